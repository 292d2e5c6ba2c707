//! Trajectory evaluation: TUM trajectory files and the relative pose error (RPE) of an
//! estimate against a reference, over pairs of poses a step-wise move apart.
//!
//! Pure functions over plain structs; poses are dsloc's `Pose2` (mm, radians), files are in
//! metres.

mod rpe;
#[cfg(test)]
mod tests;
mod tum;

pub use rpe::{
    associate, error_stats, relative_pose_error, select_pairs, Association, ErrorStats,
    PairSelection, RpeReport,
};
pub use tum::{format_tum, parse_tum, read_tum, write_tum, StampedPose, TumError};
