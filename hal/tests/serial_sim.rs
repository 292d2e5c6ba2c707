//! The real serial driver against the simulated controller over a pseudo-terminal.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::serial::line::LineAssembler;
use dsloc_hal::serial::protocol::{
    encode_command, parse_reply, Command, Reply, ReplyBody, StateWord,
};
use dsloc_hal::serial::{SerialConfig, SerialWheelController};
use dsloc_hal::sim::base::BaseSimParams;
use dsloc_hal::sim::controller::{
    ReplyFilter, SimControllerHandle, SimControllerOptions, SimWheelController,
};
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::{conformance, ErrorKind, Move, WheelController, WheelError, WheelState};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::time::{Duration, Instant};

const SEC: Duration = Duration::from_secs(2);

fn spawn_with(time_scale: f64, watchdog_ms: u64) -> SimControllerHandle {
    let params = BaseSimParams { time_scale, seed: 11, ..Default::default() };
    SimWheelController::spawn(params, GroundTruth::default(), SimControllerOptions { watchdog_ms })
        .unwrap()
}

fn open(sim: &SimControllerHandle) -> SerialWheelController {
    let cfg =
        SerialConfig { port: sim.path().into(), heartbeat_interval_ms: 50, ..Default::default() };
    assert!(cfg.validate("wheel").is_empty());
    SerialWheelController::open(&cfg).unwrap()
}

fn sim(time_scale: f64) -> (SimControllerHandle, SerialWheelController) {
    let s = spawn_with(time_scale, 500);
    let d = open(&s);
    (s, d)
}

#[test]
fn translate_and_rotate_report_odometry_and_move_the_truth() {
    let (sim, mut wheel) = sim(0.01);
    let odo = wheel.execute(Move::Translate { mm: 500.0 }, SEC).unwrap();
    assert!((odo.dz_mm - 500.0).abs() < 3.0 && odo.dy_mm == 0.0, "{odo:?}");
    let t = sim.truth().get();
    assert!((t.z_mm - 500.0).abs() < 60.0 && t.y_mm.abs() < 40.0, "{t:?}");
    let odo = wheel.execute(Move::Rotate { rad: -0.5 }, SEC).unwrap();
    assert!((odo.dtheta_rad + 0.5).abs() < 0.01 && odo.stamp.0 > 0, "{odo:?}");
    assert!((sim.truth().get().theta_rad - t.theta_rad + 0.5).abs() < 0.05);
    let total = wheel.cumulative_odometry().unwrap();
    assert!(
        (total.dz_mm - 500.0).abs() < 3.0 && (total.dtheta_rad + 0.5).abs() < 0.01,
        "{total:?}"
    );
    wheel.set_laser(true).unwrap();
    assert!(sim.laser_on());
    conformance::wheel_controller(&mut wheel, 400.0, 0.3, 0.05, SEC).unwrap();
    assert_eq!(wheel.bad_lines(), 0);
}

#[test]
fn heartbeats_keep_a_long_move_alive() {
    // 2000 mm at 400 mm/s × 0.2 = 1 s of real time, watchdog 300 ms, heartbeat 50 ms: the move
    // outlives three watchdog periods, with 250 ms of slack for a loaded machine.
    let sim = spawn_with(0.2, 300);
    let mut wheel = open(&sim);
    let odo = wheel.execute(Move::Translate { mm: 2000.0 }, 3 * SEC).unwrap();
    assert!((odo.dz_mm - 2000.0).abs() < 3.0, "{odo:?}");
}

#[test]
fn move_while_moving_is_busy_and_stop_aborts() {
    let (sim, mut wheel) = sim(1.0);
    let e = wheel.execute(Move::Translate { mm: 2000.0 }, Duration::from_millis(150)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Timeout, "{e}");
    let e = wheel.execute(Move::Rotate { rad: 0.2 }, SEC).unwrap_err();
    assert!(matches!(e, WheelError::Busy { .. }), "{e}");
    assert_eq!(wheel.status().unwrap().state, WheelState::Moving);
    wheel.stop().unwrap();
    assert_eq!(wheel.status().unwrap().state, WheelState::Idle);
    let z = sim.truth().get().z_mm;
    assert!(z > 20.0 && z < 300.0, "stopped after {z} mm");
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(sim.truth().get().z_mm, z, "the base kept moving");
    // The aborted move's late DN was skipped, not taken for this move's.
    let odo = wheel.execute(Move::Rotate { rad: 0.1 }, SEC).unwrap();
    assert!((odo.dtheta_rad - 0.1).abs() < 0.01 && odo.dz_mm == 0.0, "{odo:?}");
    assert_eq!(wheel.bad_lines(), 0);
}

