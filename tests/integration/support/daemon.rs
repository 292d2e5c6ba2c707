//! Helpers for the tests that run the daemon on the simulated robot: a configuration on its own
//! iceoryx2 prefix, an observer that keeps what the loop showed (with the ground truth at each
//! moment), the `dsloc` binary as a child process with its output collected, a subscriber to
//! `dsloc/status`, and a recording read back.
#![allow(dead_code)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc::config::Config;
use dsloc::daemon::{Observer, RunOptions, StepEvent};
use dsloc::ipc::{DaemonState, Ipc, StatusReport, StepReport, TopicSubscriber};
use dsloc::notify::Notifier;
use dsloc::record::{RecordError, Recorded, Recording};
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::{Move, Odometry, Pose2};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The simulated lab's configuration (`config/sim.toml`).
pub fn sim_toml() -> PathBuf {
    super::repo().join("config/sim.toml")
}

/// An iceoryx2 prefix of this test only.
pub fn prefix(tag: &str) -> String {
    super::unique_prefix(&format!("dsft_{tag}"))
}

/// `config/sim.toml` on the prefix of `tag`, the base `time_scale` times real time, every
/// simulator seed fixed.
pub fn sim_config(tag: &str, time_scale: f64) -> Config {
    let mut c = Config::load(&sim_toml()).unwrap();
    c.daemon.ipc_prefix = prefix(tag);
    c.sim.base.time_scale = time_scale;
    // The seeds of config/dsloc.toml, fixed here so that a change there does not move the
    // tests' route.
    c.sim.base.seed = 1;
    c.sim.laser.seed = 1;
    c.sim.stereo.seed = 2;
    assert!(c.daemon.validate("daemon").is_empty(), "{:?}", c.daemon.validate("daemon"));
    c
}

/// The `--speedup` that makes `dsloc run --config config/sim.toml` move the base at
/// `time_scale` × real time, whatever the file's own `sim.base.time_scale`.
pub fn speedup_for(time_scale: f64) -> String {
    let c = Config::load(&sim_toml()).unwrap();
    format!("{}", c.sim.base.time_scale / time_scale)
}

/// Options for an in-process run of at most `max_steps`, without systemd.
pub fn options(max_steps: u64, record: Option<PathBuf>) -> RunOptions {
    RunOptions {
        record,
        max_steps: Some(max_steps),
        shutdown: Arc::new(AtomicBool::new(false)),
        notifier: Arc::new(Notifier::disabled()),
    }
}

/// The daemon's logs on the test's output (shown for failing tests; `DSLOC_LOG` filters).
pub fn init_logs() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("DSLOC_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_test_writer().try_init();
}

pub use super::one_at_a_time;

/// A step as the observer saw it.
#[derive(Debug, Clone)]
pub struct SeenStep {
    pub report: StepReport,
    /// The laser and vision paths' failures, in full (the report cuts them at 63 bytes).
    pub laser_failure: Option<String>,
    pub vision_failure: Option<String>,
    pub accepted: bool,
    pub pose: Pose2,
    pub moved: Option<(Move, Odometry)>,
    /// The true pose when the step was published.
    pub truth: Pose2,
    pub at: Instant,
}

/// A state transition as the observer saw it.
#[derive(Debug, Clone)]
pub struct SeenStatus {
    pub state: DaemonState,
    pub detail: String,
    pub step: u64,
    pub faults: u64,
    /// The true pose when the state was entered.
    pub truth: Pose2,
    pub at: Instant,
}

type StepHook<'a> = Box<dyn FnMut(&SeenStep) + 'a>;
type StatusHook<'a> = Box<dyn FnMut(&SeenStatus) + 'a>;

/// Keeps every step and state of an in-process run; hooks run on the loop's thread, at the
/// moment the loop reports (a fault injected there hits the next capture or command).
pub struct Watch<'a> {
    truth: GroundTruth,
    pub steps: Vec<SeenStep>,
    pub statuses: Vec<SeenStatus>,
    on_step: StepHook<'a>,
    on_status: StatusHook<'a>,
}

impl<'a> Watch<'a> {
    pub fn new(truth: GroundTruth) -> Self {
        Watch {
            truth,
            steps: Vec::new(),
            statuses: Vec::new(),
            on_step: Box::new(|_| {}),
            on_status: Box::new(|_| {}),
        }
    }

    pub fn on_step(mut self, f: impl FnMut(&SeenStep) + 'a) -> Self {
        self.on_step = Box::new(f);
        self
    }

    pub fn on_status(mut self, f: impl FnMut(&SeenStatus) + 'a) -> Self {
        self.on_status = Box::new(f);
        self
    }

