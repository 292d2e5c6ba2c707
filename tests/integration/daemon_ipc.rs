//! The daemon's shared-memory services seen from other processes: the real `dsloc run` on the
//! simulated lab, and beside it subscribers in separate processes — the Python example (the
//! `iceoryx2` package in target/pyvenv, `make pyvenv`) and `dsloc echo` — and `dsloc goal`.
//! Every test has its own iceoryx2 prefix.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::pyvenv;
use crate::support::{dsloc_command, one_at_a_time, repo, Prefix};

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const STEPS: usize = 8;

#[allow(unsafe_code)]
fn send_signal(child: &Child, signal: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on our own child, which has not been waited for (its pid is not reused).
    let rc = unsafe { libc::kill(pid, signal) };
    assert_eq!(rc, 0, "kill({pid}, {signal}): {}", std::io::Error::last_os_error());
}

/// A child process whose stdout lines and stderr are collected as they come.
struct Proc {
    name: String,
    child: Option<Child>,
    lines: Receiver<String>,
    seen: Vec<String>,
    stdout_thread: Option<JoinHandle<()>>,
    stderr: Arc<Mutex<String>>,
    stderr_thread: Option<JoinHandle<()>>,
}

impl Proc {
    fn spawn(name: &str, mut cmd: Command) -> Proc {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        let (tx, lines) = mpsc::channel();
        let stdout = child.stdout.take().unwrap();
        let stdout_thread = std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let stderr = Arc::new(Mutex::new(String::new()));
        let mut pipe = child.stderr.take().unwrap();
        let sink = stderr.clone();
        let stderr_thread = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        Proc {
            name: name.to_string(),
            child: Some(child),
            lines,
            seen: Vec::new(),
            stdout_thread: Some(stdout_thread),
            stderr,
            stderr_thread: Some(stderr_thread),
        }
    }

    fn child(&self) -> &Child {
        self.child.as_ref().unwrap()
    }

    /// Wait until `done(lines so far)` holds; false at the timeout or when stdout closed first.
    fn wait_for(&mut self, timeout: Duration, done: impl Fn(&[String]) -> bool) -> bool {
        let end = Instant::now() + timeout;
        loop {
            if done(&self.seen) {
                return true;
            }
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            match self.lines.recv_timeout(left.min(Duration::from_millis(50))) {
                Ok(line) => self.seen.push(line),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return done(&self.seen),
            }
        }
    }

    /// What it wrote so far (for failure messages).
    fn report(&self) -> String {
        format!(
            "--- {} stdout:\n{}\n--- {} stderr:\n{}",
            self.name,
            self.seen.join("\n"),
            self.name,
            self.stderr.lock().unwrap()
        )
    }

