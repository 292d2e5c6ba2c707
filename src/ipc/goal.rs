//! `dsloc/goal`: where other processes send the robot.

use super::{Topic, IPC_VERSION};
use dsloc_hal::Pose2;
use iceoryx2::prelude::*;

/// The service's name.
pub const GOAL_SERVICE: &str = "dsloc/goal";

/// A goal in the map frame (REP-103: metres, x forward from the start pose, y left, yaw CCW).
/// `#[repr(C)]`; 48 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_GoalRequest_v1")]
pub struct GoalRequest {
    /// [`IPC_VERSION`] of the sender; the daemon ignores other versions (and logs them).
    pub version: u32,
    /// 0: go to the pose (after the goals before it); 1: cancel every goal and stand still.
    pub kind: u32,
    /// The sender's own count, echoed in the daemon's log.
    pub sequence: u64,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    /// 1: turn to `yaw_rad` at the goal; 0: any heading.
    pub use_yaw: u32,
    pub _reserved: u32,
}

impl GoalRequest {
    pub const GO_TO: u32 = 0;
    pub const CANCEL: u32 = 1;

    /// Go to `pose` (mm, rad), with or without its heading.
    pub fn go_to(sequence: u64, pose: &Pose2, use_yaw: bool) -> GoalRequest {
        GoalRequest {
            version: IPC_VERSION,
            kind: GoalRequest::GO_TO,
            sequence,
            x_m: pose.z_mm * 1e-3,
            y_m: pose.y_mm * 1e-3,
            yaw_rad: pose.theta_rad,
            use_yaw: u32::from(use_yaw),
            _reserved: 0,
        }
    }

    /// Cancel every goal.
    pub fn cancel(sequence: u64) -> GoalRequest {
        GoalRequest {
            kind: GoalRequest::CANCEL,
            ..GoalRequest::go_to(sequence, &Pose2::default(), false)
        }
    }

    /// The goal pose in mm and rad.
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x_m * 1e3, self.y_m * 1e3, self.yaw_rad)
    }
}

impl Topic for GoalRequest {
    const SERVICE: &'static str = GOAL_SERVICE;
}
