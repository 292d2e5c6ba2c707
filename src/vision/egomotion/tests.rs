use super::*;
use crate::vision::rectify::RectifiedRig;
use crate::vision::track::move_point;
use crate::vision::Landmark;
use dsloc_hal::geometry::wrap_angle;
use rand::Rng;
use rand_distr::{Distribution, Normal};

fn rig() -> RectifiedRig {
    let calib = dsloc_hal::sim::default_rig().stereo;
    RectifiedRig {
        width: 640,
        height: 480,
        f: 500.0,
        cx_left: 320.0,
        cx_right: 320.0,
        cy: 240.0,
        baseline_mm: 120.0,
        robot_from_rectified: calib.left_mount.robot_from_camera(),
    }
}

/// A landmark seen at `p` (robot frame), its pixels disturbed by `sigma_px`.
fn observe(
    rig: &RectifiedRig,
    p: &Vector3<f64>,
    sigma_px: f64,
    rng: &mut impl Rng,
) -> Option<Landmark> {
    let [u, v, ur] = rig.project(p)?;
    let n = Normal::new(0.0, sigma_px).ok()?;
    let (u, v, vr, ur) =
        (u + n.sample(rng), v + n.sample(rng), v + n.sample(rng), ur + n.sample(rng));
    let inside = |x: f64, lim: u32| (0.0..f64::from(lim)).contains(&x);
    if !(inside(u, rig.width) && inside(ur, rig.width) && inside(v, rig.height)) {
        return None;
    }
    let position_mm = rig.triangulate(u, 0.5 * (v + vr), ur)?;
    Some(Landmark {
        left_px: [u, v],
        right_px: [ur, vr],
        position_mm,
        descriptor: [0.0; 128],
        size: 4.0,
    })
}

/// `n` scene points seen from both poses; then `outliers` wrong matches.
fn scene(
    motion: Pose2,
    n: usize,
    outliers: usize,
    seed: u64,
) -> (Vec<Landmark>, Vec<Landmark>, Vec<ViewMatch>) {
    let rig = rig();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (mut prev, mut cur, mut matches) = (Vec::new(), Vec::new(), Vec::new());
    while matches.len() < n {
        let p = Vector3::new(
            rng.random_range(800.0..4000.0),
            rng.random_range(-2500.0..2500.0),
            rng.random_range(0.0..2400.0),
        );
        let (Some(a), Some(b)) = (
            observe(&rig, &p, 0.2, &mut rng),
            observe(&rig, &move_point(&motion, &p), 0.2, &mut rng),
        ) else {
            continue;
        };
        matches.push(ViewMatch { previous: prev.len(), current: cur.len() });
        prev.push(a);
        cur.push(b);
    }
    for _ in 0..outliers {
        let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
        if i != j {
            matches.push(ViewMatch { previous: i, current: j });
        }
    }
    (prev, cur, matches)
}

