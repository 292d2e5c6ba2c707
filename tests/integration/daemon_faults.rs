//! Faults on the simulated robot (issue 6): the daemon's loop, or the `dsloc` binary, on the
//! simulated cameras and the real serial driver talking to the simulated wheel controller over
//! a pty, with faults injected through the simulator's handles (`devices::SimRobot`) or by
//! signals. Every test has its own iceoryx2 prefix and fixed simulator seeds; they run one at a
//! time (see `one_at_a_time`).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::daemon::*;
use dsloc::daemon::{run_on, NoObserver};
use dsloc::devices;
use dsloc::ipc::{DaemonState, PoseSubscriber};
use dsloc::record::{RecordError, Recorded};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::serial::protocol::StateWord;
use dsloc_hal::sim::controller::ReplyFilter;
use dsloc_hal::sim::laser::CameraFault;
use std::os::unix::process::ExitStatusExt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread;
use std::time::{Duration, Instant};

const MS: Duration = Duration::from_millis(1);

/// A laser camera that times out for fewer attempts than the retries is absorbed; one that
/// times out on every attempt leaves its step to SIFT (laser U = 1, the failure names the
/// camera); a stereo pair that hangs past the capture timeout leaves its step to the laser, and
/// its late pair is not taken for a later step's. A sensor that missed a step rejoins one step
/// later (it needs a view of its own to match against).
///
/// The steps are those of the lab route with these seeds, where both sensors work on their own
/// at the faulted steps (1, 5, 10) and the ones after (on the route SIFT also fails by itself
/// at step 8, the laser at steps 2 and 3: not faults of this test).
#[test]
fn a_camera_timeout_is_retried_then_the_step_goes_on_with_the_other_sensor() {
    let _one = one_at_a_time();
    init_logs();
    let mut config = sim_config("camera", 0.1);
    config.daemon.capture_timeout_s = 1.0;
    let retries = config.daemon.capture_retries as usize;
    assert!(retries >= 1, "the test needs capture retries");
    let devices = devices::open(&config).unwrap();
    let sim = devices.sim.as_ref().unwrap();
    let (laser, stereo) = (sim.laser_faults.clone(), sim.stereo_faults.clone());
    let timeout = CameraFault::Timeout { after: 40 * MS };
    let hang = CameraFault::Hang(1600 * MS);
    // Injected while step n is published: they hit step n + 1's capture.
    let mut watch = Watch::new(sim.truth.clone()).on_step(|s| match s.report.step {
        0 => laser.fail_next(retries, timeout),
        4 => laser.fail_next(retries + 1, timeout),
        9 => stereo.fail_next(1, hang),
        _ => {}
    });
    let t = Instant::now();
    let outcome = run_on(&config, devices, &options(13, None), &mut watch)
        .unwrap_or_else(|e| panic!("{e}\n{}", watch.trace()));
    eprintln!("13 steps in {:.1} s, {} faults", t.elapsed().as_secs_f64(), outcome.faults);
    let summary = watch.summary();
    eprintln!("{summary}");
    assert_eq!(outcome.steps, 13, "{}", watch.trace());
    assert_eq!((laser.injected(), laser.pending()), (2 * retries as u64 + 1, 0));
    assert_eq!((stereo.injected(), stereo.pending()), (1, 0));

    // Step 1: `retries` timeouts, then a frame; nothing of it shows but the time.
    let s1 = watch.step(1);
    assert_eq!(s1.report.laser.valid, 1, "{summary}");
    assert!(s1.report.capture_ms >= 40.0 * retries as f64, "{}", s1.report.capture_ms);
    assert!(s1.accepted, "{summary}");

    // Step 5: every attempt timed out; SIFT localizes the step alone.
    let s5 = watch.step(5);
    let r = &s5.report;
    assert_eq!((r.laser.valid, r.laser.uncertainty), (0, 1.0), "{summary}");
    assert!(r.laser.failure().contains("sim:laser"), "{}", r.laser.failure());
    let why = s5.laser_failure.as_deref().unwrap();
    assert!(why.contains("no laser frame") && why.contains("no frame within 40 ms"), "{why}");
    assert!(r.capture_ms >= 40.0 * (retries + 1) as f64, "{}", r.capture_ms);
    assert!(r.vision.valid == 1 && r.vision.uncertainty < 1.0, "{summary}");
    assert!(s5.accepted, "step 5 was not localized by SIFT alone:\n{summary}");
    let (fused, sift) = (r.fused_motion().unwrap(), r.vision.motion().unwrap());
    assert!((fused.z_mm - sift.z_mm).abs() < 3.0, "{fused:?} vs SIFT {sift:?}");
    assert!(wrap_angle(fused.theta_rad - sift.theta_rad).abs() < 0.2f64.to_radians());
    // The robot went on; the laser rejoins once it has a profile to match again.
    let s6 = watch.step(6);
    assert!(s6.moved.is_some() && s6.accepted, "{summary}");
    assert!(s6.laser_failure.as_deref().is_some_and(|w| w.contains("no previous")), "{summary}");
    assert_eq!(watch.step(7).report.laser.valid, 1, "{summary}");

    // Step 10: the pair hung past the capture timeout; the step did not wait for it and went
    // on with the laser.
    let s10 = watch.step(10);
    let r = &s10.report;
    assert_eq!((r.vision.valid, r.vision.uncertainty), (0, 1.0), "{summary}");
    let why = s10.vision_failure.as_deref().unwrap();
    assert!(why.contains("sim:stereo") && why.contains("capture timeout"), "{why}");
    assert!(r.capture_ms >= 950.0 && r.capture_ms < 1500.0, "{}", r.capture_ms);
    assert!(r.laser.valid == 1 && s10.accepted, "{summary}");
    let s11 = watch.step(11);
    assert!(s11.moved.is_some() && s11.accepted, "{summary}");
    assert!(s11.vision_failure.as_deref().is_some_and(|w| w.contains("no previous")), "{summary}");
    // The late pair (seen from step 10's place) was skipped: step 12 matches a fresh one
    // against step 11's and agrees with the laser.
    let r = &watch.step(12).report;
    assert_eq!(r.vision.valid, 1, "{summary}");
    let (sift, icp) = (r.vision.motion().unwrap(), r.laser.motion().unwrap());
    assert!((sift.z_mm - icp.z_mm).abs() < 5.0, "SIFT {sift:?} vs TrICP {icp:?}");
    assert!(wrap_angle(sift.theta_rad - icp.theta_rad).abs() < 0.3f64.to_radians());
    assert!(outcome.faults >= 2, "{}", outcome.faults);
    watch.assert_motion_only_in_move();
}

