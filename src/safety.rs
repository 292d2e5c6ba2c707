//! Whether the robot may make its next move (DESIGN: no move is commanded when localization
//! failed or is too uncertain). Pure: the loop asks, and stops the base on a refusal.

use crate::fusion::{FusedEstimate, FusionError};
use crate::planner::{check_move, MoveRefused, PlannerParams};
use dsloc_hal::problems::Problems;
use dsloc_hal::Move;
use serde::{Deserialize, Serialize};

/// `[safety]`: how sure the fused pose must be before the robot moves on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyParams {
    /// Refuse when the fused mass left on the whole frame, m(Θ), exceeds this on Tz or θ.
    pub max_frame_mass: f64,
    /// Refuse when Dempster's conflict K exceeds this. On fine candidate lines K is high even
    /// for agreeing sensors (1 − Σ m1·m2 over hundreds of candidates), so only near-total
    /// conflict is a signal.
    pub max_conflict: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        SafetyParams { max_frame_mass: 0.6, max_conflict: 0.99 }
    }
}

impl SafetyParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        p.check("max_frame_mass", unit(self.max_frame_mass), "must be in [0, 1]");
        p.check("max_conflict", unit(self.max_conflict), "must be in [0, 1]");
        p.into_vec()
    }
}

/// Why the robot must not move.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The fusion gave no pose.
    #[error("localization failed: {0}")]
    NoLocalization(#[from] FusionError),
    /// The fused pose is too uncertain.
    #[error("m(Θ) = {frame_mass:.2} exceeds {limit:.2}: the pose is too uncertain to move on")]
    TooUncertain { frame_mass: f64, limit: f64 },
    /// The sources contradict each other.
    #[error("conflict K = {conflict:.3} exceeds {limit:.3}: the sensors disagree")]
    TooMuchConflict { conflict: f64, limit: f64 },
    /// The planned move is outside the bounds.
    #[error(transparent)]
    OutOfBounds(#[from] MoveRefused),
}

/// The fused pose, when it is sure enough to move on (and to build on).
pub fn trusted<'a>(
    fused: &'a Result<FusedEstimate, FusionError>,
    safety: &SafetyParams,
) -> Result<&'a FusedEstimate, Refusal> {
    let fused = fused.as_ref().map_err(|e| Refusal::NoLocalization(e.clone()))?;
    let frame_mass = fused.tz.frame_mass.max(fused.theta.frame_mass);
    // NaN refuses too.
    if frame_mass.is_nan() || frame_mass > safety.max_frame_mass {
        return Err(Refusal::TooUncertain { frame_mass, limit: safety.max_frame_mass });
    }
    let conflict = fused.tz.conflict.max(fused.theta.conflict);
    if conflict.is_nan() || conflict > safety.max_conflict {
        return Err(Refusal::TooMuchConflict { conflict, limit: safety.max_conflict });
    }
    Ok(fused)
}

/// `Ok` when `mv` may be commanded after the localization `fused`.
pub fn may_move(
    fused: &Result<FusedEstimate, FusionError>,
    mv: &Move,
    safety: &SafetyParams,
    planner: &PlannerParams,
) -> Result<(), Refusal> {
    trusted(fused, safety)?;
    check_move(mv, planner)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::{fuse, Evidence, FusionParams, MoveKind, Source};
    use dsloc_hal::Pose2;

    fn fused(u_laser: f64, u_vision: f64) -> Result<FusedEstimate, FusionError> {
        let e =
            |source, u| Evidence { source, motion: Pose2::new(516.0, 0.0, 0.0), uncertainty: u };
        let both = [e(Source::Laser, u_laser), e(Source::Vision, u_vision)];
        fuse(&both, MoveKind::Translation, &FusionParams::default())
    }

    #[test]
    fn a_sure_localization_and_a_bounded_move_pass() {
        let (s, p) = (SafetyParams::default(), PlannerParams::default());
        let go = Move::Translate { mm: 500.0 };
        assert_eq!(may_move(&fused(0.2, 0.2), &go, &s, &p), Ok(()));
        assert!(matches!(
            may_move(&fused(0.2, 0.2), &Move::Translate { mm: 5000.0 }, &s, &p),
            Err(Refusal::OutOfBounds(_))
        ));
    }

    #[test]
    fn failed_or_uncertain_localization_stops_the_robot() {
        let (s, p) = (SafetyParams::default(), PlannerParams::default());
        let go = Move::Rotate { rad: 0.3 };
        assert!(matches!(may_move(&fused(1.0, 1.0), &go, &s, &p), Err(Refusal::NoLocalization(_))));
        match may_move(&fused(0.8, 1.0), &go, &s, &p) {
            Err(Refusal::TooUncertain { frame_mass, .. }) => {
                assert!((frame_mass - 0.8).abs() < 1e-9)
            }
            other => panic!("{other:?}"),
        }
        let strict = SafetyParams { max_conflict: 0.1, ..s };
        assert!(matches!(
            may_move(&fused(0.2, 0.2), &go, &strict, &p),
            Err(Refusal::TooMuchConflict { .. })
        ));
        assert!(SafetyParams::default().validate("safety").is_empty());
    }
}
