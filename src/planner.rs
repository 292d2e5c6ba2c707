//! The next move toward a goal (paper: the robot translates 300–800 mm along Z or rotates
//! 10–40°, then stops and localizes): rotate to face the goal, then translate, re-planned from
//! each fused pose. Every move is checked against the bounds before it is commanded.

use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::problems::Problems;
use dsloc_hal::{Move, Pose2};
use serde::{Deserialize, Serialize};

/// `[planner]`: the bounds of one step, and when a goal counts as reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Shortest and longest translation of one step, mm.
    pub min_translate_mm: f64,
    pub max_translate_mm: f64,
    /// Smallest and largest rotation of one step, degrees.
    pub min_rotate_deg: f64,
    pub max_rotate_deg: f64,
    /// The goal is reached within this distance, mm.
    pub position_tolerance_mm: f64,
    /// Facing the goal (or its heading) within this is good enough, degrees.
    pub heading_tolerance_deg: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            min_translate_mm: 300.0,
            max_translate_mm: 800.0,
            min_rotate_deg: 10.0,
            max_rotate_deg: 40.0,
            position_tolerance_mm: 150.0,
            heading_tolerance_deg: 5.0,
        }
    }
}

impl PlannerParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let pos = |v: f64| v.is_finite() && v > 0.0;
        p.check("min_translate_mm", pos(self.min_translate_mm), "must be > 0");
        p.check(
            "max_translate_mm",
            self.max_translate_mm.is_finite()
                && self.max_translate_mm >= 2.0 * self.min_translate_mm,
            "must be finite and at least twice min_translate_mm (a long leg splits in two)",
        );
        p.check("min_rotate_deg", pos(self.min_rotate_deg), "must be > 0");
        p.check(
            "max_rotate_deg",
            self.max_rotate_deg <= 180.0 && self.max_rotate_deg >= 2.0 * self.min_rotate_deg,
            "must be at most 180 and at least twice min_rotate_deg",
        );
        p.check(
            "position_tolerance_mm",
            pos(self.position_tolerance_mm) && self.position_tolerance_mm >= self.min_translate_mm / 2.0,
            "must be at least half of min_translate_mm, or a short remainder could never be reached",
        );
        p.check(
            "heading_tolerance_deg",
            pos(self.heading_tolerance_deg)
                && self.heading_tolerance_deg >= self.min_rotate_deg / 2.0,
            "must be at least half of min_rotate_deg",
        );
        p.into_vec()
    }
}

/// What to do next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plan {
    /// Within the tolerances of the goal.
    Arrived,
    Move(Move),
}

/// A move outside the bounds, or not a number: it must not be commanded.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MoveRefused {
    #[error("translation of {mm} mm is outside {min}..={max} mm")]
    Translation { mm: f64, min: f64, max: f64 },
    #[error("rotation of {deg}° is outside {min}..={max}°")]
    Rotation { deg: f64, min: f64, max: f64 },
}

/// One step's size: `amount` (non-negative) cut into the bounds; a remainder too short for a
/// second step splits the leg in two equal steps instead.
fn step_size(amount: f64, min: f64, max: f64) -> f64 {
    if amount <= max {
        amount.max(min)
    } else if amount < max + min {
        amount / 2.0
    } else {
        max
    }
}

/// The next move from `pose` toward `goal` (both in the map frame), or `Arrived`. The goal's
/// heading is turned to once its position is reached.
pub fn next_move(pose: &Pose2, goal: &Pose2, params: &PlannerParams) -> Plan {
    let to_goal = pose.between(goal);
    let distance = to_goal.z_mm.hypot(to_goal.y_mm);
    let heading_tol = params.heading_tolerance_deg.to_radians();
    let (min_rot, max_rot) =
        (params.min_rotate_deg.to_radians(), params.max_rotate_deg.to_radians());
    let rotate = |angle: f64| {
        let rad = step_size(angle.abs(), min_rot, max_rot).copysign(angle);
        Plan::Move(Move::Rotate { rad })
    };
    if distance <= params.position_tolerance_mm {
        let turn = wrap_angle(to_goal.theta_rad);
        return if turn.abs() <= heading_tol { Plan::Arrived } else { rotate(turn) };
    }
    let bearing = to_goal.y_mm.atan2(to_goal.z_mm);
    if bearing.abs() > heading_tol {
        return rotate(bearing);
    }
    let mm = step_size(distance, params.min_translate_mm, params.max_translate_mm);
    Plan::Move(Move::Translate { mm })
}

/// Whether `mv` lies within the bounds (and is a number).
pub fn check_move(mv: &Move, params: &PlannerParams) -> Result<(), MoveRefused> {
    let within = |v: f64, lo: f64, hi: f64| v.is_finite() && (lo..=hi).contains(&v.abs());
    match *mv {
        Move::Translate { mm } => {
            let (min, max) = (params.min_translate_mm, params.max_translate_mm);
            within(mm, min, max).then_some(()).ok_or(MoveRefused::Translation { mm, min, max })
        }
        Move::Rotate { rad } => {
            let (min, max) = (params.min_rotate_deg, params.max_rotate_deg);
            let deg = rad.to_degrees();
            within(deg, min, max).then_some(()).ok_or(MoveRefused::Rotation { deg, min, max })
        }
    }
}

#[cfg(test)]
mod tests;
