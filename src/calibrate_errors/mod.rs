//! Calibrating the fusion's error models and uncertainty tables as the paper did (section 5,
//! Steps 3–4: Gaussian error models and the U tables "measured in 60 experiments"), from
//! simulator trials ([`trials`]) or from a recording with ground truth ([`recording`]).
//!
//! # The rule
//!
//! A *sample* is one sensor's estimate of one move that is evidence: TrICP converged and
//! constrains every direction (what Table 1 applies to), SIFT gave a motion (Table 2). Its error
//! is estimate − truth on Tz (mm), Ty (mm) and θ (°).
//!
//! - **Error models** (`[fusion.laser]`, `[fusion.vision]`): [`crate::fusion::ErrorModel::fit`]
//!   per axis (median, and σ from the median absolute deviation, at least 0.2 mm / 0.01°:
//!   robust to the tail of wrong matches, which U accounts for) over the *nominal*
//!   samples: the full laser profile and the world's own texture, the conditions the robot works
//!   in. The varied conditions below would measure their own failures, not the sensor's usual
//!   error. With 10 or more samples of each kind of move, the translations and the rotations
//!   get a model each (`[fusion.laser]` and `[fusion.laser_on_rotation]`, as the paper fitted Tz
//!   on translations and θ on rotations); with fewer, one model is fitted on all.
//! - **The gate**: estimates the fusion's validation gate refuses (`[fusion] gate_sigmas` of
//!   the odometry's model from the move's odometry: false matches) never reach the fusion, so
//!   they are left out of the models and the tables alike. One wrong match in a dozen moves
//!   would otherwise make σ a hundred times too large. With the gate off, nothing is left out.
//! - **Outliers**: a sample whose error lies beyond k = 3 σ of its sensor's model on any axis
//!   (|e − mean| > 3 σ). The fusion gives a sensor mass 1 − U on the model's Gaussian and U on
//!   the whole frame; so U is read as the probability that the estimate is *not* described by
//!   the model, i.e. Shafer's discount rate.
//! - **U of a bin** = (outliers + 1) / (samples + 2), Laplace's rule of succession (a clean bin
//!   of n samples gets about 1/n, not 0), and at least 0.05: two sensors then never reach total
//!   conflict (K ≤ (1 − U₁)(1 − U₂)). Bins: Table 1's rows (0 corners, 1 corner, ≥ 2 corners with
//!   x ≤ L/2 and with x > L/2; L kept), Table 2's bands of matched features (their edges kept).
//!   Over the x ≤ L/2 bin the table gives U = (L − x)/L · f: f is fitted so that the bin's mean
//!   U equals its rate.
//! - **Shape**: more corners, a longer overlap, more features never give a larger U. Table 1
//!   is kept in order as no_corner ≥ one_corner ≥ f ≥ 2 · well_overlapped (so U never rises with
//!   x), Table 2 as band by band down to `above`; violations are pooled (weighted by samples,
//!   pool-adjacent-violators).
//! - A bin of fewer than 10 samples keeps the configuration's value (clamped into its fitted
//!   neighbours' order) and is reported as kept.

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
