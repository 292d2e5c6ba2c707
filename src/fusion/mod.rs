//! Dempster–Shafer fusion (paper, section 5): a general evidence-combination core, and the
//! assignment and decision of Steps 2–5 over candidate poses.

pub mod consonant;
pub mod dempster;
mod fuse;
mod gate;
pub mod params;

pub use fuse::{fuse, Decision, Evidence, FusedEstimate, FusionError, Source};
pub use gate::{arbitrate, gate, Gated};
pub use params::{
    axis_difference, Assignment, ErrorModel, FusionMode, FusionParams, MoveKind, OdometrySource,
    SensorModel,
};
