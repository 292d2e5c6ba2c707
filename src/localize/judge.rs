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