/// A camera that refuses permission is not retried (retrying cannot help, unlike a timeout):
/// one attempt, the step goes on with the other sensor, and the status says which device
/// failed and that someone must act.
#[test]
fn a_camera_without_permission_is_not_retried_and_the_status_names_it() {
    let _one = one_at_a_time();
    init_logs();
    let config = sim_config("camera-denied", 0.1);
    assert!(config.daemon.capture_retries >= 1, "the test needs capture retries");
    let devices = devices::open(&config).unwrap();
    let laser = devices.sim.as_ref().unwrap().laser_faults.clone();
    let mut watch = Watch::new(devices.sim.as_ref().unwrap().truth.clone()).on_step(|s| {
        if s.report.step == 0 {
            laser.fail_next(1, CameraFault::PermissionDenied);
        }
    });
    let outcome = run_on(&config, devices, &options(3, None), &mut watch)
        .unwrap_or_else(|e| panic!("{e}\n{}", watch.trace()));
    assert_eq!(outcome.steps, 3, "{}", watch.trace());
    // One attempt: the fault was met once and no retry followed (a retry would have found
    // the camera working and given step 1 a laser estimate).
    assert_eq!((laser.injected(), laser.pending()), (1, 0));
    let s1 = watch.step(1);
    assert_eq!((s1.report.laser.valid, s1.report.laser.uncertainty), (0, 1.0));
    let why = s1.laser_failure.as_deref().unwrap();
    assert!(why.contains("sim:laser") && why.contains("permission denied"), "{why}");
    assert!(s1.accepted, "SIFT alone localizes step 1:\n{}", watch.summary());
    let note = watch.statuses.iter().find(|s| s.detail.contains("permission denied"));
    let note = note.unwrap_or_else(|| panic!("no status names the camera:\n{}", watch.trace()));
    assert!(note.detail.starts_with("not retried: camera sim:laser"), "{}", note.detail);
    assert!(outcome.faults >= 1, "{}", outcome.faults);
}

