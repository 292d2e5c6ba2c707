//! The whole vision path on the simulator: rendered stereo pairs → SIFT → stereo landmarks →
//! view-to-view matches → ego-motion and U_sift, over the lab route's steps (and perturbed
//! moves in the paper's ranges: translations 300–800 mm, rotations 10–40° either way) with
//! seeded sensor noise and odometry noise on the guess. Checks the accuracy targets on the
//! trials with ≥ 30 inliers, the texture trend of the paper's Fig. 6 (fewer features: fewer
//! matches, larger U_sift, larger errors or more failures, and never a confident wrong pose),
//! and that the same frames give the same estimate.
//!
//! `cargo test --test vision_accuracy -- --nocapture --test-threads=1` prints the tables by
//! inlier band and by texture; with `VISION_TRIALS=1` also every trial of the texture
//! experiment.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::vision::{
    stereo_view, vision_step, EgomotionError, Rectifier, StereoView, VisionEvidence, VisionFailure,
    VisionParams,
};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, Pose2, Stamp, StereoFrame};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::support;
use dsloc::stats::{mean, quantile};
use support::{lab_text, motion_of, odometry, substitute, ROUTE};

/// The lab with every `features_per_m2` scaled by `factor`.
fn scaled_lab(text: &str, factor: f64) -> World {
    let text = substitute(text, "features_per_m2 = ", |n| n * factor);
    World::from_toml_str(&text, &format!("lab × {factor}")).unwrap()
}

/// The lab with nothing to see: no blobs, no contrast, no gradient, every surface and the sky
/// the same gray (only the shading by incidence and distance tells the faces apart).
fn featureless_lab(text: &str) -> World {
    let mut text = substitute(text, "features_per_m2 = ", |_| 0.0);
    for (key, value) in [("contrast = ", 0.0), ("gradient = ", 0.0), ("base = ", 128.0)] {
        text = substitute(&text, key, |_| value);
    }
    text = substitute(&text, "sky = ", |_| 128.0);
    World::from_toml_str(&text, "featureless lab").unwrap()
}

/// Renders pairs of one world under one sensor seed.
struct Camera<'a> {
    world: &'a World,
    sim: StereoSimParams,
}

impl Camera<'_> {
    fn frame(&self, pose: &Pose2, seq: u64) -> StereoFrame {
        let calib = dsloc_hal::sim::default_rig().stereo;
        let (left, right) = render_stereo(self.world, &calib, &self.sim, pose, seq).unwrap();
        StereoFrame { meta: FrameMeta::default(), right_stamp: Stamp(0), left, right }
    }
}

fn rectifier(params: &VisionParams) -> Rectifier {
    Rectifier::new(&dsloc_hal::sim::default_rig().stereo, &params.rectify).unwrap()
}

/// One move and what the vision path made of it.
#[derive(Debug, Clone)]
struct Trial {
    /// Features per image of the current pair (mean of left and right), landmarks.
    features: f64,
    landmarks: usize,
    matched: usize,
    inliers: usize,
    /// |error| of the estimate against the truth, `None` when there is no estimate.
    err: Option<[f64; 3]>, // [|Tz| mm, |Ty| mm, |θ| °]
    failure: Option<VisionFailure>,
    uncertainty: f64,
}

impl Trial {
    fn new(view: Option<&StereoView>, ev: &VisionEvidence, truth: &Pose2) -> Trial {
        let (features, landmarks) = view.map_or((0.0, 0), |v| {
            ((v.left_features + v.right_features) as f64 / 2.0, v.landmarks.len())
        });
        let features = match &ev.estimate {
            Err(VisionFailure::NoFeatures { left, right })
            | Err(VisionFailure::NoLandmarks { left, right }) => (left + right) as f64 / 2.0,
            _ => features,
        };
        let (matched, inliers, err, failure) = match &ev.estimate {
            Ok(e) => {
                let m = e.motion;
                let err = [
                    (m.z_mm - truth.z_mm).abs(),
                    (m.y_mm - truth.y_mm).abs(),
                    wrap_angle(m.theta_rad - truth.theta_rad).abs().to_degrees(),
                ];
                (e.matched, e.inliers, Some(err), None)
            }
            Err(f) => {
                let (matched, inliers) = match f {
                    VisionFailure::Egomotion(EgomotionError::TooFewMatches { matched }) => {
                        (*matched, 0)
                    }
                    VisionFailure::Egomotion(EgomotionError::TooFewInliers {
                        matched,
                        inliers,
                        ..
                    }) => (*matched, *inliers),
                    _ => (0, 0),
                };
                (matched, inliers, None, Some(f.clone()))
            }
        };
        Trial { features, landmarks, matched, inliers, err, failure, uncertainty: ev.uncertainty }
    }
}

