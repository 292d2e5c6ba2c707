//! What the step's evidence says about the move: each sensor's estimate checked against the
//! odometry, then fused.

use crate::fusion::{
    arbitrate, fuse, gate, Evidence, FusedEstimate, FusionError, FusionParams, Gated, MoveKind,
    Source,
};
use crate::laser::LaserEvidence;
use crate::vision::VisionEvidence;
use dsloc_hal::Pose2;

/// The evidence of one step for the fusion, and the estimates the gate left out.
#[derive(Debug, Clone, Default)]
pub struct StepEvidence {
    pub evidence: Vec<Evidence>,
    pub laser_gated: Option<Gated>,
    pub vision_gated: Option<Gated>,
}

/// The step's evidence (see [`step_evidence`]) and its fusion, for a move whose odometry is
/// `odometry`.
pub fn judge(
    laser: &LaserEvidence,
    vision: &VisionEvidence,
    odometry: Pose2,
    params: &FusionParams,
) -> (StepEvidence, Result<FusedEstimate, FusionError>) {
    let evidence = step_evidence(laser, vision, odometry, params);
    let fused = fuse(&evidence.evidence, MoveKind::of(&odometry), params);
    (evidence, fused)
}

/// Each sensor's estimate with U < 1 that passes the gate around the odometry and, when the
/// two disagree, the odometry's arbitration; and the odometry itself when it takes part.
pub fn step_evidence(
    laser: &LaserEvidence,
    vision: &VisionEvidence,
    odometry: Pose2,
    params: &FusionParams,
) -> StepEvidence {
    let laser_motion = laser.estimate.as_ref().ok().map(|e| (e.motion, laser.uncertainty));
    let vision_motion = vision.estimate.as_ref().ok().map(|e| (e.motion, vision.uncertainty));
    gated_evidence(laser_motion, vision_motion, odometry, params)
}

/// [`step_evidence`] from each sensor's estimate and U, where it has an estimate.
pub fn gated_evidence(
    laser_motion: Option<(Pose2, f64)>,
    vision_motion: Option<(Pose2, f64)>,
    odometry: Pose2,
    params: &FusionParams,
) -> StepEvidence {
    let mut out = StepEvidence::default();
    for (source, motion) in [(Source::Laser, laser_motion), (Source::Vision, vision_motion)] {
        let Some((motion, uncertainty)) = motion.filter(|(_, u)| *u < 1.0) else { continue };
        match gate(&motion, &odometry, params) {
            Ok(()) => out.evidence.push(Evidence { source, motion, uncertainty }),
            Err(g) if source == Source::Laser => out.laser_gated = Some(g),
            Err(g) => out.vision_gated = Some(g),
        }
    }
    let outvoted = match out.evidence.as_slice() {
        [l, v] => arbitrate(l, v, &odometry, params),
        _ => None,
    };
    if let Some((source, why)) = outvoted {
        out.evidence.retain(|e| e.source != source);
        match source {
            Source::Laser => out.laser_gated = Some(why),
            _ => out.vision_gated = Some(why),
        }
    }
    if params.odometry.enabled {
        let u = params.odometry.uncertainty;
        out.evidence.push(Evidence { source: Source::Odometry, motion: odometry, uncertainty: u });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::tricp::{Degeneracy, IcpEstimate};
    use crate::laser::LaserFailure;
    use crate::vision::VisionFailure;
    use std::time::Duration;

    fn laser_at(z_mm: f64, uncertainty: f64) -> LaserEvidence {
        let estimate = IcpEstimate {
            motion: Pose2::new(z_mm, 0.0, 0.0),
            overlap_ratio: 0.9,
            overlap_length_mm: 2000.0,
            trimmed_mse_mm2: 1.0,
            iterations: 10,
            converged: true,
            kept_pairs: 300,
            corner_count: 4,
            observability: 0.5,
            degeneracy: Degeneracy::WellConstrained,
        };
        LaserEvidence { estimate: Ok(estimate), uncertainty }
    }

    fn no_vision() -> VisionEvidence {
        let estimate = Err(VisionFailure::NoFrame("test".into()));
        VisionEvidence { estimate, uncertainty: 1.0, motion_time: Duration::ZERO }
    }

    #[test]
    fn the_odometry_is_a_third_source_only_when_enabled() {
        let odometry = Pose2::new(500.0, 0.0, 0.0);
        let mut p = FusionParams::default();
        p.odometry.enabled = false;
        let off = step_evidence(&laser_at(503.0, 0.3), &no_vision(), odometry, &p);
        assert_eq!(off.evidence.iter().map(|e| e.source).collect::<Vec<_>>(), [Source::Laser]);
        p.odometry.enabled = true;
        let on = step_evidence(&laser_at(503.0, 0.3), &no_vision(), odometry, &p);
        let sources: Vec<Source> = on.evidence.iter().map(|e| e.source).collect();
        assert_eq!(sources, [Source::Laser, Source::Odometry]);
        let odo = on.evidence[1];
        assert_eq!((odo.motion, odo.uncertainty), (odometry, p.odometry.uncertainty));
    }

    #[test]
    fn with_the_odometry_on_a_step_without_sensors_still_fuses() {
        let odometry = Pose2::new(500.0, 0.0, 0.0);
        let none = LaserEvidence { estimate: Err(LaserFailure::NoModel), uncertainty: 1.0 };
        let mut p = FusionParams::default();
        p.odometry.enabled = false;
        let (_, off) = judge(&none, &no_vision(), odometry, &p);
        assert_eq!(off.err(), Some(FusionError::NoEvidence));
        p.odometry.enabled = true;
        let (_, on) = judge(&none, &no_vision(), odometry, &p);
        let fused = on.unwrap();
        assert_eq!(fused.sources.len(), 1);
        // The odometry's model (its bias corrected) on the candidate lattice: near the guess.
        assert!(
            (fused.motion.z_mm - 500.0).abs() < 3.0 * p.odometry.model.tz_mm.sigma,
            "{fused:?}"
        );
    }

    #[test]
    fn a_gated_estimate_gives_no_evidence_and_says_why() {
        let odometry = Pose2::new(500.0, 0.0, 0.0);
        let p = FusionParams::default();
        // 400 mm off a 500 mm odometry: far beyond 5 σ of the odometry's model.
        let far = step_evidence(&laser_at(900.0, 0.2), &no_vision(), odometry, &p);
        assert!(far.evidence.iter().all(|e| e.source != Source::Laser));
        assert!(far.laser_gated.is_some() && far.vision_gated.is_none());
    }
}
