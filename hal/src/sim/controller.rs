//! The simulated wheel controller: speaks the real serial protocol over a pseudo-terminal.
//!
//! The firmware runs in a thread on the master side of a pty; the driver under test opens the
//! slave side by its path, as it would open `/dev/ttyUSB0`. Behaviour: docs/wheel-protocol.md.
//!
//! Unplugging and plugging back: [`SimControllerHandle::unplug`] closes the pty (the host
//! sees its port fail) while the firmware keeps running, as a controller on its own power
//! does when its USB cable is pulled: a move in progress runs on until the watchdog stops it,
//! the odometry keeps counting. [`SimControllerHandle::replug`] connects it on a new pty.
//! A new pty has a new `/dev/pts/N`, so the handle also keeps a stable name,
//! [`SimControllerHandle::link`]: a symbolic link in a temporary folder, like udev's
//! `/dev/serial/by-id/...` links, that disappears on unplug and points at the new pty on
//! replug. A driver that opens the link finds the controller again with `reconnect()`.
//!
//! Here: the options, the handle a test drives the firmware by, and what the two share. The
//! firmware's protocol loop is in `controller/firmware.rs`, the pty connections and the stable
//! link in `controller/plug.rs`.

use super::base::{BaseSimParams, SimBase};
use super::truth::GroundTruth;
use super::world::World;
use crate::error::WheelError;
use crate::serial::protocol::{ReplyBody, StateWord};
use firmware::Firmware;
use plug::{link_dir, point_link, Plug};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

mod firmware;
mod plug;
#[cfg(test)]
mod tests;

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
    /// A new connection for the firmware to take (after `unplug`, which is done first).
    replug: Option<Plug>,
    /// The slave path of the connection in use (`None` while unplugged).
    pty: Option<String>,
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
    /// Start the firmware on a new pty pair; the driver opens [`SimControllerHandle::path`]
    /// (or [`SimControllerHandle::link`], to survive a replug).
    pub fn spawn(
        params: BaseSimParams,
        truth: GroundTruth,
        options: SimControllerOptions,
    ) -> Result<SimControllerHandle, WheelError> {
        Self::spawn_base(SimBase::new(params, truth.clone()), truth, options)
    }

    /// [`SimWheelController::spawn`] for a base in `world`: a move that would run the body
    /// (`body_radius_mm`) into an object stops at contact and ends with `ER,FAULT` (the bumper).
    pub fn spawn_in_world(
        world: Arc<World>,
        params: BaseSimParams,
        truth: GroundTruth,
        options: SimControllerOptions,
    ) -> Result<SimControllerHandle, WheelError> {
        Self::spawn_base(SimBase::new(params, truth.clone()).in_world(world), truth, options)
    }

    fn spawn_base(
        base: SimBase,
        truth: GroundTruth,
        options: SimControllerOptions,
    ) -> Result<SimControllerHandle, WheelError> {
        let plug = Plug::new()?;
        let path = plug.path.clone();
        let dir = link_dir()?;
        // Short: the daemon's fault details (96 bytes on dsloc/status) start with the port.
        let link = dir.join("wheel");
        if let Err(e) = point_link(&link, &path) {
            let _ = std::fs::remove_dir(&dir);
            return Err(e);
        }
        let shared = Arc::new(Mutex::new(Shared { pty: Some(path.clone()), ..Shared::default() }));
        let mut fw = Firmware::new(base, options, shared.clone(), plug);
        let thread = std::thread::Builder::new().name("sim-wheel".into()).spawn(move || fw.run());
        let thread = match thread {
            Ok(t) => t,
            Err(source) => {
                let _ = std::fs::remove_file(&link);
                let _ = std::fs::remove_dir(&dir);
                return Err(WheelError::Io { port: "sim:wheel".into(), source });
            }
        };
        let link_str = link.display().to_string();
        Ok(SimControllerHandle { path, link: link_str, dir, truth, shared, thread: Some(thread) })
    }
}

/// The running simulated controller. Dropping it stops the firmware thread.
#[derive(Debug)]
pub struct SimControllerHandle {
    path: String,
    link: String,
    dir: PathBuf,
    truth: GroundTruth,
    shared: Arc<Mutex<Shared>>,
    thread: Option<JoinHandle<()>>,
}

impl SimControllerHandle {
    /// The pty slave path (`/dev/pts/N`) to open as the controller's serial port. It is the
    /// first connection's: after [`SimControllerHandle::replug`] the controller is on another
    /// pty ([`SimControllerHandle::pty`]); [`SimControllerHandle::link`] follows it.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The controller's stable name: a symbolic link to the pty in use, like a
    /// `/dev/serial/by-id/...` link. Absent while unplugged; made again by a replug.
    pub fn link(&self) -> &str {
        &self.link
    }

    /// The pty slave path in use now; `None` while unplugged.
    pub fn pty(&self) -> Option<String> {
        lock(&self.shared).pty.clone()
    }

    /// The ground truth the simulated base moves.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// The firmware's state as of its last loop (`None` before the first, or while unplugged).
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

    /// Simulate pulling the cable: close the pty master (the host sees its port fail) and
    /// remove [`SimControllerHandle::link`]. The firmware runs on unconnected: a move in
    /// progress continues until the watchdog ends it (its `ER` is lost), and its odometry is
    /// still counted.
    pub fn unplug(&self) {
        let mut s = lock(&self.shared);
        // Under the lock, like replug's, so that the link always matches `pty`.
        let _ = std::fs::remove_file(&self.link);
        s.unplug = true;
        s.replug = None;
        s.pty = None;
    }

    /// Plug the cable back in: a new pty pair (a new `/dev/pts/N`, returned), which
    /// [`SimControllerHandle::link`] points at from now on. The firmware keeps its state (the
    /// odometry, the last seq: a host that lost count is told `ER,SEQ` and resyncs). Called
    /// while plugged, it is an unplug and a replug at once.
    pub fn replug(&self) -> Result<String, WheelError> {
        let plug = Plug::new()?;
        let path = plug.path.clone();
        let mut s = lock(&self.shared);
        // Under the lock, so that a concurrent unplug cannot leave the link pointing here.
        point_link(Path::new(&self.link), &path)?;
        s.unplug = true;
        s.replug = Some(plug);
        s.pty = Some(path.clone());
        Ok(path)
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
        let _ = std::fs::remove_file(&self.link);
        let _ = std::fs::remove_dir(&self.dir);
    }
}
