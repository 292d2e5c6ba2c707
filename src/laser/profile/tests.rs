use super::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn pt(z: f64, y: f64) -> ProfilePoint {
    ProfilePoint { z_mm: z, y_mm: y, column: 0, row: 0.0, quality: 20.0 }
}

/// Points every `step` mm along the polyline `corners`, with uniform noise ±`noise` mm.
fn polyline(corners: &[[f64; 2]], step: f64, noise: f64, rng: &mut Pcg64) -> Vec<ProfilePoint> {
    let mut out = Vec::new();
    for w in corners.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = (len / step).ceil() as usize;
        for i in 0..n {
            let t = i as f64 / n as f64;
            let (z, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            out.push(pt(
                z + rng.random_range(-noise..=noise),
                y + rng.random_range(-noise..=noise),
            ));
        }
    }
    out
}

#[test]
fn a_noisy_flat_wall_has_no_corner() {
    for seed in 0..20 {
        let mut rng = Pcg64::seed_from_u64(seed);
        let noise = 1.0 + seed as f64 * 0.2;
        let pts = polyline(&[[1200.0, -900.0], [1200.0, 900.0]], 4.0, noise, &mut rng);
        let prof = build_profile(pts, &ProfileParams::default());
        assert!(prof.corners.is_empty(), "seed {seed}: {:?}", prof.corners);
        assert!(!prof.segments.is_empty());
    }
}

#[test]
fn a_box_corner_is_one_corner_where_the_lines_meet() {
    for seed in 0..20 {
        let mut rng = Pcg64::seed_from_u64(seed);
        let apex = [900.0 + seed as f64 * 10.0, -50.0 + seed as f64 * 5.0];
        let c = [[apex[0] + 300.0, apex[1] - 300.0], apex, [apex[0] + 300.0, apex[1] + 300.0]];
        let pts = polyline(&c, 3.0, 1.5, &mut rng);
        let prof = build_profile(pts, &ProfileParams::default());
        assert_eq!(prof.corners.len(), 1, "seed {seed}: {:?}", prof.corners);
        let k = prof.corners[0];
        assert!((k.z_mm - apex[0]).hypot(k.y_mm - apex[1]) < 5.0, "{k:?} vs {apex:?}");
        assert!((k.angle_rad.to_degrees() - 90.0).abs() < 3.0);
    }
}

#[test]
fn shallow_bends_and_steps_are_not_corners() {
    let mut rng = Pcg64::seed_from_u64(1);
    // A 20° bend.
    let bend = polyline(&[[1000.0, -600.0], [1000.0, 0.0], [1200.0, 550.0]], 3.0, 1.0, &mut rng);
    assert!(build_profile(bend, &ProfileParams::default()).corners.is_empty());
    // Two parallel walls with a step of 60 mm in depth between them, no link.
    let mut step = polyline(&[[1000.0, -600.0], [1000.0, 0.0]], 3.0, 1.0, &mut rng);
    step.extend(polyline(&[[1060.0, 3.0], [1060.0, 600.0]], 3.0, 1.0, &mut rng));
    let prof = build_profile(step, &ProfileParams::default());
    assert!(prof.corners.is_empty(), "{:?}", prof.corners);
}

#[test]
fn gaps_break_and_outliers_go() {
    let mut rng = Pcg64::seed_from_u64(2);
    // An L, then (across a gap) a wall; plus an isolated stray point.
    let mut pts =
        polyline(&[[800.0, -500.0], [800.0, -100.0], [1100.0, -100.0]], 3.0, 1.0, &mut rng);
    pts.extend(polyline(&[[1400.0, 200.0], [1400.0, 700.0]], 3.0, 1.0, &mut rng));
    pts.push(pt(500.0, 60.0));
    let n = pts.len();
    let prof = build_profile(pts, &ProfileParams::default());
    assert_eq!(prof.points.len(), n - 1, "the stray point goes");
    assert_eq!(prof.corners.len(), 1, "{:?}", prof.corners);
    // Ordered by bearing, right to left.
    let bearings: Vec<f64> = prof.points.iter().map(|p| p.y_mm.atan2(p.z_mm)).collect();
    assert!(bearings.windows(2).all(|w| w[0] <= w[1]));
    for s in &prof.segments {
        assert!(s.first <= s.last && s.last < prof.points.len() && s.rms_mm < 2.0, "{s:?}");
    }
}

#[test]
fn degenerate_inputs_do_not_panic() {
    let p = ProfileParams::default();
    assert_eq!(build_profile(Vec::new(), &p), Profile::default());
    let one = build_profile(vec![pt(1000.0, 0.0)], &p);
    assert!(one.points.is_empty() && one.segments.is_empty());
    let same = build_profile(vec![pt(1000.0, 0.0); 30], &p);
    assert!(same.corners.is_empty());
    let nan = build_profile(vec![pt(f64::NAN, 0.0), pt(1.0, f64::INFINITY)], &p);
    assert!(nan.points.is_empty());
}

#[test]
fn params_validate() {
    assert!(ProfileParams::default().validate("laser.profile").is_empty());
    let bad = ProfileParams { split_mm: -1.0, min_segment_points: 1, ..Default::default() };
    let keys: Vec<String> = bad.validate("laser.profile").into_iter().map(|(k, _)| k).collect();
    assert_eq!(keys, ["laser.profile.split_mm", "laser.profile.min_segment_points"]);
}
