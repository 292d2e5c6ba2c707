//! `dsloc calibrate-errors` through the binary: on simulator trials the fitted error models are
//! close to config/sim.toml's (fitted independently, by tests/fusion_accuracy.rs, on other
//! seeds), the fragment is a configuration that `check-config`, `run` and `calibrate-errors`
//! itself take; a daemon recording with ground truth gives models of the same size; bad input
//! is a clear error.
//!
//! `cargo test --test calibrate_errors -- --nocapture` prints the summaries.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, one_at_a_time, repo, unique_prefix};
use dsloc::config::Config;
use dsloc::fusion::{ErrorModel, SensorModel};
use dsloc::record::Recorder;
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Pose2, Stamp};
use std::path::Path;
use std::process::Output;

/// `dsloc ARGS` with warnings only, its stdout echoed (shown for a failing test).
fn quiet(args: &[&str]) -> Output {
    let out = dsloc_command().args(args).env("DSLOC_LOG", "warn").output().unwrap();
    println!("$ dsloc {}\n{}", args.join(" "), String::from_utf8_lossy(&out.stdout));
    out
}

fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// The error message of a failed run.
fn failure(out: &Output) -> String {
    assert!(!out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    String::from_utf8_lossy(&out.stderr).to_string()
}

fn sim_toml() -> Config {
    Config::load(&repo().join("config/sim.toml")).unwrap()
}

fn axes(m: &SensorModel) -> [(&'static str, ErrorModel); 3] {
    [("tz", m.tz_mm), ("ty", m.ty_mm), ("theta", m.theta_deg)]
}

/// σ of `got` within a factor `factor` of `want`'s on every axis.
fn sigmas_within(got: &SensorModel, want: &SensorModel, factor: f64, what: &str) {
    for ((axis, g), (_, w)) in axes(got).into_iter().zip(axes(want)) {
        let ratio = g.sigma / w.sigma;
        assert!(
            (1.0 / factor..=factor).contains(&ratio),
            "{what} {axis}: σ {} against {} (× {ratio:.2})",
            g.sigma,
            w.sigma
        );
    }
}

#[test]
fn trials_fit_the_simulators_models_into_a_fragment_that_loads_and_runs() {
    let _one = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.toml"), dir.path().join("sub/b.toml"));
    let sim = repo().join("config/sim.toml");
    let args = |out: &Path, config: &Path| {
        let (out, config) = (out.to_str().unwrap().to_string(), config.to_str().unwrap());
        ["calibrate-errors", "--out", &out, "--config", config, "--trials", "2", "--seed", "7"]
            .map(String::from)
    };
    let run = |out: &Path, config: &Path| {
        let a = args(out, config);
        ok(&quiet(&a.iter().map(String::as_str).collect::<Vec<_>>()))
    };
    let stdout = run(&a, &sim);
    assert!(stdout.contains("2 simulator trials of 20 moves (sensor seeds 7-8)"), "{stdout}");
    let rows = ["TrICP, translations |", "TrICP, rotations |", "SIFT, translations |"];
    for row in rows.into_iter().chain(["SIFT, rotations |", "no_corner", "bands[4]", "above"]) {
        assert!(stdout.contains(row), "{row:?} missing:\n{stdout}");
    }
    let text = std::fs::read_to_string(&a).unwrap();
    assert!(text.contains("[fusion.laser]") && text.contains("[vision.uncertainty]"), "{text}");
    assert!(text.contains("sensor seeds 7-8") && text.contains("outliers"), "{text}");

    // A configuration: check-config takes it, and so does the daemon.
    let path = a.to_str().unwrap();
    assert!(ok(&quiet(&["check-config", "--config", path])).contains(": ok"));
    let fitted = Config::load(&a).unwrap();
    let prefix = unique_prefix("dsce");
    ok(&quiet(&["run", "--config", path, "--max-steps", "1", "--ipc-prefix", &prefix]));

    // Close to config/sim.toml's models (seeds 100-104), per kind of move: each median within
    // the reference σ (3 standard errors over the route's 16 translations), each robust σ
    // within × 2.5 (the median absolute deviation of 16 errors is a third as efficient as a
    // standard deviation: 3 standard errors are about × 1.9).
    assert!(text.contains("[fusion.laser_on_rotation]"), "{text}");
    let want = sim_toml().fusion;
    let rotation = |m: Option<SensorModel>| m.expect("a rotation model");
    for (got, want, what) in [
        (fitted.fusion.laser, want.laser, "TrICP"),
        (fitted.fusion.vision, want.vision, "SIFT"),
        (
            rotation(fitted.fusion.laser_on_rotation),
            rotation(want.laser_on_rotation),
            "TrICP, turns",
        ),
        (
            rotation(fitted.fusion.vision_on_rotation),
            rotation(want.vision_on_rotation),
            "SIFT, turns",
        ),
    ] {
        sigmas_within(&got, &want, 2.5, what);
        for ((axis, g), (_, w)) in axes(&got).into_iter().zip(axes(&want)) {
            assert!((g.mean - w.mean).abs() < w.sigma, "{what} {axis}: {g:?} vs {w:?}");
        }
    }
    // The fitted tables keep their shape: U never rises with the evidence.
    let (l, v) = (&fitted.laser.uncertainty, &fitted.vision.uncertainty);
    assert!(l.no_corner >= l.one_corner && l.one_corner >= l.half_overlap_factor);
    assert!(l.half_overlap_factor >= 2.0 * l.well_overlapped - 1e-3, "{l:?}");
    let u: Vec<f64> = v.bands.iter().map(|b| b.uncertainty).chain([v.above]).collect();
    assert!(u.windows(2).all(|w| w[0] >= w[1]), "{u:?}");
    assert!(l.well_overlapped < 1.0 && v.above < 1.0);

    // Calibrating again with the fragment gives the same models and tables (same seeds; the
    // tables' values decide no evidence, and the kept bins keep what the first run kept).
    run(&b, &a);
    let again = Config::load(&b).unwrap();
    for (got, want) in
        [(&again.fusion.laser, &fitted.fusion.laser), (&again.fusion.vision, &fitted.fusion.vision)]
    {
        for ((axis, g), (_, w)) in axes(got).into_iter().zip(axes(want)) {
            let same = (g.mean - w.mean).abs() < 1e-9 && (g.sigma - w.sigma).abs() < 1e-9;
            assert!(same, "{axis}: {g:?} vs {w:?}");
        }
    }
    let close = |x: f64, y: f64| (x - y).abs() < 1.5e-3;
    let (l2, v2) = (&again.laser.uncertainty, &again.vision.uncertainty);
    assert!(close(l2.no_corner, l.no_corner) && close(l2.well_overlapped, l.well_overlapped));
    assert!(close(l2.half_overlap_factor, l.half_overlap_factor), "{l2:?} vs {l:?}");
    assert!(close(v2.above, v.above), "{v2:?} vs {v:?}");
    for (x, y) in v2.bands.iter().zip(&v.bands) {
        assert!(close(x.uncertainty, y.uncertainty), "{v2:?} vs {v:?}");
    }
}

#[test]
fn a_daemon_recording_with_truth_calibrates_and_still_replays_bit_for_bit() {
    let _one = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (rec, out) = (dir.path().join("run.mcap"), dir.path().join("rec.toml"));
    let (rec_s, out_s) = (rec.to_str().unwrap(), out.to_str().unwrap());
    let sim = repo().join("config/sim.toml");
    let sim_s = sim.to_str().unwrap();
    let prefix = unique_prefix("dscr");
    let steps = "12";
    let run = ["run", "--config", sim_s, "--record", rec_s, "--max-steps", steps];
    ok(&quiet(&[&run[..], &["--ipc-prefix", &prefix, "--speedup", "5"]].concat()));
    // The truth is in the recording; the replay ignores it.
    ok(&quiet(&["replay", rec_s, "--config", sim_s]));
    let stdout =
        ok(&quiet(&["calibrate-errors", "--recording", rec_s, "--config", sim_s, "--out", out_s]));
    assert!(
        stdout.contains("12 steps") && stdout.contains("11 moves with ground truth"),
        "{stdout}"
    );
    assert!(ok(&quiet(&["check-config", "--config", out_s])).contains(": ok"));
    let fitted = Config::load(&out).unwrap().fusion;
    let trials = sim_toml().fusion;
    // 11 moves of the daemon's own route against the trials' 36: each σ within × 4 (measured:
    // × 1.6 to 3.6, the most on SIFT's θ, 0.085° against 0.024°, which the daemon's own error
    // column shows on its turns).
    sigmas_within(&fitted.laser, &trials.laser, 4.0, "TrICP");
    sigmas_within(&fitted.vision, &trials.vision, 4.0, "SIFT");
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.toml");
    let out_s = out.to_str().unwrap();
    let sim = repo().join("config/sim.toml");
    let sim_s = sim.to_str().unwrap();

    // A recording without ground truth (written as real devices would).
    let rec = dir.path().join("no-truth.mcap");
    let mut r = Recorder::create(&rec).unwrap();
    let frame = LaserFrame {
        meta: FrameMeta { seq: 0, stamp: Stamp(1) },
        laser_on: GrayImage::filled(640, 480, 0),
        laser_off: None,
    };
    r.laser(&frame).unwrap();
    r.json("/dsloc/step", Stamp(1), &serde_json::json!({ "step": 0 })).unwrap();
    r.pose(Stamp(1), &Pose2::default(), 0).unwrap();
    r.finish().unwrap();
    let rec_s = rec.to_str().unwrap();
    let e = failure(&quiet(&[
        "calibrate-errors",
        "--recording",
        rec_s,
        "--config",
        sim_s,
        "--out",
        out_s,
    ]));
    assert!(e.contains(rec_s) && e.contains("no ground truth") && e.contains("/truth/pose"), "{e}");

    let e =
        failure(&quiet(&["calibrate-errors", "--trials", "0", "--config", sim_s, "--out", out_s]));
    assert!(e.contains("trials must be at least 1"), "{e}");

    let missing = dir.path().join("missing.mcap");
    let m = missing.to_str().unwrap();
    let e =
        failure(&quiet(&["calibrate-errors", "--recording", m, "--config", sim_s, "--out", out_s]));
    assert!(e.contains(m) && e.contains("cannot read"), "{e}");

    let e = failure(&quiet(&["calibrate-errors", "--config", m, "--out", out_s]));
    assert!(e.contains(m), "{e}");
    assert!(!out.exists(), "nothing is written on an error");
}
