//! The wheel controller of the base: it executes one step-wise move at a time.

use crate::error::WheelError;
use crate::frame::Stamp;
use std::time::Duration;

/// One step of the robot: a translation along its Z (forward) axis or a rotation about its
/// vertical axis, positive counter-clockwise seen from above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Move {
    Translate { mm: f64 },
    Rotate { rad: f64 },
}

/// What the wheel encoders measured over one move, in the robot frame at the move's start:
/// Z forward, Y left, θ counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Odometry {
    pub dz_mm: f64,
    pub dy_mm: f64,
    pub dtheta_rad: f64,
    /// When the move ended, on the controller's clock.
    pub stamp: Stamp,
}

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelState {
    /// Standing still, ready for a move.
    Idle,
    /// Executing a move.
    Moving,
    /// Stopped because heartbeats ceased; the next command clears it.
    WatchdogStopped,
    /// The controller reports a fault (motor, bumper, power); no move is accepted.
    Fault,
}

/// The controller's report on itself.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelStatus {
    pub state: WheelState,
    /// Controller clock at the time of the report.
    pub stamp: Stamp,
    /// Free text from the controller: the fault, if any.
    pub detail: String,
}

/// The wheel controller. Every method is fallible; on any error the caller must assume the
/// base may be moving and call [`WheelController::stop`].
pub trait WheelController: Send {
    /// The port as configured (a path, or "sim:wheel"), for messages.
    fn name(&self) -> &str;

    /// Execute one move and block until it is done or `timeout` passes; the odometry of the
    /// move on success. Keeps the controller's watchdog fed while it waits.
    fn execute(&mut self, mv: Move, timeout: Duration) -> Result<Odometry, WheelError>;

    /// Stop the base now.
    fn stop(&mut self) -> Result<(), WheelError>;

    /// Tell the controller the host is alive; it stops the base when heartbeats cease.
    fn heartbeat(&mut self) -> Result<(), WheelError>;

    /// The controller's state.
    fn status(&mut self) -> Result<WheelStatus, WheelError>;

    /// Switch the laser line projector (wired to the controller board).
    fn set_laser(&mut self, on: bool) -> Result<(), WheelError>;
}

impl<T: WheelController + ?Sized> WheelController for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn execute(&mut self, mv: Move, timeout: Duration) -> Result<Odometry, WheelError> {
        (**self).execute(mv, timeout)
    }
    fn stop(&mut self) -> Result<(), WheelError> {
        (**self).stop()
    }
    fn heartbeat(&mut self) -> Result<(), WheelError> {
        (**self).heartbeat()
    }
    fn status(&mut self) -> Result<WheelStatus, WheelError> {
        (**self).status()
    }
    fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
        (**self).set_laser(on)
    }
}

/// A controller shared between the loop and a [`crate::camera::LaserSwitch`] (the laser is
/// wired to the controller board). Clones share the controller; each call locks it.
#[derive(Debug)]
pub struct SharedWheel<W> {
    name: String,
    inner: std::sync::Arc<std::sync::Mutex<W>>,
}

impl<W> Clone for SharedWheel<W> {
    fn clone(&self) -> Self {
        SharedWheel { name: self.name.clone(), inner: self.inner.clone() }
    }
}

impl<W: WheelController> SharedWheel<W> {
    pub fn new(wheel: W) -> Self {
        SharedWheel {
            name: wheel.name().to_string(),
            inner: std::sync::Arc::new(std::sync::Mutex::new(wheel)),
        }
    }

    /// Run `f` on the controller itself (e.g. to reconnect it), holding the lock.
    pub fn with<R>(&self, f: impl FnOnce(&mut W) -> R) -> Result<R, WheelError> {
        Ok(f(&mut *self.lock()?))
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, W>, WheelError> {
        self.inner.lock().map_err(|_| WheelError::Disconnected {
            port: self.name.clone(),
            reason: "another thread panicked while holding the controller".into(),
        })
    }
}

impl<W: WheelController> WheelController for SharedWheel<W> {
    fn name(&self) -> &str {
        &self.name
    }
    fn execute(&mut self, mv: Move, timeout: Duration) -> Result<Odometry, WheelError> {
        self.lock()?.execute(mv, timeout)
    }
    fn stop(&mut self) -> Result<(), WheelError> {
        self.lock()?.stop()
    }
    fn heartbeat(&mut self) -> Result<(), WheelError> {
        self.lock()?.heartbeat()
    }
    fn status(&mut self) -> Result<WheelStatus, WheelError> {
        self.lock()?.status()
    }
    fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
        self.lock()?.set_laser(on)
    }
}

impl<W: WheelController> crate::camera::LaserSwitch for SharedWheel<W> {
    fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
        WheelController::set_laser(self, on)
    }
}
