//! The loop: capture → localize → publish → plan → move, one step at a time, with a fault
//! state beside it. The robot moves only after a trusted localization; on any error it stands.

use super::capture::{Camera, CaptureThread};
use super::goal_request::RefusalGate;
use super::mission::{Goal, Mission, Next};
use super::supervisor::{Health, Keepers, Limits};
use crate::config::{Backend, Config};
use crate::devices::{self, Devices, Wheel};
use crate::ipc::{
    DaemonState, GoalRequest, Ipc, PoseStamped, StatusReport, StepReport, TopicPublisher,
    TopicSubscriber,
};
use crate::localize::{Frames, Localizer};
use crate::planner::check_move;
use crate::record::Recorder;
use dsloc_hal::{clock, ErrorKind, Move, Odometry, WheelController};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

mod api;
mod goals;
mod motion;
mod publish;

pub use api::{DaemonError, NoObserver, Observer, Outcome, RunOptions, StepEvent};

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
    /// [`crate::ipc::SIMULATED`] on a simulated robot, else 0: every pose, step report and
    /// status says which it is.
    simulated: u32,
    /// Bounds the log lines and status notes of refused goals (any process can send them).
    refusals: RefusalGate,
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
        let simulated = config.devices.backend == Backend::Sim || sim.is_some();
        if simulated {
            tracing::warn!(
                "SIMULATED robot (devices.backend = \"sim\"): the poses are the simulator's; \
                 every pose, step report and status carries the simulated flag"
            );
        }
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
            simulated: if simulated { crate::ipc::SIMULATED } else { 0 },
            refusals: RefusalGate::default(),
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
        self.publish_status(detail, observer);
    }

    /// Publish the current state with `detail` (a transition, or a note such as a refused goal).
    pub(super) fn publish_status(&mut self, detail: &str, observer: &mut dyn Observer) {
        let state = self.state;
        let mut s = StatusReport::new(state, self.step, clock::now().0, detail);
        s.flags = self.simulated;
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

    /// Capture both cameras at once; a camera that fails gives its error instead, and the
    /// status says so (a device that retrying cannot help stays faulted until someone acts).
    fn capture(&mut self, observer: &mut dyn Observer) -> Frames {
        self.requests += 1;
        let request = self.requests;
        let deadline =
            Instant::now() + Duration::from_secs_f64(self.config.daemon.capture_timeout_s);
        let laser_asked = self.laser.request(request);
        let stereo_asked = self.stereo.request(request);
        let laser = laser_asked.and_then(|()| self.laser.laser_frame(request, deadline));
        let stereo = stereo_asked.and_then(|()| self.stereo.stereo_frame(request, deadline));
        let mut notes = Vec::new();
        for e in [laser.as_ref().err(), stereo.as_ref().err()].into_iter().flatten() {
            self.faults += 1;
            if super::capture::retry_after(e, 0).is_none() {
                tracing::warn!("{e}; not retried (check the device); the step goes on without it");
                // First, so that the status's 96 bytes keep it.
                notes.insert(0, format!("not retried: {e}"));
            } else {
                tracing::warn!("{e}; this step goes on without it (U = 1)");
                notes.push(e.to_string());
            }
        }
        if !notes.is_empty() {
            self.publish_status(&notes.join("; "), observer);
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
            self.take_goals(observer);
            self.enter(DaemonState::Capture, "", observer);
            let t0 = Instant::now();
            let frames = self.capture(observer);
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

    /// Stand until a goal arrives (true) or a shutdown request (false).
    fn wait_for_goal(&mut self, observer: &mut dyn Observer) -> bool {
        while !self.stopping() {
            self.take_goals(observer);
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