/// When the wheel controller is unplugged during a move, the daemon reports the fault, tries
/// to reconnect with a growing backoff, commands nothing meanwhile (the controller's watchdog
/// stops the orphaned move and the base then stands), and after the replug reconnects,
/// re-localizes with the odometry the controller kept counting, and goes on.
#[test]
fn an_unplugged_wheel_controller_is_reconnected_with_backoff_and_the_base_stands_meanwhile() {
    let _one = one_at_a_time();
    init_logs();
    // Half real time: the first move (800 mm) takes 1 s, the watchdog cuts it at 0.5 s.
    let mut config = sim_config("wheel", 0.5);
    config.daemon.reconnect_initial_ms = 100;
    config.daemon.reconnect_max_ms = 400;
    let watchdog = Duration::from_millis(config.sim.controller.watchdog_ms);
    let devices = devices::open_with_stable_port(&config).unwrap();
    assert!(devices.wheel_name().contains("dsloc-sim-"), "{}", devices.wheel_name());
    let sim = devices.sim.as_ref().unwrap();
    let (controller, truth) = (sim.controller.clone(), sim.truth.clone());

    struct Away {
        unplugged: Instant,
        stood: dsloc_hal::Pose2,
        before_replug: dsloc_hal::Pose2,
        replugged: Instant,
    }
    let (started_tx, started_rx) = mpsc::channel::<()>();
    let injector = thread::spawn({
        let (controller, truth) = (controller.clone(), truth.clone());
        move || {
            started_rx.recv().unwrap();
            thread::sleep(150 * MS);
            let unplugged = Instant::now();
            controller.unplug();
            // The move goes on until the controller's watchdog ends it; then nothing moves.
            thread::sleep(watchdog + 300 * MS);
            let stood = truth.get();
            thread::sleep((unplugged + 1300 * MS).saturating_duration_since(Instant::now()));
            let before_replug = truth.get();
            controller.replug().unwrap();
            Away { unplugged, stood, before_replug, replugged: Instant::now() }
        }
    });
    let mut started = Some(started_tx);
    let mut watch = Watch::new(truth.clone()).on_status(|s| {
        if s.state == DaemonState::Move && s.step == 1 {
            if let Some(tx) = started.take() {
                tx.send(()).unwrap();
            }
        }
    });
    let t = Instant::now();
    let outcome = run_on(&config, devices, &options(5, None), &mut watch);
    let away = injector.join().unwrap();
    let outcome = outcome.unwrap_or_else(|e| panic!("{e}\n{}", watch.trace()));
    eprintln!("5 steps in {:.1} s, {} faults", t.elapsed().as_secs_f64(), outcome.faults);
    let trace = watch.trace();
    assert_eq!(outcome.steps, 5, "{trace}");

    // While unplugged: state fault only (no move commanded), retries with a growing backoff.
    let meanwhile: Vec<_> =
        watch.statuses.iter().filter(|s| s.at > away.unplugged && s.at < away.replugged).collect();
    assert!(meanwhile.iter().all(|s| s.state == DaemonState::Fault), "{trace}");
    assert!(meanwhile.first().is_some_and(|s| s.detail.contains("disconnected")), "{trace}");
    let delays: Vec<u64> = meanwhile
        .iter()
        .filter_map(|s| s.detail.strip_prefix("wheel controller away, retry in "))
        .map(|d| d.split(' ').next().unwrap().parse().unwrap())
        .collect();
    assert!(delays.len() >= 3, "{trace}");
    assert_eq!(delays[..3], [100, 200, 400], "{trace}");
    assert!(delays.iter().all(|&d| d <= 400), "{trace}");
    // The base stood still from the watchdog's stop until the replug, short of its goal.
    assert_eq!(away.stood, away.before_replug, "the base moved while unplugged");
    let move_start = watch.statuses.iter().find(|s| s.state == DaemonState::Move).unwrap();
    let cut = motion(&move_start.truth, &away.stood);
    assert!(cut.z_mm > 50.0 && cut.z_mm < 700.0, "{cut:?} ({})", move_start.detail);

    // After the replug: back to localizing (not moving) first, then on with the route.
    let after: Vec<_> = watch.statuses.iter().filter(|s| s.at > away.replugged).collect();
    let first = after.iter().find(|s| s.state != DaemonState::Fault).unwrap();
    assert_eq!(first.state, DaemonState::Capture, "{trace}");
    let steps_after: Vec<_> = watch.steps.iter().filter(|s| s.at > away.replugged).collect();
    assert!(steps_after.len() >= 2 && steps_after.iter().all(|s| s.accepted), "{trace}");
    // The move's odometry is what the controller counted, the watchdog's cut included.
    let (_, odo) = steps_after[0].moved.unwrap();
    assert!((odo.dz_mm - cut.z_mm).abs() < 30.0, "odometry {odo:?}, truth {cut:?}");
    assert!(after.iter().any(|s| s.state == DaemonState::Move), "{trace}");
    assert!(outcome.faults > delays.len() as u64, "{} faults: {trace}", outcome.faults);
    let last = watch.statuses.last().unwrap();
    assert_eq!((last.state, last.faults), (DaemonState::Stopped, outcome.faults));
}