/// The host side by hand, for what the driver never does on its own.
struct Raw {
    port: Box<dyn serialport::SerialPort>,
    lines: LineAssembler,
    queue: VecDeque<Reply>,
}

impl Raw {
    fn open(path: &str) -> Raw {
        let port =
            serialport::new(path, 115_200).timeout(Duration::from_millis(20)).open().unwrap();
        Raw { port, lines: LineAssembler::new(), queue: VecDeque::new() }
    }
    fn send(&mut self, seq: u32, cmd: Command) {
        self.port.write_all(encode_command(seq, &cmd).as_bytes()).unwrap();
    }
    fn recv(&mut self) -> Reply {
        let end = Instant::now() + SEC;
        let mut buf = [0u8; 128];
        while self.queue.is_empty() {
            assert!(Instant::now() < end, "no reply");
            if let Ok(n) = self.port.read(&mut buf) {
                let mut out = Vec::new();
                self.lines.push(&buf[..n], &mut out);
                self.queue.extend(out.into_iter().map(|l| parse_reply(&l.unwrap()).unwrap()));
            }
        }
        self.queue.pop_front().unwrap()
    }
}

#[test]
fn stop_ends_the_move_with_partial_odometry_then_ok() {
    let sim = spawn_with(1.0, 500);
    let mut raw = Raw::open(sim.path());
    raw.send(10, Command::Translate { mm: 2000.0 });
    assert_eq!(raw.recv(), Reply { seq: 10, body: ReplyBody::Accepted });
    std::thread::sleep(Duration::from_millis(100));
    raw.send(11, Command::Stop);
    let Reply { seq: 10, body: ReplyBody::Done(o) } = raw.recv() else { panic!("no DN") };
    assert!(o.z_mm > 20.0 && o.z_mm < 200.0, "{o:?}");
    assert_eq!(raw.recv(), Reply { seq: 11, body: ReplyBody::Ok });
    // Out of sequence: refused, then the next command resynchronises.
    raw.send(40, Command::Heartbeat);
    assert!(
        matches!(raw.recv(), Reply { seq: 40, body: ReplyBody::Error { code, .. } } if code == "SEQ")
    );
    raw.send(77, Command::Heartbeat);
    assert_eq!(raw.recv(), Reply { seq: 77, body: ReplyBody::Ok });
}

#[test]
fn watchdog_stops_the_base_when_the_host_goes_quiet() {
    let sim = spawn_with(1.0, 100);
    let mut raw = Raw::open(sim.path());
    raw.send(1, Command::Translate { mm: 2000.0 });
    assert_eq!(raw.recv().body, ReplyBody::Accepted);
    std::thread::sleep(Duration::from_millis(250));
    assert!(
        matches!(raw.recv(), Reply { seq: 1, body: ReplyBody::Error { code, .. } } if code == "WATCHDOG")
    );
    let z = sim.truth().get().z_mm;
    assert!(z > 10.0 && z < 200.0, "moved {z} mm");
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(sim.truth().get().z_mm, z, "the base kept moving");
    raw.send(2, Command::Status);
    assert!(matches!(raw.recv().body, ReplyBody::Status { state: StateWord::Watchdog, .. }));
    // SS does not clear it; the real driver sees it too, and any other command clears it.
    drop(raw);
    let mut wheel = open(&sim);
    assert_eq!(wheel.status().unwrap().state, WheelState::WatchdogStopped);
    wheel.heartbeat().unwrap();
    assert_eq!(wheel.status().unwrap().state, WheelState::Idle);
}

#[test]
fn garbage_lines_are_survived() {
    let (sim, mut wheel) = sim(0.05);
    sim.send_raw(b"hello\r\n$1,XX*00\r\n\xff\xfe\r\n");
    let mut long = b"$".to_vec();
    long.extend([b'7'; 300]);
    sim.send_raw(&long);
    sim.send_raw(b"\r\n$999999,AC*00\r\n");
    sim.corrupt_next(ReplyFilter::Ok);
    let odo = wheel.execute(Move::Translate { mm: 500.0 }, SEC).unwrap();
    assert!((odo.dz_mm - 500.0).abs() < 3.0);
    assert!(wheel.bad_lines() >= 4, "{}", wheel.bad_lines());
    wheel.heartbeat().unwrap();
}

