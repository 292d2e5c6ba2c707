//! The shared-memory interface (iceoryx2): the types other processes receive, and the ports.
//!
//! Types are `#[repr(C)]`, fixed-size and versioned, with an explicit iceoryx2 type name so that
//! subscribers in other languages (the `iceoryx2` Python package, C++) can match them. Poses
//! follow REP-103 at this boundary: metres, x forward (the paper's Z), y left, yaw CCW.
//! docs/ipc.md describes every service.

mod frame;
mod goal;
mod port;
mod pose;
mod status;
mod step;
pub mod text;

pub use frame::{
    FrameHeader, FramePublisher, FrameSubscriber, LASER_FRAME_SERVICE, STEREO_FRAME_SERVICE,
};
pub use goal::{GoalRequest, GOAL_SERVICE};
pub use port::{Ipc, TopicPublisher, TopicSubscriber};
pub use pose::{PosePublisher, PoseStamped, PoseSubscriber, POSE_SERVICE};
pub use status::{DaemonState, StatusReport, STATUS_SERVICE};
pub use step::{SensorReport, StepReport, STEP_SERVICE};

/// Version of the IPC types; bumped on any layout change (2: the status has flags, and every
/// pose, step report and status of a simulated run carries [`SIMULATED`]).
pub const IPC_VERSION: u32 = 2;

/// Flag bit 1 of `PoseStamped`, `StepReport` and `StatusReport`: the devices are the
/// simulator's (`devices.backend = "sim"`), so the poses are not a robot's.
pub const SIMULATED: u32 = 1 << 1;

/// A fixed-size type published on one service.
pub trait Topic: Copy + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + Send + 'static {
    /// The service name, e.g. `dsloc/pose`.
    const SERVICE: &'static str;
}

/// Opening a node, a service or a port failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IpcError {
    /// The iceoryx2 prefix is not a valid file name.
    #[error("iceoryx2 prefix {prefix:?}: {reason}")]
    Prefix { prefix: String, reason: String },
    /// The node could not be created (shared memory or the runtime directory refused).
    #[error("iceoryx2 node: {0}")]
    Node(String),
    /// The service could not be opened or created (e.g. a different type under that name).
    #[error("service {service}: {reason}")]
    Service { service: String, reason: String },
    /// The publisher or subscriber could not be created.
    #[error("service {service}: port: {reason}")]
    Port { service: String, reason: String },
}

/// Sending or receiving a sample failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TransferError {
    /// No sample memory could be loaned (the subscribers hold them all).
    #[error("service {service}: loan: {reason}")]
    Loan { service: String, reason: String },
    /// The sample could not be delivered.
    #[error("service {service}: send: {reason}")]
    Send { service: String, reason: String },
    /// Receiving failed.
    #[error("service {service}: receive: {reason}")]
    Receive { service: String, reason: String },
    /// A sample arrived that does not fit its type (wrong version, wrong size).
    #[error("service {service}: bad sample: {reason}")]
    BadSample { service: String, reason: String },
}
