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

use super::base::{BaseSimParams, SimBase};
use super::truth::GroundTruth;
use crate::error::WheelError;
use crate::serial::protocol::{ReplyBody, StateWord};
use firmware::Firmware;
use serde::{Deserialize, Serialize};
use serialport::TTYPort;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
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

/// One connection: the pty master the firmware talks on, and the slave end, which stays open
/// here so that the master never sees EIO while no host has the port open.
#[derive(Debug)]
struct Plug {
    master: TTYPort,
    _slave: TTYPort,
    /// The slave's path, which the host opens.
    path: String,
}

impl Plug {
    fn new() -> Result<Plug, WheelError> {
        let io = |source| WheelError::Io { port: "sim:wheel".into(), source };
        let (mut master, slave) = TTYPort::pair().map_err(|e| io(e.into()))?;
        let path = serialport::SerialPort::name(&slave)
            .ok_or_else(|| io(std::io::Error::other("pty slave has no name")))?;
        serialport::SerialPort::set_timeout(&mut master, Duration::from_millis(2))
            .map_err(|e| io(e.into()))?;
        Ok(Plug { master, _slave: slave, path })
    }
}

/// A fresh folder for the stable link, removed when the handle drops. Folders that killed
/// processes left behind (no handle dropped there) are removed first.
fn link_dir() -> Result<PathBuf, WheelError> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let base = std::env::temp_dir();
    remove_dead_link_dirs(&base);
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = base.join(format!("dsloc-sim-{}-{n}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            // Left by a dead process that had our pid: take the next name.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(source) => return Err(WheelError::Io { port: dir.display().to_string(), source }),
        }
    }
}

/// Remove `dsloc-sim-<pid>-<n>` folders of processes that no longer run (best effort: only
/// the link is removed, and the folder when nothing else is in it).
fn remove_dead_link_dirs(base: &Path) {
    let Ok(entries) = std::fs::read_dir(base) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix("dsloc-sim-")) else {
            continue;
        };
        let Some(pid) = rest.split_once('-').and_then(|(pid, _)| pid.parse::<u32>().ok()) else {
            continue;
        };
        if pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        let dir = entry.path();
        for file in ["wheel", "wheel.new"] {
            let _ = std::fs::remove_file(dir.join(file));
        }
        let _ = std::fs::remove_dir(&dir);
    }
}

