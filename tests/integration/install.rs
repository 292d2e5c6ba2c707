//! `make install` into a DESTDIR of its own: the configuration it installs is the robot's, which
//! `dsloc check-config` (the unit's ExecStartPre) refuses, naming the keys to fill in, so an
//! installed daemon never runs the simulator as the robot; filled in, it checks out.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, repo};
use std::path::Path;
use std::process::{Command, Output};

fn check_config(path: &Path) -> Output {
    dsloc_command().args(["check-config", "--config", path.to_str().unwrap()]).output().unwrap()
}

/// `make install` of this test's binary (no cargo: nothing is built) into `destdir`.
fn make_install(destdir: &Path) -> Output {
    Command::new("make")
        .current_dir(repo())
        .args(["--no-print-directory", "install"])
        .arg(format!("DESTDIR={}", destdir.display()))
        .arg("CARGO=dsloc-test-no-cargo")
        .arg(concat!("BIN=", env!("CARGO_BIN_EXE_dsloc")))
        .output()
        .unwrap()
}

#[test]
fn the_installed_configuration_is_the_robots_and_is_refused_until_filled_in() {
    let dest = tempfile::tempdir().unwrap();
    let out = make_install(dest.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let etc = dest.path().join("etc/dsloc/dsloc.toml");
    let installed = std::fs::read_to_string(&etc).unwrap();
    assert_eq!(installed, std::fs::read_to_string(repo().join("config/robot.toml")).unwrap());
    let reference = dest.path().join("usr/local/share/doc/dsloc/dsloc.toml");
    assert_eq!(
        std::fs::read(&reference).unwrap(),
        std::fs::read(repo().join("config/dsloc.toml")).unwrap()
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("Fill in the devices"));

    let refused = check_config(&etc);
    assert_eq!(refused.status.code(), Some(1));
    let why = String::from_utf8_lossy(&refused.stderr);
    for key in [
        "devices.laser_camera.path: not set",
        "devices.stereo_left.path: not set",
        "devices.stereo_right.path: not set",
        "devices.wheel.port: not set",
        "calibration.laser.intrinsics: ",
        "calibration.laser.mount: ",
        "calibration.laser.laser_plane: ",
        "calibration.stereo: ",
        "calibration.stereo.left: ",
        "calibration.stereo.right: ",
        "calibration.stereo.left_mount: ",
    ] {
        assert!(why.contains(key), "{key:?} not named in:\n{why}");
    }
    assert!(why.contains("the built-in values are the simulator's"), "{why}");

    // Filled in: the device paths, and a calibration fragment (here the reference file's own
    // values, standing for the user's measured ones) in `include`.
    let mut reference: toml::Table =
        toml::from_str(&std::fs::read_to_string(&reference).unwrap()).unwrap();
    let mut fragment = toml::Table::new();
    fragment.insert("calibration".into(), reference.remove("calibration").unwrap());
    let dir = etc.parent().unwrap();
    std::fs::create_dir(dir.join("calibration")).unwrap();
    std::fs::write(dir.join("calibration/rig.toml"), toml::to_string(&fragment).unwrap()).unwrap();
    let filled = installed
        .replace("include = []", "include = [\"calibration/rig.toml\"]")
        .replacen("# path = \"/dev/v4l/by-id/...\"", "path = \"/dev/v4l/by-id/laser\"", 1)
        .replacen("# path = \"/dev/v4l/by-id/...\"", "path = \"/dev/v4l/by-id/left\"", 1)
        .replacen("# path = \"/dev/v4l/by-id/...\"", "path = \"/dev/v4l/by-id/right\"", 1)
        .replace("# port = \"/dev/serial/by-id/...\"", "port = \"/dev/serial/by-id/wheel\"");
    std::fs::write(&etc, filled).unwrap();
    let ok = check_config(&etc);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(String::from_utf8_lossy(&ok.stdout).contains("backend linux"));
}

/// Before it is calibrated the robot's file still serves the calibration: the commands that
/// read its parameters take it, and `dsloc capture` (which takes the views that calibrate it)
/// asks for the devices only.
#[test]
fn the_uncalibrated_robot_configuration_serves_the_calibration() {
    let robot = repo().join("config/robot.toml");
    let c = dsloc::config::Config::load(&robot).unwrap();
    assert_eq!(c.devices.backend, dsloc::config::Backend::Linux);
    let out = tempfile::tempdir().unwrap();
    let capture = dsloc_command()
        .args(["capture", "--views", "1", "--config", robot.to_str().unwrap(), "--calibration"])
        .arg(out.path().join("views"))
        .output()
        .unwrap();
    assert_eq!(capture.status.code(), Some(1));
    let why = String::from_utf8_lossy(&capture.stderr);
    assert!(why.contains("4 problem(s)") && why.contains("devices.wheel.port: not set"), "{why}");
    assert!(!why.contains("calibration."), "capture needs no calibration: {why}");
    // The documented distorted rig (docs/calibration.md) is a linux file without devices.
    dsloc::config::Config::load(&repo().join("docs/img/src/distorted-rig.toml")).unwrap();
}
