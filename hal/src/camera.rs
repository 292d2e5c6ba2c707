//! Camera traits. Opening a device, negotiating its format and starting the stream belong to
//! the concrete constructor; a trait object only captures.

use crate::error::CameraError;
use crate::frame::{LaserFrame, StereoFrame};

/// The CCD camera of the laser structured-light range finder.
pub trait LaserLineCamera: Send {
    /// The device as configured (a path, or "sim:laser"), for messages.
    fn name(&self) -> &str;

    /// Capture one frame with the laser on, and one with the laser off where the device can
    /// switch the laser. Blocks at most the capture timeout given to the constructor.
    fn capture(&mut self) -> Result<LaserFrame, CameraError>;
}

/// The stereo pair of CCD cameras.
pub trait StereoCamera: Send {
    /// The devices as configured, for messages.
    fn name(&self) -> &str;

    /// Capture a left/right pair, as close together in time as the devices allow. Blocks at
    /// most the capture timeout given to the constructor.
    fn capture(&mut self) -> Result<StereoFrame, CameraError>;
}

impl<T: LaserLineCamera + ?Sized> LaserLineCamera for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn capture(&mut self) -> Result<LaserFrame, CameraError> {
        (**self).capture()
    }
}

impl<T: StereoCamera + ?Sized> StereoCamera for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn capture(&mut self) -> Result<StereoFrame, CameraError> {
        (**self).capture()
    }
}

/// Whatever switches the laser line projector: on the robot, the wheel controller board.
/// A laser camera given one captures a laser-off frame for ambient subtraction.
pub trait LaserSwitch: Send {
    fn set_laser(&mut self, on: bool) -> Result<(), crate::error::WheelError>;
}

impl std::fmt::Debug for dyn LaserLineCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LaserLineCamera({})", self.name())
    }
}

impl std::fmt::Debug for dyn StereoCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "StereoCamera({})", self.name())
    }
}
