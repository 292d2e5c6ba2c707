//! The daemon's loop on the simulated lab for many steps (a patrol of config/sim.toml's route):
//! capture-to-publish time of each step and the process's resident memory as it goes.
//!
//! `cargo bench --bench daemon_soak` (1,000 steps, ~8 min on 2 cores);
//! `DSLOC_SOAK_STEPS=100 cargo bench --bench daemon_soak` for a short run;
//! `DSLOC_SOAK_TRACE=1` prints the memory at every state transition;
//! `DSLOC_SOAK_CONFIG=FILE` soaks another configuration (default config/sim.toml; relative
//! paths in it resolve against its own folder);
//! `DSLOC_SOAK_SEED=N` adds N to the simulator's noise seeds (`sim.laser.seed`,
//! `sim.stereo.seed`, `sim.base.seed`; default 0: the configuration's seeds).
//! It also prints the published pose's error against the simulator's truth (median, p90, max
//! and at the end), where the robot truly is at the end, and the collisions (moves the
//! simulated bumper stopped). `DSLOC_SOAK_STEP_LOG=1` prints every step: the move and its
//! odometry, the fused motion, whether it was accepted, the true pose and the pose error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc::config::Config;
use dsloc::daemon::{self, Observer, RunOptions, StepEvent, Waypoint};
use dsloc::fusion::Gated;
use dsloc::ipc::{DaemonState, GoalRequest, Ipc, StatusReport, TopicPublisher};
use dsloc::notify::Notifier;
use dsloc::stats::quantile;
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::Pose2;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// One field of /proc/self/status in MiB (VmRSS, RssAnon, RssFile, RssShmem, VmHWM).
fn status_mib(field: &str) -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib = status
        .lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .unwrap_or(f64::NAN);
    kib / 1024.0
}

/// Resident set size of this process, MiB.
fn rss_mib() -> f64 {
    status_mib("VmRSS")
}

/// The lab route as goals, for an operator who sends the robot on again after it stood.
fn send_route(goals: &TopicPublisher<GoalRequest>, route: &[Waypoint], sequence: &mut u64) {
    for w in route {
        let (pose, use_yaw) = w.goal();
        *sequence += 1;
        goals.publish(GoalRequest::go_to(*sequence, &pose, use_yaw)).unwrap();
    }
}

struct Soak {
    goals: TopicPublisher<GoalRequest>,
    route: Vec<Waypoint>,
    sequence: u64,
    resent: u64,
    capture_to_publish_ms: Vec<f64>,
    capture_ms: Vec<f64>,
    localize_ms: Vec<f64>,
    rss: Vec<(u64, f64)>,
    not_localized: u64,
    /// Not-localized steps by reason (the refusal's variant, the fusion error's for no pose).
    refusals: std::collections::BTreeMap<String, u64>,
    /// Estimates left out of the fusion, by sensor and why ("laser gated", "vision outvoted",
    /// ...), and how many of their steps were not localized.
    left_out: std::collections::BTreeMap<String, (u64, u64)>,
    /// The simulator's true pose, and the start's (the published poses are relative to it).
    truth: GroundTruth,
    start: Pose2,
    /// The published pose's error against the truth at every step: mm, degrees.
    pose_error: Vec<(f64, f64)>,
    /// Moves the simulated base's bumper stopped (it ran into something).
    collisions: u64,
    started: Instant,
}

impl Observer for Soak {
    fn status(&mut self, s: &StatusReport) {
        if std::env::var_os("DSLOC_SOAK_TRACE").is_some() {
            eprintln!(
                "status {:?} step {}: RSS {:.1} MiB anon {:.1} peak {:.1}",
                s.daemon_state(),
                s.step,
                rss_mib(),
                status_mib("RssAnon"),
                status_mib("VmHWM")
            );
        }
        // Standing without goals (the localization was lost and the goals given up): send the
        // route again, as an operator would.
        let fault = s.daemon_state() == Some(DaemonState::Fault);
        self.collisions += u64::from(fault && s.detail().contains("bumper"));
        let lost = fault && s.detail().starts_with("localization lost");
        if lost || s.daemon_state() == Some(DaemonState::Idle) {
            self.resent += 1;
            send_route(&self.goals, &self.route, &mut self.sequence);
        }
    }

