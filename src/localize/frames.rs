//! The frames of one step, as the localizer takes them.

use dsloc_hal::{CameraError, LaserFrame, StereoFrame};

/// The frames of one step; a camera that failed gives why (its sensor has U = 1).
#[derive(Debug)]
pub struct Frames {
    pub laser: Result<LaserFrame, FrameError>,
    pub stereo: Result<StereoFrame, FrameError>,
}

/// Why a step has no frame from a camera.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The camera failed to capture; its kind says what the loop does about it.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The camera captured, but the frame did not reach the loop (the capture thread or the
    /// frame service failed).
    #[error("camera {camera}: {reason}")]
    Transfer { camera: String, reason: String },
    /// Replay: the recording holds no frame for the step; what the daemon recorded instead.
    #[error("{0}")]
    NotRecorded(String),
    /// The localizer runs without this sensor (`LocalizeOptions::sensors`).
    #[error("not used by this localizer")]
    NotUsed,
}
