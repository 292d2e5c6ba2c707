//! The laser structured-light camera: a V4L2 camera plus, optionally, a switch for the laser
//! so that a laser-off frame can be captured for ambient subtraction.

use std::fmt;

use super::{FrameSource, V4l2Camera};
use crate::camera::{LaserLineCamera, LaserSwitch};
use crate::error::CameraError;
use crate::frame::LaserFrame;
use crate::image::GrayImage;

/// Frames dropped after switching the laser, by default: the frame exposed while the laser
/// switched is half lit.
pub const DEFAULT_SETTLE_FRAMES: u32 = 1;

/// A [`LaserLineCamera`] on a V4L2 device (or any [`FrameSource`]).
pub struct V4l2LaserCamera<C: FrameSource = V4l2Camera> {
    camera: C,
    switch: Option<Box<dyn LaserSwitch>>,
    settle_frames: u32,
    /// What we last told the switch; `None` when unknown (at start, after a failure).
    laser_on: Option<bool>,
    /// Sequence number of the next laser frame: settle and laser-off frames use driver
    /// sequence numbers too, so the frame numbering is our own.
    next_seq: u64,
}

impl<C: FrameSource> fmt::Debug for V4l2LaserCamera<C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("V4l2LaserCamera")
            .field("camera", &self.camera.name())
            .field("switch", &self.switch.is_some())
            .field("settle_frames", &self.settle_frames)
            .finish()
    }
}

impl V4l2LaserCamera<V4l2Camera> {
    /// The laser camera on `camera`; with a `switch`, every capture also takes a laser-off
    /// frame.
    pub fn new(camera: V4l2Camera, switch: Option<Box<dyn LaserSwitch>>) -> Self {
        Self::with_source(camera, switch)
    }
}

impl<C: FrameSource> V4l2LaserCamera<C> {
    /// The laser camera on any frame source.
    pub fn with_source(camera: C, switch: Option<Box<dyn LaserSwitch>>) -> Self {
        V4l2LaserCamera {
            camera,
            switch,
            settle_frames: DEFAULT_SETTLE_FRAMES,
            laser_on: None,
            next_seq: 0,
        }
    }

    /// Drop `n` frames after each switch of the laser instead of [`DEFAULT_SETTLE_FRAMES`].
    pub fn with_settle_frames(mut self, n: u32) -> Self {
        self.settle_frames = n;
        self
    }

    /// Frames dropped after each switch of the laser.
    pub fn settle_frames(&self) -> u32 {
        self.settle_frames
    }

    /// The camera underneath.
    pub fn camera(&self) -> &C {
        &self.camera
    }

    fn settle(&mut self) -> Result<(), CameraError> {
        for _ in 0..self.settle_frames {
            self.camera.capture()?;
        }
        Ok(())
    }

    /// Switch the laser off, take the off frame, switch it back on. Failures cost only the
    /// off frame: the on frame is already taken.
    fn capture_off(&mut self) -> Option<GrayImage> {
        let switch = self.switch.as_mut()?;
        if let Err(e) = switch.set_laser(false) {
            tracing::warn!(camera = %self.camera.name(), "laser-off frame skipped: cannot switch the laser off: {e}");
            self.laser_on = None;
            return None;
        }
        self.laser_on = Some(false);
        let off = self.settle().and_then(|()| self.camera.capture());
        let off = match off {
            Ok((_, image)) => Some(image),
            Err(e) => {
                tracing::warn!(camera = %self.camera.name(), "laser-off frame lost: {e}");
                None
            }
        };
        let switch = self.switch.as_mut()?;
        match switch.set_laser(true) {
            Ok(()) => self.laser_on = Some(true),
            Err(e) => {
                tracing::warn!(camera = %self.camera.name(), "cannot switch the laser back on: {e}");
                self.laser_on = None;
            }
        }
        off
    }
}

impl<C: FrameSource> LaserLineCamera for V4l2LaserCamera<C> {
    fn name(&self) -> &str {
        self.camera.name()
    }

    fn capture(&mut self) -> Result<LaserFrame, CameraError> {
        if self.laser_on != Some(true) {
            if let Some(switch) = self.switch.as_mut() {
                // Without the laser the on frame is worthless: this one is an error.
                switch.set_laser(true).map_err(|e| CameraError::Io {
                    device: self.camera.name().to_string(),
                    source: std::io::Error::other(format!("cannot switch the laser on: {e}")),
                })?;
                self.laser_on = Some(true);
                self.settle()?;
            }
        }
        let (mut meta, laser_on) = self.camera.capture()?;
        let laser_off = self.capture_off();
        meta.seq = self.next_seq;
        self.next_seq += 1;
        Ok(LaserFrame { meta, laser_on, laser_off })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::error::{ErrorKind, WheelError};
    use crate::v4l2::testing::Scripted;
    use std::sync::{Arc, Mutex};

    type Log = Arc<Mutex<Vec<String>>>;

    /// A switch that logs into the same log as the camera, failing the calls listed.
    struct Switch {
        log: Log,
        fail: Vec<bool>,
    }

    impl LaserSwitch for Switch {
        fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
            let fail = if self.fail.is_empty() { false } else { self.fail.remove(0) };
            self.log.lock().unwrap().push(format!(
                "laser {}{}",
                if on { "on" } else { "off" },
                if fail { " failed" } else { "" }
            ));
            if fail {
                return Err(WheelError::Timeout {
                    port: "/dev/ttyUSB0".into(),
                    waiting_for: "ack".into(),
                    timeout_ms: 5,
                });
            }
            Ok(())
        }
    }

