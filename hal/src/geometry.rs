//! Calibration and pose types shared by the drivers, the simulator and the perception code.
//!
//! Frames (docs/frames.md): the robot frame has Z forward, Y left and "up" vertical, origin on
//! the floor at the centre of rotation; 3-D robot vectors are `[forward, left, up]` in mm.
//! Camera frames follow OpenCV: x right, y down, z along the optical axis.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics with OpenCV's radial-tangential distortion `[k1, k2, p1, p2, k3]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default)]
    pub distortion: [f64; 5],
}

impl Intrinsics {
    /// Apply the distortion model to normalized image coordinates.
    pub fn distort(&self, xn: f64, yn: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = xn * xn + yn * yn;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
        let yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
        (xd, yd)
    }

    /// Pixel of a point in the camera frame; `None` behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<Vector2<f64>> {
        if p.z <= 1e-9 {
            return None;
        }
        let (xd, yd) = self.distort(p.x / p.z, p.y / p.z);
        Some(Vector2::new(self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Normalized, undistorted coordinates of a pixel; the ray through the pixel is
    /// `(x, y, 1)` in the camera frame. Newton's method on the distortion model, from the
    /// distorted coordinates; `None` where the model cannot be inverted (it folds over there,
    /// or the iteration does not reach the pixel).
    pub fn unproject(&self, u: f64, v: f64) -> Option<Vector2<f64>> {
        let target = Vector2::new((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        if !(target.x.is_finite() && target.y.is_finite()) {
            return None;
        }
        if self.distortion.iter().all(|&k| k == 0.0) {
            return Some(target);
        }
        // Newton converges quadratically: iterate to round-off, accept anything within 1e-4 px.
        let accept = 1e-4 / self.fx.max(self.fy);
        let mut p = target;
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            let (dx, dy) = self.distort(p.x, p.y);
            let residual = Vector2::new(dx, dy) - target;
            let jacobian = self.distortion_jacobian(p.x, p.y);
            // A non-positive determinant means the model folds over: no unique ray.
            if jacobian.determinant() <= 0.0 {
                return None;
            }
            best = residual.amax();
            if best < 1e-13 {
                return Some(p);
            }
            p -= jacobian.try_inverse()? * residual;
            if !(p.x.is_finite() && p.y.is_finite()) {
                return None;
            }
        }
        (best < accept).then_some(p)
    }

    /// ∂(distorted)/∂(undistorted) at normalized coordinates `(x, y)`.
    fn distortion_jacobian(&self, x: f64, y: f64) -> nalgebra::Matrix2<f64> {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2); // ∂radial/∂(r²)
        let cross = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y;
        nalgebra::Matrix2::new(
            radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x,
            cross,
            cross,
            radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x,
        )
    }

    /// Every problem with these intrinsics, keys under `key_prefix`: sizes 1..=8192, finite
    /// positive focal lengths, the principal point inside the image, a distortion model that
    /// can be inverted over the whole image.
    pub fn problems(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = crate::problems::Problems::new(key_prefix);
        for (name, v) in [("width", self.width), ("height", self.height)] {
            p.check(name, (1..=8192).contains(&v), format!("{v} is outside 1..=8192 pixels"));
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            p.check(name, v.is_finite() && v > 0.0, "focal length must be a positive number");
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        p.check("cx", self.cx.is_finite() && (0.0..=w).contains(&self.cx), "must lie in 0..=width");
        p.check(
            "cy",
            self.cy.is_finite() && (0.0..=h).contains(&self.cy),
            "must lie in 0..=height",
        );
        if p.finite("distortion", &self.distortion) && p.is_empty() {
            let border = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h), (w / 2.0, 0.0), (0.0, h / 2.0)];
            let invertible = border.iter().all(|&(u, v)| self.unproject(u, v).is_some());
            p.check("distortion", invertible, "cannot be inverted over the image (folds over)");
        }
        p.into_vec()
    }
}

/// Where a camera sits on the robot. Position `[forward, left, up]` in mm from the robot
/// origin; with all angles zero the optical axis points forward, image x to the robot's right
/// and image y down. Yaw turns the axis left (counter-clockwise), pitch tilts it down, roll
/// turns the image clockwise about the optical axis as the camera sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mount {
    pub position_mm: [f64; 3],
    #[serde(default)]
    pub yaw_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub roll_deg: f64,
}

impl Mount {
    /// Rotation taking camera-frame vectors into the robot frame.
    pub fn rotation(&self) -> Rotation3<f64> {
        // Columns: the camera's x (right), y (down), z (forward) in robot axes.
        let base = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_deg.to_radians());
        let pitch = Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch_deg.to_radians());
        let roll = Rotation3::from_axis_angle(&Vector3::z_axis(), self.roll_deg.to_radians());
        yaw * pitch * base * roll
    }

    /// The transform taking camera-frame points into the robot frame.
    pub fn robot_from_camera(&self) -> Isometry3<f64> {
        let [f, l, u] = self.position_mm;
        Isometry3::from_parts(
            Translation3::new(f, l, u),
            UnitQuaternion::from_rotation_matrix(&self.rotation()),
        )
    }
}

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

