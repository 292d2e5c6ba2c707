//! The simulated controller against the serial driver: the stable link, unplug and replug.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use crate::serial::{SerialConfig, SerialWheelController};
use crate::{ErrorKind, Move, WheelController, WheelState};
use std::time::{Duration, Instant};

fn spawn(time_scale: f64, watchdog_ms: u64) -> SimControllerHandle {
    let params = BaseSimParams { time_scale, seed: 5, ..Default::default() };
    SimWheelController::spawn(params, GroundTruth::default(), SimControllerOptions { watchdog_ms })
        .unwrap()
}

fn open(port: &str) -> Result<SerialWheelController, WheelError> {
    let cfg = SerialConfig { port: port.into(), heartbeat_interval_ms: 50, ..Default::default() };
    SerialWheelController::open(&cfg)
}

#[test]
fn the_link_names_the_pty_and_the_driver_opens_it() {
    // What a killed process left (pids beyond Linux's maximum, 2^22, never run).
    let dead = std::env::temp_dir().join("dsloc-sim-4999999-0");
    std::fs::create_dir_all(&dead).unwrap();
    let _ = std::os::unix::fs::symlink("/dev/pts/4242", dead.join("wheel"));
    let sim = spawn(0.01, 500);
    assert!(!dead.exists(), "{} left behind", dead.display());
    let target = std::fs::read_link(sim.link()).unwrap();
    assert_eq!(target.to_str(), Some(sim.path()));
    assert_eq!(sim.pty().as_deref(), Some(sim.path()));
    let mut wheel = open(sim.link()).unwrap();
    assert_eq!(wheel.name(), sim.link());
    let odo = wheel.execute(Move::Translate { mm: 300.0 }, Duration::from_secs(2)).unwrap();
    assert!((odo.dz_mm - 300.0).abs() < 3.0, "{odo:?}");
    let dir = Path::new(sim.link()).parent().unwrap().to_path_buf();
    drop(wheel);
    drop(sim);
    assert!(!dir.exists(), "{} left behind", dir.display());
}

#[test]
fn unplug_stops_by_watchdog_and_replug_lets_the_driver_reconnect() {
    // 2000 mm at 400 mm/s take 5 s: the move is still running when the cable goes.
    let sim = spawn(1.0, 150);
    let mut wheel = open(sim.link()).unwrap();
    wheel.heartbeat().unwrap();
    let truth = sim.truth().clone();
    let mover = std::thread::spawn(move || {
        let r = wheel.execute(Move::Translate { mm: 2000.0 }, Duration::from_secs(10));
        (wheel, r)
    });
    std::thread::sleep(Duration::from_millis(150));
    sim.unplug();
    let (mut wheel, r) = mover.join().unwrap();
    assert_eq!(r.unwrap_err().kind(), ErrorKind::Disconnected);
    assert!(sim.pty().is_none() && std::fs::symlink_metadata(sim.link()).is_err());
    // Away: the link is gone, reconnecting fails by name.
    let e = wheel.reconnect().unwrap_err();
    assert_eq!(e.kind(), ErrorKind::NotFound, "{e}");
    // The firmware's watchdog ends the orphaned move; then the base stands.
    std::thread::sleep(Duration::from_millis(300));
    let stood = truth.get();
    assert!(stood.z_mm > 40.0 && stood.z_mm < 400.0, "{stood:?}");
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(truth.get(), stood, "the base moved while unplugged");
    assert_eq!(sim.state(), None);
    let pty = sim.replug().unwrap();
    assert_eq!(sim.pty().as_deref(), Some(pty.as_str()));
    assert_eq!(std::fs::read_link(sim.link()).unwrap().to_str(), Some(pty.as_str()));
    let t = Instant::now();
    wheel.reconnect().unwrap();
    // The driver's seq ran on while the firmware kept its own: one ER,SEQ, then in step.
    assert_eq!(wheel.status().unwrap().state, WheelState::WatchdogStopped);
    assert!(t.elapsed() < Duration::from_secs(1));
    // The odometry kept counting the part of the move made before the watchdog.
    let total = wheel.cumulative_odometry().unwrap();
    assert!((total.dz_mm - stood.z_mm).abs() < 60.0, "{total:?} vs {stood:?}");
    let odo = wheel.execute(Move::Rotate { rad: 0.1 }, Duration::from_secs(2)).unwrap();
    assert!((odo.dtheta_rad - 0.1).abs() < 0.01, "{odo:?}");
    // A replug while plugged is an unplug and a replug at once.
    sim.replug().unwrap();
    // The old pty closes as the firmware switches over: a heartbeat already in flight may
    // still be answered, the next ones find the port gone.
    let gone = (0..5).find_map(|_| {
        let r = wheel.heartbeat().err();
        std::thread::sleep(Duration::from_millis(20));
        r
    });
    assert_eq!(gone.map(|e| e.kind()), Some(ErrorKind::Disconnected));
    wheel.reconnect().unwrap();
    wheel.heartbeat().unwrap();
}

