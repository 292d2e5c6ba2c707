//! The experiments of the paper's section 6 on the simulator: TrICP error and U_icp against
//! the laser overlap (Fig. 5), SIFT error and U_sift against the SIFT features (Fig. 6), the
//! fusion against the SIFT features beside each sensor alone (Fig. 7), and the maps of a route
//! built with each (Fig. 9).
//!
//! A trial walks a route under one sensor seed: each move's truth, the odometry guess every
//! localizer starts from, and what each (one per method, as the robot runs it) made of it
//! ([`walk`]). The experiments vary one
//! setting over seeded trials, write a CSV of every step and a PNG plot, and summarise.

mod error;
pub mod features;
pub mod maps;
pub mod methods;
pub mod outcome;
pub mod overlap;
pub mod plot;
pub mod route;
pub mod route_maps;
pub mod runner;
pub mod stats;
pub mod sweep;
pub mod table;
pub mod walk;
pub mod world;

pub use error::ExperimentError;
pub use outcome::{LaserOutcome, Reading, VisionOutcome};
pub use runner::{run_experiment, Experiment, ExperimentParams, Report};
pub use walk::{walk, Run, RunStep, StepRecord, Walk, WalkParams};