/// A planar pose or motion: `z_mm` forward, `y_mm` left, `theta_rad` counter-clockwise.
/// As a motion it is expressed in the frame of the pose it starts from.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    pub z_mm: f64,
    pub y_mm: f64,
    pub theta_rad: f64,
}

impl Pose2 {
    pub fn new(z_mm: f64, y_mm: f64, theta_rad: f64) -> Self {
        Pose2 { z_mm, y_mm, theta_rad }
    }

    /// `self ⊕ motion`: the pose reached by doing `motion` (in this pose's frame).
    pub fn compose(&self, motion: &Pose2) -> Pose2 {
        let (s, c) = self.theta_rad.sin_cos();
        Pose2 {
            z_mm: self.z_mm + c * motion.z_mm - s * motion.y_mm,
            y_mm: self.y_mm + s * motion.z_mm + c * motion.y_mm,
            theta_rad: wrap_angle(self.theta_rad + motion.theta_rad),
        }
    }

    /// The inverse motion: `p.compose(&p.inverse())` is the identity.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta_rad.sin_cos();
        Pose2 {
            z_mm: -(c * self.z_mm + s * self.y_mm),
            y_mm: s * self.z_mm - c * self.y_mm,
            theta_rad: wrap_angle(-self.theta_rad),
        }
    }

    /// The motion from `self` to `other`, in `self`'s frame.
    pub fn between(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// A point `[z, y]` in this pose's frame, expressed in the parent frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta_rad.sin_cos();
        [self.z_mm + c * p[0] - s * p[1], self.y_mm + s * p[0] + c * p[1]]
    }

    /// This planar pose as a 3-D transform in robot axes (`[forward, left, up]`).
    pub fn to_isometry3(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.z_mm, self.y_mm, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.theta_rad),
        )
    }
}

/// An angle in (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut x = a.rem_euclid(std::f64::consts::TAU);
    if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Intrinsics {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 500.0,
            fy: 500.0,
            cx: 320.0,
            cy: 240.0,
            distortion: [-0.2, 0.05, 0.001, -0.001, 0.0],
        }
    }

    #[test]
    fn unproject_inverts_project() {
        let k = cam();
        for &(x, y) in &[(0.1, -0.2), (-0.5, 0.3), (0.0, 0.0), (0.4, 0.4)] {
            let px = k.project(&Vector3::new(x, y, 1.0)).unwrap();
            let back = k.unproject(px.x, px.y).unwrap();
            assert!((back.x - x).abs() < 1e-9 && (back.y - y).abs() < 1e-9, "{x},{y} -> {back}");
        }
    }

    #[test]
    fn strong_distortion_is_inverted_or_refused() {
        let mut k = cam();
        k.fx = 300.0;
        k.fy = 300.0;
        k.distortion = [-0.3, 0.1, 0.0, 0.0, 0.0];
        let back = k.unproject(0.0, 0.0).unwrap();
        let px = k.project(&Vector3::new(back.x, back.y, 1.0)).unwrap();
        assert!(px.x.abs() < 1e-3 && px.y.abs() < 1e-3, "{px}");
        k.distortion = [-0.4, 0.2, 0.0, 0.0, -0.05];
        assert_eq!(k.unproject(0.0, 0.0), None);
        assert!(k.problems("cam").iter().any(|(key, _)| key == "cam.distortion"));
        assert!(cam().problems("cam").is_empty());
        let huge = Intrinsics { width: u32::MAX, ..cam() };
        assert_eq!(huge.problems("cam")[0].0, "cam.width");
    }

    #[test]
    fn level_mount_maps_optical_axis_forward() {
        let m = Mount {
            position_mm: [100.0, 50.0, 300.0],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
        };
        let t = m.robot_from_camera();
        let ahead = t * Point3::new(0.0, 0.0, 1000.0);
        assert!((ahead - Point3::new(1100.0, 50.0, 300.0)).norm() < 1e-9);
        let right = t.rotation * Vector3::x();
        assert!((right - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        let down = t.rotation * Vector3::y();
        assert!((down - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn pitch_tilts_down_and_yaw_turns_left() {
        let m = Mount { position_mm: [0.0; 3], yaw_deg: 0.0, pitch_deg: 30.0, roll_deg: 0.0 };
        let axis = m.rotation() * Vector3::z();
        assert!(axis.z < -0.49 && axis.x > 0.86);
        let m = Mount { position_mm: [0.0; 3], yaw_deg: 90.0, pitch_deg: 0.0, roll_deg: 0.0 };
        let axis = m.rotation() * Vector3::z();
        assert!((axis - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn pose_compose_inverse_between() {
        let a = Pose2::new(1000.0, -200.0, 0.7);
        let m = Pose2::new(450.0, 12.0, -0.3);
        let b = a.compose(&m);
        let back = a.between(&b);
        assert!((back.z_mm - m.z_mm).abs() < 1e-9);
        assert!((back.y_mm - m.y_mm).abs() < 1e-9);
        assert!((back.theta_rad - m.theta_rad).abs() < 1e-12);
        let id = a.compose(&a.inverse());
        assert!(id.z_mm.abs() < 1e-9 && id.y_mm.abs() < 1e-9 && id.theta_rad.abs() < 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.1) + 0.1).abs() < 1e-15);
    }
}
