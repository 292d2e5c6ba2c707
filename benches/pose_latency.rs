//! Pose delivery over shared memory: a publisher sends `dsloc/pose` samples stamped with
//! CLOCK_MONOTONIC, a subscriber in a second process (this binary again) receives them and
//! measures the delay. The publisher also times its own `publish` call: the write and send the
//! delay includes, then the loan of the next sample, which comes after the subscriber could
//! have the pose. `cargo bench --bench pose_latency`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc::ipc::{Ipc, PoseStamped};
use dsloc_hal::{clock, Pose2};
use nalgebra::Matrix3;
use std::time::{Duration, Instant};

const SAMPLES: u64 = 20_000;
const ROLE: &str = "DSLOC_LATENCY_ROLE";

fn subscriber(prefix: &str) {
    let ipc = Ipc::open(Some(prefix)).unwrap();
    let sub = ipc.subscriber::<PoseStamped>().unwrap();
    println!("ready");
    let mut delays = Vec::with_capacity(SAMPLES as usize);
    let deadline = Instant::now() + Duration::from_secs(60);
    while (delays.len() as u64) < SAMPLES && Instant::now() < deadline {
        // Busy polling: what a latency-sensitive subscriber does (a waitset adds a wake-up).
        if let Some(p) = sub.try_receive().unwrap() {
            delays.push(clock::now().0.saturating_sub(p.stamp_ns) as f64 / 1e3);
        }
    }
    delays.sort_by(f64::total_cmp);
    let q = |x: f64| delays[((delays.len() - 1) as f64 * x).round() as usize];
    println!(
        "pose delivery µs over {} samples: median {:.2}, p90 {:.2}, p99 {:.2}, p99.9 {:.2}, max {:.2}",
        delays.len(),
        q(0.5),
        q(0.9),
        q(0.99),
        q(0.999),
        q(1.0)
    );
}

fn main() {
    let prefix = format!("dsloc_latency_{}_", std::process::id());
    if let Ok(p) = std::env::var(ROLE) {
        return subscriber(&p);
    }
    let ipc = Ipc::open(Some(&prefix)).unwrap();
    let publisher = ipc.publisher::<PoseStamped>().unwrap();
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .env(ROLE, &prefix)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    std::io::BufRead::read_line(&mut out, &mut line).unwrap();
    assert_eq!(line.trim(), "ready");
    std::thread::sleep(Duration::from_millis(200));
    // 2 kHz: far faster than the daemon's few poses a second, slow enough not to queue.
    let mut publish_us = Vec::with_capacity(SAMPLES as usize + 100);
    for seq in 0..SAMPLES + 100 {
        let pose = PoseStamped::new(
            seq,
            clock::now().0,
            &Pose2::new(1.0, 2.0, 0.1),
            &Matrix3::identity(),
            0,
        );
        publisher.publish(pose).unwrap();
        publish_us.push(clock::now().0.saturating_sub(pose.stamp_ns) as f64 / 1e3);
        std::thread::sleep(Duration::from_micros(500));
        if child.try_wait().unwrap().is_some() {
            break;
        }
    }
    let rest = std::io::read_to_string(out).unwrap();
    print!("{rest}");
    publish_us.sort_by(f64::total_cmp);
    let q = |x: f64| publish_us[((publish_us.len() - 1) as f64 * x).round() as usize];
    println!(
        "the publish call (send, then the next loan) µs: median {:.2}, p90 {:.2}, p99 {:.2}, p99.9 {:.2}, max {:.2}",
        q(0.5),
        q(0.9),
        q(0.99),
        q(0.999),
        q(1.0)
    );
    child.wait().unwrap();
}
