//! Trajectory evaluation: TUM trajectory files and the relative pose error (RPE) of an
//! estimate against a reference, over pairs of poses a step-wise move apart.
//!
//! Pure functions over plain structs; poses are dsloc's `Pose2` (mm, radians), files are in
//! metres. The poses of two files are associated by timestamp or, when both declare the scans
//! of one laser log they are, by scan index ([`associate`]).

mod associate;
mod rpe;
mod scans;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_association;
mod tum;

pub use associate::{
    associate, associate_by_scan, associate_by_time, AssociateBy, AssociatedBy, Association,
    AssociationError,
};
pub use rpe::{
    error_stats, relative_pose_error, select_pairs, ErrorStats, PairSelection, RpeReport,
};
pub use scans::{ScanIndex, ScanIndexError};
pub use tum::{
    format_trajectory, format_tum, parse_trajectory, parse_tum, read_trajectory, read_tum,
    write_trajectory, write_tum, StampedPose, Trajectory, TumError,
};
