//! dsloc-hal: the devices of a step-wise robot, and nothing of localization.
//!
//! One trait per device kind ([`LaserLineCamera`], [`StereoCamera`], [`WheelController`]),
//! every method fallible with an error whose [`ErrorKind`] a caller can act on. Opening and
//! configuring a device is the job of each concrete constructor: the V4L2 and serial drivers
//! ([`v4l2`], [`serial`]), the simulator ([`sim`]) and scripted mocks ([`mock`]).

pub mod camera;
pub mod clock;
pub mod conformance;
pub mod error;
pub mod frame;
pub mod geometry;
pub mod image;
pub mod mock;
pub mod probe;
pub mod problems;
pub mod serial;
pub mod sim;
pub mod text;
pub mod v4l2;
pub mod wheel;

pub use camera::{LaserLineCamera, LaserSwitch, StereoCamera};
pub use error::{CameraError, ErrorKind, WheelError};
pub use frame::{FrameMeta, LaserFrame, Stamp, StereoFrame};
pub use geometry::{
    Intrinsics, LaserCameraCalibration, LaserPlane, Mount, Pose2, StereoCalibration,
};
pub use image::GrayImage;
pub use wheel::{Move, Odometry, SharedWheel, WheelController, WheelState, WheelStatus};
