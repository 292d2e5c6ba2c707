//! `[daemon]`: the loop's goals, timeouts and recovery (the daemon re-exports these types).

use dsloc_hal::problems::Problems;
use dsloc_hal::serial::CONTROLLER_WATCHDOG_MS;
use dsloc_hal::Pose2;
use serde::{Deserialize, Serialize};

/// `[daemon]` in the configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaemonParams {
    /// iceoryx2 prefix of every shared-memory resource ("" = iceoryx2's default, `iox2_`).
    pub ipc_prefix: String,
    /// The route to follow after start: waypoints, or fixed moves.
    pub route: RouteParams,
    /// After the route and every received goal: exit (true), or stand and wait for goals.
    pub exit_when_done: bool,
    /// How long one move may take before it counts as failed, s.
    pub move_timeout_s: f64,
    /// How long a capture may take (both cameras, retries included) before the sensor
    /// counts as missing for the step, s.
    pub capture_timeout_s: f64,
    /// Captures retried after a camera error, per step and camera.
    pub capture_retries: u32,
    /// Re-localizations from the same place after a failed or refused one, before the
    /// daemon gives up the goals and stands (state fault) until a new goal (it re-anchors on
    /// dead reckoning) or a restart.
    pub localization_retries: u32,
    /// First and longest wait between reconnection attempts to the wheel controller, ms.
    pub reconnect_initial_ms: u64,
    pub reconnect_max_ms: u64,
    /// The loop counts as stalled when a state other than a move lasts this long, s: the
    /// base is stopped and the systemd watchdog is no longer fed.
    pub stall_timeout_s: f64,
    /// How often the controller hears a heartbeat while the base stands, ms.
    pub heartbeat_interval_ms: u64,
    /// Goals on `dsloc/goal` farther than this from the robot's pose are refused, m.
    pub max_goal_distance_m: f64,
}

impl Default for DaemonParams {
    fn default() -> Self {
        DaemonParams {
            ipc_prefix: String::new(),
            route: RouteParams::default(),
            exit_when_done: false,
            move_timeout_s: 30.0,
            capture_timeout_s: 3.0,
            capture_retries: 2,
            localization_retries: 3,
            reconnect_initial_ms: 100,
            reconnect_max_ms: 5000,
            stall_timeout_s: 10.0,
            heartbeat_interval_ms: 200,
            max_goal_distance_m: 50.0,
        }
    }
}

/// `[daemon.route]`: at most one of the two lists.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteParams {
    /// Poses to reach in turn, in the map frame (the start pose is the origin).
    pub waypoints: Vec<Waypoint>,
    /// Moves to make in turn, open loop: "T<mm>" translates, "R<degrees>" rotates (CCW
    /// positive). Each is checked against `[planner]`'s bounds.
    pub moves: Vec<String>,
    /// Start the route again once it is done (a patrol), instead of going on to received goals.
    pub repeat: bool,
}

/// A goal pose: mm, mm, degrees (the heading is turned to when `theta_deg` is given).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    pub z_mm: f64,
    pub y_mm: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
}

impl Waypoint {
    /// The pose (heading 0 when none is given) and whether the heading counts.
    pub fn goal(&self) -> (Pose2, bool) {
        let theta = self.theta_deg.unwrap_or(0.0).to_radians();
        (Pose2::new(self.z_mm, self.y_mm, theta), self.theta_deg.is_some())
    }
}

impl DaemonParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        p.check(
            "ipc_prefix",
            self.ipc_prefix.len() < 64
                && self.ipc_prefix.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)),
            "must be at most 63 letters, digits, '_', '-' or '.'",
        );
        let route = &self.route;
        p.check(
            "route",
            route.waypoints.is_empty() || route.moves.is_empty(),
            "give waypoints or moves, not both",
        );
        // The moves are checked against [planner]'s bounds with it (config validation).
        for (i, w) in route.waypoints.iter().enumerate() {
            let finite =
                w.z_mm.is_finite() && w.y_mm.is_finite() && w.theta_deg.is_none_or(f64::is_finite);
            p.check(&format!("route.waypoints[{i}]"), finite, "must be finite numbers");
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        p.check("move_timeout_s", pos(self.move_timeout_s), "must be > 0");
        p.check("capture_timeout_s", pos(self.capture_timeout_s), "must be > 0");
        p.check("capture_retries", self.capture_retries <= 10, "must be at most 10");
        p.check("localization_retries", self.localization_retries <= 100, "must be at most 100");
        p.check("reconnect_initial_ms", self.reconnect_initial_ms >= 1, "must be at least 1");
        p.check(
            "reconnect_max_ms",
            self.reconnect_max_ms >= self.reconnect_initial_ms,
            "must be at least reconnect_initial_ms",
        );
        p.check(
            "stall_timeout_s",
            pos(self.stall_timeout_s) && self.stall_timeout_s >= self.capture_timeout_s,
            "must be > 0 and at least capture_timeout_s",
        );
        p.check(
            "heartbeat_interval_ms",
            (1..=CONTROLLER_WATCHDOG_MS / 2).contains(&self.heartbeat_interval_ms),
            "must be between 1 and half the controller watchdog (250 ms)",
        );
        p.check(
            "max_goal_distance_m",
            (1.0..=10_000.0).contains(&self.max_goal_distance_m),
            "must be between 1 and 10000 m",
        );
        p.into_vec()
    }

    /// The iceoryx2 prefix, `None` for iceoryx2's default.
    pub fn prefix(&self) -> Option<&str> {
        (!self.ipc_prefix.is_empty()).then_some(self.ipc_prefix.as_str())
    }
}