/// Point `link` at `target`, replacing what it pointed at in one step (rename over it).
fn point_link(link: &Path, target: &str) -> Result<(), WheelError> {
    let io = |source| WheelError::Io { port: link.display().to_string(), source };
    let tmp = link.with_extension("new");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp).map_err(io)?;
    std::fs::rename(&tmp, link).map_err(io)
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
        let mut fw =
            Firmware::new(SimBase::new(params, truth.clone()), options, shared.clone(), plug);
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::serial::{SerialConfig, SerialWheelController};
    use crate::{ErrorKind, Move, WheelController, WheelState};
    use std::time::Instant;

    fn spawn(time_scale: f64, watchdog_ms: u64) -> SimControllerHandle {
        let params = BaseSimParams { time_scale, seed: 5, ..Default::default() };
        SimWheelController::spawn(
            params,
            GroundTruth::default(),
            SimControllerOptions { watchdog_ms },
        )
        .unwrap()
    }

    fn open(port: &str) -> Result<SerialWheelController, WheelError> {
        let cfg =
            SerialConfig { port: port.into(), heartbeat_interval_ms: 50, ..Default::default() };
        SerialWheelController::open(&cfg)
    }

    #[test]
    fn the_link_names_the_pty_and_the_driver_opens_it() {
        // What a killed process left (pids beyond Linux's maximum, 2^22, never run).
        let dead = std::env::temp_dir().join("dsloc-sim-4999999-0");
        std::fs::create_dir_all(&dead).unwrap();
        let _ = std::os::unix::fs::symlink("/dev/pts/4242", dead.join("wheel"));
        let sim = spawn(0.01, 500);
        assert!(!dead.exists(), "{} left behind", dead.display());
        let target = std::fs::read_link(sim.link()).unwrap();
        assert_eq!(target.to_str(), Some(sim.path()));
        assert_eq!(sim.pty().as_deref(), Some(sim.path()));
        let mut wheel = open(sim.link()).unwrap();
        assert_eq!(wheel.name(), sim.link());
        let odo = wheel.execute(Move::Translate { mm: 300.0 }, Duration::from_secs(2)).unwrap();
        assert!((odo.dz_mm - 300.0).abs() < 3.0, "{odo:?}");
        let dir = Path::new(sim.link()).parent().unwrap().to_path_buf();
        drop(wheel);
        drop(sim);
        assert!(!dir.exists(), "{} left behind", dir.display());
    }

    #[test]
    fn unplug_stops_by_watchdog_and_replug_lets_the_driver_reconnect() {
        // 2000 mm at 400 mm/s take 5 s: the move is still running when the cable goes.
        let sim = spawn(1.0, 150);
        let mut wheel = open(sim.link()).unwrap();
        wheel.heartbeat().unwrap();
        let truth = sim.truth().clone();
        let mover = std::thread::spawn(move || {
            let r = wheel.execute(Move::Translate { mm: 2000.0 }, Duration::from_secs(10));
            (wheel, r)
        });
        std::thread::sleep(Duration::from_millis(150));
        sim.unplug();
        let (mut wheel, r) = mover.join().unwrap();
        assert_eq!(r.unwrap_err().kind(), ErrorKind::Disconnected);
        assert!(sim.pty().is_none() && std::fs::symlink_metadata(sim.link()).is_err());
        // Away: the link is gone, reconnecting fails by name.
        let e = wheel.reconnect().unwrap_err();
        assert_eq!(e.kind(), ErrorKind::NotFound, "{e}");
        // The firmware's watchdog ends the orphaned move; then the base stands.
        std::thread::sleep(Duration::from_millis(300));
        let stood = truth.get();
        assert!(stood.z_mm > 40.0 && stood.z_mm < 400.0, "{stood:?}");
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(truth.get(), stood, "the base moved while unplugged");
        assert_eq!(sim.state(), None);
        let pty = sim.replug().unwrap();
        assert_eq!(sim.pty().as_deref(), Some(pty.as_str()));
        assert_eq!(std::fs::read_link(sim.link()).unwrap().to_str(), Some(pty.as_str()));
        let t = Instant::now();
        wheel.reconnect().unwrap();
        // The driver's seq ran on while the firmware kept its own: one ER,SEQ, then in step.
        assert_eq!(wheel.status().unwrap().state, WheelState::WatchdogStopped);
        assert!(t.elapsed() < Duration::from_secs(1));
        // The odometry kept counting the part of the move made before the watchdog.
        let total = wheel.cumulative_odometry().unwrap();
        assert!((total.dz_mm - stood.z_mm).abs() < 60.0, "{total:?} vs {stood:?}");
        let odo = wheel.execute(Move::Rotate { rad: 0.1 }, Duration::from_secs(2)).unwrap();
        assert!((odo.dtheta_rad - 0.1).abs() < 0.01, "{odo:?}");
        // A replug while plugged is an unplug and a replug at once.
        sim.replug().unwrap();
        // The old pty closes as the firmware switches over: a heartbeat already in flight may
        // still be answered, the next ones find the port gone.
        let gone = (0..5).find_map(|_| {
            let r = wheel.heartbeat().err();
            std::thread::sleep(Duration::from_millis(20));
            r
        });
        assert_eq!(gone.map(|e| e.kind()), Some(ErrorKind::Disconnected));
        wheel.reconnect().unwrap();
        wheel.heartbeat().unwrap();
    }
}