    /// Wait for the exit (killing it after `timeout`, which fails the test); its exit status
    /// and every stdout line.
    fn finish(&mut self, timeout: Duration) -> (ExitStatus, Vec<String>) {
        let end = Instant::now() + timeout;
        let status = loop {
            if let Some(status) = self.child.as_mut().unwrap().try_wait().unwrap() {
                break status;
            }
            if Instant::now() >= end {
                let _ = self.child.as_mut().unwrap().kill();
                let _ = self.child.as_mut().unwrap().wait();
                self.drain();
                panic!("{} did not end within {timeout:?}\n{}", self.name, self.report());
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        self.drain();
        (status, self.seen.clone())
    }

    fn drain(&mut self) {
        for t in [self.stdout_thread.take(), self.stderr_thread.take()].into_iter().flatten() {
            let _ = t.join();
        }
        self.seen.extend(self.lines.try_iter());
    }

    /// SIGTERM, then `finish`.
    fn terminate(&mut self, timeout: Duration) -> (ExitStatus, Vec<String>) {
        if self.child.as_mut().unwrap().try_wait().unwrap().is_none() {
            send_signal(self.child(), libc::SIGTERM);
        }
        self.finish(timeout)
    }
}

impl Drop for Proc {
    /// A failed test leaves no process behind.
    fn drop(&mut self) {
        if let Some(child) = self.child.as_mut() {
            if matches!(child.try_wait(), Ok(None)) {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
    }
}

/// `dsloc run` on the simulated lab (config/sim.toml unless `config`) under `prefix`.
fn daemon(prefix: &str, config: Option<&Path>, max_steps: Option<usize>) -> Proc {
    let config = config.map(Path::to_path_buf).unwrap_or_else(|| repo().join("config/sim.toml"));
    let mut cmd = dsloc_command();
    cmd.arg("run").arg("--config").arg(&config);
    cmd.args(["--speedup", "20", "--ipc-prefix", prefix]);
    if let Some(n) = max_steps {
        cmd.args(["--max-steps", &n.to_string()]);
    }
    cmd.env("DSLOC_LOG", "info").env("NO_COLOR", "1");
    Proc::spawn("dsloc run", cmd)
}

fn echo(what: &str, prefix: &str, extra: &[&str]) -> Proc {
    let mut cmd = dsloc_command();
    cmd.args(["echo", what, "--prefix", prefix]).args(extra);
    Proc::spawn(&format!("dsloc echo {what}"), cmd)
}

/// The interpreter of `make pyvenv`, with the iceoryx2 package of the crate's version.
fn pyvenv_python() -> PathBuf {
    let python = pyvenv::python("iceoryx2", "the iceoryx2 Python package");
    let check = Command::new(&python)
        .args(["-c", "import importlib.metadata as m; print(m.version('iceoryx2'))"])
        .output()
        .unwrap();
    let version = String::from_utf8_lossy(&check.stdout).trim().to_string();
    assert!(
        version.starts_with("0.10."),
        "target/pyvenv has iceoryx2 {version}, the crate is 0.10: run `make pyvenv`"
    );
    python
}

/// A daemon step line: (step, move label, Z mm, Y mm, θ°, laser cell, vision cell).
#[derive(Debug, Clone)]
struct DaemonStep {
    step: u64,
    label: String,
    z_mm: f64,
    y_mm: f64,
    theta_deg: f64,
    laser: String,
    vision: String,
}

fn daemon_steps(stdout: &[String]) -> Vec<DaemonStep> {
    stdout
        .iter()
        .filter_map(|line| {
            let cells: Vec<&str> = line.split('|').collect();
            let step = cells.first()?.trim().parse().ok()?;
            let pose: Vec<f64> =
                cells.get(2)?.split_whitespace().map(|v| v.parse().unwrap()).collect();
            Some(DaemonStep {
                step,
                label: cells[1].trim().to_string(),
                z_mm: pose[0],
                y_mm: pose[1],
                theta_deg: pose[2],
                laser: cells.get(3)?.trim().to_string(),
                vision: cells.get(4)?.trim().to_string(),
            })
        })
        .collect()
}

/// `key value key value ...` → map (the pose lines of `dsloc echo pose` and the Python example).
fn fields(line: &str) -> HashMap<String, String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    words.chunks(2).filter(|c| c.len() == 2).map(|c| (c[0].into(), c[1].into())).collect()
}

fn num(f: &HashMap<String, String>, key: &str, line: &str) -> f64 {
    let v: f64 = f.get(key).unwrap_or_else(|| panic!("no {key} in {line:?}")).parse().unwrap();
    assert!(v.is_finite(), "{key} not finite in {line:?}");
    v
}

/// Check the pose lines of one subscriber: ≥ 5, consecutive sequence numbers, version 2,
/// marked simulated, frame map, finite, and the daemon's own printout of the same step (mm / 0.1° there).
fn check_poses(who: &str, lines: &[String], steps: &[DaemonStep]) {
    assert!(lines.len() >= 5, "{who}: {} poses\n{}", lines.len(), lines.join("\n"));
    let mut last: Option<u64> = None;
    for line in lines {
        let f = fields(line);
        let seq: u64 = f.get("seq").unwrap_or_else(|| panic!("{who}: {line}")).parse().unwrap();
        if let Some(prev) = last {
            assert_eq!(seq, prev + 1, "{who}: sequence numbers not consecutive: {line}");
        }
        last = Some(seq);
        assert_eq!(f.get("version").map(String::as_str), Some("2"), "{who}: {line}");
        assert_eq!(f.get("source").map(String::as_str), Some("sim"), "{who}: {line}");
        let flags: u32 = f["flags"].parse().unwrap();
        assert_eq!(flags & dsloc::ipc::SIMULATED, dsloc::ipc::SIMULATED, "{who}: {line}");
        assert_eq!(f.get("frame").map(String::as_str), Some("map"), "{who}: {line}");
        let (x, y, yaw) = (num(&f, "x", line), num(&f, "y", line), num(&f, "yaw", line));
        for key in ["sd_x", "sd_yaw", "stamp_ns"] {
            num(&f, key, line);
        }
        // The daemon publishes one pose per step: sequence = step.
        let d = steps.iter().find(|s| s.step == seq).unwrap_or_else(|| {
            panic!("{who}: pose {seq} but the daemon printed no step {seq}: {line}")
        });
        // x, y: 0.1 mm here, 1 mm there; yaw: 1e-5 rad here, 0.1° there.
        assert!((x * 1e3 - d.z_mm).abs() <= 0.56, "{who}: x {x} m vs Z {} mm: {line}", d.z_mm);
        assert!((y * 1e3 - d.y_mm).abs() <= 0.56, "{who}: y {y} m vs Y {} mm: {line}", d.y_mm);
        let dth = (yaw.to_degrees() - d.theta_deg + 180.0).rem_euclid(360.0) - 180.0;
        assert!(dth.abs() <= 0.051, "{who}: yaw {yaw} rad vs θ {}°: {line}", d.theta_deg);
    }
}

#[test]
fn python_and_rust_subscribers_in_other_processes_get_the_daemons_poses() {
    let _one = one_at_a_time();
    let python = pyvenv_python();
    let p = Prefix::new("dsloc_it_pose");
    let mut d = daemon(&p, None, Some(STEPS));
    // Right after the daemon starts, before its first pose (it opens the simulated devices
    // first): a subscriber that exists when a pose is published receives it.
    let mut py = {
        let mut cmd = Command::new(&python);
        cmd.env("PYTHONDONTWRITEBYTECODE", "1"); // no __pycache__ in examples/python
        cmd.arg(repo().join("examples/python/pose_subscriber.py"));
        cmd.args(["--prefix", &p, "--count", "5", "--timeout", "60"]);
        Proc::spawn("pose_subscriber.py", cmd)
    };
    let mut rust = echo("pose", &p, &["--count", "5", "--timeout", "60"]);

    let (status, out) = d.finish(Duration::from_secs(60));
    assert!(status.success(), "{}", d.report());
    let steps = daemon_steps(&out);
    assert_eq!(steps.len(), STEPS, "{}", d.report());
    assert!(out.iter().any(|l| l.contains(&format!("{STEPS} poses published"))), "{}", d.report());

    let (py_status, py_lines) = py.finish(Duration::from_secs(60));
    assert!(py_status.success(), "{}", py.report());
    assert_eq!(py_lines.len(), 5, "{}", py.report());
    check_poses("python", &py_lines, &steps);

    let (rust_status, rust_lines) = rust.finish(Duration::from_secs(60));
    assert!(rust_status.success(), "{}", rust.report());
    assert_eq!(rust_lines.len(), 5, "{}", rust.report());
    check_poses("dsloc echo pose", &rust_lines, &steps);

    // Both read the same samples: where their sequence numbers overlap, the same values.
    for a in &py_lines {
        let fa = fields(a);
        if let Some(b) = rust_lines.iter().find(|b| fields(b).get("seq") == fa.get("seq")) {
            let fb = fields(b);
            assert_eq!(fa.get("stamp_ns"), fb.get("stamp_ns"), "{a}\n{b}");
            for key in ["x", "y", "yaw", "sd_x", "sd_yaw"] {
                assert!((num(&fa, key, a) - num(&fb, key, b)).abs() < 1e-4, "{key}: {a}\n{b}");
            }
        }
    }
}

/// The sensor cell of a `dsloc echo step` line: `laser ...` up to the next `|`.
fn step_cell<'a>(line: &'a str, name: &str) -> &'a str {
    line.split(" | ")
        .find_map(|c| c.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no {name} cell in {line}"))
}

#[test]
fn echo_step_and_status_follow_the_loop() {
    let _one = one_at_a_time();
    let p = Prefix::new("dsloc_it_step");
    let mut d = daemon(&p, None, Some(STEPS));
    let mut step = echo("step", &p, &["--timeout", "60"]);
    let mut status = echo("status", &p, &["--timeout", "60"]);

    let (code, out) = d.finish(Duration::from_secs(60));
    assert!(code.success(), "{}", d.report());
    let steps = daemon_steps(&out);
    assert_eq!(steps.len(), STEPS, "{}", d.report());
    // The last status ("stopped") is sent as the daemon ends; let the echoes read it.
    assert!(
        status.wait_for(Duration::from_secs(10), |l| l
            .iter()
            .any(|l| l.starts_with("state stopped"))),
        "no stopped status\n{}",
        status.report()
    );
    assert!(
        step.wait_for(Duration::from_secs(10), |l| l
            .iter()
            .any(|l| l.starts_with(&format!("step {} ", STEPS - 1)))),
        "no report of the last step\n{}",
        step.report()
    );
    let (code, step_lines) = step.terminate(Duration::from_secs(10));
    assert!(code.success(), "{}", step.report());
    let (code, status_lines) = status.terminate(Duration::from_secs(10));
    assert!(code.success(), "{}", status.report());

    // Step reports: consecutive, each as the daemon printed it.
    assert!(step_lines.len() >= 5, "{}", step_lines.join("\n"));
    let mut prev: Option<u64> = None;
    for line in &step_lines {
        let f = fields(line);
        let n: u64 = f["step"].parse().unwrap();
        if let Some(p) = prev {
            assert_eq!(n, p + 1, "{line}");
        }
        prev = Some(n);
        assert!(line.ends_with(" version 2"), "{line}");
        assert_eq!(f["source"], "sim", "{line}");
        let d = steps.iter().find(|s| s.step == n).unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = words.iter().position(|w| *w == "move").unwrap();
        let (kind, value) = (words[at + 1], words.get(at + 2).copied().unwrap_or(""));
        match d.label.chars().next().unwrap() {
            's' => assert_eq!(kind, "none", "{line}"),
            'T' => {
                assert_eq!(kind, "translate", "{line}");
                let mm: f64 = d.label[1..].parse().unwrap();
                assert!((value.parse::<f64>().unwrap() * 1e3 - mm).abs() <= 0.51, "{line}");
            }
            'R' => {
                assert_eq!(kind, "rotate", "{line}");
                let deg: f64 = d.label[1..].parse().unwrap();
                assert!((value.parse::<f64>().unwrap().to_degrees() - deg).abs() <= 0.51, "{line}");
            }
            _ => assert_eq!(kind, "none", "{line} after {:?}", d.label),
        }
        for (name, printed) in [("laser", &d.laser), ("vision", &d.vision)] {
            let cell = step_cell(line, name);
            let c = fields(&format!("state {cell}"));
            let u = num(&c, "U", line);
            assert!((0.0..=1.0).contains(&u), "{line}");
            if n == 0 {
                continue; // no previous view: nothing to match
            }
            let cols: Vec<&str> = printed.split_whitespace().collect();
            if let (Some("ok"), Ok(tz)) =
                (c.get("state").map(String::as_str), cols[0].parse::<f64>())
            {
                // The daemon prints Tz mm (0.1), θ°, errors, support, U (0.01).
                let x = num(&c, "x", line);
                assert!((x * 1e3 - tz).abs() <= 0.06, "{name}: {line} vs {printed}");
                assert_eq!(c["support"], cols[4], "{name}: {line} vs {printed}");
                let pu: f64 = cols[5].parse().unwrap();
                assert!((u - pu).abs() <= 0.0051, "{name}: {line} vs {printed}");
            } else {
                assert!(cell.contains("failure"), "{name}: {line} vs {printed}");
            }
        }
        let m = line.split(" m(Θ) ").nth(1).unwrap();
        let masses: Vec<f64> = m.split_whitespace().take(2).map(|v| v.parse().unwrap()).collect();
        assert!(masses.iter().all(|v| (0.0..=1.0).contains(v)), "{line}");
        let t = fields(line.rsplit(" | ").next().unwrap());
        let (capture, localize, total) = (
            num(&t, "capture_ms", line),
            num(&t, "localize_ms", line),
            num(&t, "capture_to_publish_ms", line),
        );
        assert!(capture > 0.0 && localize >= 0.0 && total >= capture, "{line}");
    }
    assert_eq!(prev, Some(STEPS as u64 - 1));

    // Status: every state of the loop, then stopped as the last word.
    let states: Vec<&str> =
        status_lines.iter().map(|l| l.split_whitespace().nth(1).unwrap()).collect();
    for s in ["capture", "localize", "publish", "plan", "move"] {
        assert!(states.contains(&s), "no {s}: {states:?}");
    }
    assert_eq!(states.last(), Some(&"stopped"), "{}", status_lines.join("\n"));
    let last = fields(status_lines.last().unwrap());
    assert_eq!(last["poses"], STEPS.to_string(), "{}", status_lines.join("\n"));
    assert!(
        status_lines.iter().all(|l| l.contains(" version 2 ") && l.contains(" source sim ")),
        "{}",
        status_lines.join("\n")
    );
    let step_of: Vec<u64> =
        status_lines.iter().map(|l| fields(l)["step"].parse().unwrap()).collect();
    assert!(step_of.windows(2).all(|w| w[0] <= w[1]), "steps go back: {step_of:?}");
}

/// config/sim.toml with no route, waiting for goals, and the world by absolute path.
fn goal_config(dir: &Path) -> PathBuf {
    let src = repo().join("config/sim.toml");
    let mut config: toml::Table = toml::from_str(&std::fs::read_to_string(&src).unwrap()).unwrap();
    let table = |c: &toml::Table, key: &str| -> toml::Table {
        c.get(key).and_then(|v| v.as_table()).cloned().unwrap_or_default()
    };
    let mut daemon = table(&config, "daemon");
    daemon.insert("exit_when_done".into(), false.into());
    let mut route = toml::Table::new();
    route.insert("waypoints".into(), toml::Value::Array(Vec::new()));
    daemon.insert("route".into(), route.into());
    config.insert("daemon".into(), daemon.into());
    let mut sim = table(&config, "sim");
    let world = sim.get("world").and_then(|w| w.as_str()).unwrap_or("worlds/lab.toml");
    let world = repo().join("config").join(world);
    sim.insert("world".into(), world.display().to_string().into());
    config.insert("sim".into(), sim.into());
    let path = dir.join("goal.toml");
    std::fs::write(&path, toml::to_string(&config).unwrap()).unwrap();
    path
}

#[test]
fn a_goal_moves_the_robot_and_sigterm_stops_the_daemon() {
    let _one = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let config = goal_config(dir.path());
    let p = Prefix::new("dsloc_it_goal");

    // Nobody listens yet: the goal would be lost, so `dsloc goal` refuses.
    let out =
        dsloc_command().args(["goal", "--x", "0.6", "--y", "0", "--prefix", &p]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no process subscribes"), "{out:?}");

    let mut d = daemon(&p, Some(&config), None);
    let mut poses = echo("pose", &p, &["--timeout", "60"]);
    let mut status = echo("status", &p, &["--timeout", "60"]);
    let mut goals = echo("goal", &p, &["--timeout", "60"]);

    // The first view, then it stands: no route.
    assert!(
        d.wait_for(Duration::from_secs(30), |l| daemon_steps(l).iter().any(|s| s.step == 0)),
        "{}",
        d.report()
    );
    assert!(
        status.wait_for(Duration::from_secs(10), |l| l.iter().any(|l| l.starts_with("state idle"))),
        "{}",
        status.report()
    );
    let out = dsloc_command()
        .args(["goal", "--x", "0.6", "--y", "0", "--prefix", &p, "--sequence", "7"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{said}{}", String::from_utf8_lossy(&out.stderr));
    assert!(said.contains("goal 7: go to x 0.600 m, y 0.000 m: taken by the daemon"), "{said}");

    // It moves there, then stands again: idle after a move.
    let arrived = |l: &[String]| {
        let moved = l.iter().position(|s| s.starts_with("state move"));
        moved.is_some_and(|m| l[m..].iter().any(|s| s.starts_with("state idle")))
    };
    assert!(status.wait_for(Duration::from_secs(40), arrived), "{}", status.report());

    // SIGTERM: the base stops, the status says stopped, exit status 0.
    let (code, out) = d.terminate(Duration::from_secs(20));
    assert_eq!(code.code(), Some(0), "{}", d.report());
    assert!(out.iter().any(|l| l.contains("stopped by a signal")), "{}", d.report());
    let last = daemon_steps(&out).last().cloned().unwrap();
    assert!((last.z_mm - 600.0).abs() <= 150.0 && last.y_mm.abs() <= 150.0, "{last:?}");
    assert!(
        status.wait_for(Duration::from_secs(10), |l| l
            .last()
            .is_some_and(|s| s.starts_with("state stopped"))),
        "{}",
        status.report()
    );
    let (code, pose_lines) = poses.terminate(Duration::from_secs(10));
    assert!(code.success(), "{}", poses.report());
    let (code, _) = status.terminate(Duration::from_secs(10));
    assert!(code.success(), "{}", status.report());
    let (code, goal_lines) = goals.terminate(Duration::from_secs(10));
    assert!(code.success(), "{}", goals.report());

    // Seen by a subscriber: the robot went about 0.6 m forward.
    let end = fields(pose_lines.last().unwrap());
    let (x, y) = (num(&end, "x", "last pose"), num(&end, "y", "last pose"));
    assert!((x - 0.6).abs() <= 0.15 && y.abs() <= 0.15, "{}", pose_lines.join("\n"));
    assert!(pose_lines.len() >= 3, "{}", pose_lines.join("\n"));
    assert_eq!(goal_lines, ["goal 7 go_to x 0.6000 y 0.0000 version 2"]);
}