/// Garbage lines, corrupt and fake replies from the controller, during moves and between
/// them: nothing crashes, the loop goes on, and the base moves only when commanded, by what
/// its odometry says.
#[test]
fn garbage_from_the_wheel_controller_is_survived_without_unintended_motion() {
    let _one = one_at_a_time();
    init_logs();
    let config = sim_config("garbage", 0.1);
    let devices = devices::open(&config).unwrap();
    let sim = devices.sim.as_ref().unwrap();
    let (controller, truth) = (sim.controller.clone(), sim.truth.clone());
    let wheel = devices.wheel.clone();
    let done = Arc::new(AtomicBool::new(false));
    let noise = thread::spawn({
        let (controller, done) = (controller.clone(), done.clone());
        move || {
            let mut long = b"$".to_vec();
            long.extend([b'7'; 300]);
            long.extend(b"\r\n");
            let garbage: [&[u8]; 6] = [
                b"hello\r\n",
                b"$1,XX*00\r\n",
                b"\xff\xfe\x00\x01\r\n",
                &long,
                b"$999999,AC*00\r\n",
                b"$3,DN,500.000,0.000,0.00000,12*00\r\n",
            ];
            let mut sent = 0u64;
            while !done.load(Ordering::SeqCst) {
                controller.send_raw(garbage[sent as usize % garbage.len()]);
                sent += 1;
                thread::sleep(60 * MS);
            }
            sent
        }
    });
    // Corrupt replies, one at a time (a burst of them beyond the driver's retries would be
    // a dead line, not noise): an AC (the driver asks SS and waits for the DN), a DN (the move
    // fails after its timeout; the odometry is read back), heartbeats' OKs (resent).
    let mut watch = Watch::new(truth.clone()).on_status(|s| match (s.state, s.step) {
        (DaemonState::Move, 1) => controller.corrupt_next(ReplyFilter::Accepted),
        (DaemonState::Move, 3) => controller.corrupt_next(ReplyFilter::Done),
        (DaemonState::Capture, 2 | 5 | 6) => controller.corrupt_next(ReplyFilter::Ok),
        _ => {}
    });
    let t = Instant::now();
    let outcome = run_on(&config, devices, &options(8, None), &mut watch);
    done.store(true, Ordering::SeqCst);
    let sent = noise.join().unwrap();
    let outcome = outcome.unwrap_or_else(|e| panic!("{e}\n{}", watch.trace()));
    eprintln!("8 steps in {:.1} s, {} faults", t.elapsed().as_secs_f64(), outcome.faults);
    let trace = watch.trace();
    assert_eq!(outcome.steps, 8, "{trace}");
    assert!(watch.steps.iter().all(|s| s.accepted), "{trace}");
    let bad = wheel.with(|w| w.bad_lines()).unwrap();
    assert!(sent >= 10 && bad >= sent / 2, "{bad} bad lines of {sent} sent");
    // The lost DN failed its move within a second (the driver asks SS), the base was stopped,
    // the odometry read back.
    assert!(
        watch
            .statuses
            .iter()
            .any(|s| s.state == DaemonState::Fault && s.detail.contains("DN was lost")),
        "{trace}"
    );
    watch.assert_motion_only_in_move();
    // The base was left standing: the controller idle, the truth still.
    let end = truth.get();
    thread::sleep(300 * MS);
    assert_eq!(truth.get(), end, "the base moves after the run");
    assert_eq!(controller.state(), Some(StateWord::Idle));
    // Every move's odometry is the true motion (to the slip): no move ran twice or unasked.
    for pair in watch.steps.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let truly = motion(&a.truth, &b.truth);
        match b.moved {
            None => assert_eq!(a.truth, b.truth, "moved before step {}", b.report.step),
            Some((mv, odo)) => {
                let dz = (odo.dz_mm - truly.z_mm).abs();
                let dth = wrap_angle(odo.dtheta_rad - truly.theta_rad).abs().to_degrees();
                assert!(
                    dz < 0.1 * odo.dz_mm.abs() + 10.0
                        && dth < 0.1 * odo.dtheta_rad.abs().to_degrees() + 2.0,
                    "step {}: {mv:?} odometry {odo:?}, truth {truly:?}",
                    b.report.step
                );
            }
        }
    }
}

