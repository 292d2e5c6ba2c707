//! The camera model's inverse and checks, the mount's axes, and planar pose algebra.
#![allow(clippy::unwrap_used)]

use super::*;
use nalgebra::{Point3, Vector3};

fn cam() -> Intrinsics {
    Intrinsics {
        width: 640,
        height: 480,
        fx: 500.0,
        fy: 500.0,
        cx: 320.0,
        cy: 240.0,
        distortion: [-0.2, 0.05, 0.001, -0.001, 0.0],
    }
}

#[test]
fn unproject_inverts_project() {
    let k = cam();
    for &(x, y) in &[(0.1, -0.2), (-0.5, 0.3), (0.0, 0.0), (0.4, 0.4)] {
        let px = k.project(&Vector3::new(x, y, 1.0)).unwrap();
        let back = k.unproject(px.x, px.y).unwrap();
        assert!((back.x - x).abs() < 1e-9 && (back.y - y).abs() < 1e-9, "{x},{y} -> {back}");
    }
}

#[test]
fn strong_distortion_is_inverted_or_refused() {
    let mut k = cam();
    k.fx = 300.0;
    k.fy = 300.0;
    k.distortion = [-0.3, 0.1, 0.0, 0.0, 0.0];
    let back = k.unproject(0.0, 0.0).unwrap();
    let px = k.project(&Vector3::new(back.x, back.y, 1.0)).unwrap();
    assert!(px.x.abs() < 1e-3 && px.y.abs() < 1e-3, "{px}");
    k.distortion = [-0.4, 0.2, 0.0, 0.0, -0.05];
    assert_eq!(k.unproject(0.0, 0.0), None);
    assert!(k.problems("cam").iter().any(|(key, _)| key == "cam.distortion"));
    assert!(cam().problems("cam").is_empty());
    let huge = Intrinsics { width: u32::MAX, ..cam() };
    assert_eq!(huge.problems("cam")[0].0, "cam.width");
}

/// Found by tests/parse_config.rs: a focal length of 3e-163 px passes its own check and makes
/// the distortion fold over; the problem must name the focal length it comes from.
#[test]
fn a_fold_over_names_the_focal_lengths() {
    let tiny = Intrinsics { fx: 2.971888740844884e-163, ..cam() };
    let problems = tiny.problems("cam");
    let (key, reason) = &problems[0];
    assert_eq!(key, "cam.distortion");
    assert!(reason.contains("fx = 0.000") && reason.contains("fy = 500"), "{reason}");
}

#[test]
fn level_mount_maps_optical_axis_forward() {
    let m =
        Mount { position_mm: [100.0, 50.0, 300.0], yaw_deg: 0.0, pitch_deg: 0.0, roll_deg: 0.0 };
    let t = m.robot_from_camera();
    let ahead = t * Point3::new(0.0, 0.0, 1000.0);
    assert!((ahead - Point3::new(1100.0, 50.0, 300.0)).norm() < 1e-9);
    let right = t.rotation * Vector3::x();
    assert!((right - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    let down = t.rotation * Vector3::y();
    assert!((down - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
}

#[test]
fn pitch_tilts_down_and_yaw_turns_left() {
    let m = Mount { position_mm: [0.0; 3], yaw_deg: 0.0, pitch_deg: 30.0, roll_deg: 0.0 };
    let axis = m.rotation() * Vector3::z();
    assert!(axis.z < -0.49 && axis.x > 0.86);
    let m = Mount { position_mm: [0.0; 3], yaw_deg: 90.0, pitch_deg: 0.0, roll_deg: 0.0 };
    let axis = m.rotation() * Vector3::z();
    assert!((axis - Vector3::y()).norm() < 1e-12);
}

#[test]
fn pose_compose_inverse_between() {
    let a = Pose2::new(1000.0, -200.0, 0.7);
    let m = Pose2::new(450.0, 12.0, -0.3);
    let b = a.compose(&m);
    let back = a.between(&b);
    assert!((back.z_mm - m.z_mm).abs() < 1e-9);
    assert!((back.y_mm - m.y_mm).abs() < 1e-9);
    assert!((back.theta_rad - m.theta_rad).abs() < 1e-12);
    let id = a.compose(&a.inverse());
    assert!(id.z_mm.abs() < 1e-9 && id.y_mm.abs() < 1e-9 && id.theta_rad.abs() < 1e-12);
}

#[test]
fn wrap_angle_range() {
    assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    assert!((wrap_angle(-0.1) + 0.1).abs() < 1e-15);
}