    fn step(&mut self, ev: &StepEvent<'_>) {
        let r = ev.report;
        if r.step > 0 {
            self.capture_to_publish_ms.push(r.capture_to_publish_ms);
            self.capture_ms.push(r.capture_ms);
            self.localize_ms.push(r.localize_ms);
        }
        let e = self.start.compose(&ev.pose).between(&self.truth.get());
        self.pose_error.push((e.z_mm.hypot(e.y_mm), e.theta_rad.abs().to_degrees()));
        if std::env::var_os("DSLOC_SOAK_STEP_LOG").is_some() {
            let t = self.truth.get();
            eprintln!(
                "step {} moved {:?} fused {:?} accepted {} | truth Z {:.0} Y {:.0} θ {:.1} | error {:.1} mm {:.2}°",
                ev.report.step,
                ev.moved.map(|(m, o)| (m, (o.dz_mm * 10.0).round() / 10.0)),
                ev.report.fused_motion().map(|m| ((m.z_mm * 10.0).round() / 10.0, (m.theta_rad.to_degrees() * 100.0).round() / 100.0)),
                ev.localized.accepted.is_ok(),
                t.z_mm,
                t.y_mm,
                t.theta_rad.to_degrees(),
                e.z_mm.hypot(e.y_mm),
                e.theta_rad.abs().to_degrees()
            );
        }
        let l = ev.localized;
        for (sensor, gated) in [("laser", &l.laser_gated), ("vision", &l.vision_gated)] {
            let why = match gated {
                Some(Gated::Odometry { .. }) => "gated",
                Some(Gated::Outvoted { .. }) => "outvoted",
                None => continue,
            };
            let count = self.left_out.entry(format!("{sensor} {why}")).or_default();
            count.0 += 1;
            count.1 += u64::from(l.accepted.is_err());
        }
        if let Err(e) = &ev.localized.accepted {
            self.not_localized += 1;
            // The variant's name: `NoLocalization(NoEvidence)`, `TooUncertain`, ...
            let reason: String =
                format!("{e:?}").split(['{', ' ', ',']).next().unwrap_or_default().to_string();
            let open = reason.matches('(').count().saturating_sub(reason.matches(')').count());
            let reason = reason + &")".repeat(open);
            *self.refusals.entry(reason).or_default() += 1;
        }
        if r.step.is_multiple_of(50) {
            let rss = rss_mib();
            self.rss.push((r.step, rss));
            eprintln!(
                "step {:>5}: RSS {rss:>6.1} MiB (anon {:.1}, file {:.1}, shmem {:.1}; peak {:.1}), {:.0} s",
                r.step,
                status_mib("RssAnon"),
                status_mib("RssFile"),
                status_mib("RssShmem"),
                status_mib("VmHWM"),
                self.started.elapsed().as_secs_f64()
            );
        }
    }
}

