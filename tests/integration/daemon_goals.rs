//! Goals from another process are outside input: the real `dsloc run` on the simulated lab, and
//! in this process a raw iceoryx2 publisher on `dsloc/goal` (not `dsloc goal`, which checks its
//! own arguments) sending what a buggy or hostile process might. Each bad goal is refused with a
//! log line and a `dsloc/status` note, the robot stays where it is, and a good goal after them
//! is still taken.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, repo};

use crate::support::daemon::*;
use dsloc::ipc::{DaemonState, GoalRequest, Ipc, StatusReport, IPC_VERSION, SIMULATED};
use dsloc_hal::Pose2;
use std::path::Path;
use std::time::{Duration, Instant};

/// config/sim.toml on `prefix` with no route, waiting for goals.
fn idle_config(dir: &Path, prefix: &str) -> std::path::PathBuf {
    let mut c = sim_config("goals", 0.1);
    c.daemon.ipc_prefix = prefix.to_string();
    c.daemon.exit_when_done = false;
    c.daemon.route = Default::default();
    c.sim.world = repo().join("config/worlds/lab.toml");
    let path = dir.join("idle.toml");
    std::fs::write(&path, toml::to_string(&c).unwrap()).unwrap();
    path
}

fn go_to(sequence: u64, x_m: f64, y_m: f64) -> GoalRequest {
    GoalRequest { x_m, y_m, ..GoalRequest::go_to(sequence, &Pose2::default(), false) }
}

#[test]
fn goals_out_of_bounds_are_refused_across_processes() {
    let _serial = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("goals");
    let config = idle_config(dir.path(), &p);
    let mut status = StatusWatch::new(&p);
    let mut daemon = Dsloc::spawn(&["run", "--config", config.to_str().unwrap()]);
    let idle = |s: &StatusReport| s.daemon_state() == Some(DaemonState::Idle);
    status.wait_for(Duration::from_secs(60), idle, || daemon.output());

    let ipc = Ipc::open_without_signals(Some(&p)).unwrap();
    let goals = ipc.publisher::<GoalRequest>().unwrap();
    let bad = [
        (
            go_to(1, 1e308, 1e308),
            "goal 1 refused: 1.41e308 m away (daemon.max_goal_distance_m 50 m)",
        ),
        (go_to(2, 50.5, 0.0), "goal 2 refused: 50.5 m away (daemon.max_goal_distance_m 50 m)"),
        (GoalRequest { kind: 5, ..go_to(3, 1.0, 0.0) }, "goal 3 refused: unknown kind 5"),
        (go_to(4, f64::NAN, 0.0), "goal 4 refused: x, y or yaw is not a finite number"),
        (GoalRequest { use_yaw: 9, ..go_to(5, 1.0, 0.0) }, "goal 5 refused: use_yaw 9"),
        (
            GoalRequest { version: IPC_VERSION + 7, ..go_to(6, 1.0, 0.0) },
            "goal 6 refused: IPC version",
        ),
    ];
    for (g, _) in &bad {
        goals.publish(*g).unwrap();
    }
    // The notes, in the order sent.
    let wants: Vec<&str> = bad.iter().map(|(_, want)| *want).collect();
    let notes = |seen: &[(StatusReport, Instant)]| -> Vec<StatusReport> {
        seen.iter().map(|(s, _)| *s).filter(|s| s.detail().contains(" refused: ")).collect()
    };
    let end = Instant::now() + Duration::from_secs(20);
    while notes(&status.seen).len() < wants.len() && Instant::now() < end {
        status.poll();
        std::thread::sleep(Duration::from_millis(5));
    }
    let got = notes(&status.seen);
    assert_eq!(got.len(), wants.len(), "{}", daemon.output());
    for (note, want) in got.iter().zip(&wants) {
        assert!(note.detail().starts_with(want), "{:?} is not {want:?}", note.detail());
        // A note in the state the daemon is in, marked as a simulated run's.
        assert_eq!(note.daemon_state(), Some(DaemonState::Idle), "{}", note.detail());
        assert_eq!(note.flags & SIMULATED, SIMULATED);
        assert_eq!(note.has_goal, 0, "a refused goal was queued: {}", note.detail());
    }
    let log = daemon.stderr_text();
    assert!(log.contains("goal 1 refused: 1.41e308 m away"), "{log}");
    assert!(log.contains("goal 3 refused: unknown kind 5"), "{log}");

    // `dsloc goal` cannot know the robot's pose: the daemon's refusal is its error.
    let out = dsloc_command()
        .args(["goal", "--x", "80", "--y", "0", "--prefix", &p, "--sequence", "8"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(
        said.contains("goal 8: go to x 80.000 m, y 0.000 m: refused by the daemon: 80 m away"),
        "{said}"
    );

    // Nothing moved; a good goal after the bad ones is taken and driven to.
    assert!(!status.states().contains(&DaemonState::Move), "{:?}", status.states());
    goals.publish(go_to(7, 0.6, 0.0)).unwrap();
    let moving = |s: &StatusReport| s.daemon_state() == Some(DaemonState::Move);
    let m = status.wait_for(Duration::from_secs(30), moving, || daemon.output());
    assert_eq!(m.has_goal, 1);
    assert!((m.goal[0] - 0.6).abs() < 1e-9 && m.goal[1] == 0.0, "{:?}", m.goal);

    daemon.sigterm();
    let end = Instant::now() + Duration::from_secs(30);
    let code = daemon.wait_for(end - Instant::now()).expect("the daemon did not stop");
    assert_eq!(code.code(), Some(0), "{}", daemon.output());
    daemon.drain();
    assert!(daemon.stderr_text().contains("SIMULATED robot"), "{}", daemon.output());
    // Into a pipe, without NO_COLOR: plain text, no ANSI escapes.
    assert!(!daemon.output().contains('\u{1b}'), "{:?}", daemon.stderr_text());
}