/// The route under sensor seed `seed`: each route step from the previous pose's view, and
/// (with `perturbed`) a second move from the same start, drawn in the paper's ranges around
/// the route's step, in either direction for rotations.
fn walk(world: &World, seed: u64, perturbed: bool, params: &VisionParams) -> Vec<Trial> {
    let rect = rectifier(params);
    let cam = Camera { world, sim: StereoSimParams { seed, ..StereoSimParams::default() } };
    let mut rng = Pcg64::seed_from_u64(1000 + seed);
    let mut pose = Pose2::default();
    let mut seq = 0u64;
    let mut prev = stereo_view(&cam.frame(&pose, seq), &rect, params).ok();
    let mut out = Vec::new();
    for step in ROUTE {
        if perturbed {
            let motion = match step {
                ('T', mm) => {
                    Pose2::new((mm + rng.random_range(-100.0..100.0)).clamp(300.0, 800.0), 0.0, 0.0)
                }
                (_, deg) => {
                    let d = (deg + rng.random_range(-10.0..10.0)).clamp(10.0, 40.0);
                    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    Pose2::new(0.0, 0.0, (sign * d).to_radians())
                }
            };
            seq += 1;
            let frame = cam.frame(&pose.compose(&motion), seq);
            let guess = odometry(&motion, &mut rng);
            let (view, ev) = vision_step(prev.as_ref(), &frame, &rect, guess, params);
            out.push(Trial::new(view.as_ref(), &ev, &motion));
        }
        let motion = motion_of(step);
        pose = pose.compose(&motion);
        seq += 1;
        let frame = cam.frame(&pose, seq);
        let guess = odometry(&motion, &mut rng);
        let (view, ev) = vision_step(prev.as_ref(), &frame, &rect, guess, params);
        out.push(Trial::new(view.as_ref(), &ev, &motion));
        prev = view;
    }
    out
}

fn errs(trials: &[&Trial], axis: usize) -> Vec<f64> {
    trials.iter().filter_map(|t| t.err.map(|e| e[axis])).collect()
}

/// Bands of the inlier count: (label, from, below).
const BANDS: [(&str, usize, usize); 4] =
    [("< 8", 0, 8), ("8–22", 8, 23), ("23–29", 23, 30), ("≥ 30", 30, usize::MAX)];

#[test]
fn vision_meets_the_accuracy_targets_along_the_lab_route() {
    let params = VisionParams::default();
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    let mut all = Vec::new();
    for seed in 0..2 {
        all.extend(walk(&world, 10 + seed, true, &params));
    }
    println!(
        "inliers | trials | estimates | |Tz| p50 / p90 mm | θ p50 / p90 ° | |Ty| p50 mm | mean U"
    );
    for (name, lo, hi) in BANDS {
        let band: Vec<&Trial> = all.iter().filter(|t| (lo..hi).contains(&t.inliers)).collect();
        let (tz, th, ty) = (errs(&band, 0), errs(&band, 2), errs(&band, 1));
        println!(
            "{name:>7} | {:>6} | {:>9} | {:>6.2} / {:>6.2} | {:.3} / {:.3} | {:>6.2} | {:.2}",
            band.len(),
            tz.len(),
            quantile(&tz, 0.5),
            quantile(&tz, 0.9),
            quantile(&th, 0.5),
            quantile(&th, 0.9),
            quantile(&ty, 0.5),
            mean(band.iter().map(|t| t.uncertainty)),
        );
    }
    let good: Vec<&Trial> = all.iter().filter(|t| t.inliers >= 30 && t.err.is_some()).collect();
    let (tz, th) = (errs(&good, 0), errs(&good, 2));
    let (tz50, tz90, th50, th90) =
        (quantile(&tz, 0.5), quantile(&tz, 0.9), quantile(&th, 0.5), quantile(&th, 0.9));
    println!(
        "{} of {} trials with >= 30 inliers: |Tz err| median {tz50:.2} mm p90 {tz90:.2} mm; \
         |θ err| median {th50:.3}° p90 {th90:.3}°",
        good.len(),
        all.len()
    );
    assert!(good.len() * 2 >= all.len(), "most trials have >= 30 inliers: {}", good.len());
    // The targets, then regression limits at about three times what is measured
    // (0.33 mm / 0.010° median, 0.88 mm / 0.040° p90, |Ty| 0.45 mm median on 2026-12-12).
    assert!(tz50 <= 5.0, "median |Tz error| {tz50:.2} mm");
    assert!(th50 <= 0.3, "median |θ error| {th50:.3}°");
    assert!(tz50 <= 1.0 && th50 <= 0.03, "median {tz50:.2} mm, {th50:.3}°");
    assert!(tz90 <= 3.0 && th90 <= 0.12, "p90 {tz90:.2} mm, {th90:.3}°");
    let ty = errs(&good, 1);
    let ty50 = quantile(&ty, 0.5);
    assert!(ty50 <= 1.5, "median |Ty error| {ty50:.2} mm");
    // Whatever the band: a failure is no evidence, and a confident estimate is never far off.
    for t in &all {
        match (&t.failure, t.err) {
            (Some(f), _) => assert_eq!(t.uncertainty, 1.0, "U of a failure ({f:?})"),
            (None, Some([tz, _, th])) if t.uncertainty <= 0.4 => {
                assert!(tz <= 50.0 && th <= 2.0, "confident but wrong: {t:?}")
            }
            _ => {}
        }
    }
}

