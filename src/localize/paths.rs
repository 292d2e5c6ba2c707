//! Each sensor's path of a step, as the localizer runs it: the laser path (TrICP on the
//! profile) and the vision path (stereo SIFT), each from the step's frame or its failure.

use super::frames::FrameError;
use super::localizer::LocalizerParams;
use crate::laser::tricp::ModelTree;
use crate::laser::{laser_step_on_share, LaserEvidence, LaserFailure, Profile};
use crate::vision::{
    vision_step, Rectifier, StereoView, VisionEvidence, VisionFailure, VisionParams,
};
use dsloc_hal::{LaserFrame, Pose2, StereoFrame};
use std::time::{Duration, Instant};

/// What a sensor's path gave: its new model (profile or view), its evidence, its time.
pub(super) type PathOut<M, E> = (Option<M>, E, Duration);

/// The laser path on `frame` against `model` (the reference profile's tree), from `guess`.
pub(super) fn laser_path(
    model: Option<&ModelTree>,
    frame: &Result<LaserFrame, FrameError>,
    guess: Pose2,
    params: &LocalizerParams,
) -> PathOut<Profile, LaserEvidence> {
    let t0 = Instant::now();
    let frame = match frame {
        Ok(f) => f,
        Err(why) => {
            let evidence = LaserEvidence {
                estimate: Err(LaserFailure::NoFrame(why.to_string())),
                uncertainty: params.laser.uncertainty.no_evidence,
            };
            return (None, evidence, t0.elapsed());
        }
    };
    let share = params.options.profile_share;
    let (profile, evidence) =
        laser_step_on_share(model, frame, &params.laser_calibration, guess, &params.laser, share);
    (profile, evidence, t0.elapsed())
}

/// The vision path on `frame` against `view` (the reference view), from `guess`.
pub(super) fn vision_path(
    view: Option<&StereoView>,
    frame: &Result<StereoFrame, FrameError>,
    guess: Pose2,
    rectifier: &Rectifier,
    params: &VisionParams,
) -> PathOut<StereoView, VisionEvidence> {
    let t0 = Instant::now();
    let frame = match frame {
        Ok(f) => f,
        Err(why) => {
            let evidence = VisionEvidence {
                estimate: Err(VisionFailure::NoFrame(why.to_string())),
                uncertainty: params.uncertainty.no_evidence,
                motion_time: Duration::ZERO,
            };
            return (None, evidence, t0.elapsed());
        }
    };
    let (view, evidence) = vision_step(view, frame, rectifier, guess, params);
    (view, evidence, t0.elapsed())
}

/// A sensor left out gives no evidence (U = 1, whatever `no_evidence` says).
pub(super) fn laser_off() -> PathOut<Profile, LaserEvidence> {
    let estimate = Err(LaserFailure::NoFrame(FrameError::NotUsed.to_string()));
    (None, LaserEvidence { estimate, uncertainty: 1.0 }, Duration::ZERO)
}

pub(super) fn vision_off() -> PathOut<StereoView, VisionEvidence> {
    let estimate = Err(VisionFailure::NoFrame(FrameError::NotUsed.to_string()));
    let evidence = VisionEvidence { estimate, uncertainty: 1.0, motion_time: Duration::ZERO };
    (None, evidence, Duration::ZERO)
}
