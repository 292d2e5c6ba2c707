//! Scripted mocks of each device, for unit tests of error paths: each call takes the next
//! scripted result; a finished script answers `Disconnected` ("script exhausted").

use crate::camera::{LaserLineCamera, StereoCamera};
use crate::error::{CameraError, WheelError};
use crate::frame::{LaserFrame, StereoFrame};
use crate::wheel::{Move, Odometry, WheelController, WheelStatus};
use std::collections::VecDeque;
use std::time::Duration;

fn exhausted_camera(name: &str) -> CameraError {
    CameraError::Disconnected { device: name.into(), reason: "script exhausted".into() }
}

fn exhausted_wheel(name: &str) -> WheelError {
    WheelError::Disconnected { port: name.into(), reason: "script exhausted".into() }
}

/// A laser camera that returns scripted frames and errors in order.
#[derive(Debug)]
pub struct ScriptedLaserCamera {
    name: String,
    script: VecDeque<Result<LaserFrame, CameraError>>,
}

impl ScriptedLaserCamera {
    pub fn new(script: impl IntoIterator<Item = Result<LaserFrame, CameraError>>) -> Self {
        ScriptedLaserCamera { name: "mock:laser".into(), script: script.into_iter().collect() }
    }
}

impl LaserLineCamera for ScriptedLaserCamera {
    fn name(&self) -> &str {
        &self.name
    }
    fn capture(&mut self) -> Result<LaserFrame, CameraError> {
        self.script.pop_front().unwrap_or_else(|| Err(exhausted_camera(&self.name)))
    }
}

/// A stereo camera that returns scripted pairs and errors in order.
#[derive(Debug)]
pub struct ScriptedStereoCamera {
    name: String,
    script: VecDeque<Result<StereoFrame, CameraError>>,
}

impl ScriptedStereoCamera {
    pub fn new(script: impl IntoIterator<Item = Result<StereoFrame, CameraError>>) -> Self {
        ScriptedStereoCamera { name: "mock:stereo".into(), script: script.into_iter().collect() }
    }
}

impl StereoCamera for ScriptedStereoCamera {
    fn name(&self) -> &str {
        &self.name
    }
    fn capture(&mut self) -> Result<StereoFrame, CameraError> {
        self.script.pop_front().unwrap_or_else(|| Err(exhausted_camera(&self.name)))
    }
}

/// One call made to a [`ScriptedWheelController`], recorded for assertions.
#[derive(Debug, Clone, PartialEq)]
pub enum WheelCall {
    Execute(Move),
    Stop,
    Heartbeat,
    Status,
    SetLaser(bool),
}

/// What a [`ScriptedWheelController`] answers to its next call.
#[derive(Debug)]
pub enum WheelReply {
    Odometry(Odometry),
    Ok,
    Status(WheelStatus),
    Err(WheelError),
}

/// A wheel controller that answers from a script and records every call. A reply of the wrong
/// sort for the call (odometry to a stop, say) is answered as a protocol error, so a test
/// with a wrong script fails loudly.
#[derive(Debug)]
pub struct ScriptedWheelController {
    name: String,
    script: VecDeque<WheelReply>,
    calls: Vec<WheelCall>,
}

impl ScriptedWheelController {
    pub fn new(script: impl IntoIterator<Item = WheelReply>) -> Self {
        ScriptedWheelController {
            name: "mock:wheel".into(),
            script: script.into_iter().collect(),
            calls: Vec::new(),
        }
    }

    /// Every call made so far, in order.
    pub fn calls(&self) -> &[WheelCall] {
        &self.calls
    }

    fn next(&mut self, call: WheelCall) -> Result<WheelReply, WheelError> {
        self.calls.push(call);
        match self.script.pop_front() {
            Some(WheelReply::Err(e)) => Err(e),
            Some(reply) => Ok(reply),
            None => Err(exhausted_wheel(&self.name)),
        }
    }

    fn wrong(&self, reply: WheelReply) -> WheelError {
        WheelError::Protocol {
            port: self.name.clone(),
            reason: format!("script answered {reply:?} to {:?}", self.calls.last()),
        }
    }

    fn expect_ok(&mut self, call: WheelCall) -> Result<(), WheelError> {
        match self.next(call)? {
            WheelReply::Ok => Ok(()),
            other => Err(self.wrong(other)),
        }
    }
}

impl WheelController for ScriptedWheelController {
    fn name(&self) -> &str {
        &self.name
    }
    fn execute(&mut self, mv: Move, _timeout: Duration) -> Result<Odometry, WheelError> {
        match self.next(WheelCall::Execute(mv))? {
            WheelReply::Odometry(o) => Ok(o),
            other => Err(self.wrong(other)),
        }
    }
    fn stop(&mut self) -> Result<(), WheelError> {
        self.expect_ok(WheelCall::Stop)
    }
    fn heartbeat(&mut self) -> Result<(), WheelError> {
        self.expect_ok(WheelCall::Heartbeat)
    }
    fn status(&mut self) -> Result<WheelStatus, WheelError> {
        match self.next(WheelCall::Status)? {
            WheelReply::Status(s) => Ok(s),
            other => Err(self.wrong(other)),
        }
    }
    fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
        self.expect_ok(WheelCall::SetLaser(on))
    }
}
