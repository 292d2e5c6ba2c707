//! Calibration and pose types shared by the drivers, the simulator and the perception code.
//!
//! Frames (docs/frames.md): the robot frame has Z forward, Y left and "up" vertical, origin on
//! the floor at the centre of rotation; 3-D robot vectors are `[forward, left, up]` in mm.
//! Camera frames follow OpenCV: x right, y down, z along the optical axis.
//!
//! Here: a camera's [`Mount`] on the robot and the planar [`Pose2`]. The camera model
//! ([`Intrinsics`]) is in `geometry/intrinsics.rs`, the laser range finder's and the stereo
//! pair's calibrations in `geometry/calibration.rs`.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

mod calibration;
mod intrinsics;
#[cfg(test)]
mod tests;

pub use calibration::{LaserCameraCalibration, LaserPlane, StereoCalibration};
pub use intrinsics::Intrinsics;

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
