//! The daemon: the step-wise localize-then-move loop over the devices, its shared-memory
//! services, and the pieces it is made of.

mod capture;
mod goal_request;
mod mission;
mod replay;
mod report;
mod run;
mod supervisor;

pub use crate::config::{DaemonParams, RouteParams, Waypoint};
pub use capture::CaptureStartError;
pub use goal_request::{
    check_goal_request, refusal_note, refusal_reason, GoalCommand, GoalRefused,
};
pub use mission::{Goal, Mission, Next};
pub use replay::{
    count_steps, replay, ReplayError, ReplaySummary, ReplayedStep, REANCHOR_TOPIC, STEP_TOPIC,
};
pub use run::{
    prepare, run, run_on, DaemonError, NoObserver, Observer, Outcome, RunOptions, StepEvent,
};
pub use supervisor::STALL_EXIT_CODE;
