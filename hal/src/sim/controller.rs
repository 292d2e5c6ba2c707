//! The simulated wheel controller: speaks the real serial protocol over a pseudo-terminal.
//!
//! The firmware runs in a thread on the master side of a pty; the driver under test opens the
//! slave side by its path, as it would open `/dev/ttyUSB0`. Behaviour: docs/wheel-protocol.md.

use super::base::{BaseSimParams, SimBase};
use super::truth::GroundTruth;
use crate::error::WheelError;
use crate::serial::protocol::{ReplyBody, StateWord};
use firmware::Firmware;
use serde::{Deserialize, Serialize};
use serialport::TTYPort;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

mod firmware;

/// Firmware settings of the simulated controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimControllerOptions {
    /// Stop a move when no valid command arrived for this long, in ms (real time, not scaled).
    pub watchdog_ms: u64,
}

impl Default for SimControllerOptions {
    fn default() -> Self {
        SimControllerOptions { watchdog_ms: 500 }
    }
}

/// Which replies a fault injection applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyFilter {
    /// The next reply of any kind.
    Any,
    /// The next `AC`.
    Accepted,
    /// The next `DN`.
    Done,
    /// The next `OK`.
    Ok,
    /// The next `SS`.
    Status,
    /// The next `ER`.
    Error,
}

impl ReplyFilter {
    fn matches(self, body: &ReplyBody) -> bool {
        matches!(
            (self, body),
            (ReplyFilter::Any, _)
                | (ReplyFilter::Accepted, ReplyBody::Accepted)
                | (ReplyFilter::Done, ReplyBody::Done(_))
                | (ReplyFilter::Ok, ReplyBody::Ok)
                | (ReplyFilter::Status, ReplyBody::Status { .. })
                | (ReplyFilter::Error, ReplyBody::Error { .. })
        )
    }
}

/// What the test asks of the firmware, and what it shows back.
#[derive(Debug, Default)]
struct Shared {
    garbage: VecDeque<Vec<u8>>,
    corrupt: Vec<ReplyFilter>,
    drop: Vec<ReplyFilter>,
    fault: Option<String>,
    unplug: bool,
    quit: bool,
    state: Option<StateWord>,
    laser: bool,
}

fn lock(s: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    s.lock().unwrap_or_else(|e| e.into_inner())
}

/// The simulated wheel controller firmware.
#[derive(Debug)]
pub struct SimWheelController;

impl SimWheelController {
    /// Start the firmware on a new pty pair; the driver opens [`SimControllerHandle::path`].
    pub fn spawn(
        params: BaseSimParams,
        truth: GroundTruth,
        options: SimControllerOptions,
    ) -> Result<SimControllerHandle, WheelError> {
        let io = |source| WheelError::Io { port: "sim:wheel".into(), source };
        let (mut master, slave) = TTYPort::pair().map_err(|e| io(e.into()))?;
        let path = serialport::SerialPort::name(&slave)
            .ok_or_else(|| io(std::io::Error::other("pty slave has no name")))?;
        serialport::SerialPort::set_timeout(&mut master, Duration::from_millis(2))
            .map_err(|e| io(e.into()))?;
        let shared = Arc::new(Mutex::new(Shared::default()));
        let mut fw =
            Firmware::new(SimBase::new(params, truth.clone()), options, shared.clone(), master);
        let thread = std::thread::Builder::new()
            .name("sim-wheel".into())
            // The slave stays open here so the master never sees EIO while no host is connected.
            .spawn(move || {
                let _slave = slave;
                fw.run();
            })
            .map_err(io)?;
        Ok(SimControllerHandle { path, truth, shared, thread: Some(thread) })
    }
}

/// The running simulated controller. Dropping it stops the firmware thread.
#[derive(Debug)]
pub struct SimControllerHandle {
    path: String,
    truth: GroundTruth,
    shared: Arc<Mutex<Shared>>,
    thread: Option<JoinHandle<()>>,
}

impl SimControllerHandle {
    /// The pty slave path (`/dev/pts/N`) to open as the controller's serial port.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The ground truth the simulated base moves.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// The firmware's state as of its last loop (`None` before the first, or after unplug).
    pub fn state(&self) -> Option<StateWord> {
        lock(&self.shared).state
    }

    /// Whether the host last switched the laser on.
    pub fn laser_on(&self) -> bool {
        lock(&self.shared).laser
    }

    /// Send these raw bytes to the host now (e.g. a garbage line).
    pub fn send_raw(&self, bytes: &[u8]) {
        lock(&self.shared).garbage.push_back(bytes.to_vec());
    }

    /// Send the next reply matching `filter` with a wrong checksum.
    pub fn corrupt_next(&self, filter: ReplyFilter) {
        lock(&self.shared).corrupt.push(filter);
    }

    /// Do not send the next reply matching `filter` at all.
    pub fn drop_next(&self, filter: ReplyFilter) {
        lock(&self.shared).drop.push(filter);
    }

    /// Enter (`Some(detail)`) or leave (`None`) the fault state: moves are refused with FAULT.
    pub fn set_fault(&self, detail: Option<&str>) {
        lock(&self.shared).fault = detail.map(str::to_string);
    }

    /// Simulate pulling the cable: close the pty master; the host sees the port vanish.
    pub fn unplug(&self) {
        lock(&self.shared).unplug = true;
    }

    /// Stop the firmware and wait for its thread.
    pub fn shutdown(mut self) {
        self.stop_thread();
    }

    fn stop_thread(&mut self) {
        lock(&self.shared).quit = true;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SimControllerHandle {
    fn drop(&mut self) {
        self.stop_thread();
    }
}