#[test]
fn a_lost_ac_is_recovered_by_status_and_the_move_is_not_sent_twice() {
    // 200 mm take 0.5 s: the controller is still moving when the driver asks SS.
    let (sim, mut wheel) = sim(1.0);
    sim.drop_next(ReplyFilter::Accepted);
    let odo = wheel.execute(Move::Translate { mm: 200.0 }, SEC).unwrap();
    assert!((odo.dz_mm - 200.0).abs() < 3.0, "{odo:?}");
    sim.corrupt_next(ReplyFilter::Accepted);
    let odo = wheel.execute(Move::Translate { mm: 200.0 }, SEC).unwrap();
    assert!((odo.dz_mm - 200.0).abs() < 3.0, "{odo:?}");
    let z = sim.truth().get().z_mm;
    assert!((z - 400.0).abs() < 40.0, "truth {z}: a move ran twice or not at all");
    assert_eq!(wheel.bad_lines(), 1);
}

#[test]
fn a_corrupt_dn_is_a_protocol_error() {
    let (sim, mut wheel) = sim(0.01);
    sim.corrupt_next(ReplyFilter::Done);
    let e = wheel.execute(Move::Translate { mm: 300.0 }, Duration::from_millis(300)).unwrap_err();
    assert!(matches!(e, WheelError::Protocol { .. }) && e.kind() == ErrorKind::BadData, "{e}");
    assert!(e.to_string().contains("checksum"), "{e}");
    wheel.execute(Move::Translate { mm: 300.0 }, SEC).unwrap();
}

#[test]
fn faults_and_ranges_are_rejected() {
    let (sim, mut wheel) = sim(0.01);
    let e = wheel.execute(Move::Translate { mm: 2500.0 }, SEC).unwrap_err();
    assert!(matches!(&e, WheelError::Rejected { code, .. } if code == "RANGE"), "{e}");
    let e = wheel.execute(Move::Rotate { rad: f64::NAN }, SEC).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Rejected);
    sim.set_fault(Some("bumper pressed"));
    let e = wheel.execute(Move::Rotate { rad: 0.2 }, SEC).unwrap_err();
    assert!(
        matches!(&e, WheelError::Rejected { code, message, .. } if code == "FAULT" && message == "bumper pressed")
    );
    let s = wheel.status().unwrap();
    assert_eq!((s.state, s.detail.as_str()), (WheelState::Fault, "bumper pressed"));
    sim.set_fault(None);
    wheel.execute(Move::Rotate { rad: 0.2 }, SEC).unwrap();
    assert_eq!(sim.truth().get().z_mm, 0.0);
}

#[test]
fn unplug_is_disconnected_and_a_new_host_resyncs() {
    let (sim, mut wheel) = sim(1.0);
    wheel.heartbeat().unwrap();
    drop(wheel);
    // A new driver starts from seq 1; the controller answers ER,SEQ and resynchronises.
    let mut wheel = open(&sim);
    wheel.heartbeat().unwrap();
    wheel.reconnect().unwrap();
    wheel.status().unwrap();
    let mover = std::thread::spawn(move || wheel.execute(Move::Translate { mm: 2000.0 }, SEC));
    std::thread::sleep(Duration::from_millis(100));
    sim.unplug();
    let e = mover.join().unwrap().unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Disconnected, "{e}");
    assert_eq!(e.port(), sim.path());
}

#[test]
fn a_missing_port_is_not_found_by_name() {
    let t = Instant::now();
    let cfg = SerialConfig { port: "/dev/ttyDOESNOTEXIST".into(), ..Default::default() };
    let e = SerialWheelController::open(&cfg).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::NotFound, "{e}");
    assert_eq!(e.port(), "/dev/ttyDOESNOTEXIST");
    assert!(e.to_string().contains("/dev/ttyDOESNOTEXIST"));
    assert!(t.elapsed() < Duration::from_millis(500));
}

#[test]
fn a_lost_dn_is_found_out_within_seconds_not_at_the_move_timeout() {
    let (sim, mut wheel) = sim(0.02);
    sim.drop_next(ReplyFilter::Done);
    let t = Instant::now();
    let e = wheel.execute(Move::Translate { mm: 300.0 }, Duration::from_secs(30)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::BadData, "{e}");
    assert!(e.to_string().contains("DN was lost"), "{e}");
    // The status is asked about once a second (every fifth heartbeat).
    assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    // The controller stands and takes the next move.
    let odo = wheel.execute(Move::Translate { mm: 300.0 }, SEC).unwrap();
    assert!((odo.dz_mm - 300.0).abs() < 5.0, "{odo:?}");
}
