use super::synth::{self, Scanner};
use super::*;
use crate::laser::{Corner, ProfilePoint};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn gauss(rng: &mut Pcg64) -> f64 {
    let u: f64 = rng.random::<f64>().max(1e-300);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn noisy(mut pts: Vec<ProfilePoint>, sigma: f64, rng: &mut Pcg64) -> Vec<ProfilePoint> {
    for p in &mut pts {
        p.z_mm += sigma * gauss(rng);
        p.y_mm += sigma * gauss(rng);
    }
    pts
}

fn profile(points: Vec<ProfilePoint>, corners: usize) -> Profile {
    let c = Corner { z_mm: 0.0, y_mm: 0.0, angle_rad: 1.0 };
    Profile { points, segments: vec![], corners: vec![c; corners] }
}

fn pair(walls: &[synth::Wall], motion: Pose2, sigma: f64, seed: u64) -> (ModelTree, Profile) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let s = Scanner::default();
    let model = noisy(synth::scan(walls, Pose2::default(), &s), sigma, &mut rng);
    let data = noisy(synth::scan(walls, motion, &s), sigma, &mut rng);
    (ModelTree::new(&model, &TricpParams::default()).unwrap(), profile(data, 3))
}

#[test]
fn recovers_a_motion_without_noise() {
    let truth = Pose2::new(400.0, 30.0, 25f64.to_radians());
    let (m, d) = pair(&synth::room_fragment(), truth, 0.0, 1);
    let guess = Pose2::new(415.0, 20.0, 27f64.to_radians());
    let est = trimmed_icp(&m, &d, guess, &TricpParams::default()).unwrap();
    assert!(est.converged, "{est:?}");
    assert!((est.motion.z_mm - truth.z_mm).abs() < 0.5, "{est:?}");
    assert!((est.motion.y_mm - truth.y_mm).abs() < 0.5, "{est:?}");
    assert!((est.motion.theta_rad - truth.theta_rad).abs() < 0.02f64.to_radians(), "{est:?}");
    assert_eq!(est.degeneracy, Degeneracy::WellConstrained);
    assert_eq!(est.corner_count, 3);
    assert!(est.overlap_ratio >= 0.4 && est.overlap_ratio <= 1.0);
    assert!(est.overlap_length_mm > 500.0, "{est:?}");
}

#[test]
fn golden_section_matches_a_brute_force_scan_of_psi() {
    let mut rng = Pcg64::seed_from_u64(7);
    for trial in 0..20 {
        let n = 400;
        let inliers = 150 + 10 * trial;
        let mut r: Vec<f64> = (0..n)
            .map(|i| {
                if i < inliers {
                    (2.0 * gauss(&mut rng)).powi(2)
                } else {
                    400.0 + 5e3 * rng.random::<f64>()
                }
            })
            .collect();
        r.sort_by(f64::total_cmp);
        let mut prefix = vec![0.0];
        for v in &r {
            prefix.push(prefix.last().unwrap() + v);
        }
        let xi = golden_section_xi(&prefix, n, 0.4, 2.0, 1e-4);
        let brute = (0..=6000)
            .map(|i| 0.4 + 0.6 * i as f64 / 6000.0)
            .map(|x| psi(&prefix, n, x, 2.0))
            .fold(f64::INFINITY, f64::min);
        let got = psi(&prefix, n, xi, 2.0);
        assert!(got <= brute * (1.0 + 1e-3), "trial {trial}: ψ({xi}) = {got} vs {brute}");
        // Never more than the inliers (λ = 2 trims some of their tail too).
        let expect = (inliers as f64 / n as f64).max(0.4);
        assert!(xi >= 0.4 && xi <= expect + 0.01, "trial {trial}: ξ {xi} vs {expect}");
    }
}

#[test]
fn a_straight_wall_leaves_translation_along_it_unobservable() {
    let truth = Pose2::new(300.0, 0.0, 10f64.to_radians());
    let (m, d) = pair(&synth::straight_wall(), truth, 2.0, 3);
    let guess = Pose2::new(310.0, 40.0, 11f64.to_radians());
    let est = trimmed_icp(&m, &d, guess, &TricpParams::default()).unwrap();
    let Degeneracy::Unobservable { direction } = est.degeneracy else {
        panic!("expected a degenerate verdict: {est:?}");
    };
    // The wall runs along y in the model frame.
    let t = direction[1].abs() / direction[0].hypot(direction[1]);
    assert!(t > 0.95, "{direction:?}");
    assert!(est.observability < 0.02);
}

#[test]
fn typed_errors() {
    let p = TricpParams::default();
    let (m, d) = pair(&synth::l_corner(), Pose2::new(300.0, 0.0, 0.2), 1.0, 4);
    let few = profile(d.points[..10].to_vec(), 0);
    let err = trimmed_icp(&m, &few, Pose2::default(), &p).unwrap_err();
    assert_eq!(err, TricpError::TooFewPoints { model: m.len(), data: 10, needed: 20 });
    let empty = ModelTree::new(&[], &p).unwrap();
    assert!(matches!(
        trimmed_icp(&empty, &d, Pose2::default(), &p),
        Err(TricpError::TooFewPoints { model: 0, .. })
    ));
    let mut bad = d.clone();
    bad.points[5].y_mm = f64::NAN;
    assert_eq!(trimmed_icp(&m, &bad, Pose2::default(), &p), Err(TricpError::NonFinite));
    let nan_guess = Pose2::new(0.0, f64::INFINITY, 0.0);
    assert_eq!(trimmed_icp(&m, &d, nan_guess, &p), Err(TricpError::NonFinite));
    assert_eq!(ModelTree::new(&bad.points, &p).unwrap_err(), TricpError::NonFinite);
    let far = Pose2::new(-5000.0, 0.0, 0.0);
    assert_eq!(trimmed_icp(&m, &d, far, &p), Err(TricpError::NoCorrespondences));
}

#[test]
fn plain_icp_keeps_every_gated_pair_and_caps_iterations() {
    let (m, d) = pair(&synth::diamond_box(), Pose2::new(350.0, 0.0, 0.3), 1.0, 5);
    let plain =
        TricpParams { trimmed: false, max_correspondence_mm: f64::INFINITY, ..Default::default() };
    let est = trimmed_icp(&m, &d, Pose2::new(340.0, 10.0, 0.28), &plain).unwrap();
    assert_eq!(est.overlap_ratio, 1.0);
    assert_eq!(est.kept_pairs, d.points.len());
    let once = TricpParams { max_iterations: 1, ..Default::default() };
    let est = trimmed_icp(&m, &d, Pose2::new(340.0, 10.0, 0.28), &once).unwrap();
    assert!(!est.converged && est.iterations == 1);
}

#[test]
fn params_validate_and_default_from_an_empty_table() {
    assert!(TricpParams::default().validate("laser.tricp").is_empty());
    let bad = TricpParams {
        xi_min: 0.0,
        lambda: f64::NAN,
        max_correspondence_mm: 0.0,
        ..Default::default()
    };
    let keys: Vec<String> = bad.validate("laser.tricp").into_iter().map(|k| k.0).collect();
    assert_eq!(
        keys,
        ["laser.tricp.xi_min", "laser.tricp.lambda", "laser.tricp.max_correspondence_mm"]
    );
    let p: TricpParams = toml::from_str("max_correspondence_mm = inf").unwrap();
    assert!(p.max_correspondence_mm.is_infinite() && p.validate("").is_empty());
    assert!(toml::from_str::<TricpParams>("bogus = 1").is_err());
}
