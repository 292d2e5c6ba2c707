//! `dsloc check-config` on good and bad files: exit status and messages that name the file,
//! the key and the line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, repo};
use std::path::PathBuf;
use std::process::Output;

fn shipped() -> PathBuf {
    repo().join("config/dsloc.toml")
}

/// A copy of the shipped config (and its worlds) with `edit` applied, in a temp folder.
fn edited(edit: impl Fn(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped()).unwrap();
    std::fs::create_dir(dir.path().join("worlds")).unwrap();
    let lab = repo().join("config/worlds/lab.toml");
    std::fs::copy(lab, dir.path().join("worlds/lab.toml")).unwrap();
    let path = dir.path().join("dsloc.toml");
    std::fs::write(&path, edit(text)).unwrap();
    (dir, path)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_shipped_config_checks_out() {
    let o = dsloc(&["check-config", "--config", shipped().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok"));
}

#[test]
fn the_simulator_config_differs_from_the_defaults_only_in_the_fusion_the_route_and_the_pace() {
    let path = repo().join("config/sim.toml");
    let out = dsloc(&["check-config", "--config", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut fitted = dsloc::config::Config::load(&path).unwrap();
    let defaults = dsloc::config::Config::default();
    assert_ne!(fitted.fusion, defaults.fusion);
    assert!(fitted.daemon.exit_when_done && !fitted.daemon.route.waypoints.is_empty());
    fitted.fusion = defaults.fusion.clone();
    fitted.daemon = defaults.daemon.clone();
    assert!(fitted.sim.base.time_scale < 1.0);
    fitted.sim.base.time_scale = defaults.sim.base.time_scale;
    fitted.source = None;
    assert_eq!(fitted, defaults);
}

#[test]
fn a_missing_file_fails_naming_it() {
    let o = dsloc(&["check-config", "--config", "/nonexistent/dsloc.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/nonexistent/dsloc.toml"), "{}", stderr(&o));
}

#[test]
fn a_corrupt_file_fails_naming_file_and_line() {
    let (_dir, path) = edited(|t| t.replacen("[devices]", "[devices\n", 1));
    let o = dsloc(&["check-config", "--config", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text.lines().position(|l| l == "[devices").unwrap() + 1;
    assert!(err.contains(&format!("dsloc.toml:{line}:")), "line {line} not named: {err}");
}

#[test]
fn bad_values_fail_naming_every_key() {
    let (_dir, path) = edited(|t| {
        t.replacen("fx = 500.0", "fx = -5.0", 1).replacen("baud = 115200", "baud = 0", 1)
    });
    let o = dsloc(&["check-config", "--config", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("calibration.laser.intrinsics.fx"), "{err}");
    assert!(err.contains("devices.wheel.baud"), "{err}");
}

#[test]
fn a_corrupt_world_fails_naming_the_world_file() {
    let (dir, path) = edited(|t| t);
    std::fs::write(dir.path().join("worlds/lab.toml"), "[[objects]]\nname = 3\n").unwrap();
    let o = dsloc(&["check-config", "--config", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("sim.world") && err.contains("lab.toml"), "{err}");
}

#[test]
fn probe_runs_on_a_machine_without_devices() {
    let o = dsloc(&["probe"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("V4L2 devices"));
}
