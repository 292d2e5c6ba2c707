//! HAL conformance, written once (`dsloc_hal::conformance`) and run on every backend through
//! the same `devices::open` the daemon uses: the simulator here, the real devices on the robot
//! with `DSLOC_TEST_CONFIG=/etc/dsloc/dsloc.toml cargo test --test conformance -- --ignored`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use dsloc::config::{Backend, Config};
use dsloc::devices::{self, Devices};
use dsloc_hal::conformance;
use std::path::Path;
use std::time::Duration;

fn sim_config() -> Config {
    let path = repo().join("config/dsloc.toml");
    let mut c = Config::load(&path).unwrap();
    assert_eq!(c.devices.backend, Backend::Sim);
    c.sim.base.time_scale = 0.02; // moves take milliseconds
    c
}

fn real_config() -> Config {
    let path = std::env::var("DSLOC_TEST_CONFIG")
        .unwrap_or_else(|_| panic!("set DSLOC_TEST_CONFIG to the robot's configuration file"));
    let c = Config::load(Path::new(&path)).unwrap();
    assert_eq!(c.devices.backend, Backend::Linux, "{path}: devices.backend must be \"linux\"");
    c
}

fn size(c: &Config) -> ((u32, u32), (u32, u32)) {
    let (l, s) = (&c.calibration.laser.intrinsics, &c.calibration.stereo.left);
    ((l.width, l.height), (s.width, s.height))
}

fn cameras(c: &Config) {
    let (laser_size, stereo_size) = size(c);
    let mut d: Devices = devices::open(c).unwrap();
    conformance::laser_camera(d.laser.as_mut(), 3, laser_size).unwrap();
    conformance::stereo_camera(d.stereo.as_mut(), 3, stereo_size, Duration::from_millis(50))
        .unwrap();
}

fn wheel(c: &Config, timeout: Duration) {
    let mut d = devices::open(c).unwrap();
    conformance::wheel_controller(&mut d.wheel, 300.0, 20f64.to_radians(), 0.15, timeout).unwrap();
}

#[test]
fn sim_cameras_conform() {
    cameras(&sim_config());
}

#[test]
fn sim_wheel_controller_conforms_over_a_pty() {
    let c = sim_config();
    wheel(&c, Duration::from_secs(5));
}

#[test]
fn sim_moves_change_the_ground_truth() {
    let c = sim_config();
    let mut d = devices::open(&c).unwrap();
    let truth = d.sim.as_ref().unwrap().truth.clone();
    let before = truth.get();
    use dsloc_hal::WheelController;
    let odo =
        d.wheel.execute(dsloc_hal::Move::Translate { mm: 500.0 }, Duration::from_secs(5)).unwrap();
    let moved = before.between(&truth.get());
    assert!((moved.z_mm - 500.0).abs() < 100.0, "{moved:?}");
    assert!((odo.dz_mm - moved.z_mm).abs() < 60.0, "odometry {odo:?} vs truth {moved:?}");
}

#[test]
#[ignore = "needs the robot: DSLOC_TEST_CONFIG=/etc/dsloc/dsloc.toml"]
fn real_cameras_conform() {
    cameras(&real_config());
}

#[test]
#[ignore = "needs the robot, and moves it 300 mm forward and turns it 20°"]
fn real_wheel_controller_conforms() {
    wheel(&real_config(), Duration::from_secs(20));
}
