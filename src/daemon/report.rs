//! What one step publishes: the pose, the step report and the recording's copy of both.

use crate::fusion::Gated;
use crate::ipc::{text, PoseStamped, SensorReport, StepReport};
use crate::laser::LaserEvidence;
use crate::localize::Localized;
use crate::vision::VisionEvidence;
use dsloc_hal::{Move, Odometry, Pose2};
use nalgebra::Matrix3;
use serde_json::json;
use std::time::Duration;

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn sensor_report(
    estimate: Result<(Pose2, u32), &dyn std::fmt::Display>,
    uncertainty: f64,
    gated: Option<&Gated>,
    time: Duration,
) -> SensorReport {
    let mut r = SensorReport::new(estimate, uncertainty, ms(time));
    if let Some(g) = gated {
        // The estimate stays visible; it counted for nothing.
        r.uncertainty = 1.0;
        r.failure = text::fixed(&format!("gated: {g}"));
    }
    r
}

fn laser_report(e: &LaserEvidence, gated: Option<&Gated>, time: Duration) -> SensorReport {
    let estimate = match &e.estimate {
        Ok(est) => Ok((est.motion, est.kept_pairs as u32)),
        Err(why) => Err(why as &dyn std::fmt::Display),
    };
    sensor_report(estimate, e.uncertainty, gated, time)
}

fn vision_report(e: &VisionEvidence, gated: Option<&Gated>, time: Duration) -> SensorReport {
    let estimate = match &e.estimate {
        Ok(est) => Ok((est.motion, est.inliers as u32)),
        Err(why) => Err(why as &dyn std::fmt::Display),
    };
    sensor_report(estimate, e.uncertainty, gated, time)
}

/// The step report of `localized` (step `step`, after `moved` when the base moved).
pub(super) fn step_report(
    step: u64,
    stamp_ns: u64,
    moved: Option<&(Move, Odometry)>,
    localized: &Localized,
) -> StepReport {
    let odometry = moved.map(|(_, o)| *o).unwrap_or_default();
    let mut r = StepReport::new(step, stamp_ns, moved.map(|(m, _)| m), &odometry);
    r.laser = laser_report(&localized.laser, localized.laser_gated.as_ref(), localized.laser_time);
    r.vision =
        vision_report(&localized.vision, localized.vision_gated.as_ref(), localized.vision_time);
    if let Ok(f) = &localized.fused {
        r.fused = [f.motion.z_mm * 1e-3, f.motion.y_mm * 1e-3, f.motion.theta_rad];
        r.conflict = [f.tz.conflict, f.theta.conflict];
        r.frame_mass = [f.tz.frame_mass, f.theta.frame_mass];
    }
    if localized.accepted.is_ok() {
        r.flags &= !StepReport::NOT_LOCALIZED;
    }
    r.localize_ms = ms(localized.laser_time.max(localized.vision_time) + localized.fusion_time);
    r
}

/// The pose to publish: the localized one, or dead reckoning flagged as not localized.
pub(super) fn pose_stamped(
    sequence: u64,
    stamp_ns: u64,
    pose: &Pose2,
    covariance: &Matrix3<f64>,
    localized: bool,
) -> PoseStamped {
    let flags = if localized { 0 } else { PoseStamped::NOT_LOCALIZED };
    PoseStamped::new(sequence, stamp_ns, pose, covariance, flags)
}

/// The step report as JSON for the recording, with the attempt's context.
pub(super) fn step_json(
    r: &StepReport,
    attempt: u32,
    refusal: Option<String>,
) -> serde_json::Value {
    let sensor = |s: &SensorReport| {
        json!({
            "valid": s.valid == 1, "support": s.support, "x_m": s.x_m, "y_m": s.y_m,
            "yaw_rad": s.yaw_rad, "uncertainty": s.uncertainty, "time_ms": s.time_ms,
            "failure": s.failure(),
        })
    };
    json!({
        "step": r.step, "attempt": attempt, "localized": r.flags & StepReport::NOT_LOCALIZED == 0,
        "refusal": refusal, "move_kind": r.move_kind, "move_value": r.move_value,
        "odometry": r.odometry, "laser": sensor(&r.laser), "vision": sensor(&r.vision),
        "fused": r.fused, "conflict": r.conflict, "frame_mass": r.frame_mass,
        "capture_ms": r.capture_ms, "localize_ms": r.localize_ms,
        "capture_to_publish_ms": r.capture_to_publish_ms,
    })
}
