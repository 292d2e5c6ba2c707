//! The stereo pair: two V4L2 cameras captured at the same time, in two threads.

use std::fmt;

use super::{FrameSource, V4l2Camera};
use crate::camera::StereoCamera;
use crate::error::CameraError;
use crate::frame::{FrameMeta, StereoFrame};

/// A [`StereoCamera`] on two V4L2 devices (or any two [`FrameSource`]s).
pub struct V4l2StereoCamera<C: FrameSource = V4l2Camera> {
    left: C,
    right: C,
    name: String,
    next_seq: u64,
}

impl<C: FrameSource> fmt::Debug for V4l2StereoCamera<C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("V4l2StereoCamera")
            .field("name", &self.name)
            .field("next_seq", &self.next_seq)
            .finish()
    }
}

impl V4l2StereoCamera<V4l2Camera> {
    /// The stereo pair of `left` and `right`.
    pub fn new(left: V4l2Camera, right: V4l2Camera) -> Self {
        Self::with_sources(left, right)
    }
}

impl<C: FrameSource> V4l2StereoCamera<C> {
    /// The stereo pair of any two frame sources.
    pub fn with_sources(left: C, right: C) -> Self {
        let name = format!("left={},right={}", left.name(), right.name());
        V4l2StereoCamera { left, right, name, next_seq: 0 }
    }

    /// The left camera.
    pub fn left(&self) -> &C {
        &self.left
    }

    /// The right camera.
    pub fn right(&self) -> &C {
        &self.right
    }
}

impl<C: FrameSource> StereoCamera for V4l2StereoCamera<C> {
    fn name(&self) -> &str {
        &self.name
    }

    fn capture(&mut self) -> Result<StereoFrame, CameraError> {
        let left_name = self.left.name().to_string();
        let (left, right) = (&mut self.left, &mut self.right);
        // The cameras are not hardware-triggered: waiting for both at once keeps the two
        // exposures within about one frame period.
        let (l, r) = std::thread::scope(|s| {
            let left_thread = s.spawn(|| left.capture());
            let r = right.capture();
            let l = left_thread.join().unwrap_or_else(|_| {
                Err(CameraError::Io {
                    device: left_name,
                    source: std::io::Error::other("capture thread panicked"),
                })
            });
            (l, r)
        });
        let (left_meta, left) = l?;
        let (right_meta, right) = r?;
        if (left.width(), left.height()) != (right.width(), right.height()) {
            return Err(CameraError::BadFrame {
                device: self.name.clone(),
                reason: format!(
                    "left image is {}x{}, right image is {}x{}",
                    left.width(),
                    left.height(),
                    right.width(),
                    right.height()
                ),
            });
        }
        let meta = FrameMeta { seq: self.next_seq, stamp: left_meta.stamp };
        self.next_seq += 1;
        Ok(StereoFrame { meta, right_stamp: right_meta.stamp, left, right })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::frame::Stamp;
    use crate::v4l2::testing::Scripted;
    use std::sync::{Arc, Mutex};

    fn pair(left: Scripted, right: Scripted) -> V4l2StereoCamera<Scripted> {
        V4l2StereoCamera::with_sources(left, right)
    }

    #[test]
    fn pairs_are_numbered_and_stamped() {
        let log = Arc::new(Mutex::new(Vec::new()));
        let mut left = Scripted::new("/dev/video2", log.clone()).push(1, 4).push(2, 4);
        left.seq = 10;
        let right = Scripted::new("/dev/video4", log.clone()).push(5, 4).push(6, 4);
        let mut cam = pair(left, right);
        assert_eq!(cam.name(), "left=/dev/video2,right=/dev/video4");
        let first = cam.capture().unwrap();
        assert_eq!(first.meta, FrameMeta { seq: 0, stamp: Stamp(11_000) });
        assert_eq!(first.right_stamp, Stamp(1000));
        assert_eq!((first.left.get(0, 0), first.right.get(0, 0)), (Some(1), Some(5)));
        let second = cam.capture().unwrap();
        assert_eq!(second.meta.seq, 1);
        assert_eq!(log.lock().unwrap().len(), 4);
    }

    #[test]
    fn different_sizes_are_a_bad_frame_naming_both() {
        let log = Arc::new(Mutex::new(Vec::new()));
        let left = Scripted::new("/dev/video2", log.clone()).push(1, 4);
        let right = Scripted::new("/dev/video4", log).push(1, 6);
        let err = pair(left, right).capture().unwrap_err();
        assert_eq!(err.kind(), ErrorKind::BadData);
        assert!(err.device().contains("/dev/video2") && err.device().contains("/dev/video4"));
        assert!(err.to_string().contains("4x2") && err.to_string().contains("6x2"), "{err}");
    }

    #[test]
    fn an_error_of_either_side_is_returned_and_does_not_count_a_pair() {
        let log = Arc::new(Mutex::new(Vec::new()));
        let left = Scripted::new("/dev/video2", log.clone()).push(1, 4).push(1, 4);
        let right = Scripted::new("/dev/video4", log)
            .push_err(CameraError::Disconnected {
                device: "/dev/video4".into(),
                reason: "unplugged".into(),
            })
            .push(1, 4);
        let mut cam = pair(left, right);
        let err = cam.capture().unwrap_err();
        assert_eq!((err.kind(), err.device()), (ErrorKind::Disconnected, "/dev/video4"));
        assert_eq!(cam.capture().unwrap().meta.seq, 0);
    }
}
