//! The loop: capture → localize → publish → plan → move, one step at a time, with a fault
//! state beside it. The robot moves only after a trusted localization; on any error it stands.

use super::capture::{Camera, CaptureStartError, CaptureThread};
use super::localizer::{Frames, Localized, Localizer};
use super::mission::{Goal, Mission, Next};
use super::report::{pose_stamped, step_json, step_report};
use super::supervisor::{Health, Keepers, Limits};
use crate::config::Config;
use crate::devices::{self, Devices, OpenError, Wheel};
use crate::ipc::{
    DaemonState, GoalRequest, Ipc, IpcError, PoseStamped, StatusReport, StepReport, TopicPublisher,
    TopicSubscriber, IPC_VERSION,
};
use crate::notify::Notifier;
use crate::planner::check_move;
use crate::record::{RecordError, Recorder};
use crate::vision::CalibrationError;
use dsloc_hal::{clock, ErrorKind, Move, Odometry, Pose2, WheelController, WheelError, WheelState};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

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

/// Open the devices of `config` and run the loop until the goals run out (with
/// `daemon.exit_when_done`), `max_steps`, or a shutdown request.
pub fn run(
    config: &Config,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome, DaemonError> {
    let devices = prepare(config)?;
    run_on(config, devices, options, observer)
}

/// Clean what a crashed predecessor left in shared memory, then open the devices.
pub fn prepare(config: &Config) -> Result<Devices, DaemonError> {
    let cleaned = Ipc::remove_stale(config.daemon.prefix())?;
    if cleaned > 0 {
        tracing::info!("removed the shared memory of {cleaned} dead iceoryx2 node(s)");
    }
    Ok(devices::open(config)?)
}

/// Run the loop on devices already open (the simulator's tests inject faults through them).
pub fn run_on(
    config: &Config,
    devices: Devices,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome, DaemonError> {
    let ipc = Ipc::open_without_signals(config.daemon.prefix())?;
    let mut d = Daemon::open(config, devices, &ipc, options)?;
    let limits = Limits {
        stall: Duration::from_secs_f64(config.daemon.stall_timeout_s),
        moving: Duration::from_secs_f64(config.daemon.move_timeout_s + 5.0),
        heartbeat: Duration::from_millis(config.daemon.heartbeat_interval_ms),
    };
    let keepers = Keepers::start(&d.health, &d.wheel, &options.notifier, limits)
        .map_err(DaemonError::Thread)?;
    if let Err(e) = options.notifier.ready() {
        tracing::warn!("systemd notify: {e}");
    }
    tracing::info!("devices open, services up; localizing");
    let result = d.run_loop(observer);
    d.shut_down(observer);
    drop(keepers);
    let recorder = d.recorder.take();
    let finished = recorder.map(Recorder::finish).transpose();
    let interrupted = result?;
    finished?;
    Ok(Outcome {
        localizer: d.localizer,
        steps: d.step,
        poses: d.poses,
        faults: d.faults,
        interrupted,
    })
}

struct Daemon<'a> {
    config: &'a Config,
    options: &'a RunOptions,
    wheel: Wheel,
    laser: CaptureThread,
    stereo: CaptureThread,
    pose_out: TopicPublisher<PoseStamped>,
    step_out: TopicPublisher<StepReport>,
    status_out: TopicPublisher<StatusReport>,
    goals_in: TopicSubscriber<GoalRequest>,
    localizer: Localizer,
    mission: Mission,
    recorder: Option<Recorder>,
    health: Arc<Health>,
    /// The simulator, kept alive while the loop runs; its ground truth is recorded each step
    /// (`/truth/pose`) for calibration, and never seen by the localization.
    sim: Option<devices::SimRobot>,
    step: u64,
    poses: u64,
    faults: u64,
    requests: u64,
    state: DaemonState,
}

impl<'a> Daemon<'a> {
    fn open(
        config: &'a Config,
        devices: Devices,
        ipc: &Ipc,
        options: &'a RunOptions,
    ) -> Result<Self, DaemonError> {
        let prefix = config.daemon.prefix().map(str::to_string);
        let retries = config.daemon.capture_retries;
        let laser_size =
            (config.calibration.laser.intrinsics.width, config.calibration.laser.intrinsics.height);
        let stereo_size =
            (config.calibration.stereo.left.width, config.calibration.stereo.left.height);
        let Devices { laser, stereo, wheel, sim } = devices;
        // A shutdown request stops a running move at once.
        wheel.with(|w| w.set_abort(options.shutdown.clone()))?;
        let localizer = Localizer::new(config)?;
        let laser =
            CaptureThread::spawn(Camera::Laser(laser), ipc, prefix.clone(), laser_size, retries)?;
        let stereo =
            CaptureThread::spawn(Camera::Stereo(stereo), ipc, prefix, stereo_size, retries)?;
        let recorder = options.record.as_deref().map(Recorder::create).transpose()?;
        Ok(Daemon {
            config,
            options,
            wheel,
            laser,
            stereo,
            pose_out: ipc.publisher()?,
            step_out: ipc.publisher()?,
            status_out: ipc.publisher()?,
            goals_in: ipc.subscriber()?,
            localizer,
            mission: Mission::from_route(&config.daemon.route),
            recorder,
            health: Health::new(),
            sim,
            step: 0,
            poses: 0,
            faults: 0,
            requests: 0,
            state: DaemonState::Starting,
        })
    }

    fn stopping(&self) -> bool {
        self.options.shutdown.load(Ordering::SeqCst)
    }

    /// Enter `state`: tell the keepers, the status service, systemd and the observer.
    fn enter(&mut self, state: DaemonState, detail: &str, observer: &mut dyn Observer) {
        self.state = state;
        self.health.enter(state);
        let mut s = StatusReport::new(state, self.step, clock::now().0, detail);
        s.poses = self.poses;
        s.faults = self.faults;
        s.goals_queued = self.mission.queued() as u32;
        if let Some(goal) = self.mission.current() {
            s.has_goal = 1;
            s.goal = match goal {
                Goal::Pose { pose, .. } => [pose.z_mm * 1e-3, pose.y_mm * 1e-3, pose.theta_rad],
                Goal::Move(_) => [0.0; 3],
            };
        }
        if let Err(e) = self.status_out.publish(s) {
            tracing::warn!("{e}");
        }
        let (pose, _) = self.localizer.pose();
        let text = format!(
            "{} step {}: x {:.3} m y {:.3} m yaw {:.1}°{}{}",
            state.name(),
            self.step,
            pose.z_mm * 1e-3,
            pose.y_mm * 1e-3,
            pose.theta_rad.to_degrees(),
            if detail.is_empty() { "" } else { " — " },
            detail
        );
        if let Err(e) = self.options.notifier.status(&text) {
            tracing::debug!("systemd notify: {e}");
        }
        observer.status(&s);
    }

    /// Goals received since the last look.
    fn take_goals(&mut self) {
        loop {
            match self.goals_in.try_receive() {
                Ok(Some(g)) if g.version != IPC_VERSION => {
                    tracing::warn!(
                        "goal {} ignored: IPC version {} (expected {IPC_VERSION})",
                        g.sequence,
                        g.version
                    )
                }
                Ok(Some(g)) if g.kind == GoalRequest::CANCEL => {
                    tracing::info!("goal {}: cancel every goal", g.sequence);
                    self.mission.cancel();
                }
                Ok(Some(g))
                    if g.kind == GoalRequest::GO_TO
                        && [g.x_m, g.y_m, g.yaw_rad].iter().all(|v| v.is_finite()) =>
                {
                    let pose = g.pose();
                    tracing::info!(
                        "goal {}: go to x {:.3} m, y {:.3} m{}",
                        g.sequence,
                        g.x_m,
                        g.y_m,
                        if g.use_yaw == 1 {
                            format!(", yaw {:.1}°", g.yaw_rad.to_degrees())
                        } else {
                            String::new()
                        }
                    );
                    self.mission.push(Goal::Pose { pose, use_heading: g.use_yaw == 1 });
                }
                Ok(Some(g)) => tracing::warn!(
                    "goal {} ignored: kind {} or values not valid",
                    g.sequence,
                    g.kind
                ),
                Ok(None) => return,
                Err(e) => {
                    tracing::warn!("{e}");
                    return;
                }
            }
        }
    }

    /// Capture both cameras at once; a camera that fails gives its error instead.
    fn capture(&mut self) -> Frames {
        self.requests += 1;
        let request = self.requests;
        let deadline =
            Instant::now() + Duration::from_secs_f64(self.config.daemon.capture_timeout_s);
        let laser_asked = self.laser.request(request);
        let stereo_asked = self.stereo.request(request);
        let laser = laser_asked.and_then(|()| self.laser.laser_frame(request, deadline));
        let stereo = stereo_asked.and_then(|()| self.stereo.stereo_frame(request, deadline));
        for e in [laser.as_ref().err(), stereo.as_ref().err()].into_iter().flatten() {
            self.faults += 1;
            tracing::warn!("{e}; this step goes on without it (U = 1)");
        }
        Frames { laser, stereo }
    }

    /// Returns true when interrupted, false when the goals ran out.
    fn run_loop(&mut self, observer: &mut dyn Observer) -> Result<bool, DaemonError> {
        let mut moved: Option<(Move, Odometry)> = None;
        let mut failures = 0u32;
        loop {
            if self.stopping() {
                return Ok(true);
            }
            if self.options.max_steps.is_some_and(|n| self.step >= n) {
                return Ok(false);
            }
            self.take_goals();
            self.enter(DaemonState::Capture, "", observer);
            let t0 = Instant::now();
            let frames = self.capture();
            let capture_time = t0.elapsed();
            self.enter(DaemonState::Localize, "", observer);
            let localized = self.localizer.localize(&frames);
            self.enter(DaemonState::Publish, "", observer);
            self.publish(
                &frames,
                &localized,
                moved.as_ref(),
                t0,
                capture_time,
                failures,
                observer,
            )?;
            self.step += 1;
            if let Err(refusal) = &localized.accepted {
                failures += 1;
                self.faults += 1;
                let why = refusal.to_string();
                tracing::warn!("step {}: not localized ({why}); the robot stands", self.step - 1);
                if failures > self.config.daemon.localization_retries {
                    if self.config.daemon.exit_when_done {
                        return Err(DaemonError::LocalizationLost {
                            attempts: failures,
                            last: why,
                        });
                    }
                    // Give the goals up: only a new one (or a restart) makes the robot try again.
                    self.mission.cancel();
                    self.enter(DaemonState::Fault, &format!("localization lost: {why}"), observer);
                    if !self.wait_for_goal(observer) {
                        return Ok(true);
                    }
                    // The operator's new goal: go on from the dead-reckoned pose, re-anchored
                    // on the views taken next (the covariance grows by the odometry's model).
                    tracing::warn!(
                        "new goal after a lost localization: re-anchoring on dead reckoning"
                    );
                    self.localizer.reanchor();
                    if let Some(rec) = &mut self.recorder {
                        rec.json(
                            super::replay::REANCHOR_TOPIC,
                            clock::now(),
                            &serde_json::json!({}),
                        )?;
                    }
                    failures = 0;
                } else {
                    self.enter(DaemonState::Fault, &format!("re-localizing: {why}"), observer);
                    self.pause(Duration::from_millis(200));
                }
                moved = None;
                continue;
            }
            failures = 0;
            // The step limit ends the run on a localized pose, never after an unlocalized move.
            if self.options.max_steps.is_some_and(|n| self.step >= n) {
                return Ok(false);
            }
            self.enter(DaemonState::Plan, "", observer);
            let (pose, _) = self.localizer.pose();
            let mut reached = Vec::new();
            let next = self.mission.next(&pose, &self.config.planner, |g| reached.push(*g));
            for g in reached {
                tracing::info!("goal reached: {g:?}");
            }
            let mv = match next {
                Next::Move(mv) => mv,
                Next::Done if self.config.daemon.exit_when_done => return Ok(false),
                Next::Done => {
                    self.enter(DaemonState::Idle, "waiting for a goal on dsloc/goal", observer);
                    if !self.wait_for_goal(observer) {
                        return Ok(true);
                    }
                    moved = None;
                    continue;
                }
            };
            if let Err(e) = check_move(&mv, &self.config.planner) {
                // The planner keeps to the bounds; a refusal here means a goal it cannot reach.
                self.faults += 1;
                tracing::error!("move refused, goal dropped: {e}");
                self.mission.cancel();
                moved = None;
                continue;
            }
            moved = self.execute(mv, observer)?;
            if let Some((_, odo)) = &moved {
                self.localizer.moved(odo);
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn publish(
        &mut self,
        frames: &Frames,
        localized: &Localized,
        moved: Option<&(Move, Odometry)>,
        t0: Instant,
        capture_time: Duration,
        attempt: u32,
        observer: &mut dyn Observer,
    ) -> Result<(), DaemonError> {
        let stamp = frames
            .laser
            .as_ref()
            .map(|f| f.meta.stamp)
            .or_else(|_| frames.stereo.as_ref().map(|f| f.meta.stamp))
            .unwrap_or_else(|_| clock::now());
        let accepted = localized.accepted.is_ok();
        let (pose, covariance) = if accepted {
            self.localizer.pose()
        } else {
            (self.localizer.dead_reckoning(), self.localizer.pose().1)
        };
        let mut report = step_report(self.step, stamp.0, moved, localized);
        report.capture_ms = capture_time.as_secs_f64() * 1e3;
        if let Err(e) =
            self.pose_out.publish(pose_stamped(self.poses, stamp.0, &pose, &covariance, accepted))
        {
            tracing::warn!("{e}");
        }
        self.poses += 1;
        report.capture_to_publish_ms = t0.elapsed().as_secs_f64() * 1e3;
        if let Err(e) = self.step_out.publish(report) {
            tracing::warn!("{e}");
        }
        observer.step(&StepEvent { report: &report, localized, pose, moved: moved.copied() });
        if let Some(rec) = &mut self.recorder {
            if let Ok(f) = &frames.laser {
                rec.laser(f)?;
            }
            if let Ok(f) = &frames.stereo {
                rec.stereo(f)?;
            }
            if let Some(sim) = &self.sim {
                rec.truth(stamp, &sim.truth.get())?;
            }
            let refusal = localized.accepted.as_ref().err().map(|r| r.to_string());
            let mut value = step_json(&report, attempt, refusal);
            value["laser_frame_error"] = frames.laser.as_ref().err().cloned().into();
            value["stereo_frame_error"] = frames.stereo.as_ref().err().cloned().into();
            rec.json(super::replay::STEP_TOPIC, stamp, &value)?;
            if let Some(p) = &localized.profile {
                let points: Vec<(f64, f64)> = p.points.iter().map(|q| (q.z_mm, q.y_mm)).collect();
                rec.laser_points(stamp, &points)?;
            }
            rec.pose(stamp, &pose, if accepted { 0 } else { PoseStamped::NOT_LOCALIZED })?;
            rec.flush()?;
        }
        Ok(())
    }

    /// Execute `mv`; its odometry, or `None` when it failed before the base moved. After a
    /// failure the base is stopped, the controller reconnected if it went away, and the
    /// odometry read from the controller's running total.
    fn execute(
        &mut self,
        mv: Move,
        observer: &mut dyn Observer,
    ) -> Result<Option<(Move, Odometry)>, DaemonError> {
        // A faulty controller gets no command: stand until it is well, then re-localize.
        if matches!(self.wheel.status(), Ok(s) if s.state == WheelState::Fault) {
            self.await_no_fault(observer);
            return Ok(None);
        }
        let before = self.wheel.with(|w| w.cumulative_odometry()).and_then(|r| r);
        self.enter(DaemonState::Move, &format!("{mv:?}"), observer);
        let timeout = Duration::from_secs_f64(self.config.daemon.move_timeout_s);
        let result = self.wheel.execute(mv, timeout);
        let odo = match result {
            Ok(odo) => odo,
            Err(e) => {
                self.faults += 1;
                if e.kind() == ErrorKind::Interrupted {
                    return Ok(None);
                }
                tracing::error!("move {mv:?} failed: {e}; stopping the base");
                self.enter(DaemonState::Fault, &e.to_string(), observer);
                self.recover_wheel(&e, observer);
                let after = self.wheel.with(|w| w.cumulative_odometry()).and_then(|r| r);
                match (before, after) {
                    (Ok(b), Ok(a)) => between(&b, &a),
                    _ => {
                        tracing::warn!(
                            "the move's odometry is unknown; assuming the base did not move"
                        );
                        Odometry { stamp: clock::now(), ..Odometry::default() }
                    }
                }
            }
        };
        if let Some(rec) = &mut self.recorder {
            rec.odometry(self.step, &mv, &odo)?;
        }
        Ok(Some((mv, odo)))
    }

    /// Stop the base; reconnect with backoff while the controller is away (no motion
    /// meanwhile), until it answers or the daemon is asked to stop.
    fn recover_wheel(&mut self, error: &WheelError, observer: &mut dyn Observer) {
        let mut backoff = Duration::from_millis(self.config.daemon.reconnect_initial_ms);
        let max = Duration::from_millis(self.config.daemon.reconnect_max_ms);
        let mut gone = error.kind() == ErrorKind::Disconnected;
        loop {
            if !gone {
                match self.wheel.stop() {
                    Ok(()) => return self.await_no_fault(observer),
                    Err(e) if e.kind() == ErrorKind::Disconnected => {}
                    Err(e) => {
                        tracing::warn!("stopping the base: {e}");
                        return;
                    }
                }
            }
            if self.stopping() {
                return;
            }
            let reconnected = self.wheel.with(|w| w.reconnect()).and_then(|r| r);
            match reconnected.and_then(|()| self.wheel.status()) {
                Ok(status) => {
                    tracing::info!("wheel controller back ({:?}); stopping the base", status.state);
                    gone = false;
                }
                Err(e) => {
                    self.faults += 1;
                    let detail =
                        format!("wheel controller away, retry in {} ms: {e}", backoff.as_millis());
                    tracing::warn!("{detail}");
                    self.enter(DaemonState::Fault, &detail, observer);
                    self.pause(backoff);
                    backoff = (backoff * 2).min(max);
                }
            }
        }
    }

    /// While the controller reports a fault (motor, bumper, power), stand in the fault state
    /// and ask again with backoff: no move is commanded to a faulty device.
    fn await_no_fault(&mut self, observer: &mut dyn Observer) {
        let mut backoff = Duration::from_millis(self.config.daemon.reconnect_initial_ms);
        let max = Duration::from_millis(self.config.daemon.reconnect_max_ms);
        while !self.stopping() {
            match self.wheel.status() {
                Ok(s) if s.state == WheelState::Fault => {
                    self.faults += 1;
                    let detail = format!("wheel controller fault: {}", s.detail);
                    tracing::warn!("{detail}; asking again in {} ms", backoff.as_millis());
                    self.enter(DaemonState::Fault, &detail, observer);
                    self.pause(backoff);
                    backoff = (backoff * 2).min(max);
                }
                _ => return,
            }
        }
    }

    /// Stand until a goal arrives (true) or a shutdown request (false).
    fn wait_for_goal(&mut self, _observer: &mut dyn Observer) -> bool {
        while !self.stopping() {
            self.take_goals();
            if self.mission.current().is_some() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    /// Sleep, waking early on a shutdown request.
    fn pause(&self, d: Duration) {
        let end = Instant::now() + d;
        while !self.stopping() && Instant::now() < end {
            std::thread::sleep(
                Duration::from_millis(10).min(end.saturating_duration_since(Instant::now())),
            );
        }
    }

    /// The base stopped, the services told, systemd told.
    fn shut_down(&mut self, observer: &mut dyn Observer) {
        if let Err(e) = self.options.notifier.stopping() {
            tracing::debug!("systemd notify: {e}");
        }
        // A stop lost on the line is sent again; the controller's watchdog stops the base in
        // any case once the heartbeats end with this process.
        let mut stopped = self.wheel.stop();
        for _ in 0..2 {
            match &stopped {
                Err(e) if e.kind() != ErrorKind::Disconnected => stopped = self.wheel.stop(),
                _ => break,
            }
        }
        let detail = match stopped {
            Ok(()) => String::new(),
            Err(e) => {
                tracing::error!("stopping the base: {e}; the controller's watchdog stops it");
                format!("stop not acknowledged: {e}")
            }
        };
        self.enter(DaemonState::Stopped, &detail, observer);
    }
}

/// The move from cumulative odometry `a` to `b`, in the frame of `a`.
fn between(a: &Odometry, b: &Odometry) -> Odometry {
    let pa = Pose2::new(a.dz_mm, a.dy_mm, a.dtheta_rad);
    let d = pa.between(&Pose2::new(b.dz_mm, b.dy_mm, b.dtheta_rad));
    Odometry { dz_mm: d.z_mm, dy_mm: d.y_mm, dtheta_rad: d.theta_rad, stamp: b.stamp }
}
