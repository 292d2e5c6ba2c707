//! Replay: the localization re-run offline on a recording of `dsloc run --record`. The
//! localizer sees the same frames and odometry in the same order, so with the same
//! configuration it gives the same poses, bit for bit; the replay checks that it does.

use crate::config::Config;
use crate::localize::{FrameError, Frames, Localized, Localizer};
use crate::record::{RecordError, Recorded, Recording};
use crate::vision::CalibrationError;
use dsloc_hal::{LaserFrame, Pose2, StereoFrame};

/// The topic each step's report is recorded on (the daemon writes it after the frames).
pub const STEP_TOPIC: &str = "/dsloc/step";
/// Marks where the daemon re-anchored on dead reckoning (a new goal after a lost localization).
pub const REANCHOR_TOPIC: &str = "/dsloc/reanchor";

/// One replayed step.
#[derive(Debug)]
pub struct ReplayedStep<'a> {
    pub step: u64,
    pub localized: &'a Localized,
    /// The pose the replay gives (dead reckoning when the step was not accepted).
    pub pose: Pose2,
    /// The pose the daemon recorded for the step, when the recording has it.
    pub recorded: Option<Pose2>,
    /// The simulator's true pose at the step (`/truth/pose`), when the recording has it; the
    /// localization never sees it.
    pub truth: Option<Pose2>,
    /// The step only took the first views (at the start, or after a re-anchoring): no move
    /// was estimated.
    pub first_view: bool,
}

impl ReplayedStep<'_> {
    /// Whether the replayed pose equals the recorded one in every bit.
    pub fn identical(&self) -> bool {
        self.recorded.is_some_and(|r| same_bits(&r, &self.pose))
    }
}

fn same_bits(a: &Pose2, b: &Pose2) -> bool {
    a.z_mm.to_bits() == b.z_mm.to_bits()
        && a.y_mm.to_bits() == b.y_mm.to_bits()
        && a.theta_rad.to_bits() == b.theta_rad.to_bits()
}

/// What a replay found.
#[derive(Debug)]
pub struct ReplaySummary {
    pub steps: u64,
    pub accepted: u64,
    /// Steps whose pose equals the recorded one bit for bit.
    pub identical: u64,
    /// Steps with a recorded pose that differs: (step, recorded, replayed).
    pub differing: Vec<(u64, Pose2, Pose2)>,
    /// The recording ended inside a chunk (its writer was killed): every earlier step was read.
    pub truncated: Option<String>,
    /// The localizer at the end: pose, trajectory, maps.
    pub localizer: Localizer,
}

/// Why a replay could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The configuration's stereo calibration cannot be used.
    #[error("calibration.stereo: {0}")]
    Calibration(#[from] CalibrationError),
    /// The recording cannot be read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The recording's events do not follow the daemon's order.
    #[error("{path}: step {step}: {reason}")]
    Malformed { path: String, step: u64, reason: String },
}

/// Steps in `recording` (a pass over it; for a progress bar).
pub fn count_steps(recording: &Recording) -> u64 {
    recording
        .events()
        .filter(|e| matches!(e, Ok(Recorded::Json { topic, .. }) if topic == STEP_TOPIC))
        .count() as u64
}

/// Re-run the localization of `recording` with `config`, calling `each` after every step.
pub fn replay(
    config: &Config,
    recording: &Recording,
    mut each: impl FnMut(&ReplayedStep<'_>),
) -> Result<ReplaySummary, ReplayError> {
    let path = recording.path().display().to_string();
    let mut localizer = Localizer::new(config)?;
    let (mut laser, mut stereo): (Option<LaserFrame>, Option<StereoFrame>) = (None, None);
    let mut truth: Option<Pose2> = None;
    // A step's pose follows its report; the check waits for it.
    let mut pending: Option<Pending> = None;
    let mut summary = Summary::default();
    for event in recording.events() {
        let event = match event {
            Ok(e) => e,
            Err(e @ RecordError::Truncated { .. }) => {
                summary.truncated = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        };
        match event {
            Recorded::Laser(f) => laser = Some(f),
            Recorded::Stereo(f) => stereo = Some(f),
            Recorded::Odometry { odometry, .. } => localizer.moved(&odometry),
            Recorded::Truth { pose, .. } => truth = Some(pose),
            Recorded::Json { topic, value, .. } if topic == STEP_TOPIC => {
                if let Some(p) = pending.take() {
                    summary.finish(p, None, &mut each);
                }
                let step = value["step"].as_u64().ok_or_else(|| ReplayError::Malformed {
                    path: path.clone(),
                    step: summary.steps,
                    reason: "step report without a step number".into(),
                })?;
                let missing = |key: &str, what: &str| {
                    let said = value[key].as_str();
                    FrameError::NotRecorded(
                        said.map_or_else(|| format!("no {what} in the recording"), str::to_string),
                    )
                };
                let frames = Frames {
                    laser: laser.take().ok_or_else(|| missing("laser_frame_error", "laser frame")),
                    stereo: stereo
                        .take()
                        .ok_or_else(|| missing("stereo_frame_error", "stereo pair")),
                };
                let first_view = !localizer.started();
                let localized = localizer.localize(&frames);
                let pose = if localized.accepted.is_ok() {
                    localizer.pose().0
                } else {
                    localizer.dead_reckoning()
                };
                pending = Some(Pending { step, pose, localized, truth: truth.take(), first_view });
            }
            Recorded::Pose { pose: recorded, .. } => {
                if let Some(p) = pending.take() {
                    summary.finish(p, Some(recorded), &mut each);
                }
            }
            Recorded::Json { topic, .. } if topic == REANCHOR_TOPIC => {
                if let Some(p) = pending.take() {
                    summary.finish(p, None, &mut each);
                }
                localizer.reanchor();
            }
            Recorded::Json { .. } => {}
        }
    }
    if let Some(p) = pending.take() {
        summary.finish(p, None, &mut each);
    }
    Ok(ReplaySummary {
        steps: summary.steps,
        accepted: summary.accepted,
        identical: summary.identical,
        differing: summary.differing,
        truncated: summary.truncated,
        localizer,
    })
}

/// A replayed step waiting for its recorded pose.
struct Pending {
    step: u64,
    pose: Pose2,
    localized: Localized,
    truth: Option<Pose2>,
    first_view: bool,
}

#[derive(Default)]
struct Summary {
    steps: u64,
    accepted: u64,
    identical: u64,
    differing: Vec<(u64, Pose2, Pose2)>,
    truncated: Option<String>,
}

impl Summary {
    fn finish(
        &mut self,
        p: Pending,
        recorded: Option<Pose2>,
        each: &mut impl FnMut(&ReplayedStep<'_>),
    ) {
        let Pending { step, pose, localized, truth, first_view } = p;
        let s = ReplayedStep { step, localized: &localized, pose, recorded, truth, first_view };
        self.steps += 1;
        self.accepted += u64::from(localized.accepted.is_ok());
        match recorded {
            Some(_) if s.identical() => self.identical += 1,
            Some(r) => self.differing.push((step, r, pose)),
            None => {}
        }
        each(&s);
    }
}