/// A subscriber of `dsloc/pose` killed mid-run (SIGKILL, so it cleans nothing) does not stop
/// the daemon: it publishes every pose on, another subscriber gets them all, a new one
/// connects.
#[test]
fn a_crashed_pose_subscriber_does_not_stop_the_daemon() {
    let _one = one_at_a_time();
    init_logs();
    let config = sim_config("subcrash", 0.1);
    let prefix = config.daemon.ipc_prefix.clone();
    let poses = PoseSubscriber::create(Some(&prefix)).unwrap();
    let mut seqs = Vec::new();
    let drain = |seqs: &mut Vec<u64>| {
        while let Some(p) = poses.try_receive().unwrap() {
            seqs.push(p.sequence);
        }
    };
    let devices = devices::open(&config).unwrap();
    let daemon =
        thread::spawn(move || run_on(&config, devices, &options(14, None), &mut NoObserver));

    let mut crasher = Dsloc::spawn(&["echo", "pose", "--prefix", &prefix, "--timeout", "60"]);
    let end = Instant::now() + Duration::from_secs(40);
    while crasher.stdout_lines().len() < 2 {
        assert!(Instant::now() < end, "the subscriber got no poses\n{}", crasher.output());
        drain(&mut seqs);
        thread::sleep(5 * MS);
    }
    let killed = crasher.sigkill();
    assert_eq!(killed.signal(), Some(9), "{killed:?}");
    crasher.drain();
    drain(&mut seqs);
    let at_kill = seqs.len();
    // The daemon publishes on while the dead subscriber's port is still connected (until a
    // new node cleans it up: iceoryx2 removes dead nodes when one is created).
    let end = Instant::now() + Duration::from_secs(20);
    while seqs.len() < at_kill + 3 {
        assert!(Instant::now() < end, "no poses after the crash: {seqs:?}");
        drain(&mut seqs);
        thread::sleep(5 * MS);
    }
    let last_of_crasher: u64 = crasher
        .stdout_lines()
        .last()
        .and_then(|l| l.split_whitespace().nth(1).map(|s| s.parse().unwrap()))
        .unwrap();

    let mut late =
        Dsloc::spawn(&["echo", "pose", "--prefix", &prefix, "--count", "3", "--timeout", "40"]);
    let end = Instant::now() + Duration::from_secs(45);
    let exit = loop {
        drain(&mut seqs);
        if let Some(s) = late.wait_for(5 * MS) {
            break s;
        }
        assert!(Instant::now() < end, "the new subscriber never finished\n{}", late.output());
    };
    late.drain();
    assert!(exit.success(), "{}", late.output());
    let got: Vec<u64> = late
        .stdout_lines()
        .iter()
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(got.len() == 3 && got.iter().all(|&s| s > last_of_crasher), "{got:?}");

    let outcome = daemon.join().unwrap().unwrap();
    drain(&mut seqs);
    assert_eq!(outcome.steps, 14);
    // Every pose reached the subscriber that stayed, before and after the crash.
    assert_eq!(seqs, (0..outcome.poses).collect::<Vec<_>>());
    assert!(seqs.len() > at_kill + 5, "{} poses after the crash", seqs.len() - at_kill);
}

