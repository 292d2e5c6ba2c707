//! One localization step, composed once (paper, section 5): the laser path (TrICP on the
//! laser profile) and the vision path (stereo SIFT) on the step's frames, in parallel; each
//! estimate checked against the odometry (the validation gate, and the odometry's
//! arbitration when the two disagree); Dempster–Shafer fusion; the safety check; then the
//! pose, the models of the next step and the maps move on.
//!
//! The daemon, `dsloc replay`, every `dsloc experiment`, `dsloc sim route`, `dsloc
//! calibrate-errors` and `dsloc vision euroc` drive this [`Localizer`]: what is measured is
//! what the robot runs. Sensor-only runs and the paper's frame-to-frame reference are
//! [`LocalizeOptions`], not copies. Nothing here does I/O: frames and odometry come in, a
//! [`Localized`] step goes out.

mod covariance;
mod frames;
mod judge;
mod localizer;
mod options;
mod paths;

pub use frames::{FrameError, Frames};
pub use judge::{gated_evidence, judge, step_evidence, StepEvidence};
pub use localizer::{Localized, Localizer, LocalizerParams, ViewCounts};
pub use options::{LocalizeOptions, Reference, Sensors};
