//! Frames as the drivers deliver them: images stamped with the device's own monotonic time.

use crate::image::GrayImage;

/// A monotonic time in nanoseconds, on the clock of the device that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Stamp(pub u64);

impl Stamp {
    /// Seconds, for display.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
}

/// Sequence number and time of capture, set by the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameMeta {
    /// Counts the frames a camera object delivered through its trait since it was built, from
    /// 0, without gaps (frames the driver dropped or used internally are not counted).
    pub seq: u64,
    /// When the frame was exposed, on the device's clock.
    pub stamp: Stamp,
}

/// One capture of the laser structured-light camera.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserFrame {
    pub meta: FrameMeta,
    /// The image with the laser line on.
    pub laser_on: GrayImage,
    /// The same view with the laser off, for ambient subtraction, where the device can switch
    /// the laser.
    pub laser_off: Option<GrayImage>,
}

/// One capture of the stereo pair.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoFrame {
    /// Sequence number of the pair and the left image's time.
    pub meta: FrameMeta,
    /// The right image's time, on the same clock (the two cameras are not hardware-triggered).
    pub right_stamp: Stamp,
    pub left: GrayImage,
    pub right: GrayImage,
}