/// SIGTERM during a move: the move is stopped (the process does not wait for it to end), the
/// daemon goes to state stopped without a fault, exits 0 within a second or so, and its
/// recording is complete: every step it printed, nothing cut off.
#[test]
fn sigterm_during_a_move_stops_the_base_closes_the_recording_and_exits_0() {
    let _one = one_at_a_time();
    let prefix = prefix("sigterm");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.mcap");
    let mut status = StatusWatch::new(&prefix);
    // At 2.5 × real time the second move (≈ 380 mm) takes ≈ 2.4 s.
    let config = sim_toml();
    let speedup = speedup_for(2.5);
    let args = ["run", "--config", config.to_str().unwrap(), "--speedup", &speedup];
    let mut d = Dsloc::spawn(
        &[&args[..], &["--ipc-prefix", &prefix, "--record", rec.to_str().unwrap()]].concat(),
    );
    let mv = status.wait_for(
        Duration::from_secs(50),
        |s| s.daemon_state() == Some(DaemonState::Move) && s.step >= 2,
        || d.output(),
    );
    thread::sleep(200 * MS);
    let printed_before = step_lines(&d.stdout_lines());
    let t = Instant::now();
    d.sigterm();
    let exit = d
        .wait_for(Duration::from_secs(5))
        .unwrap_or_else(|| panic!("still running 5 s after SIGTERM\n{}", d.output()));
    let took = t.elapsed();
    d.drain();
    eprintln!("exited {took:?} after SIGTERM during {}", mv.detail());
    let out = d.stdout_lines();
    assert_eq!(exit.code(), Some(0), "{}", d.output());
    // Well before the move would have ended on its own.
    assert!(took < Duration::from_millis(1500), "{took:?}\n{}", d.output());
    assert!(out.iter().any(|l| l.contains("stopped by a signal")), "{}", d.output());
    // The move was stopped and acknowledged: straight from move to stopped, no fault.
    status.poll();
    let states = status.states();
    let i = states.iter().rposition(|s| *s == DaemonState::Move).unwrap();
    assert_eq!(states[i + 1..], [DaemonState::Stopped], "{states:?}");
    let stderr = d.stderr_text();
    assert!(!stderr.contains("ERROR") && !stderr.contains("stopping the base:"), "{stderr}");

    let steps = step_lines(&out);
    assert_eq!(steps.len(), printed_before.len(), "a step after the signal:\n{}", d.output());
    assert!(steps.len() >= 2, "{}", d.output());
    let (events, error) = read_recording(&rec);
    assert!(error.is_none(), "{error:?}");
    let recorded = recorded_steps(&events);
    assert_eq!(recorded.len(), steps.len());
    for (json, (n, _)) in recorded.iter().zip(&steps) {
        assert_eq!(json["step"].as_u64(), Some(*n));
    }
    let poses = recorded_poses(&events);
    assert_eq!(poses.len(), steps.len());
    let (z, y, th) = printed_pose(&steps.last().unwrap().1);
    let last = poses.last().unwrap();
    assert!((last.z_mm - z).abs() <= 0.51 && (last.y_mm - y).abs() <= 0.51, "{last:?} vs {z} {y}");
    assert!((last.theta_rad.to_degrees() - th).abs() <= 0.051);
    // The moves that ended are in it; the interrupted one has no odometry.
    let moves: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            Recorded::Odometry { step, mv, odometry } => Some((*step, *mv, *odometry)),
            _ => None,
        })
        .collect();
    assert_eq!(moves.len(), steps.len() - 1, "{moves:?}\n{}", d.output());
}

