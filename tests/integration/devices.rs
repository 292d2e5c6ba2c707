//! Opening the devices a configuration names: unknown devices fail at once, naming the device.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use dsloc::config::{Backend, Config};
use dsloc::devices::{self, OpenError};
use dsloc_hal::sim::controller::{SimControllerOptions, SimWheelController};
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::ErrorKind;

use std::time::{Duration, Instant};

fn linux_config() -> Config {
    let path = repo().join("config/dsloc.toml");
    let mut c = Config::load(&path).unwrap();
    c.devices.backend = Backend::Linux;
    c
}

#[test]
fn an_unknown_serial_port_is_named() {
    let mut c = linux_config();
    c.devices.wheel.port = "/dev/ttyDSLOC_MISSING".into();
    let t = Instant::now();
    let e = devices::open(&c).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(1));
    assert!(matches!(&e, OpenError::Wheel(w) if w.kind() == ErrorKind::NotFound), "{e}");
    assert!(e.to_string().contains("/dev/ttyDSLOC_MISSING"), "{e}");
}

#[test]
fn an_unknown_camera_is_named() {
    // A live controller on a pty, so that opening gets as far as the cameras.
    let sim = SimWheelController::spawn(
        Default::default(),
        GroundTruth::default(),
        SimControllerOptions::default(),
    )
    .unwrap();
    let mut c = linux_config();
    c.devices.wheel.port = sim.path().to_string();
    c.devices.laser_camera.path = "/dev/v4l/by-id/dsloc-missing-laser".into();
    let t = Instant::now();
    let e = devices::open(&c).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(1));
    assert!(matches!(&e, OpenError::Camera(c) if c.kind() == ErrorKind::NotFound), "{e}");
    assert!(e.to_string().contains("/dev/v4l/by-id/dsloc-missing-laser"), "{e}");
}

#[test]
fn the_sim_backend_opens_every_device() {
    let path = repo().join("config/dsloc.toml");
    let d = devices::open(&Config::load(&path).unwrap()).unwrap();
    assert_eq!(d.laser.name(), "sim:laser");
    assert_eq!(d.stereo.name(), "sim:stereo");
    assert!(d.wheel_name().starts_with("/dev/pts/"), "{}", d.wheel_name());
    assert!(d.sim.is_some());
}
