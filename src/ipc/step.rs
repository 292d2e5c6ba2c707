//! `dsloc/step`: what each sensor made of the last move, the fusion's decision and the timings.

use super::{text, Topic, IPC_VERSION};
use dsloc_hal::{Move, Odometry, Pose2};
use iceoryx2::prelude::*;

/// The service's name.
pub const STEP_SERVICE: &str = "dsloc/step";

/// One sensor's estimate of the last move, in the robot frame at the move's start (REP-103:
/// metres, x forward, y left, yaw CCW). `#[repr(C)]`; 112 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_SensorReport_v1")]
pub struct SensorReport {
    /// 1 when the sensor gave an estimate, 0 when it failed (see `failure`).
    pub valid: u32,
    /// TrICP: the profile points kept by the trimming; SIFT: the inlier matches.
    pub support: u32,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    /// The sensor's uncertainty U in [0, 1] (1 when it failed).
    pub uncertainty: f64,
    /// Time the sensor's path took, ms.
    pub time_ms: f64,
    /// Why there is no estimate, NUL-padded ASCII (empty when valid).
    pub failure: [u8; 64],
}

impl SensorReport {
    /// A sensor's result: its estimate and its support (matched points or inliers), or why
    /// it has none.
    pub fn new(
        estimate: Result<(Pose2, u32), &dyn std::fmt::Display>,
        uncertainty: f64,
        time_ms: f64,
    ) -> SensorReport {
        let (valid, support, motion, failure) = match estimate {
            Ok((m, support)) => (1, support, m, [0; 64]),
            Err(why) => (0, 0, Pose2::default(), text::fixed(&why.to_string())),
        };
        SensorReport {
            valid,
            support,
            x_m: motion.z_mm * 1e-3,
            y_m: motion.y_mm * 1e-3,
            yaw_rad: motion.theta_rad,
            uncertainty,
            time_ms,
            failure,
        }
    }

    /// The estimate in mm and rad, when there is one.
    pub fn motion(&self) -> Option<Pose2> {
        (self.valid == 1).then(|| Pose2::new(self.x_m * 1e3, self.y_m * 1e3, self.yaw_rad))
    }

    /// Why there is no estimate.
    pub fn failure(&self) -> &str {
        text::read(&self.failure)
    }
}

/// One localization step. `#[repr(C)]`; 368 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_StepReport_v1")]
pub struct StepReport {
    /// [`IPC_VERSION`] of the sender.
    pub version: u32,
    /// Flags: bit 0 [`Self::NOT_LOCALIZED`], bit 1 [`Self::SIMULATED`].
    pub flags: u32,
    /// Steps localized since the daemon started (the first view is step 0).
    pub step: u64,
    /// Capture time of the step's laser frame, CLOCK_MONOTONIC ns (device clock).
    pub stamp_ns: u64,
    /// The move before this step: 0 none, 1 translate (`move_value` m), 2 rotate (rad).
    pub move_kind: u32,
    pub _reserved: u32,
    pub move_value: f64,
    /// The wheel odometry of that move (x, y m; yaw rad).
    pub odometry: [f64; 3],
    pub laser: SensorReport,
    pub vision: SensorReport,
    /// The fused estimate of the move (x, y m; yaw rad); zeros when not localized.
    pub fused: [f64; 3],
    /// Dempster's conflict K on the Tz and the θ lines.
    pub conflict: [f64; 2],
    /// Mass left on the whole frame, m(Θ), on the Tz and the θ lines.
    pub frame_mass: [f64; 2],
    /// From the capture request to the frames' arrival, ms.
    pub capture_ms: f64,
    /// Laser and vision paths (in parallel) and the fusion, ms.
    pub localize_ms: f64,
    /// From the capture request to the pose's publication, ms.
    pub capture_to_publish_ms: f64,
}

impl StepReport {
    /// Flag: the fusion gave no pose (the robot did not move on it).
    pub const NOT_LOCALIZED: u32 = 1;
    /// Flag: the devices are the simulator's, not a robot's.
    pub const SIMULATED: u32 = super::SIMULATED;

    /// A report of step `step` after `mv` (none for the first view), before the fusion and
    /// the timings are filled in.
    pub fn new(step: u64, stamp_ns: u64, mv: Option<&Move>, odometry: &Odometry) -> StepReport {
        let (move_kind, move_value) = match mv {
            None => (0, 0.0),
            Some(Move::Translate { mm }) => (1, mm * 1e-3),
            Some(Move::Rotate { rad }) => (2, *rad),
        };
        let empty = SensorReport::new(Err(&""), 1.0, 0.0);
        StepReport {
            version: IPC_VERSION,
            flags: StepReport::NOT_LOCALIZED,
            step,
            stamp_ns,
            move_kind,
            _reserved: 0,
            move_value,
            odometry: [odometry.dz_mm * 1e-3, odometry.dy_mm * 1e-3, odometry.dtheta_rad],
            laser: empty,
            vision: empty,
            fused: [0.0; 3],
            conflict: [0.0; 2],
            frame_mass: [1.0; 2],
            capture_ms: 0.0,
            localize_ms: 0.0,
            capture_to_publish_ms: 0.0,
        }
    }

    /// The fused move in mm and rad, when localized.
    pub fn fused_motion(&self) -> Option<Pose2> {
        (self.flags & StepReport::NOT_LOCALIZED == 0)
            .then(|| Pose2::new(self.fused[0] * 1e3, self.fused[1] * 1e3, self.fused[2]))
    }
}

impl Topic for StepReport {
    const SERVICE: &'static str = STEP_SERVICE;
}