/// Texture factors of the Fig. 6 experiment, richest first; the last row is the featureless lab.
const TEXTURE: [f64; 5] = [1.0, 0.3, 0.1, 0.03, 0.0];

/// The failures that say "nothing to see here".
fn says_no_features(f: &VisionFailure) -> bool {
    matches!(
        f,
        VisionFailure::NoFeatures { .. }
            | VisionFailure::NoLandmarks { .. }
            | VisionFailure::NoPreviousView
            | VisionFailure::Egomotion(EgomotionError::TooFewMatches { .. })
            | VisionFailure::Egomotion(EgomotionError::TooFewInliers { .. })
    )
}

/// Summary of one texture variant.
#[derive(Debug, Clone, Copy)]
struct Row {
    features: f64,
    landmarks: f64,
    matched: f64,
    inliers: f64,
    failures: usize,
    estimates: usize,
    tz50: f64,
    th50: f64,
    u: f64,
}

fn summary(trials: &[Trial]) -> Row {
    let all: Vec<&Trial> = trials.iter().collect();
    let (tz, th) = (errs(&all, 0), errs(&all, 2));
    Row {
        features: mean(trials.iter().map(|t| t.features)),
        landmarks: mean(trials.iter().map(|t| t.landmarks as f64)),
        matched: mean(trials.iter().map(|t| t.matched as f64)),
        inliers: mean(trials.iter().map(|t| t.inliers as f64)),
        failures: trials.len() - tz.len(),
        estimates: tz.len(),
        tz50: quantile(&tz, 0.5),
        th50: quantile(&th, 0.5),
        u: mean(trials.iter().map(|t| t.uncertainty)),
    }
}

