//! `dsloc/pose` across processes over real iceoryx2 shared memory: this process publishes,
//! `dsloc echo pose` in a child process receives and prints. Each run has its own prefix.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{dsloc_command, unique_prefix};
use dsloc::ipc::{PosePublisher, PoseStamped, IPC_VERSION};
use dsloc_hal::Pose2;
use nalgebra::Matrix3;
use std::process::Stdio;
use std::time::{Duration, Instant};

#[test]
fn poses_reach_a_subscriber_in_another_process() {
    let prefix = unique_prefix("dsloc_test");
    let mut child = dsloc_command()
        .args(["echo", "pose", "--prefix", &prefix, "--count", "3", "--timeout", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let publisher = PosePublisher::create(Some(&prefix)).unwrap();
    let cov = Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 9.0, 1e-4));
    let start = Instant::now();
    let mut seq = 0;
    // The subscriber connects some time after it starts: publish until it has had three.
    while child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(30), "the subscriber never finished");
        let pose = Pose2::new(500.0 + seq as f64, -20.0, 0.25);
        publisher.publish(PoseStamped::new(seq, 1_000 + seq, &pose, &cov, 0)).unwrap();
        seq += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    for line in lines {
        // x in metres (REP-103), y, yaw; covariance scaled from mm² to m².
        assert!(
            line.contains("frame map")
                && line.contains("y -0.0200")
                && line.contains("yaw 0.25000"),
            "{line}"
        );
        assert!(line.contains("sd_x 0.00200") && line.contains("sd_yaw 0.010000"), "{line}");
        let seq: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(line.contains(&format!("x {:.4}", (500.0 + seq as f64) * 1e-3)), "{line}");
        assert!(line.contains(&format!("stamp_ns {}", 1_000 + seq)), "{line}");
    }
}

#[test]
fn the_pose_type_is_fixed_and_versioned() {
    assert_eq!(std::mem::size_of::<PoseStamped>(), 136);
    let p = PoseStamped::new(7, 9, &Pose2::new(1234.0, -56.0, -0.5), &Matrix3::identity(), 1);
    assert_eq!((p.version, p.flags, p.frame()), (IPC_VERSION, PoseStamped::NOT_LOCALIZED, "map"));
    let back = p.pose();
    assert!((back.z_mm - 1234.0).abs() < 1e-9 && (back.y_mm + 56.0).abs() < 1e-9);
    assert!((p.covariance[0] - 1e-6).abs() < 1e-18 && (p.covariance[8] - 1.0).abs() < 1e-12);
}