fn errors(est: &SiftEstimate, truth: &Pose2) -> (f64, f64) {
    let d = truth.inverse().compose(&est.motion);
    (d.z_mm.hypot(d.y_mm), wrap_angle(d.theta_rad).abs().to_degrees())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn recovers_translations_and_rotations_through_outliers() {
    let params = EgomotionParams::default();
    let mut t_err = Vec::new();
    let mut r_err = Vec::new();
    for seed in 0..40 {
        let motion = match seed % 4 {
            0 => Pose2::new(300.0 + 12.0 * seed as f64, 0.0, 0.0),
            1 => Pose2::new(0.0, 0.0, (10.0 + seed as f64 * 0.7).to_radians()),
            2 => Pose2::new(0.0, 0.0, -(10.0 + seed as f64 * 0.7).to_radians()),
            _ => Pose2::new(650.0, 30.0, 0.03),
        };
        let (prev, cur, matches) = scene(motion, 60, 30, seed);
        let est = estimate_motion(&prev, &cur, &matches, &rig(), &params).unwrap();
        let (t, r) = errors(&est, &motion);
        t_err.push(t);
        r_err.push(r);
        assert!(est.inliers >= 55 && est.inliers <= 64, "seed {seed}: {} inliers", est.inliers);
        assert!(est.residual_px < 0.8, "seed {seed}: residual {}", est.residual_px);
    }
    let worst_t = t_err.iter().cloned().fold(0.0, f64::max);
    let t = median(t_err);
    println!("egomotion: translation median {t:.2} mm, worst {worst_t:.2} mm");
    assert!(t < 3.0 && worst_t < 15.0, "translation error median {t} / worst {worst_t}");
    let r = median(r_err);
    assert!(r < 0.05, "rotation error median {r}");
}

#[test]
fn the_same_input_gives_the_same_estimate() {
    let motion = Pose2::new(500.0, 0.0, 0.0);
    let (prev, cur, matches) = scene(motion, 40, 20, 3);
    let a = estimate_motion(&prev, &cur, &matches, &rig(), &EgomotionParams::default());
    let b = estimate_motion(&prev, &cur, &matches, &rig(), &EgomotionParams::default());
    assert_eq!(a, b);
}

#[test]
fn too_few_matches_and_no_consensus_are_typed() {
    let motion = Pose2::new(500.0, 0.0, 0.0);
    let (prev, cur, matches) = scene(motion, 30, 0, 4);
    let params = EgomotionParams::default();
    let one = estimate_motion(&prev, &cur, &matches[..1], &rig(), &params);
    assert_eq!(one, Err(EgomotionError::TooFewMatches { matched: 1 }));
    // Every match wrong: a cyclic shift of the correspondences.
    let wrong: Vec<ViewMatch> =
        (0..30).map(|i| ViewMatch { previous: i, current: (i + 7) % 30 }).collect();
    match estimate_motion(&prev, &cur, &wrong, &rig(), &params) {
        Err(EgomotionError::TooFewInliers { matched: 30, inliers, .. }) => assert!(inliers < 3),
        other => panic!("expected too few inliers, got {other:?}"),
    }
}

#[test]
fn copies_of_one_point_are_one_match_and_bunched_inliers_are_no_motion() {
    let motion = Pose2::new(300.0, 0.0, 0.0);
    let (prev, cur, matches) = scene(motion, 30, 0, 5);
    let params = EgomotionParams::default();
    // Four copies of one match (one keypoint per SIFT orientation) are one match.
    let copies = vec![matches[0]; 4];
    let one = estimate_motion(&prev, &cur, &copies, &rig(), &params);
    assert_eq!(one, Err(EgomotionError::TooFewMatches { matched: 1 }));
    // Landmarks all within a few centimetres: a position, not a rotation.
    let mut near_prev = Vec::new();
    let mut near_cur = Vec::new();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    while near_prev.len() < 6 {
        let p = Vector3::new(1500.0, rng.random_range(-20.0..20.0), rng.random_range(500.0..700.0));
        if let (Some(a), Some(b)) = (
            observe(&rig(), &p, 0.0, &mut rng),
            observe(&rig(), &move_point(&motion, &p), 0.0, &mut rng),
        ) {
            near_prev.push(a);
            near_cur.push(b);
        }
    }
    let all: Vec<ViewMatch> = (0..6).map(|i| ViewMatch { previous: i, current: i }).collect();
    let params = EgomotionParams { min_sample_spread_mm: 0.0, ..params };
    let est = estimate_motion(&near_prev, &near_cur, &all, &rig(), &params);
    assert!(est.is_ok(), "with no spread required: {est:?}");
    let params = EgomotionParams { min_sample_spread_mm: 100.0, ..params };
    match estimate_motion(&near_prev, &near_cur, &all, &rig(), &params) {
        Err(EgomotionError::Bunched { inliers: 6, spread_mm }) => assert!(spread_mm < 100.0),
        other => panic!("expected bunched matches, got {other:?}"),
    }
}