    fn rig(frames: &[u8], fail: Vec<bool>) -> (V4l2LaserCamera<Scripted>, Log) {
        let log: Log = Arc::default();
        let cam =
            frames.iter().fold(Scripted::new("/dev/video0", log.clone()), |c, &v| c.push(v, 3));
        let switch = Switch { log: log.clone(), fail };
        (V4l2LaserCamera::with_source(cam, Some(Box::new(switch))), log)
    }

    fn take(log: &Log) -> Vec<String> {
        std::mem::take(&mut *log.lock().unwrap())
    }

    #[test]
    fn without_a_switch_only_the_on_frame_is_taken() {
        let log: Log = Arc::default();
        let cam = Scripted::new("/dev/video0", log.clone()).push(7, 3);
        let mut laser = V4l2LaserCamera::with_source(cam, None);
        let frame = laser.capture().unwrap();
        assert_eq!(frame.laser_on.get(0, 0), Some(7));
        assert!(frame.laser_off.is_none());
        assert_eq!(take(&log), ["capture /dev/video0"]);
        assert_eq!(laser.name(), "/dev/video0");
    }

    #[test]
    fn on_then_settled_off_then_back_on() {
        // First capture: switch on, settle (1), on frame, off, settle (1), off frame, on.
        let (mut laser, log) = rig(&[0, 200, 1, 10, 201, 2, 11], vec![]);
        let frame = laser.capture().unwrap();
        assert_eq!(frame.laser_on.get(0, 0), Some(200));
        assert_eq!(frame.laser_off.as_ref().and_then(|i| i.get(0, 0)), Some(10));
        let c = "capture /dev/video0";
        assert_eq!(take(&log), ["laser on", c, c, "laser off", c, c, "laser on"]);
        // Second capture: the laser is known to be on, no settling before the on frame.
        let second = laser.capture().unwrap();
        assert_eq!(second.laser_on.get(0, 0), Some(201));
        assert_eq!(second.laser_off.as_ref().and_then(|i| i.get(0, 0)), Some(11));
        assert_eq!(take(&log), [c, "laser off", c, c, "laser on"]);
        // Settle and off frames do not count: laser frames are numbered 0, 1, ...
        assert_eq!((frame.meta.seq, second.meta.seq), (0, 1));
    }

    #[test]
    fn a_failed_switch_off_keeps_the_on_frame() {
        let (laser, log) = rig(&[200, 201], vec![false, true]);
        let mut laser = laser.with_settle_frames(0);
        let frame = laser.capture().unwrap();
        assert_eq!(frame.laser_on.get(0, 0), Some(200));
        assert!(frame.laser_off.is_none());
        assert_eq!(take(&log), ["laser on", "capture /dev/video0", "laser off failed"]);
    }

    #[test]
    fn a_lost_off_frame_keeps_the_on_frame_and_switches_back() {
        let log: Log = Arc::default();
        let cam = Scripted::new("/dev/video0", log.clone())
            .push(200, 3)
            .push_err(CameraError::BadFrame { device: "/dev/video0".into(), reason: "x".into() });
        let switch = Switch { log: log.clone(), fail: vec![] };
        let mut laser =
            V4l2LaserCamera::with_source(cam, Some(Box::new(switch))).with_settle_frames(0);
        let frame = laser.capture().unwrap();
        assert!(frame.laser_off.is_none());
        assert_eq!(take(&log).last().map(String::as_str), Some("laser on"));
    }

    #[test]
    fn a_laser_that_cannot_be_switched_on_is_an_error_naming_the_camera() {
        let (mut laser, _log) = rig(&[200], vec![true]);
        let err = laser.capture().unwrap_err();
        assert_eq!(err.device(), "/dev/video0");
        assert_eq!(err.kind(), ErrorKind::Other);
        assert!(err.to_string().contains("cannot switch the laser on"), "{err}");
    }

    #[test]
    fn a_failed_switch_back_on_is_retried_before_the_next_on_frame() {
        let (laser, log) = rig(&[200, 10, 201, 11], vec![false, false, true]);
        let mut laser = laser.with_settle_frames(0);
        let frame = laser.capture().unwrap();
        assert!(frame.laser_off.is_some(), "the off frame was taken before the failure");
        take(&log);
        laser.capture().unwrap();
        assert_eq!(take(&log)[0], "laser on");
    }
}
