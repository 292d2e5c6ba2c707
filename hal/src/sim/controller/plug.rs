//! The controller's connections: a pty pair per plug, and the stable symbolic link that
//! follows the pty in use.

use crate::error::WheelError;
use serialport::TTYPort;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// One connection: the pty master the firmware talks on, and the slave end, which stays open
/// here so that the master never sees EIO while no host has the port open.
#[derive(Debug)]
pub(super) struct Plug {
    pub(super) master: TTYPort,
    _slave: TTYPort,
    /// The slave's path, which the host opens.
    pub(super) path: String,
}

impl Plug {
    pub(super) fn new() -> Result<Plug, WheelError> {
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
pub(super) fn link_dir() -> Result<PathBuf, WheelError> {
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
pub(super) fn point_link(link: &Path, target: &str) -> Result<(), WheelError> {
    let io = |source| WheelError::Io { port: link.display().to_string(), source };
    let tmp = link.with_extension("new");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp).map_err(io)?;
    std::fs::rename(&tmp, link).map_err(io)
}
