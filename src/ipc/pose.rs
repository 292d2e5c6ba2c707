//! `dsloc/pose`: the fused pose in the map frame, with its covariance.

use super::{
    text, Ipc, IpcError, Topic, TopicPublisher, TopicSubscriber, TransferError, IPC_VERSION,
};
use dsloc_hal::Pose2;
use iceoryx2::prelude::*;
use nalgebra::Matrix3;

/// The pose service's name.
pub const POSE_SERVICE: &str = "dsloc/pose";

/// A stamped pose, as published. `#[repr(C)]`; 136 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_PoseStamped_v1")]
pub struct PoseStamped {
    /// [`IPC_VERSION`] of the sender.
    pub version: u32,
    /// Flags: bit 0 [`Self::NOT_LOCALIZED`], bit 1 [`Self::SIMULATED`].
    pub flags: u32,
    /// Counts the poses published since the daemon started.
    pub sequence: u64,
    /// When the sensor data of this pose were captured, CLOCK_MONOTONIC ns.
    pub stamp_ns: u64,
    /// The frame, NUL-padded ASCII ("map").
    pub frame_id: [u8; 16],
    /// Position, m (REP-103: x forward from the start pose, y left).
    pub x_m: f64,
    pub y_m: f64,
    /// Heading, rad, counter-clockwise.
    pub yaw_rad: f64,
    /// Covariance of (x, y, yaw), row-major, m² and rad².
    pub covariance: [f64; 9],
}

impl PoseStamped {
    /// Flag: the pose was not localized (the step's localization failed).
    pub const NOT_LOCALIZED: u32 = 1;
    /// Flag: the devices are the simulator's (`devices.backend = "sim"`), not a robot's.
    pub const SIMULATED: u32 = super::SIMULATED;

    /// From a map-frame pose in mm and rad, and its covariance in mm² / rad².
    pub fn new(
        sequence: u64,
        stamp_ns: u64,
        pose: &Pose2,
        covariance: &Matrix3<f64>,
        flags: u32,
    ) -> Self {
        let frame_id = text::fixed("map");
        let scale = [1e-3, 1e-3, 1.0]; // mm → m on the position rows and columns
        let mut cov = [0.0; 9];
        for (i, c) in cov.iter_mut().enumerate() {
            let (r, k) = (i / 3, i % 3);
            *c = covariance[(r, k)] * scale[r] * scale[k];
        }
        PoseStamped {
            version: IPC_VERSION,
            flags,
            sequence,
            stamp_ns,
            frame_id,
            x_m: pose.z_mm * 1e-3,
            y_m: pose.y_mm * 1e-3,
            yaw_rad: pose.theta_rad,
            covariance: cov,
        }
    }

    /// The pose in the library's units (mm, rad).
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x_m * 1e3, self.y_m * 1e3, self.yaw_rad)
    }

    /// The frame id as text.
    pub fn frame(&self) -> &str {
        text::read(&self.frame_id)
    }
}

impl Topic for PoseStamped {
    const SERVICE: &'static str = POSE_SERVICE;
}

/// Publishes on `dsloc/pose`, on a node of its own.
#[derive(Debug)]
pub struct PosePublisher {
    _ipc: Ipc,
    port: TopicPublisher<PoseStamped>,
}

impl PosePublisher {
    /// Open (or create) the pose service under `prefix` and a publisher on it.
    pub fn create(prefix: Option<&str>) -> Result<Self, IpcError> {
        let ipc = Ipc::open(prefix)?;
        let port = ipc.publisher()?;
        Ok(PosePublisher { _ipc: ipc, port })
    }

    /// Send one pose to every subscriber (zero-copy).
    pub fn publish(&self, pose: PoseStamped) -> Result<(), TransferError> {
        self.port.publish(pose)
    }
}

/// Receives from `dsloc/pose`, on a node of its own.
#[derive(Debug)]
pub struct PoseSubscriber {
    ipc: Ipc,
    port: TopicSubscriber<PoseStamped>,
}

impl PoseSubscriber {
    /// Open (or create) the pose service under `prefix` and a subscriber on it.
    pub fn create(prefix: Option<&str>) -> Result<Self, IpcError> {
        let ipc = Ipc::open(prefix)?;
        let port = ipc.subscriber()?;
        Ok(PoseSubscriber { ipc, port })
    }

    /// The next pose, if one has arrived.
    pub fn try_receive(&self) -> Result<Option<PoseStamped>, TransferError> {
        self.port.try_receive()
    }

    /// Wait up to `cycle` (false when the process was asked to stop: SIGINT / SIGTERM).
    pub fn wait(&self, cycle: std::time::Duration) -> bool {
        self.ipc.wait(cycle)
    }
}
