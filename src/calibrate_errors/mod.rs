//! Calibrating the fusion's error models and uncertainty tables as the paper did (section 5,
//! Steps 3–4: Gaussian error models and the U tables "measured in 60 experiments"), from
//! simulator trials ([`trials`]) or from a recording with ground truth ([`recording`]).
//!
//! The rule (which samples count, outliers, U of a bin, the tables' order, kept bins) is in
//! docs/calibrate-errors.md.

mod fit;
mod output;
pub mod recording;
pub mod trials;

pub use fit::{calibrate, Bin, Calibration, ModelFit, Rule};
pub use output::{date_of_unix_seconds, fragment, summary};

use crate::daemon::ReplayError;
use crate::experiment::ExperimentError;
use crate::fusion::MoveKind;
use crate::record::RecordError;
use std::path::PathBuf;

/// One evidence estimate of TrICP against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserSample {
    /// estimate − truth: Tz mm, Ty mm, θ °.
    pub error: [f64; 3],
    /// Corners of the current profile and the overlap length x, mm (Table 1's inputs).
    pub corners: usize,
    pub overlap_mm: f64,
    /// Full profile, the world as it is: the error model's data.
    pub nominal: bool,
    /// The fusion's gate refuses it (a false match): left out of every fit.
    pub gated: bool,
    /// The kind of move (from its odometry).
    pub kind: MoveKind,
}

/// One evidence estimate of SIFT against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionSample {
    /// estimate − truth: Tz mm, Ty mm, θ °.
    pub error: [f64; 3],
    /// Matched features (the inliers Table 2 counts).
    pub inliers: usize,
    /// The world's own texture: the error model's data.
    pub nominal: bool,
    /// The fusion's gate refuses it (a false match): left out of every fit.
    pub gated: bool,
    /// The kind of move (from its odometry).
    pub kind: MoveKind,
}

/// What a calibration is fitted on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// Moves each sensor was run on in the nominal condition, with evidence or not.
    pub laser_moves: usize,
    pub vision_moves: usize,
    pub laser: Vec<LaserSample>,
    pub vision: Vec<VisionSample>,
    /// Where the samples come from (trials and seeds, or the recording), for the fragment.
    pub source: String,
    /// The simulator's world the samples were taken in.
    pub world: PathBuf,
}

/// Why a calibration could not run.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// A parameter out of its range (no trials, an empty route).
    #[error("{0}")]
    BadParameter(String),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Replay(#[from] ReplayError),
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The recording carries no ground truth to measure the errors against.
    #[error(
        "{}: the recording has no ground truth (no {} messages); record one with simulated \
         devices: dsloc run --config FILE --record F.mcap, with devices.backend = \"sim\"",
        path.display(),
        crate::record::TRUTH_POSE_TOPIC
    )]
    NoTruth { path: PathBuf },
    /// Too few estimates to fit a sensor's error model.
    #[error(
        "{sensor}: {evidence} of {moves} moves gave evidence that passes the fusion's gate; an \
         error model needs 2 or more"
    )]
    TooFewEvidence { sensor: &'static str, moves: usize, evidence: usize },
}