/// SIGKILL mid-run, then a restart on the same prefix: the new daemon removes what the dead
/// one left in shared memory and serves again (a subscriber that stayed gets its poses), and
/// the dead one's recording reads up to its last step, then says it is truncated.
#[test]
fn after_sigkill_a_restart_cleans_the_stale_shared_memory_and_serves_again() {
    let _one = one_at_a_time();
    let prefix = prefix("sigkill");
    let dir = tempfile::tempdir().unwrap();
    let (rec1, rec2) = (dir.path().join("killed.mcap"), dir.path().join("restarted.mcap"));
    let config = sim_toml();
    let config = config.to_str().unwrap();
    let mut status = StatusWatch::new(&prefix);
    let poses = PoseSubscriber::create(Some(&prefix)).unwrap();
    let mut seqs = Vec::new();
    let drain = |seqs: &mut Vec<u64>| {
        while let Some(p) = poses.try_receive().unwrap() {
            seqs.push(p.sequence);
        }
    };

    let run = ["run", "--config", config, "--ipc-prefix", &prefix];
    let (slow, fast) = (speedup_for(0.5), speedup_for(0.1));
    let mut first = Dsloc::spawn(
        &[&run[..], &["--speedup", &slow, "--record", rec1.to_str().unwrap()]].concat(),
    );
    let end = Instant::now() + Duration::from_secs(50);
    loop {
        drain(&mut seqs);
        let moving = status
            .poll()
            .iter()
            .any(|s| s.daemon_state() == Some(DaemonState::Move) && s.step >= 3);
        if moving {
            break;
        }
        assert!(Instant::now() < end, "no third move\n{}", first.output());
        thread::sleep(2 * MS);
    }
    thread::sleep(100 * MS);
    let killed = first.sigkill();
    assert_eq!(killed.signal(), Some(9), "{killed:?}");
    first.drain();
    drain(&mut seqs);
    let printed = step_lines(&first.stdout_lines());
    assert!(printed.len() >= 3, "{}", first.output());
    assert_eq!(seqs, (0..printed.len() as u64).collect::<Vec<_>>(), "{}", first.output());

    let mut second = Dsloc::spawn(
        &[&run[..], &["--speedup", &fast, "--max-steps", "3", "--record", rec2.to_str().unwrap()]]
            .concat(),
    );
    let end = Instant::now() + Duration::from_secs(50);
    let mut after = Vec::new();
    let exit = loop {
        drain(&mut after);
        // Received while the publisher lives: a dead publisher's unread samples are gone.
        status.poll();
        if let Some(s) = second.wait_for(5 * MS) {
            break s;
        }
        assert!(Instant::now() < end, "the restart did not finish\n{}", second.output());
    };
    second.drain();
    drain(&mut after);
    assert!(exit.success(), "{}", second.output());
    let stderr = second.stderr_text();
    let cleaned: usize = stderr
        .split("removed the shared memory of ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cleaning reported:\n{stderr}"));
    assert!(cleaned >= 1 && stderr.contains("dead iceoryx2 node(s)"), "{stderr}");
    // The subscriber that stayed through the crash gets the new daemon's poses.
    assert_eq!(after, [0, 1, 2], "{}", second.output());
    assert_eq!(step_lines(&second.stdout_lines()).len(), 3);
    status.poll();
    assert_eq!(status.states().last(), Some(&DaemonState::Stopped));

    // The killed run's recording: every step it printed, then the truncated end.
    let (events, error) = read_recording(&rec1);
    assert!(matches!(error, Some(RecordError::Truncated { .. })), "{error:?}");
    let recorded = recorded_steps(&events);
    assert_eq!(recorded.len(), printed.len());
    for (json, (n, _)) in recorded.iter().zip(&printed) {
        assert_eq!(json["step"].as_u64(), Some(*n));
    }
    assert_eq!(recorded_poses(&events).len(), printed.len());
    let (events, error) = read_recording(&rec2);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(recorded_steps(&events).len(), 3);
}

