//! The daemon speaks systemd's notify protocol on a real NOTIFY_SOCKET datagram socket: READY
//! once the devices are open, STATUS on every state with the step and the pose, WATCHDOG while
//! the loop makes progress, STOPPING at the end.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{dsloc_command, one_at_a_time, repo, unique_prefix};
use std::os::unix::net::UnixDatagram;

use std::time::Duration;

#[test]
fn the_daemon_notifies_ready_status_watchdog_and_stopping() {
    let _one = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let socket_path = dir.path().join("notify.sock");
    let socket = UnixDatagram::bind(&socket_path).unwrap();
    socket.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let config = repo().join("config/sim.toml");
    let mut daemon = dsloc_command()
        .args(["run", "--config", config.to_str().unwrap(), "--max-steps", "3", "--speedup", "5"])
        .args(["--ipc-prefix", &unique_prefix("dsloc_notify")])
        .env("NOTIFY_SOCKET", &socket_path)
        // 0.2 s: the keeper thread pings every 0.1 s, several times over three steps.
        .env("WATCHDOG_USEC", "200000")
        .env_remove("WATCHDOG_PID")
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut messages = Vec::new();
    let mut buf = [0u8; 4096];
    while !messages.iter().any(|m: &String| m == "STOPPING=1") {
        match socket.recv(&mut buf) {
            Ok(n) => messages.push(String::from_utf8_lossy(&buf[..n]).into_owned()),
            Err(e) => panic!("no STOPPING=1 ({e}); got {messages:?}"),
        }
    }
    let status = daemon.wait().unwrap();
    // What came after STOPPING (the final status) is queued on the socket.
    socket.set_nonblocking(true).unwrap();
    while let Ok(n) = socket.recv(&mut buf) {
        messages.push(String::from_utf8_lossy(&buf[..n]).into_owned());
    }
    assert!(status.success(), "{status}");
    let position = |m: &str| messages.iter().position(|x| x == m);
    let ready = position("READY=1").expect("READY=1");
    let stopping = position("STOPPING=1").unwrap();
    assert!(ready < stopping);
    let statuses: Vec<&String> = messages.iter().filter(|m| m.starts_with("STATUS=")).collect();
    // Every state of a step is told, with the step and the pose.
    for state in ["capture", "localize", "publish", "plan", "move"] {
        assert!(
            statuses.iter().any(|s| s.starts_with(&format!("STATUS={state} step "))),
            "no {state} in {statuses:?}"
        );
    }
    assert!(statuses.iter().all(|s| s.contains(" m yaw ") && !s.contains('\n')), "{statuses:?}");
    // Three steps take some 0.5 s: the watchdog was fed meanwhile.
    assert!(messages.iter().filter(|m| *m == "WATCHDOG=1").count() >= 2, "{messages:?}");
    let last_status = statuses.last().unwrap();
    assert!(last_status.starts_with("STATUS=stopped"), "{last_status}");
}
