//! The calibrations of the devices: the laser range finder (camera and laser plane) and the
//! stereo pair, with the checks that they describe one.

use super::{Intrinsics, Mount};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The laser light plane in the laser camera's frame: points X with `normal · X = distance_mm`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserPlane {
    pub normal: [f64; 3],
    pub distance_mm: f64,
}

impl LaserPlane {
    /// The unit normal and the matching distance; `None` for a zero normal.
    pub fn normalized(&self) -> Option<(Vector3<f64>, f64)> {
        let n = Vector3::from(self.normal);
        let norm = n.norm();
        if !norm.is_finite() || norm < 1e-12 {
            return None;
        }
        Some((n / norm, self.distance_mm / norm))
    }

    /// Where the camera ray `(x, y, 1)·t` meets the plane; `None` when the ray is parallel to
    /// the plane or meets it behind the camera.
    pub fn intersect_ray(&self, ray: &Vector3<f64>) -> Option<Point3<f64>> {
        let (n, d) = self.normalized()?;
        let denom = n.dot(ray);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = d / denom;
        (t > 0.0).then(|| Point3::from(ray * t))
    }
}

/// The laser structured-light range finder: its camera and the laser plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserCameraCalibration {
    pub intrinsics: Intrinsics,
    pub mount: Mount,
    pub laser_plane: LaserPlane,
}

/// The stereo pair, as OpenCV's stereoCalibrate gives it: each camera's intrinsics, the pose of
/// the right camera relative to the left (`X_right = R · X_left + T`, R as a Rodrigues vector
/// in radians) and the left camera's mount on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StereoCalibration {
    pub left: Intrinsics,
    pub right: Intrinsics,
    pub rotation_right_from_left: [f64; 3],
    pub translation_right_from_left_mm: [f64; 3],
    pub left_mount: Mount,
    /// True when the images arrive already rectified (the simulator), so no remap is needed.
    #[serde(default)]
    pub rectified: bool,
}

impl StereoCalibration {
    /// `X_right = right_from_left · X_left`.
    pub fn right_from_left(&self) -> Isometry3<f64> {
        let r = Vector3::from(self.rotation_right_from_left);
        let [tx, ty, tz] = self.translation_right_from_left_mm;
        Isometry3::from_parts(Translation3::new(tx, ty, tz), UnitQuaternion::from_scaled_axis(r))
    }

    /// The transform taking right-camera points into the robot frame.
    pub fn robot_from_right(&self) -> Isometry3<f64> {
        self.left_mount.robot_from_camera() * self.right_from_left().inverse()
    }

    /// The baseline length in mm.
    pub fn baseline_mm(&self) -> f64 {
        Vector3::from(self.translation_right_from_left_mm).norm()
    }

    /// Every problem of `calib` that keeps it from describing a stereo pair, as (key, reason)
    /// with keys under `key_prefix` (e.g. `"calibration.stereo"`).
    pub fn problems(&self, key_prefix: &str) -> Vec<(String, String)> {
        let calib = self;
        let mut p = crate::problems::Problems::new(key_prefix);
        p.extend(calib.left.problems(&p.key("left")));
        p.extend(calib.right.problems(&p.key("right")));
        let (l, r) = (&calib.left, &calib.right);
        p.check(
            "right",
            (l.width, l.height) == (r.width, r.height),
            "image size differs from left",
        );
        let rot_ok = p.finite("rotation_right_from_left", &calib.rotation_right_from_left);
        let t = calib.translation_right_from_left_mm;
        if p.finite("translation_right_from_left_mm", &t) {
            p.check(
                "translation_right_from_left_mm",
                calib.baseline_mm() > 1.0,
                "the baseline must be longer than 1 mm",
            );
        }
        if rot_ok && p.is_empty() {
            // The right camera's centre in the left camera's frame: to the right, along x.
            let c = calib.right_from_left().inverse().translation.vector;
            p.check(
                "translation_right_from_left_mm",
                c.x > 0.0 && c.x > 2.0 * c.y.abs().max(c.z.abs()),
                format!(
                    "puts the right camera at [{:.1}, {:.1}, {:.1}] mm from the left one; it \
                     must sit to its right, along its x axis",
                    c.x, c.y, c.z
                ),
            );
        }
        if rot_ok {
            let angle = Vector3::from(calib.rotation_right_from_left).norm();
            p.check(
                "rotation_right_from_left",
                angle < 0.5,
                format!("{:.1}° between the cameras is not a stereo pair", angle.to_degrees()),
            );
        }
        if calib.rectified {
            let rectified = l.distortion == [0.0; 5]
                && r.distortion == [0.0; 5]
                && l.fx == l.fy
                && (l.fx, l.fy, l.cy) == (r.fx, r.fy, r.cy)
                && calib.rotation_right_from_left == [0.0; 3]
                && t[0] < 0.0
                && t[1] == 0.0
                && t[2] == 0.0;
            p.check(
                "rectified",
                rectified,
                "rectified images need equal focal lengths and rows, no distortion, no rotation and \
                 translation [-baseline, 0, 0]",
            );
        }
        p.into_vec()
    }
}
