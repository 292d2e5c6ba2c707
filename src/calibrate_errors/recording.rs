//! Samples from a recording with ground truth (`/truth/pose`, recorded by `dsloc run` on
//! simulated devices): the localization replayed ([`crate::daemon::replay`]), each step's laser
//! and vision estimates against the true motion since the last accepted step (the move the
//! sensors estimate: their models are that step's views). Every step is nominal.

use super::{CalibrateError, LaserSample, Samples, VisionSample};
use crate::config::Config;
use crate::daemon::{replay, ReplayedStep, STEP_TOPIC};
use crate::experiment::stats::step_error;
use crate::fusion::{gate, FusionParams, MoveKind};
use crate::record::{Recorded, Recording};
use dsloc_hal::Pose2;

/// Replay `recording` with `config` and collect the samples. A recording without ground
/// truth is [`CalibrateError::NoTruth`].
pub fn recording_samples(
    config: &Config,
    recording: &Recording,
) -> Result<Samples, CalibrateError> {
    let no_truth = || CalibrateError::NoTruth { path: recording.path().to_path_buf() };
    // The daemon records the truth before each step's report: the first step tells.
    let mut has_truth = false;
    for event in recording.events() {
        match event? {
            Recorded::Truth { .. } => has_truth = true,
            Recorded::Json { topic, .. } if topic == STEP_TOPIC => break,
            _ => {}
        }
    }
    if !has_truth {
        return Err(no_truth());
    }
    let mut samples = Samples::default();
    let mut last: Option<Pose2> = None;
    let fusion = &config.fusion;
    let summary = replay(config, recording, |s| add_step(&mut samples, &mut last, s, fusion))?;
    let truncated = if summary.truncated.is_some() { ", truncated" } else { "" };
    samples.source = format!(
        "the recording {} ({} steps{truncated}, {} moves with ground truth), configuration {}",
        recording.path().display(),
        summary.steps,
        samples.laser_moves,
        config.source.as_ref().map_or("(built-in)".into(), |p| p.display().to_string()),
    );
    samples.world = config.world_path();
    Ok(samples)
}

/// One replayed step: a move when the previous views were set and both ends have a truth.
fn add_step(
    samples: &mut Samples,
    last: &mut Option<Pose2>,
    s: &ReplayedStep<'_>,
    fusion: &FusionParams,
) {
    let accepted = s.localized.accepted.is_ok();
    if s.first_view {
        *last = s.truth.filter(|_| accepted);
        return;
    }
    let (Some(from), Some(to)) = (*last, s.truth) else {
        return;
    };
    let truth = from.between(&to);
    let gated = |motion: &Pose2| gate(motion, &s.localized.guess, fusion).is_err();
    let kind = MoveKind::of(&s.localized.guess);
    samples.laser_moves += 1;
    samples.vision_moves += 1;
    if let Ok(e) = &s.localized.laser.estimate {
        if e.converged && !e.degeneracy.is_degenerate() {
            samples.laser.push(LaserSample {
                error: step_error(&e.motion, &truth),
                corners: e.corner_count,
                overlap_mm: e.overlap_length_mm,
                nominal: true,
                gated: gated(&e.motion),
                kind,
            });
        }
    }
    if let Ok(e) = &s.localized.vision.estimate {
        samples.vision.push(VisionSample {
            error: step_error(&e.motion, &truth),
            inliers: e.inliers,
            nominal: true,
            gated: gated(&e.motion),
            kind,
        });
    }
    if accepted {
        *last = Some(to);
    }
}
