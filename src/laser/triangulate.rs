//! Triangulation (paper, section 3): each stripe pixel's undistorted camera ray meets the
//! calibrated laser plane; the point is carried into the robot frame and kept as `(z, y)`.
//!
//! Range is measured in the floor plane from the laser camera's position on the robot, the
//! sensor's own range (the paper's 1.7 m): the camera sits within a few centimetres of the
//! emitter, and the camera is what the calibration knows.

use super::stripe::StripePeak;
use super::ProfilePoint;
use dsloc_hal::problems::Problems;
use dsloc_hal::LaserCameraCalibration;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of triangulation (`[laser.triangulation]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TriangulationParams {
    /// Points farther than this from the laser camera (measured in the floor plane) are
    /// dropped: depth error grows with the square of the range. Default 1700 mm.
    pub max_range_mm: f64,
    /// Points nearer than this to the laser camera are dropped (the robot's own body, stray
    /// light on the lens). Default 100 mm.
    pub min_range_mm: f64,
    /// Points whose camera ray meets the laser plane at more than this angle from the plane's
    /// normal are dropped (grazing rays: tiny row errors, huge depth errors). A camera 150 mm
    /// above the plane sees a point 1.7 m away at about 85°, hence the default 88°.
    pub max_incidence_deg: f64,
}

impl Default for TriangulationParams {
    fn default() -> Self {
        TriangulationParams { max_range_mm: 1700.0, min_range_mm: 100.0, max_incidence_deg: 88.0 }
    }
}

impl TriangulationParams {
    /// Every problem as `(key path, reason)`, keys prefixed with `key_prefix` (e.g.
    /// `"laser.triangulation"`); empty when the parameters are usable.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let (lo, hi) = (self.min_range_mm, self.max_range_mm);
        p.check("min_range_mm", lo.is_finite() && lo >= 0.0, "must be a number >= 0");
        p.check(
            "max_range_mm",
            hi.is_finite() && hi > lo,
            "must be finite and beyond min_range_mm",
        );
        let a = self.max_incidence_deg;
        p.check("max_incidence_deg", a > 0.0 && a < 90.0, "must be within (0, 90)");
        p.into_vec()
    }
}

/// Why a calibration cannot triangulate the stripe.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TriangulationError {
    /// The laser plane's normal is zero or not finite, or its distance is not finite.
    #[error("laser plane unusable: normal {normal:?}, distance {distance_mm} mm")]
    InvalidPlane {
        /// The calibrated normal.
        normal: [f64; 3],
        /// The calibrated distance, mm.
        distance_mm: f64,
    },
    /// The laser plane passes through the camera centre: every ray meets it at the centre.
    #[error("laser plane passes {distance_mm:.2} mm from the camera centre: no triangulation")]
    DegeneratePlane {
        /// Distance of the camera centre from the plane, mm.
        distance_mm: f64,
    },
    /// The intrinsics have a zero image size or non-positive or non-finite focal lengths.
    #[error("laser camera intrinsics unusable ({width}x{height}, fx {fx}, fy {fy})")]
    InvalidIntrinsics {
        /// Calibrated image width.
        width: u32,
        /// Calibrated image height.
        height: u32,
        /// Focal length x, pixels.
        fx: f64,
        /// Focal length y, pixels.
        fy: f64,
    },
    /// The frame's size differs from the calibrated image size.
    #[error(
        "laser frame is {frame_width}x{frame_height} but the calibration is for \
         {calibration_width}x{calibration_height}"
    )]
    MismatchedCalibration {
        /// Frame width, pixels.
        frame_width: u32,
        /// Frame height, pixels.
        frame_height: u32,
        /// Calibrated width, pixels.
        calibration_width: u32,
        /// Calibrated height, pixels.
        calibration_height: u32,
    },
    /// A stripe peak lies outside the calibrated image (it came from a differently sized
    /// frame).
    #[error("stripe peak at column {column}, row {row} outside the calibrated {width}x{height}")]
    OutsideImage {
        /// The peak's column.
        column: u32,
        /// The peak's row.
        row: f64,
        /// Calibrated width, pixels.
        width: u32,
        /// Calibrated height, pixels.
        height: u32,
    },
}

/// Check that a `width` × `height` frame is what `calib` was made for.
pub fn check_frame_size(
    calib: &LaserCameraCalibration,
    width: u32,
    height: u32,
) -> Result<(), TriangulationError> {
    let k = &calib.intrinsics;
    if (k.width, k.height) != (width, height) {
        return Err(TriangulationError::MismatchedCalibration {
            frame_width: width,
            frame_height: height,
            calibration_width: k.width,
            calibration_height: k.height,
        });
    }
    Ok(())
}

/// Profile points in the robot frame, one per usable peak, in peak order. Peaks whose ray
/// misses the plane (parallel, behind the camera), meets it at a grazing angle, or lands out of
/// the range gate give no point; a calibration that cannot triangulate at all is an error.
pub fn triangulate(
    peaks: &[StripePeak],
    calib: &LaserCameraCalibration,
    params: &TriangulationParams,
) -> Result<Vec<ProfilePoint>, TriangulationError> {
    let k = &calib.intrinsics;
    let focal_ok = [k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) && k.fx > 0.0;
    if !focal_ok || k.fy <= 0.0 || k.width == 0 || k.height == 0 {
        return Err(TriangulationError::InvalidIntrinsics {
            width: k.width,
            height: k.height,
            fx: k.fx,
            fy: k.fy,
        });
    }
    let plane = &calib.laser_plane;
    let Some((n, d)) = plane.normalized().filter(|(_, d)| d.is_finite()) else {
        return Err(TriangulationError::InvalidPlane {
            normal: plane.normal,
            distance_mm: plane.distance_mm,
        });
    };
    if d.abs() < 1.0 {
        return Err(TriangulationError::DegeneratePlane { distance_mm: d.abs() });
    }
    let robot_from_camera = calib.mount.robot_from_camera();
    let [cam_z, cam_y, _] = calib.mount.position_mm;
    let cos_max = params.max_incidence_deg.to_radians().cos();
    let mut out = Vec::with_capacity(peaks.len());
    for p in peaks {
        let outside = p.row < -1.0 || p.row > f64::from(k.height);
        if p.column >= k.width || (p.row.is_finite() && outside) {
            return Err(TriangulationError::OutsideImage {
                column: p.column,
                row: p.row,
                width: k.width,
                height: k.height,
            });
        }
        if !p.row.is_finite() {
            continue;
        }
        // Pixels where the distortion model cannot be inverted give no point.
        let Some(xy) = k.unproject(f64::from(p.column), p.row) else { continue };
        let ray = Vector3::new(xy.x, xy.y, 1.0);
        let cos = n.dot(&ray).abs() / ray.norm();
        if cos.is_nan() || cos < cos_max {
            continue;
        }
        let Some(pc) = plane.intersect_ray(&ray) else { continue };
        let pr = robot_from_camera * pc;
        let range = (pr.x - cam_z).hypot(pr.y - cam_y);
        let finite = pr.x.is_finite() && pr.y.is_finite();
        if !finite || range < params.min_range_mm || range > params.max_range_mm {
            continue;
        }
        out.push(ProfilePoint {
            z_mm: pr.x,
            y_mm: pr.y,
            column: p.column,
            row: p.row,
            quality: p.quality,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsloc_hal::sim::default_rig;
    use nalgebra::Point3;

    fn peak(column: u32, row: f64) -> StripePeak {
        StripePeak { column, row, height: 100.0, quality: 30.0 }
    }

    /// The pixel where the camera sees robot point `[z, y]` on the default plane.
    fn pixel_of(calib: &LaserCameraCalibration, z: f64, y: f64) -> (f64, f64) {
        let p = Point3::new(z, y, 150.0);
        let pc = calib.mount.robot_from_camera().inverse() * p;
        let px = calib.intrinsics.project(&pc.coords).unwrap();
        (px.x, px.y)
    }

    #[test]
    fn projected_points_come_back() {
        let calib = default_rig().laser;
        for &(z, y) in &[(600.0, 0.0), (1000.0, 300.0), (1500.0, -600.0), (400.0, 150.0)] {
            let (u, v) = pixel_of(&calib, z, y);
            // Peaks sit on integer columns: move the target along the column's ray instead.
            let col = u.round();
            let pts = triangulate(&[peak(col as u32, v)], &calib, &Default::default()).unwrap();
            assert_eq!(pts.len(), 1);
            let back = pixel_of(&calib, pts[0].z_mm, pts[0].y_mm);
            assert!((back.0 - col).abs() < 1e-6 && (back.1 - v).abs() < 1e-6, "{back:?}");
            if (u - col).abs() < 1e-9 {
                assert!((pts[0].z_mm - z).abs() < 1e-6 && (pts[0].y_mm - y).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn range_and_grazing_gates() {
        let calib = default_rig().laser;
        let (u, v) = pixel_of(&calib, 2500.0, 0.0);
        let pts = triangulate(&[peak(u.round() as u32, v)], &calib, &Default::default()).unwrap();
        assert!(pts.is_empty(), "beyond 1.7 m");
        let wide = TriangulationParams { max_range_mm: 5000.0, ..Default::default() };
        let pts = triangulate(&[peak(u.round() as u32, v)], &calib, &wide).unwrap();
        assert_eq!(pts.len(), 1);
        let steep = TriangulationParams { max_incidence_deg: 80.0, ..wide };
        assert!(triangulate(&[peak(u.round() as u32, v)], &calib, &steep).unwrap().is_empty());
        // Rows above the horizon look away from the plane: behind the camera.
        let pts = triangulate(&[peak(320, 5.0)], &calib, &wide).unwrap();
        assert!(pts.is_empty());
        let bad = [peak(10, f64::NAN), peak(11, f64::INFINITY)];
        assert!(triangulate(&bad, &calib, &wide).unwrap().is_empty());
    }

    #[test]
    fn unusable_calibrations_are_errors() {
        let good = default_rig().laser;
        let mut c = good;
        c.laser_plane.normal = [0.0; 3];
        let e = triangulate(&[peak(1, 300.0)], &c, &Default::default());
        assert!(matches!(e, Err(TriangulationError::InvalidPlane { .. })));
        let mut c = good;
        c.laser_plane.distance_mm = 0.0;
        let e = triangulate(&[], &c, &Default::default());
        assert!(matches!(e, Err(TriangulationError::DegeneratePlane { .. })));
        let mut c = good;
        c.intrinsics.fx = 0.0;
        let e = triangulate(&[], &c, &Default::default());
        assert!(matches!(e, Err(TriangulationError::InvalidIntrinsics { .. })));
        let e = triangulate(&[peak(640, 300.0)], &good, &Default::default());
        assert!(matches!(e, Err(TriangulationError::OutsideImage { .. })));
        let e = check_frame_size(&good, 320, 240).unwrap_err();
        assert!(e.to_string().contains("320x240") && e.to_string().contains("640x480"), "{e}");
        assert!(check_frame_size(&good, 640, 480).is_ok());
    }

    #[test]
    fn params_validate() {
        assert!(TriangulationParams::default().validate("laser.triangulation").is_empty());
        let p = TriangulationParams {
            max_range_mm: 50.0,
            max_incidence_deg: 90.0,
            ..Default::default()
        };
        let keys: Vec<String> = p.validate("t").into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["t.max_range_mm", "t.max_incidence_deg"]);
    }
}
