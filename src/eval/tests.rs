use super::*;
use dsloc_hal::Pose2;
use std::path::Path;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn line(points_m: &[f64]) -> Vec<Pose2> {
    points_m.iter().map(|&x| Pose2::new(x * 1000.0, 0.0, 0.0)).collect()
}

#[test]
fn stats_by_hand() {
    let s = error_stats(&[4.0, 1.0, 3.0, 2.0]);
    assert_eq!(s.count, 4);
    assert!(close(s.mean, 2.5) && close(s.median, 2.5));
    assert!(close(s.rmse, 7.5f64.sqrt()));
    // Position 0.9 · 3 = 2.7: 3 + 0.7 · (4 − 3).
    assert!(close(s.p90, 3.7));
    let odd = error_stats(&[5.0, 1.0, 2.0]);
    assert!(close(odd.median, 2.0) && close(odd.p90, 2.0 + 0.8 * 3.0));
    let none = error_stats(&[]);
    assert_eq!(none.count, 0);
    assert!(none.mean.is_nan() && none.p90.is_nan());
}

#[test]
fn translation_pairs_by_travel() {
    let r = line(&[0.0, 0.25, 0.5, 0.75, 1.0]);
    let pairs = select_pairs(&r, &PairSelection::default());
    assert_eq!(pairs, vec![(0, 2), (0, 3), (1, 3), (1, 4), (2, 4)]);
}

#[test]
fn rotation_pairs_by_turn() {
    let r: Vec<Pose2> =
        [0.0f64, 6.0, 18.0, 60.0].iter().map(|d| Pose2::new(0.0, 0.0, d.to_radians())).collect();
    assert_eq!(select_pairs(&r, &PairSelection::default()), vec![(0, 2), (1, 2)]);
}

#[test]
fn a_return_is_not_a_short_pair() {
    // Out 0.5 m and back: no displacement, but 1 m of travel.
    let r = line(&[0.0, 0.5, 0.0]);
    assert_eq!(select_pairs(&r, &PairSelection::default()), vec![(0, 1), (1, 2)]);
}

#[test]
fn rpe_by_hand_and_frame_free() {
    let reference = line(&[0.0, 0.5]);
    // The estimate moved 0.5 m ahead, 0.1 m left and turned 2°, from a different origin.
    let start = Pose2::new(3000.0, -1000.0, 1.0);
    let estimate = vec![start, start.compose(&Pose2::new(500.0, 100.0, 2f64.to_radians()))];
    let r = relative_pose_error(&reference, &estimate, &PairSelection::default());
    assert_eq!((r.pairs, r.translation_pairs, r.rotation_pairs), (1, 1, 0));
    assert!(close(r.translation_m.mean, 0.1), "{:?}", r.translation_m);
    assert!(close(r.rotation_deg.median, 2.0), "{:?}", r.rotation_deg);
    let same = relative_pose_error(&reference, &reference, &PairSelection::default());
    assert!(close(same.translation_m.rmse, 0.0) && close(same.rotation_deg.p90, 0.0));
}

#[test]
fn rpe_error_is_expressed_in_the_reference_step() {
    // Truth: 0.5 m ahead then a 90° turn left. Estimate: the same turn but 0.6 m ahead.
    // E = truth⁻¹ · est: with both ending at 90°, the 0.1 m surplus lies along the old Z,
    // which is −Y in the end frame: |E.t| = 0.1 m, rotation 0.
    let sel = PairSelection { max_rotation_deg: 90.0, ..PairSelection::default() };
    let turn = std::f64::consts::FRAC_PI_2;
    let reference = vec![Pose2::default(), Pose2::new(500.0, 0.0, turn)];
    let estimate = vec![Pose2::default(), Pose2::new(600.0, 0.0, turn)];
    let r = relative_pose_error(&reference, &estimate, &sel);
    assert!(close(r.translation_m.mean, 0.1) && close(r.rotation_deg.mean, 0.0));
    assert_eq!((r.translation_pairs, r.rotation_pairs), (1, 1));
}

#[test]
fn tum_round_trip_and_yaw() {
    let poses: Vec<StampedPose> =
        [(0.5, 1.0, -2.0, 0.3), (1.25, 0.0, 0.0, 3.1), (2.0, 0.0, 0.0, -3.1)]
            .iter()
            .map(|&(t, x, y, th)| StampedPose { t, pose: Pose2::new(x * 1000.0, y * 1000.0, th) })
            .collect();
    let text = format_tum(&poses);
    assert!(text.lines().nth(1).unwrap().starts_with("0.500000 1.000000 -2.000000 0 0 0 "));
    let back = parse_tum(&text, Path::new("t.tum")).unwrap();
    for (a, b) in poses.iter().zip(&back) {
        assert!(close(a.t, b.t) && (a.pose.z_mm - b.pose.z_mm).abs() < 1e-3);
        assert!((a.pose.theta_rad - b.pose.theta_rad).abs() < 1e-8, "{a:?} {b:?}");
    }
    // A 90° yaw, not normalised: (0, 0, 2, 2).
    let q = parse_tum("1 0 0 5 0 0 2 2\n", Path::new("t.tum")).unwrap();
    assert!(close(q[0].pose.theta_rad, std::f64::consts::FRAC_PI_2));
}

#[test]
fn tum_errors_name_the_line() {
    let p = Path::new("t.tum");
    let e = parse_tum("# h\n1 2 3\n", p).unwrap_err().to_string();
    assert_eq!(e, "t.tum:2: expected 8 fields (t x y z qx qy qz qw), found 3");
    let e = parse_tum("1 2 3 4 x 0 0 1\n", p).unwrap_err().to_string();
    assert_eq!(e, "t.tum:1: field 5: expected a number, found \"x\"");
    let e = parse_tum("1 2 3 4 0 0 0 0\n", p).unwrap_err().to_string();
    assert!(e.contains("zero quaternion"), "{e}");
    let e = read_tum(Path::new("/nonexistent/t.tum")).unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/t.tum: "), "{e}");
}

/// Found by tests/parse_tum.rs: a finite x in metres that is infinite in millimetres.
#[test]
fn a_position_beyond_f64_in_mm_is_refused_at_its_line() {
    let text = "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n2.0 5.2e305 0 0 0 0 0 1\n";
    let e = parse_tum(text, Path::new("t.tum")).unwrap_err();
    assert!(e.to_string().starts_with("t.tum:3: x 5.2e305 m or y 0e0 m is out of range"), "{e}");
}
