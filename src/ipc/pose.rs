//! `dsloc/pose`: the fused pose in the map frame, with its covariance.

use super::{node, IpcError, TransferError, IPC_VERSION};
use dsloc_hal::Pose2;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use nalgebra::Matrix3;

/// The pose service's name.
pub const POSE_SERVICE: &str = "dsloc/pose";

/// A stamped pose, as published. `#[repr(C)]`; 128 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_PoseStamped_v1")]
pub struct PoseStamped {
    /// [`IPC_VERSION`] of the sender.
    pub version: u32,
    /// Status flags: bit 0 = the pose comes from a failed localization (dead reckoning).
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

    /// From a map-frame pose in mm and rad, and its covariance in mm² / rad².
    pub fn new(
        sequence: u64,
        stamp_ns: u64,
        pose: &Pose2,
        covariance: &Matrix3<f64>,
        flags: u32,
    ) -> Self {
        let mut frame_id = [0u8; 16];
        frame_id[..3].copy_from_slice(b"map");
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
        let end = self.frame_id.iter().position(|&b| b == 0).unwrap_or(self.frame_id.len());
        std::str::from_utf8(self.frame_id.get(..end).unwrap_or_default()).unwrap_or("")
    }
}

fn service(
    node: &Node<ipc::Service>,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, PoseStamped, ()>,
    IpcError,
> {
    let err = |reason: String| IpcError::Service { service: POSE_SERVICE.into(), reason };
    let name: ServiceName = POSE_SERVICE.try_into().map_err(|e| err(format!("{e:?}")))?;
    node.service_builder(&name)
        .publish_subscribe::<PoseStamped>()
        .open_or_create()
        .map_err(|e| err(e.to_string()))
}

fn port_error(e: impl std::fmt::Display) -> IpcError {
    IpcError::Port { service: POSE_SERVICE.into(), reason: e.to_string() }
}

/// Publishes on `dsloc/pose`.
pub struct PosePublisher {
    _node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, PoseStamped, ()>,
}

impl std::fmt::Debug for PosePublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PosePublisher")
    }
}

impl PosePublisher {
    /// Open (or create) the pose service under `prefix` and a publisher on it.
    pub fn create(prefix: Option<&str>) -> Result<Self, IpcError> {
        let node = node(prefix)?;
        let publisher = service(&node)?.publisher_builder().create().map_err(port_error)?;
        Ok(PosePublisher { _node: node, publisher })
    }

    /// Send one pose to every subscriber (zero-copy).
    pub fn publish(&self, pose: PoseStamped) -> Result<(), TransferError> {
        let service = || POSE_SERVICE.to_string();
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| TransferError::Loan { service: service(), reason: e.to_string() })?;
        sample
            .write_payload(pose)
            .send()
            .map_err(|e| TransferError::Send { service: service(), reason: e.to_string() })?;
        Ok(())
    }
}

/// Receives from `dsloc/pose`.
pub struct PoseSubscriber {
    node: Node<ipc::Service>,
    subscriber: Subscriber<ipc::Service, PoseStamped, ()>,
}

impl std::fmt::Debug for PoseSubscriber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PoseSubscriber")
    }
}

impl PoseSubscriber {
    /// Open (or create) the pose service under `prefix` and a subscriber on it.
    pub fn create(prefix: Option<&str>) -> Result<Self, IpcError> {
        let node = node(prefix)?;
        let subscriber = service(&node)?.subscriber_builder().create().map_err(port_error)?;
        Ok(PoseSubscriber { node, subscriber })
    }

    /// The next pose, if one has arrived.
    pub fn try_receive(&self) -> Result<Option<PoseStamped>, TransferError> {
        self.subscriber.receive().map(|s| s.map(|sample| *sample)).map_err(|e| {
            TransferError::Receive { service: POSE_SERVICE.into(), reason: e.to_string() }
        })
    }

    /// Wait up to `cycle` (false when the process was asked to stop: SIGINT / SIGTERM).
    pub fn wait(&self, cycle: std::time::Duration) -> bool {
        self.node.wait(cycle).is_ok()
    }
}
