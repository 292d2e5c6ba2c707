//! The daemon's loop on the simulated lab, in-process: the main job's route (config/sim.toml)
//! is completed closed-loop from the fused poses, the states follow the state machine, and the
//! recording replays to the same poses bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support;
use crate::support::{one_at_a_time, repo};
use dsloc::stats::quantile;

use dsloc::config::Config;
use dsloc::daemon::{self, Observer, RunOptions, StepEvent};
use dsloc::ipc::{DaemonState, StatusReport};
use dsloc::notify::Notifier;
use dsloc::record::Recording;
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::Pose2;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Each step's fused error against the truth, and the states seen.
struct Watch {
    truth: GroundTruth,
    start: Pose2,
    last: Pose2,
    fused_errors: Vec<(f64, f64)>,
    not_localized: usize,
    states: Vec<DaemonState>,
}

impl Observer for Watch {
    fn step(&mut self, ev: &StepEvent<'_>) {
        let now = self.truth.get();
        if let Some(m) = ev.report.fused_motion() {
            let t = self.last.between(&now);
            self.fused_errors.push((
                (m.z_mm - t.z_mm).hypot(m.y_mm - t.y_mm),
                wrap_angle(m.theta_rad - t.theta_rad).to_degrees().abs(),
            ));
        }
        if ev.localized.accepted.is_ok() {
            self.last = now;
        } else if ev.report.step > 0 {
            self.not_localized += 1;
        }
    }

    fn status(&mut self, s: &StatusReport) {
        let state = s.daemon_state().unwrap();
        if self.states.last() != Some(&state) {
            self.states.push(state);
        }
    }
}

/// config/sim.toml, faster, on an iceoryx2 prefix of the test's own.
fn sim_config(test: &str) -> Config {
    let mut c = Config::load(&repo().join("config/sim.toml")).unwrap();
    c.daemon.ipc_prefix = support::unique_prefix(&format!("dsloc_{test}"));
    c.sim.base.time_scale = 0.02;
    c
}

#[test]
fn the_lab_route_is_driven_closed_loop_and_replays_bit_for_bit() {
    let _one = one_at_a_time();
    let config = sim_config("route");
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("run.mcap");
    let options = RunOptions {
        record: Some(recording.clone()),
        max_steps: Some(60),
        shutdown: Arc::new(AtomicBool::new(false)),
        notifier: Arc::new(Notifier::disabled()),
    };
    let devices = daemon::prepare(&config).unwrap();
    let truth = devices.sim.as_ref().unwrap().truth.clone();
    let start = truth.get();
    let mut watch = Watch {
        truth: truth.clone(),
        start,
        last: start,
        fused_errors: Vec::new(),
        not_localized: 0,
        states: Vec::new(),
    };
    let outcome = daemon::run_on(&config, devices, &options, &mut watch).unwrap();

    // The goals ran out (the route has an end), well before the step limit.
    assert!(!outcome.interrupted);
    assert!((15..50).contains(&outcome.steps), "{} steps", outcome.steps);
    assert_eq!(outcome.poses, outcome.steps);
    assert_eq!(watch.not_localized, 0, "every step of the lab route localizes");
    // Back at the start: the truth says so, and so does the fused pose.
    let end = watch.start.between(&truth.get());
    assert!(end.z_mm.hypot(end.y_mm) < 150.0 + 60.0, "true end {end:?}");
    let (pose, cov) = outcome.localizer.pose();
    let drift = watch.start.compose(&pose).between(&truth.get());
    println!(
        "drift {:.1} mm {:.2}°; σ {:.1} mm",
        drift.z_mm.hypot(drift.y_mm),
        drift.theta_rad.to_degrees(),
        cov[(0, 0)].sqrt()
    );
    assert!(
        drift.z_mm.hypot(drift.y_mm) < 60.0 && drift.theta_rad.abs().to_degrees() < 1.5,
        "{drift:?}"
    );
    let dz: Vec<f64> = watch.fused_errors.iter().map(|e| e.0).collect();
    let dth: Vec<f64> = watch.fused_errors.iter().map(|e| e.1).collect();
    let (mz, mth) = (quantile(&dz, 0.5), quantile(&dth, 0.5));
    println!(
        "fused step error median {mz:.2} mm {mth:.3}°, max {:.2} mm",
        dz.iter().cloned().fold(0.0, f64::max)
    );
    assert!(mz < 1.0 && mth < 0.1, "{mz} mm {mth}°");
    // Regression bound at about 3× what is measured (2026-12-23: median 0.24 mm, 0.009°;
    // drift 22.5 mm, 0.52°, which the bound above holds at 2.7× and 2.9×).
    assert!(mz < 0.75 && mth < 0.03, "{mz} mm {mth}°");
    assert!(
        dz.iter().all(|&e| e < 20.0),
        "a step off by {:?} mm",
        dz.iter().cloned().fold(0.0, f64::max)
    );
    // The state machine's order, and the end.
    use DaemonState::*;
    assert_eq!(&watch.states[..5], &[Capture, Localize, Publish, Plan, Move]);
    assert_eq!(watch.states.last(), Some(&Stopped));

    // The recording replays to the same poses, bit for bit.
    let rec = Recording::open(&recording).unwrap();
    let replayed = daemon::replay(&config, &rec, |_| {}).unwrap();
    assert_eq!(replayed.steps, outcome.steps);
    assert_eq!(replayed.identical, outcome.steps, "differing: {:?}", replayed.differing);
    assert!(replayed.truncated.is_none());
}

#[test]
fn a_shutdown_request_stops_the_loop_and_closes_the_recording() {
    let _one = one_at_a_time();
    let config = sim_config("shutdown");
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("run.mcap");
    let shutdown = Arc::new(AtomicBool::new(false));
    let options = RunOptions {
        record: Some(recording.clone()),
        max_steps: None,
        shutdown: shutdown.clone(),
        notifier: Arc::new(Notifier::disabled()),
    };
    /// Asks for the shutdown after step 2's pose.
    struct StopAt(Arc<AtomicBool>);
    impl Observer for StopAt {
        fn step(&mut self, ev: &StepEvent<'_>) {
            if ev.report.step == 2 {
                self.0.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        }
    }
    let outcome = daemon::run(&config, &options, &mut StopAt(shutdown)).unwrap();
    assert!(outcome.interrupted);
    assert_eq!(outcome.steps, 3);
    let rec = Recording::open(&recording).unwrap();
    let replayed = daemon::replay(&config, &rec, |_| {}).unwrap();
    assert_eq!((replayed.steps, replayed.identical), (3, 3));
    assert!(replayed.truncated.is_none(), "the recording was finished");
}
