//! Why an experiment could not run or write its results.

use crate::map::MapError;
use crate::vision::CalibrationError;
use dsloc_hal::sim::world::WorldError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("unknown experiment {0:?}: expected overlap, features, fusion or maps")]
    UnknownExperiment(String),
    /// A parameter out of its range (no trials, an empty route, a share above 1...).
    #[error("{0}")]
    BadParameter(String),
    #[error("world: {0}")]
    World(#[from] WorldError),
    #[error("world {origin}: the texture cannot be scaled: {reason}")]
    Texture { origin: String, reason: String },
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The simulator could not render the stereo pair (an unrectified calibration).
    #[error("rendering the stereo pair: {0}")]
    Render(String),
    #[error("cannot write {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot draw {}: {reason}", path.display())]
    Plot { path: PathBuf, reason: String },
    #[error(transparent)]
    Map(#[from] MapError),
    #[error("a trial's thread panicked")]
    TrialPanicked,
}