/// Both cameras fail on every attempt for longer than the re-localizations allow: the robot
/// stands (no motion from the first failure on), gives its goals up and says so; an operator's
/// new goal then re-anchors the pose on dead reckoning (its covariance grows) and the robot
/// goes on, localizing again.
#[test]
fn a_lost_localization_stands_until_a_new_goal_which_re_anchors() {
    let _one = one_at_a_time();
    init_logs();
    let mut config = sim_config("lost", 0.1);
    config.daemon.exit_when_done = false;
    config.daemon.capture_timeout_s = 1.0;
    let attempts = (config.daemon.capture_retries as usize + 1)
        * (config.daemon.localization_retries as usize + 1);
    let devices = devices::open(&config).unwrap();
    let sim = devices.sim.as_ref().unwrap();
    let (laser, stereo) = (sim.laser_faults.clone(), sim.stereo_faults.clone());
    let ipc = dsloc::ipc::Ipc::open(Some(&config.daemon.ipc_prefix)).unwrap();
    let goals = ipc.publisher::<dsloc::ipc::GoalRequest>().unwrap();
    let fault = CameraFault::Timeout { after: 5 * MS };
    let sent = std::cell::Cell::new(false);
    let opts = options(12, None);
    let shutdown = opts.shutdown.clone();
    let mut watch = Watch::new(sim.truth.clone())
        .on_step(|s| {
            if s.report.step == 2 {
                laser.fail_next(attempts, fault);
                stereo.fail_next(attempts, fault);
            }
        })
        .on_status(|s| {
            // The new goal reached, the daemon would wait for the next one: end the run.
            if s.state == DaemonState::Idle {
                shutdown.store(true, Ordering::SeqCst);
            }
            if s.state == DaemonState::Fault
                && s.detail.starts_with("localization lost")
                && !sent.get()
            {
                sent.set(true);
                let goal = dsloc_hal::Pose2::new(1200.0, 600.0, 0.0);
                goals.publish(dsloc::ipc::GoalRequest::go_to(1, &goal, false)).unwrap();
            }
        });
    let outcome = run_on(&config, devices, &opts, &mut watch)
        .unwrap_or_else(|e| panic!("{e}\n{}", watch.trace()));
    let summary = watch.summary();
    assert!(sent.get(), "never lost: {summary}");
    assert!(outcome.steps >= 10, "{summary}");
    // Steps 3 to 6 failed (both sensors without frames), then the goals were given up.
    for n in 3..=6 {
        let s = watch.step(n);
        assert!(
            !s.accepted && s.report.laser.valid == 0 && s.report.vision.valid == 0,
            "{summary}"
        );
    }
    // The base stood from the first failure until the new goal's first move.
    let (t3, t7) = (watch.step(3).truth, watch.step(7).truth);
    let still = t3.between(&t7);
    assert!(still.z_mm.hypot(still.y_mm) < 1.0 && still.theta_rad.abs() < 1e-3, "{still:?}");
    // Step 7 re-anchors (the views become the models), then the robot moves and localizes.
    assert!(watch.step(7).accepted && watch.step(7).moved.is_none(), "{summary}");
    let later: Vec<&SeenStep> = watch.steps.iter().filter(|s| s.report.step >= 8).collect();
    assert!(later.iter().all(|s| s.accepted && s.moved.is_some()), "{summary}");
    assert!(
        later.iter().any(|s| s.report.laser.valid == 1 && s.report.vision.valid == 1),
        "{summary}"
    );
    let (_, cov) = outcome.localizer.pose();
    let odometry_sigma = config.fusion.odometry.model.tz_mm.sigma;
    assert!(cov[(0, 0)] + cov[(1, 1)] > odometry_sigma.powi(2), "covariance {cov}");
    watch.assert_motion_only_in_move();
}