#[test]
fn fewer_features_give_fewer_matches_larger_uncertainty_and_never_a_confident_wrong_pose() {
    let params = VisionParams::default();
    let text = lab_text();
    let mut variants: Vec<(String, World)> =
        TEXTURE.iter().map(|&f| (format!("{f}"), scaled_lab(&text, f))).collect();
    variants.push(("none".into(), featureless_lab(&text)));
    println!(
        "texture | trials | features/img | landmarks | matched | inliers | failures | \
         |Tz| p50 mm | θ p50 ° | mean U"
    );
    let mut rows = Vec::new();
    for (name, world) in &variants {
        let trials = walk(world, 20, true, &params);
        let r = summary(&trials);
        println!(
            "{name:>7} | {:>6} | {:>12.1} | {:>9.1} | {:>7.1} | {:>7.1} | {:>8} | {:>11.2} | \
             {:>7.3} | {:.2}",
            trials.len(),
            r.features,
            r.landmarks,
            r.matched,
            r.inliers,
            r.failures,
            r.tz50,
            r.th50,
            r.u
        );
        if std::env::var_os("VISION_TRIALS").is_some() {
            trials.iter().for_each(|t| println!("    {t:?}"));
        }
        // Every failure is no evidence; every estimate's U follows Table 2.
        for t in &trials {
            match &t.failure {
                Some(f) => assert_eq!(t.uncertainty, 1.0, "{name}: U of a failure ({f:?})"),
                None => assert_eq!(
                    t.uncertainty,
                    params.uncertainty.for_count(t.inliers),
                    "{name}: U of {} inliers",
                    t.inliers
                ),
            }
            // Never a confident wrong pose, whatever the texture.
            if let (Some([tz, _, th]), true) = (t.err, t.uncertainty <= 0.4) {
                assert!(
                    tz <= 50.0 && th <= 2.0,
                    "{name}: U = {} but {tz:.1} mm {th:.2}°",
                    t.uncertainty
                );
            }
        }
        rows.push((name.clone(), r, trials));
    }
    let n = rows[0].2.len();
    let (rich, poor) = (rows[0].1, rows[TEXTURE.len() - 1].1);
    // Fig. 6: as the features fall, so do the matches and inliers, and U_sift rises.
    for w in rows[..TEXTURE.len()].windows(2) {
        let (a, b) = (&w[0].1, &w[1].1);
        let pair = format!("{} → {}: {a:?} → {b:?}", w[0].0, w[1].0);
        assert!(b.features < a.features, "features per image fall: {pair}");
        assert!(b.matched <= a.matched + 0.5, "matches do not rise: {pair}");
        assert!(b.inliers <= a.inliers + 0.5, "inliers do not rise: {pair}");
        assert!(b.u >= a.u - 0.02, "U_sift does not fall: {pair}");
        assert!(b.failures + 2 >= a.failures, "failures do not fall: {pair}");
    }
    assert!(rich.inliers >= 30.0, "the rich lab gives >= 30 inliers on average: {rich:?}");
    assert!(rich.inliers > 10.0 * poor.inliers.max(0.1), "{rich:?} vs {poor:?}");
    assert!(rich.matched > 10.0 * poor.matched.max(0.1), "{rich:?} vs {poor:?}");
    assert!(rich.u + 0.5 < poor.u, "U_sift rises: {rich:?} vs {poor:?}");
    assert!(rich.failures * 5 <= n, "few failures in the rich lab: {rich:?}");
    assert!(poor.failures * 10 >= n * 9, "the blob-free lab mostly fails: {poor:?}");
    // Errors rise: the poorest variant with ten estimates or more against the richest.
    let thin = rows[..TEXTURE.len()].iter().rev().find(|r| r.1.estimates >= 10).unwrap();
    assert!(thin.1.tz50 > rich.tz50, "|Tz| median rises: {rich:?} vs {} {:?}", thin.0, thin.1);
    assert!(thin.1.th50 > rich.th50, "θ median rises: {rich:?} vs {} {:?}", thin.0, thin.1);
    // Without blobs the few object-edge features never give a confident estimate; with
    // nothing at all the outcome says so.
    for t in &rows[TEXTURE.len() - 1].2 {
        assert!(t.uncertainty > 0.4, "blob-free lab, confident: {t:?}");
    }
    for t in &rows[TEXTURE.len()].2 {
        let said = t.failure.as_ref().is_some_and(says_no_features);
        assert!(said && t.uncertainty == 1.0, "featureless lab: {t:?}");
    }
}

#[test]
fn the_same_frames_give_the_same_estimate() {
    let params = VisionParams::default();
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    let rect = rectifier(&params);
    let cam =
        Camera { world: &world, sim: StereoSimParams { seed: 7, ..StereoSimParams::default() } };
    let motion = Pose2::new(0.0, 0.0, 30f64.to_radians());
    let start = Pose2::new(700.0, 0.0, 0.0);
    let guess = Pose2::new(8.0, -5.0, 31f64.to_radians());
    let run = || {
        let (a, b) = (cam.frame(&start, 1), cam.frame(&start.compose(&motion), 2));
        let prev = stereo_view(&a, &rect, &params).unwrap();
        let (view, ev) = vision_step(Some(&prev), &b, &rect, guess, &params);
        ((a, b), prev, view, ev)
    };
    let (frames1, prev1, view1, ev1) = run();
    let (frames2, prev2, view2, ev2) = run();
    assert!(frames1 == frames2, "the renderer is reproducible");
    // The views (their timing aside) and the estimates are the same.
    let key = |v: &StereoView| (v.landmarks.clone(), v.left_features, v.right_features);
    assert!(key(&prev1) == key(&prev2), "the previous view differs");
    let (view1, view2) = (view1.unwrap(), view2.unwrap());
    assert!(key(&view1) == key(&view2), "the current view differs");
    let est = ev1.estimate.clone().unwrap();
    assert_eq!(ev1.estimate, ev2.estimate);
    assert_eq!(ev1.uncertainty, ev2.uncertainty);
    assert!(est.inliers >= 30, "a well-textured move: {est:?}");
    // And the same view pair a third time, without re-rendering.
    let (_, ev3) = vision_step(Some(&prev1), &frames1.1, &rect, guess, &params);
    assert_eq!(ev3.estimate, ev1.estimate);
}
