//! Goals from other processes (`dsloc/goal`) are checked before the mission takes them: any
//! process of the daemon's user can publish, so a goal is outside input like a file.

use super::mission::Goal;
use crate::ipc::{GoalRequest, IPC_VERSION};
use dsloc_hal::Pose2;
use std::time::Instant;

/// What a valid request asks of the mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalCommand {
    /// Pursue this goal after the ones queued.
    GoTo(Goal),
    /// Drop every goal and stand still.
    Cancel,
}

/// Why a goal request was refused; the robot's goals stay as they were.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GoalRefused {
    /// The sender speaks another version of the IPC types.
    #[error("IPC version {0} (expected {IPC_VERSION})")]
    Version(u32),
    /// `kind` is neither go-to (0) nor cancel (1).
    #[error("unknown kind {0} (0 go to, 1 cancel)")]
    UnknownKind(u32),
    /// `use_yaw` is neither 0 nor 1.
    #[error("use_yaw {0} is neither 0 nor 1")]
    UseYaw(u32),
    /// x, y or yaw is NaN or infinite.
    #[error("x, y or yaw is not a finite number")]
    NotFinite,
    /// Farther from the robot's pose than `daemon.max_goal_distance_m`.
    #[error("{} m away (daemon.max_goal_distance_m {} m)", metres(*.distance_m, f64::ceil), metres(*.limit_m, f64::floor))]
    TooFar {
        /// From the robot's current pose to the goal, m.
        distance_m: f64,
        limit_m: f64,
    },
}

/// A distance printed short whatever its size (a refusal fits a status detail of 96 bytes),
/// rounded to the millimetre by `round` (up for the distance, down for the limit, so that one
/// never reads as the other), trailing zeros left out.
fn metres(m: f64, round: fn(f64) -> f64) -> String {
    if m.abs() >= 1e6 {
        return format!("{m:.2e}");
    }
    let text = format!("{:.3}", round(m * 1e3) / 1e3);
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Refusals logged and noted per second at most, in a burst and on average: any process can
/// send goals, and one sending nonsense in a loop must not flood the journal or the status.
const REFUSALS_PER_S: f64 = 10.0;

/// A token bucket over the refusals that are logged and noted.
#[derive(Debug, Clone, Default)]
pub struct RefusalGate {
    /// Refusals that may still be said now, up to [`REFUSALS_PER_S`].
    tokens: f64,
    /// When `tokens` was last brought up to date; `None` before the first refusal.
    at: Option<Instant>,
    /// Refusals not said since the last one that was.
    unsaid: u64,
}

impl RefusalGate {
    /// Whether a refusal at `now` is said; if so, how many before it were not.
    pub fn admit(&mut self, now: Instant) -> Option<u64> {
        let elapsed =
            self.at.map_or(f64::INFINITY, |t| now.saturating_duration_since(t).as_secs_f64());
        self.tokens = (self.tokens + elapsed * REFUSALS_PER_S).min(REFUSALS_PER_S);
        self.at = Some(now);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            Some(std::mem::take(&mut self.unsaid))
        } else {
            self.unsaid += 1;
            None
        }
    }
}

/// The status note of a refused goal: `goal N refused: WHY`.
pub fn refusal_note(sequence: u64, why: &GoalRefused) -> String {
    format!("goal {sequence} refused: {why}")
}

/// The reason of a status note, when it is the refusal of goal `sequence`.
pub fn refusal_reason(detail: &str, sequence: u64) -> Option<&str> {
    detail.strip_prefix(&format!("goal {sequence} refused: "))
}

