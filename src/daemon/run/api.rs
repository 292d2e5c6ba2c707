//! What the loop's callers see: how it was started, what observers get, how it ended and why
//! it failed.

use crate::daemon::capture::CaptureStartError;
use crate::devices::OpenError;
use crate::ipc::{IpcError, StatusReport, StepReport};
use crate::localize::{Localized, Localizer};
use crate::notify::Notifier;
use crate::record::RecordError;
use crate::vision::CalibrationError;
use dsloc_hal::{Move, Odometry, Pose2, WheelError};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How `dsloc run` was started.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Record every frame, odometry, estimate and pose into this MCAP file.
    pub record: Option<PathBuf>,
    /// Stop after this many localization steps (tests, benchmarks).
    pub max_steps: Option<u64>,
    /// Set (by SIGTERM / SIGINT) to stop: the base is stopped, the recording closed.
    pub shutdown: Arc<AtomicBool>,
    /// systemd's notification socket (or nothing).
    pub notifier: Arc<Notifier>,
}

/// One localization step, as observers see it.
#[derive(Debug)]
pub struct StepEvent<'a> {
    pub report: &'a StepReport,
    pub localized: &'a Localized,
    /// The pose published (localized, or dead reckoning when not).
    pub pose: Pose2,
    /// The move before the step and its odometry.
    pub moved: Option<(Move, Odometry)>,
}

/// Watches the loop (the command line prints it; tests check it).
pub trait Observer {
    fn step(&mut self, _event: &StepEvent<'_>) {}
    fn status(&mut self, _status: &StatusReport) {}
}

/// An observer that watches nothing.
#[derive(Debug, Default)]
pub struct NoObserver;
impl Observer for NoObserver {}

/// How the loop ended without an error.
#[derive(Debug)]
pub struct Outcome {
    /// The localizer: final pose, trajectory and maps.
    pub localizer: Localizer,
    pub steps: u64,
    pub poses: u64,
    pub faults: u64,
    /// True when a signal (or `shutdown`) ended it, false when the goals ran out.
    pub interrupted: bool,
}

/// Why the daemon could not start or had to give up.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The shared-memory services could not be opened.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A device could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// The stereo calibration cannot be used.
    #[error("calibration.stereo: {0}")]
    Calibration(#[from] CalibrationError),
    /// A capture thread could not start.
    #[error(transparent)]
    Capture(#[from] CaptureStartError),
    /// The recording could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The wheel controller could not be set up.
    #[error(transparent)]
    Wheel(#[from] WheelError),
    /// A keeper thread could not be spawned.
    #[error("starting the heartbeat and watchdog threads: {0}")]
    Thread(std::io::Error),
    /// Localization failed `attempts` times in a row at one place and nobody can give a new
    /// goal (`daemon.exit_when_done`): the robot stands.
    #[error("localization failed {attempts} times in a row; the robot stands. Last: {last}")]
    LocalizationLost { attempts: u32, last: String },
}