#[test]
fn each_move_over_the_serial_line_advances_the_simulated_clock() {
    let sim = spawn(0.01, 500);
    let mut wheel = open(sim.path()).unwrap();
    wheel.execute(Move::Translate { mm: 400.0 }, Duration::from_secs(2)).unwrap();
    wheel.execute(Move::Rotate { rad: 60f64.to_radians() }, Duration::from_secs(2)).unwrap();
    let c = sim.truth().clock();
    // 1 s and 1 s of robot time (time scale not applied) plus two 2 s dwells; the protocol
    // sends angles to 6 decimals.
    assert_eq!(c.moves, 2);
    assert!((c.time_s - 6.0).abs() < 1e-4, "{c:?}");
}

#[test]
fn a_move_into_a_wall_stops_at_contact_and_ends_with_the_bumper_fault() {
    // A wall 1000 mm ahead: the 250 mm body touches it after 750 mm.
    let text = "name = \"wall\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\nclosed = false\n\
                polygon = [[1000, -800], [1000, 800]]\ntop_mm = 2000\n";
    let world = Arc::new(World::from_toml_str(text, "wall.toml").unwrap());
    let params = BaseSimParams { time_scale: 0.01, seed: 5, ..Default::default() };
    let (truth, options) = (GroundTruth::default(), SimControllerOptions::default());
    let sim = SimWheelController::spawn_in_world(world, params, truth, options).unwrap();
    let mut wheel = open(sim.link()).unwrap();
    let e = wheel.execute(Move::Translate { mm: 1500.0 }, Duration::from_secs(2)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Rejected, "{e}");
    assert!(matches!(&e, WheelError::Rejected { code, .. } if code == "FAULT"), "{e}");
    assert!(e.to_string().contains("bumper"), "{e}");
    let at = sim.truth().get();
    assert!((at.z_mm.hypot(at.y_mm) - 750.0).abs() < 40.0, "stopped at {at:?}");
    let odo = wheel.cumulative_odometry().unwrap();
    assert!(odo.dz_mm > 650.0 && odo.dz_mm < 800.0, "the encoders counted {odo:?}");
    // Not latched: backing off works, and pushing on stops at once.
    let back = wheel.execute(Move::Translate { mm: -300.0 }, Duration::from_secs(2)).unwrap();
    assert!((back.dz_mm + 300.0).abs() < 3.0, "{back:?}");
    let again = wheel.execute(Move::Translate { mm: 600.0 }, Duration::from_secs(2));
    assert_eq!(again.unwrap_err().kind(), ErrorKind::Rejected);
}

#[test]
fn without_a_world_or_with_no_body_the_base_passes_through_everything() {
    let text = "name = \"wall\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\nclosed = false\n\
                polygon = [[1000, -800], [1000, 800]]\ntop_mm = 2000\n";
    let world = Arc::new(World::from_toml_str(text, "wall.toml").unwrap());
    let params =
        BaseSimParams { time_scale: 0.01, seed: 5, body_radius_mm: 0.0, ..Default::default() };
    let (truth, options) = (GroundTruth::default(), SimControllerOptions::default());
    let sim = SimWheelController::spawn_in_world(world, params, truth, options).unwrap();
    let mut wheel = open(sim.link()).unwrap();
    let odo = wheel.execute(Move::Translate { mm: 1500.0 }, Duration::from_secs(2)).unwrap();
    assert!((odo.dz_mm - 1500.0).abs() < 3.0, "{odo:?}");
}
