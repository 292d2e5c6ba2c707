//! V4L2 camera drivers (the real laser-line and stereo cameras), on the `v4l` crate.
//!
//! [`V4l2Camera`] is one capture device delivering gray frames; [`V4l2LaserCamera`] and
//! [`V4l2StereoCamera`] build the device traits on it. The pixel conversions are pure
//! functions in [`pixfmt`], usable without a device.

mod config;
mod device;
pub mod formats;
mod laser;
mod mjpg;
mod negotiate;
pub mod pixfmt;
mod stereo;
mod stream;

pub use config::{
    PixelFormat, V4l2Config, MAX_CAPTURE_TIMEOUT_MS, MAX_DIMENSION, MAX_REOPEN_ATTEMPTS,
};
pub use device::V4l2Camera;
pub use laser::{V4l2LaserCamera, DEFAULT_SETTLE_FRAMES};
pub use pixfmt::{CaptureFormat, FrameLayout};
pub use stereo::V4l2StereoCamera;

use crate::error::CameraError;
use crate::frame::FrameMeta;
use crate::image::GrayImage;

/// One camera delivering stamped gray frames: what the laser and stereo drivers are built on
/// ([`V4l2Camera`] on the robot, a scripted source in tests).
pub trait FrameSource: Send {
    /// The device as configured, for messages.
    fn name(&self) -> &str;

    /// The next frame, exposed after the call began.
    fn capture(&mut self) -> Result<(FrameMeta, GrayImage), CameraError>;
}

/// Run a `v4l` call that parses the driver's answer. The crate unwraps on values it does not
/// know (a card name cut inside a UTF-8 character, a newer colorspace); that must cost one
/// call, not the daemon.
pub(crate) fn guarded<T>(
    what: &str,
    call: impl FnOnce() -> std::io::Result<T>,
) -> std::io::Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).unwrap_or_else(|_| {
        Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("v4l could not parse the driver's answer to {what}"),
        ))
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
pub(crate) mod testing {
    //! A scripted frame source for the laser and stereo tests.

    use super::FrameSource;
    use crate::error::CameraError;
    use crate::frame::{FrameMeta, Stamp};
    use crate::image::GrayImage;
    use std::collections::VecDeque;
    use std::sync::{Arc, Mutex};

    /// Frames (or errors) handed out in order; each capture is logged into `log`.
    pub struct Scripted {
        pub name: String,
        pub frames: VecDeque<Result<GrayImage, CameraError>>,
        pub log: Arc<Mutex<Vec<String>>>,
        pub seq: u64,
    }

    impl Scripted {
        pub fn new(name: &str, log: Arc<Mutex<Vec<String>>>) -> Self {
            Scripted { name: name.into(), frames: VecDeque::new(), log, seq: 0 }
        }

        pub fn push(mut self, value: u8, width: u32) -> Self {
            self.frames.push_back(Ok(GrayImage::filled(width, 2, value)));
            self
        }

        pub fn push_err(mut self, err: CameraError) -> Self {
            self.frames.push_back(Err(err));
            self
        }
    }

    impl FrameSource for Scripted {
        fn name(&self) -> &str {
            &self.name
        }

        fn capture(&mut self) -> Result<(FrameMeta, GrayImage), CameraError> {
            self.log.lock().unwrap().push(format!("capture {}", self.name));
            self.seq += 1;
            let meta = FrameMeta { seq: self.seq, stamp: Stamp(self.seq * 1000) };
            match self.frames.pop_front() {
                Some(frame) => frame.map(|img| (meta, img)),
                None => Err(CameraError::Timeout { device: self.name.clone(), timeout_ms: 1 }),
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    #[test]
    fn a_panicking_v4l_call_becomes_an_error() {
        let err = super::guarded("VIDIOC_TEST", || -> std::io::Result<()> {
            panic!("unknown colorspace")
        })
        .unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidData);
        assert!(err.to_string().contains("VIDIOC_TEST"));
        assert_eq!(super::guarded("x", || Ok(3)).unwrap(), 3);
    }
}