/// Check `request` against the robot's pose `robot` (mm, rad) and the distance limit.
pub fn check_goal_request(
    request: &GoalRequest,
    robot: &Pose2,
    max_goal_distance_m: f64,
) -> Result<GoalCommand, GoalRefused> {
    if request.version != IPC_VERSION {
        return Err(GoalRefused::Version(request.version));
    }
    match request.kind {
        GoalRequest::CANCEL => return Ok(GoalCommand::Cancel),
        GoalRequest::GO_TO => {}
        other => return Err(GoalRefused::UnknownKind(other)),
    }
    let use_heading = match request.use_yaw {
        0 => false,
        1 => true,
        other => return Err(GoalRefused::UseYaw(other)),
    };
    if ![request.x_m, request.y_m, request.yaw_rad].iter().all(|v| v.is_finite()) {
        return Err(GoalRefused::NotFinite);
    }
    // In metres, as sent: 1e308 m stays finite here, where in millimetres it would not.
    let distance_m = (request.x_m - robot.z_mm * 1e-3).hypot(request.y_m - robot.y_mm * 1e-3);
    if distance_m > max_goal_distance_m {
        return Err(GoalRefused::TooFar { distance_m, limit_m: max_goal_distance_m });
    }
    Ok(GoalCommand::GoTo(Goal::Pose { pose: request.pose(), use_heading }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// As another process sends it: metres (in millimetres, 1e308 m would not be finite).
    fn go_to(x_m: f64, y_m: f64) -> GoalRequest {
        GoalRequest { x_m, y_m, ..GoalRequest::go_to(7, &Pose2::new(0.0, 0.0, 0.5), true) }
    }

    #[test]
    fn a_goal_within_reach_is_taken_with_its_heading() {
        let robot = Pose2::new(1000.0, 0.0, 0.0);
        let got = check_goal_request(&go_to(40.0, 20.0), &robot, 50.0).unwrap();
        let GoalCommand::GoTo(Goal::Pose { pose, use_heading }) = got else { panic!("{got:?}") };
        assert!(use_heading);
        assert_eq!((pose.z_mm, pose.y_mm, pose.theta_rad), (40_000.0, 20_000.0, 0.5));
    }

    #[test]
    fn the_distance_counts_from_the_robot_not_the_origin() {
        let robot = Pose2::new(45_000.0, 0.0, 0.0);
        assert!(check_goal_request(&go_to(90.0, 0.0), &robot, 50.0).is_ok());
        let far = check_goal_request(&go_to(-10.0, 0.0), &robot, 50.0).unwrap_err();
        assert_eq!(far, GoalRefused::TooFar { distance_m: 55.0, limit_m: 50.0 });
    }

    #[test]
    fn a_goal_1e308_m_away_is_refused_and_said_short() {
        let e = check_goal_request(&go_to(1e308, 1e308), &Pose2::default(), 50.0).unwrap_err();
        assert!(matches!(e, GoalRefused::TooFar { distance_m, .. } if distance_m > 1e308));
        assert_eq!(e.to_string(), "1.41e308 m away (daemon.max_goal_distance_m 50 m)");
        let e = check_goal_request(&go_to(3e9, 0.0), &Pose2::default(), 50.0).unwrap_err();
        assert_eq!(e.to_string(), "3.00e9 m away (daemon.max_goal_distance_m 50 m)");
        // Just beyond: the distance rounds up, the limit down.
        let e = check_goal_request(&go_to(50.0001, 0.0), &Pose2::default(), 50.0).unwrap_err();
        assert_eq!(e.to_string(), "50.001 m away (daemon.max_goal_distance_m 50 m)");
        let e = check_goal_request(&go_to(12.3456, 0.0), &Pose2::default(), 12.3455).unwrap_err();
        assert_eq!(e.to_string(), "12.346 m away (daemon.max_goal_distance_m 12.345 m)");
    }

    #[test]
    fn unknown_kinds_flags_versions_and_nan_are_refused() {
        let robot = Pose2::default();
        let mut g = go_to(1.0, 0.0);
        g.kind = 2;
        assert_eq!(check_goal_request(&g, &robot, 50.0), Err(GoalRefused::UnknownKind(2)));
        let mut g = go_to(1.0, 0.0);
        g.use_yaw = 3;
        assert_eq!(check_goal_request(&g, &robot, 50.0), Err(GoalRefused::UseYaw(3)));
        let mut g = go_to(1.0, 0.0);
        g.version = 99;
        assert_eq!(check_goal_request(&g, &robot, 50.0), Err(GoalRefused::Version(99)));
        let mut g = go_to(1.0, 0.0);
        g.yaw_rad = f64::NAN;
        assert_eq!(check_goal_request(&g, &robot, 50.0), Err(GoalRefused::NotFinite));
    }

    #[test]
    fn refusals_are_said_ten_a_second_and_the_rest_counted() {
        let mut gate = RefusalGate::default();
        let t0 = Instant::now();
        let said: Vec<Option<u64>> = (0..25).map(|_| gate.admit(t0)).collect();
        assert!(said[..10].iter().all(|s| *s == Some(0)), "{said:?}");
        assert!(said[10..].iter().all(Option::is_none), "{said:?}");
        // 0.25 s later two more may be said; the first counts the 15 it stands for.
        let t1 = t0 + std::time::Duration::from_millis(250);
        assert_eq!((gate.admit(t1), gate.admit(t1), gate.admit(t1)), (Some(15), Some(0), None));
        // After a quiet second the burst is whole again.
        let t2 = t1 + std::time::Duration::from_secs(2);
        assert!((0..10).all(|_| gate.admit(t2).is_some()));
    }

    #[test]
    fn a_cancel_needs_no_position() {
        let mut g = GoalRequest::cancel(3);
        g.x_m = f64::NAN;
        assert_eq!(check_goal_request(&g, &Pose2::default(), 50.0), Ok(GoalCommand::Cancel));
    }

    #[test]
    fn every_refusal_fits_the_status_detail() {
        let worst = [
            GoalRefused::Version(u32::MAX),
            GoalRefused::UnknownKind(u32::MAX),
            GoalRefused::UseYaw(u32::MAX),
            GoalRefused::NotFinite,
            GoalRefused::TooFar { distance_m: f64::MAX, limit_m: 10_000.0 },
        ];
        for e in worst {
            let detail = refusal_note(u64::MAX, &e);
            assert!(detail.len() < 96, "{} bytes: {detail}", detail.len());
            assert_eq!(refusal_reason(&detail, u64::MAX), Some(e.to_string().as_str()));
            assert_eq!(refusal_reason(&detail, 1), None);
        }
    }
}