    /// The step numbered `n` (steps are numbered from 0, failed ones included).
    pub fn step(&self, n: u64) -> &SeenStep {
        self.steps
            .iter()
            .find(|s| s.report.step == n)
            .unwrap_or_else(|| panic!("no step {n} among {}", self.steps.len()))
    }

    /// The states in order, as names (for messages).
    pub fn trace(&self) -> String {
        self.statuses
            .iter()
            .map(|s| {
                if s.detail.is_empty() {
                    format!("{}:{}", s.step, s.state.name())
                } else {
                    format!("{}:{}({})", s.step, s.state.name(), s.detail)
                }
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// One line per step: the move, each sensor (valid, U, failure) and the decision.
    pub fn summary(&self) -> String {
        let sensor = |r: &dsloc::ipc::SensorReport, why: &Option<String>| {
            format!(
                "{} U {:.2}{}",
                if r.valid == 1 { "ok" } else { "--" },
                r.uncertainty,
                why.as_ref().map(|w| format!(" ({w})")).unwrap_or_default()
            )
        };
        self.steps
            .iter()
            .map(|s| {
                format!(
                    "step {} after {:?}: laser {} | SIFT {} | {} | capture {:.0} ms",
                    s.report.step,
                    s.moved.map(|(m, _)| m),
                    sensor(&s.report.laser, &s.laser_failure),
                    sensor(&s.report.vision, &s.vision_failure),
                    if s.accepted { "localized" } else { "NOT localized" },
                    s.report.capture_ms
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The true pose may change only while the loop is in state move: between entering any
    /// other state and entering the next, it stands still (to the bit).
    pub fn assert_motion_only_in_move(&self) {
        for pair in self.statuses.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if a.state != DaemonState::Move {
                assert_eq!(
                    a.truth,
                    b.truth,
                    "the base moved between {} (step {}) and {} (step {}):\n{}",
                    a.state.name(),
                    a.step,
                    b.state.name(),
                    b.step,
                    self.trace()
                );
            }
        }
    }
}

impl Observer for Watch<'_> {
    fn step(&mut self, ev: &StepEvent<'_>) {
        let seen = SeenStep {
            report: *ev.report,
            laser_failure: ev.localized.laser.estimate.as_ref().err().map(|e| e.to_string()),
            vision_failure: ev.localized.vision.estimate.as_ref().err().map(|e| e.to_string()),
            accepted: ev.localized.accepted.is_ok(),
            pose: ev.pose,
            moved: ev.moved,
            truth: self.truth.get(),
            at: Instant::now(),
        };
        (self.on_step)(&seen);
        self.steps.push(seen);
    }

    fn status(&mut self, s: &StatusReport) {
        let seen = SeenStatus {
            state: s.daemon_state().unwrap(),
            detail: s.detail().to_string(),
            step: s.step,
            faults: s.faults,
            truth: self.truth.get(),
            at: Instant::now(),
        };
        (self.on_status)(&seen);
        self.statuses.push(seen);
    }
}

/// The motion from `a` to `b` in the frame of `a` (mm, rad).
pub fn motion(a: &Pose2, b: &Pose2) -> Pose2 {
    a.between(b)
}

/// A line of a child's output and when the test read it.
#[derive(Debug, Clone)]
pub struct Line {
    pub text: String,
    pub at: Instant,
}

/// The `dsloc` binary as a child process, its stdout and stderr collected line by line.
pub struct Dsloc {
    pub child: Child,
    pub stdout: Arc<Mutex<Vec<Line>>>,
    pub stderr: Arc<Mutex<Vec<Line>>>,
    readers: Vec<std::thread::JoinHandle<()>>,
}

fn collect(
    pipe: impl std::io::Read + Send + 'static,
    into: Arc<Mutex<Vec<Line>>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(text) = line else { return };
            into.lock().unwrap().push(Line { text, at: Instant::now() });
        }
    })
}

impl Dsloc {
    pub fn spawn(args: &[&str]) -> Dsloc {
        let mut child = super::dsloc_command()
            .args(args)
            .env("DSLOC_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = Arc::new(Mutex::new(Vec::new()));
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let readers = vec![
            collect(child.stdout.take().unwrap(), stdout.clone()),
            collect(child.stderr.take().unwrap(), stderr.clone()),
        ];
        Dsloc { child, stdout, stderr, readers }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn stdout_lines(&self) -> Vec<String> {
        self.stdout.lock().unwrap().iter().map(|l| l.text.clone()).collect()
    }

    pub fn stderr_text(&self) -> String {
        let lines = self.stderr.lock().unwrap();
        lines.iter().map(|l| l.text.as_str()).collect::<Vec<_>>().join("\n")
    }

    /// Everything it printed, for failure messages.
    pub fn output(&self) -> String {
        format!("stdout:\n{}\nstderr:\n{}", self.stdout_lines().join("\n"), self.stderr_text())
    }

    /// Send SIGTERM, with the shell's `kill` builtin (the crate forbids unsafe code, so no
    /// `libc::kill`; `sh` is on every machine, procps' kill(1) is not).
    pub fn sigterm(&self) {
        let pid = self.pid();
        let ok = Command::new("sh")
            .args(["-c", &format!("kill -TERM {pid}")])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill -TERM {pid} failed");
    }

    /// Send SIGKILL and reap the process.
    pub fn sigkill(&mut self) -> ExitStatus {
        self.child.kill().unwrap();
        self.child.wait().unwrap()
    }

    /// The exit status, once it exits within `limit`; `None` if it is still running.
    pub fn wait_for(&mut self, limit: Duration) -> Option<ExitStatus> {
        let end = Instant::now() + limit;
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return Some(s);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Wait for the output readers to reach the end of both pipes (after the exit).
    pub fn drain(&mut self) {
        for r in self.readers.drain(..) {
            let _ = r.join();
        }
    }
}

impl Drop for Dsloc {
    fn drop(&mut self) {
        // A failed test must not leave a daemon running.
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The step lines `dsloc run` printed ("   3 | T500  | ..."), by step number.
pub fn step_lines(stdout: &[String]) -> Vec<(u64, String)> {
    stdout
        .iter()
        .filter_map(|l| {
            let mut words = l.split_whitespace();
            let n = words.next()?.parse().ok()?;
            (words.next() == Some("|")).then(|| (n, l.clone()))
        })
        .collect()
}

/// The pose columns of a step line: Z mm, Y mm, θ degrees.
pub fn printed_pose(line: &str) -> (f64, f64, f64) {
    let cells: Vec<&str> = line.split('|').collect();
    let v: Vec<f64> = cells[2].split_whitespace().map(|w| w.parse().unwrap()).collect();
    (v[0], v[1], v[2])
}

/// Watches `dsloc/status` under a prefix from this process.
pub struct StatusWatch {
    _ipc: Ipc,
    subscriber: TopicSubscriber<StatusReport>,
    pub seen: Vec<(StatusReport, Instant)>,
}

impl StatusWatch {
    pub fn new(prefix: &str) -> StatusWatch {
        let ipc = Ipc::open_without_signals(Some(prefix)).unwrap();
        let subscriber = ipc.subscriber::<StatusReport>().unwrap();
        StatusWatch { _ipc: ipc, subscriber, seen: Vec::new() }
    }

    /// Take what arrived; the new reports.
    pub fn poll(&mut self) -> Vec<StatusReport> {
        let mut new = Vec::new();
        while let Some(s) = self.subscriber.try_receive().unwrap() {
            self.seen.push((s, Instant::now()));
            new.push(s);
        }
        new
    }

    /// Poll until a report satisfies `want` (it is returned) or `limit` passes (panics, with
    /// what `context` says).
    pub fn wait_for(
        &mut self,
        limit: Duration,
        mut want: impl FnMut(&StatusReport) -> bool,
        context: impl Fn() -> String,
    ) -> StatusReport {
        let end = Instant::now() + limit;
        loop {
            if let Some(s) = self.poll().into_iter().find(|s| want(s)) {
                return s;
            }
            assert!(Instant::now() < end, "no such status within {limit:?}\n{}", context());
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    pub fn states(&self) -> Vec<DaemonState> {
        self.seen.iter().filter_map(|(s, _)| s.daemon_state()).collect()
    }
}

/// Every event of `path`, and the error that ended the reading, if one did.
pub fn read_recording(path: &Path) -> (Vec<Recorded>, Option<RecordError>) {
    Recording::open(path).unwrap().read_all()
}

/// The `/dsloc/step` reports of a recording, as JSON.
pub fn recorded_steps(events: &[Recorded]) -> Vec<&serde_json::Value> {
    events
        .iter()
        .filter_map(|e| match e {
            Recorded::Json { topic, value, .. } if topic == "/dsloc/step" => Some(value),
            _ => None,
        })
        .collect()
}

/// The poses of a recording (`/pose/exact`).
pub fn recorded_poses(events: &[Recorded]) -> Vec<Pose2> {
    events
        .iter()
        .filter_map(|e| match e {
            Recorded::Pose { pose, .. } => Some(*pose),
            _ => None,
        })
        .collect()
}