fn main() {
    // `cargo bench` passes --bench; nothing to parse.
    let steps: u64 =
        std::env::var("DSLOC_SOAK_STEPS").ok().and_then(|s| s.parse().ok()).unwrap_or(1000);
    // DSLOC_SOAK_DEFAULT_HEAP=1: glibc's defaults (freed memory returned), for comparison.
    if std::env::var_os("DSLOC_SOAK_DEFAULT_HEAP").is_none() {
        dsloc::heap::keep_freed_memory();
    }
    let path = std::env::var_os("DSLOC_SOAK_CONFIG").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("config/sim.toml"),
        std::path::PathBuf::from,
    );
    let mut config = Config::load(&path).unwrap();
    let seed: u64 = std::env::var("DSLOC_SOAK_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    config.sim.laser.seed = config.sim.laser.seed.wrapping_add(seed);
    config.sim.stereo.seed = config.sim.stereo.seed.wrapping_add(seed);
    config.sim.base.seed = config.sim.base.seed.wrapping_add(seed);
    eprintln!(
        "daemon soak: config {}, seeds laser {} stereo {} base {}",
        path.display(),
        config.sim.laser.seed,
        config.sim.stereo.seed,
        config.sim.base.seed
    );
    config.daemon.ipc_prefix = format!("dsloc_soak_{}_", std::process::id());
    config.daemon.route.repeat = true;
    config.daemon.exit_when_done = false;
    let ipc = Ipc::open(Some(&config.daemon.ipc_prefix)).unwrap();
    config.sim.base.time_scale = 0.02;
    let options = RunOptions {
        record: None,
        max_steps: Some(steps),
        shutdown: Arc::new(AtomicBool::new(false)),
        notifier: Arc::new(Notifier::disabled()),
    };
    let devices = daemon::prepare(&config).unwrap();
    let truth = devices.sim.as_ref().expect("the soak runs on the simulator").truth.clone();
    let start = truth.get();
    let mut soak = Soak {
        goals: ipc.publisher().unwrap(),
        route: config.daemon.route.waypoints.clone(),
        sequence: 0,
        resent: 0,
        capture_to_publish_ms: Vec::new(),
        capture_ms: Vec::new(),
        localize_ms: Vec::new(),
        rss: Vec::new(),
        not_localized: 0,
        refusals: Default::default(),
        left_out: Default::default(),
        truth,
        start,
        pose_error: Vec::new(),
        collisions: 0,
        started: Instant::now(),
    };
    let outcome = daemon::run_on(&config, devices, &options, &mut soak).unwrap();
    let c = &soak.capture_to_publish_ms;
    println!(
        "daemon soak: {} steps in {:.0} s, {} not localized, the route sent again {} times, {} collisions",
        outcome.steps,
        soak.started.elapsed().as_secs_f64(),
        soak.not_localized,
        soak.resent,
        soak.collisions
    );
    println!("not localized by reason: {:?}", soak.refusals);
    println!("left out of the fusion (steps, of them not localized): {:?}", soak.left_out);
    println!(
        "capture-to-publish ms: median {:.1}, p90 {:.1}, p99 {:.1}, max {:.1} (capture median {:.1}, localize median {:.1})",
        quantile(c, 0.5),
        quantile(c, 0.9),
        quantile(c, 0.99),
        quantile(c, 1.0),
        quantile(&soak.capture_ms, 0.5),
        quantile(&soak.localize_ms, 0.5)
    );
    println!(
        "maps at the end: {} laser cells, {} SIFT features",
        outcome.localizer.laser_map().len(),
        outcome.localizer.feature_map().len()
    );
    let (mm, deg): (Vec<f64>, Vec<f64>) = soak.pose_error.iter().copied().unzip();
    let last = soak.pose_error.last().copied().unwrap_or((f64::NAN, f64::NAN));
    let at = soak.truth.get();
    println!(
        "pose error against the truth: median {:.1} mm {:.2}°, p90 {:.1} mm {:.2}°, max {:.1} mm {:.2}°, at the end {:.1} mm {:.2}°; the robot truly at Z {:.0} Y {:.0} mm θ {:.1}°",
        quantile(&mm, 0.5),
        quantile(&deg, 0.5),
        quantile(&mm, 0.9),
        quantile(&deg, 0.9),
        quantile(&mm, 1.0),
        quantile(&deg, 1.0),
        last.0,
        last.1,
        at.z_mm,
        at.y_mm,
        at.theta_rad.to_degrees()
    );
    let first_half: Vec<f64> =
        soak.rss.iter().filter(|(s, _)| *s >= 50 && *s < steps / 2).map(|r| r.1).collect();
    let second_half: Vec<f64> =
        soak.rss.iter().filter(|(s, _)| *s >= steps / 2).map(|r| r.1).collect();
    let peak = soak.rss.iter().map(|r| r.1).fold(0.0, f64::max);
    println!(
        "RSS MiB: at step 50 {:.1}, median of the first half {:.1}, of the second half {:.1}, peak {peak:.1}",
        soak.rss.iter().find(|r| r.0 == 50).map_or(f64::NAN, |r| r.1),
        quantile(&first_half, 0.5),
        quantile(&second_half, 0.5)
    );
}
