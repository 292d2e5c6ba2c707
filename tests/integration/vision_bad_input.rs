//! The vision path on input it cannot use: blank and saturated images, images of the wrong
//! size, featureless worlds, perfectly repeated texture, no previous view, and broken stereo
//! calibrations. Each must give a typed outcome without panicking: `VisionFailure` with U_sift
//! = 1 (no evidence for the fusion), or `CalibrationError::Invalid` naming the key at fault.
//!
//! `cargo test --test vision_bad_input -- --nocapture` prints what each case gave.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::vision::{
    stereo_view, vision_step, CalibrationError, EgomotionError, Rectifier, StereoView,
    VisionEvidence, VisionFailure, VisionParams,
};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, GrayImage, Pose2, Stamp, StereoCalibration, StereoFrame};

use crate::support;
use support::{lab_text, substitute};

fn calib() -> StereoCalibration {
    dsloc_hal::sim::default_rig().stereo
}

fn rectifier() -> Rectifier {
    Rectifier::new(&calib(), &VisionParams::default().rectify).unwrap()
}

fn frame(left: GrayImage, right: GrayImage) -> StereoFrame {
    StereoFrame { meta: FrameMeta::default(), right_stamp: Stamp(0), left, right }
}

fn render(world: &World, pose: &Pose2, seq: u64) -> StereoFrame {
    let sim = StereoSimParams { seed: 5, ..StereoSimParams::default() };
    let (left, right) = render_stereo(world, &calib(), &sim, pose, seq).unwrap();
    frame(left, right)
}

/// A well-textured view of the lab, to match the bad frames against.
fn lab_view(rect: &Rectifier, params: &VisionParams) -> StereoView {
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    stereo_view(&render(&world, &Pose2::default(), 0), rect, params).unwrap()
}

/// No evidence: an error, and U_sift = 1.
fn assert_no_evidence(case: &str, ev: &VisionEvidence) -> VisionFailure {
    println!("{case}: {:?}, U = {}", ev.estimate, ev.uncertainty);
    assert_eq!(ev.uncertainty, 1.0, "{case}: U_sift");
    match &ev.estimate {
        Err(f) => f.clone(),
        Ok(e) => panic!("{case}: an estimate from bad input: {e:?}"),
    }
}

#[test]
fn blank_and_saturated_images_have_no_features() {
    let (rect, params) = (rectifier(), VisionParams::default());
    let prev = lab_view(&rect, &params);
    let (w, h) = (calib().left.width, calib().left.height);
    for value in [0u8, 128, 255] {
        let f = frame(GrayImage::filled(w, h, value), GrayImage::filled(w, h, value));
        for previous in [None, Some(&prev)] {
            let case = format!("all {value}, previous {}", previous.is_some());
            let (view, ev) = vision_step(previous, &f, &rect, Pose2::default(), &params);
            let failure = assert_no_evidence(&case, &ev);
            assert!(
                matches!(failure, VisionFailure::NoFeatures { left: 0, right: 0 }),
                "{case}: {failure:?}"
            );
            assert!(view.is_none(), "{case}: no view from a blank pair");
        }
    }
    // One blank image of a good pair is enough.
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    let mut f = render(&world, &Pose2::new(300.0, 0.0, 0.0), 1);
    f.right = GrayImage::filled(w, h, 255);
    let (view, ev) = vision_step(Some(&prev), &f, &rect, Pose2::new(300.0, 0.0, 0.0), &params);
    let failure = assert_no_evidence("right saturated", &ev);
    assert!(matches!(failure, VisionFailure::NoFeatures { right: 0, .. }), "{failure:?}");
    assert!(view.is_none());
}

#[test]
fn images_of_the_wrong_size_are_refused() {
    let (rect, params) = (rectifier(), VisionParams::default());
    let prev = lab_view(&rect, &params);
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    let good = render(&world, &Pose2::new(300.0, 0.0, 0.0), 1);
    let small = |i: &GrayImage| {
        let mut data = Vec::new();
        for y in 0..240 {
            data.extend_from_slice(&i.row(y).unwrap()[..320]);
        }
        GrayImage::from_vec(320, 240, data).unwrap()
    };
    let cases = [
        ("right smaller", good.left.clone(), small(&good.right), (640, 480), (320, 240)),
        ("left smaller", small(&good.left), good.right.clone(), (320, 240), (640, 480)),
        ("both smaller", small(&good.left), small(&good.right), (320, 240), (320, 240)),
        (
            "both larger",
            GrayImage::filled(1280, 960, 90),
            GrayImage::filled(1280, 960, 90),
            (1280, 960),
            (1280, 960),
        ),
        ("empty", GrayImage::filled(0, 0, 0), GrayImage::filled(0, 0, 0), (0, 0), (0, 0)),
    ];
    for (case, left, right, l, r) in cases {
        let (view, ev) =
            vision_step(Some(&prev), &frame(left, right), &rect, Pose2::default(), &params);
        let failure = assert_no_evidence(case, &ev);
        assert_eq!(
            failure,
            VisionFailure::ImageSize { left: l, right: r, expected: (640, 480) },
            "{case}"
        );
        assert!(view.is_none(), "{case}");
    }
}

fn says_nothing_to_see(f: &VisionFailure) -> bool {
    matches!(f, VisionFailure::NoFeatures { .. } | VisionFailure::NoLandmarks { .. })
}

#[test]
fn featureless_worlds_give_no_features_or_no_landmarks() {
    let (rect, params) = (rectifier(), VisionParams::default());
    // The lab with every texture plain and every surface (and the sky) the same gray: only
    // the shading by incidence tells faces apart.
    let mut text = lab_text().replace("\"blobs\"", "\"plain\"");
    for key in ["base = ", "sky = "] {
        text = substitute(&text, key, |_| 128.0);
    }
    text = substitute(&text, "gradient = ", |_| 0.0);
    let plain_lab = World::from_toml_str(&text, "plain lab").unwrap();
    // A single plain wall ahead, 1.5 m away, over a plain floor.
    let wall = World::from_toml_str(
        r#"
name = "plain wall"
sky = 150
[floor]
pattern = "plain"
base = 100
[[objects]]
name = "wall"
kind = "wall"
closed = false
polygon = [[1500, 5000], [1500, -5000]]
top_mm = 3000
texture = { pattern = "plain", base = 150 }
"#,
        "plain wall",
    )
    .unwrap();
    let route = [
        Pose2::default(),
        Pose2::new(700.0, 0.0, 0.0),
        Pose2::new(1200.0, 0.0, 0.0),
        Pose2::new(1200.0, 0.0, 60f64.to_radians()),
        Pose2::new(1200.0, 0.0, 90f64.to_radians()),
        Pose2::new(1200.0, 600.0, 90f64.to_radians()),
    ];
    for (name, world, poses) in
        [("plain lab", &plain_lab, &route[..]), ("plain wall", &wall, &route[..1])]
    {
        let mut prev: Option<StereoView> = None;
        for (i, pose) in poses.iter().enumerate() {
            let f = render(world, pose, i as u64);
            let guess = poses.get(i.wrapping_sub(1)).map_or(Pose2::default(), |p| p.between(pose));
            let (view, ev) = vision_step(prev.as_ref(), &f, &rect, guess, &params);
            let case = format!("{name} at {pose:?}");
            let failure = assert_no_evidence(&case, &ev);
            assert!(says_nothing_to_see(&failure), "{case}: {failure:?}");
            assert!(view.is_none(), "{case}");
            prev = view;
        }
    }
    // And matched against a good view of the lab: still nothing.
    let good = lab_view(&rect, &params);
    let (_, ev) = vision_step(
        Some(&good),
        &render(&wall, &Pose2::default(), 9),
        &rect,
        Pose2::default(),
        &params,
    );
    assert!(says_nothing_to_see(&assert_no_evidence("plain wall after the lab", &ev)));
}

/// A perfectly periodic image: `motif(x mod 16, y mod 16)`, shifted `shift` px to the left,
/// plus sensor-like noise of ±`noise` gray levels keyed by `key` (0: none).
fn periodic(motif: &dyn Fn(u32, u32) -> f64, shift: u32, noise: f64, key: u64) -> GrayImage {
    let (w, h) = (calib().left.width, calib().left.height);
    let mut data = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            // A splitmix-style hash of (key, x, y) to [-1, 1).
            let mut z = key
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(u64::from(y) << 32 | u64::from(x));
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            let n = ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            let v = motif((x + shift) % 16, y % 16) + noise * n;
            data.push(v.round().clamp(0.0, 255.0) as u8);
        }
    }
    GrayImage::from_vec(w, h, data).unwrap()
}

type Motif = Box<dyn Fn(u32, u32) -> f64>;

/// Motifs of 16 × 16 px: a dark and a bright blob, and a checkerboard of 8 px squares.
fn motifs() -> Vec<(&'static str, Motif)> {
    let blob = |x: u32, y: u32, cx: f64, cy: f64, s: f64| {
        let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
        (-(dx * dx + dy * dy) / (2.0 * s * s)).exp()
    };
    vec![
        (
            "blobs",
            Box::new(move |x, y| {
                128.0 - 90.0 * blob(x, y, 5.0, 5.0, 2.5) + 80.0 * blob(x, y, 11.5, 10.5, 1.8)
            }),
        ),
        ("checks", Box::new(|x, y| if (x / 8 + y / 8) % 2 == 0 { 60.0 } else { 190.0 })),
    ]
}

/// The guesses tried on repeated texture: no move, forward, turns either way.
const GUESSES: [(f64, f64, f64); 5] =
    [(0.0, 0.0, 0.0), (300.0, 0.0, 0.0), (0.0, 0.0, 0.35), (500.0, 20.0, 0.0), (0.0, 0.0, -0.2)];

/// Every (case, outcome) of the repeated motifs: `pair(k)` is the k-th capture of the pair
/// with disparity `shift` (k = 0 the previous view), the same image each time but for noise.
fn repeated_outcomes(shifts: &[u32], noises: &[f64]) -> Vec<(String, VisionEvidence, bool)> {
    let (rect, params) = (rectifier(), VisionParams::default());
    let mut out = Vec::new();
    for (name, motif) in motifs() {
        for &shift in shifts {
            for &noise in noises {
                // right(x) = left(x + shift): every point at disparity `shift`.
                let key = 100 * u64::from(shift);
                let pair = |k: u64| {
                    let left = periodic(&motif, 0, noise, key + 2 * k);
                    frame(left, periodic(&motif, shift, noise, key + 2 * k + 1))
                };
                let first = stereo_view(&pair(0), &rect, &params);
                let case = format!("{name}, disparity {shift} px, noise ±{noise}");
                match &first {
                    Ok(v) => println!(
                        "{case}: {} landmarks of {} / {} features",
                        v.landmarks.len(),
                        v.left_features,
                        v.right_features
                    ),
                    Err(e) => println!("{case}: {e:?}"),
                }
                for (k, &(z, y, th)) in GUESSES.iter().enumerate() {
                    let guess = Pose2::new(z, y, th);
                    let (view, ev) = vision_step(
                        first.as_ref().ok(),
                        &pair(k as u64 + 1),
                        &rect,
                        guess,
                        &params,
                    );
                    out.push((format!("{case}, guess {guess:?}"), ev, view.is_some()));
                }
            }
        }
    }
    out
}

/// Repeated texture: a typed outcome and U_sift = 1, whatever the guess; lists every offender.
fn assert_no_evidence_on_repeated_texture(outcomes: &[(String, VisionEvidence, bool)]) {
    let mut offenders = Vec::new();
    for (case, ev, _) in outcomes {
        println!("  {case}: {:?}, U = {}", ev.estimate, ev.uncertainty);
        if ev.uncertainty != 1.0 || ev.estimate.is_ok() {
            offenders.push(format!("{case}: {:?}, U = {}", ev.estimate, ev.uncertainty));
        }
    }
    assert!(
        offenders.is_empty(),
        "{} of {} repeated-texture steps gave evidence:\n{}",
        offenders.len(),
        outcomes.len(),
        offenders.join("\n")
    );
}

#[test]
fn repeated_texture_gives_no_landmarks() {
    // Noise-free tiles: every left feature has identical candidates along its row.
    let outcomes = repeated_outcomes(&[3, 4, 6], &[0.0]);
    for (case, ev, view) in &outcomes {
        let failure = assert_no_evidence(case, ev);
        assert!(matches!(failure, VisionFailure::NoLandmarks { .. }), "{case}: {failure:?}");
        assert!(!view, "{case}: no view");
    }
}

/// With sensor noise the ratio test lets some wrong stereo and view matches through; they
/// must not add up to evidence for the fusion.
#[test]
fn noisy_repeated_texture_gives_no_evidence() {
    let outcomes = repeated_outcomes(&[2, 4, 5], &[1.5, 3.0]);
    assert_no_evidence_on_repeated_texture(&outcomes);
}

#[test]
fn without_a_previous_view_the_view_comes_back_and_no_evidence() {
    let (rect, params) = (rectifier(), VisionParams::default());
    let world = World::from_toml_str(&lab_text(), "lab").unwrap();
    let f = render(&world, &Pose2::default(), 0);
    let (view, ev) = vision_step(None, &f, &rect, Pose2::new(500.0, 0.0, 0.0), &params);
    assert_eq!(assert_no_evidence("first step", &ev), VisionFailure::NoPreviousView);
    let view = view.expect("the first step's view is the next step's model");
    assert!(view.landmarks.len() >= 30, "{} landmarks", view.landmarks.len());
    // A guess that is not a number gives no matches, not a panic.
    let (_, ev) = vision_step(Some(&view), &f, &rect, Pose2::new(f64::NAN, 0.0, f64::NAN), &params);
    let failure = assert_no_evidence("NaN guess", &ev);
    assert!(
        matches!(failure, VisionFailure::Egomotion(EgomotionError::TooFewMatches { .. })),
        "{failure:?}"
    );
}

/// Rectifier::new on `calib`: the problems' keys, and the message.
fn calibration_problems(calib: &StereoCalibration) -> (Vec<String>, String) {
    match Rectifier::new(calib, &VisionParams::default().rectify) {
        Ok(r) => panic!("a broken calibration was accepted: {r:?}"),
        Err(e) => {
            let message = e.to_string();
            match e {
                CalibrationError::Invalid { problems } => {
                    (problems.into_iter().map(|(k, _)| k).collect(), message)
                }
                other => panic!("not Invalid: {other:?}"),
            }
        }
    }
}

#[test]
fn broken_calibrations_are_refused_with_the_key_at_fault() {
    type Edit = fn(&mut StereoCalibration);
    let cases: [(&str, Edit, &str); 11] = [
        (
            "the cameras swapped",
            |c| {
                c.rectified = false;
                c.translation_right_from_left_mm = [120.0, 0.0, 0.0];
            },
            "calibration.stereo.translation_right_from_left_mm",
        ),
        (
            "a vertical baseline",
            |c| {
                c.rectified = false;
                c.translation_right_from_left_mm = [-10.0, -120.0, 0.0];
            },
            "calibration.stereo.translation_right_from_left_mm",
        ),
        ("NaN focal length", |c| c.left.fx = f64::NAN, "calibration.stereo.left.fx"),
        ("zero right focal length", |c| c.right.fy = 0.0, "calibration.stereo.right.fy"),
        (
            "zero baseline",
            |c| c.translation_right_from_left_mm = [0.0; 3],
            "calibration.stereo.translation_right_from_left_mm",
        ),
        (
            "NaN baseline",
            |c| c.translation_right_from_left_mm[0] = f64::NAN,
            "calibration.stereo.translation_right_from_left_mm",
        ),
        (
            "rectified with distortion",
            |c| c.left.distortion = [-0.1, 0.01, 0.0, 0.0, 0.0],
            "calibration.stereo.rectified",
        ),
        (
            "left and right of different sizes",
            |c| {
                c.right.width = 320;
                c.right.height = 240;
                c.right.cx = 160.0;
                c.right.cy = 120.0;
            },
            "calibration.stereo.right",
        ),
        (
            "40° between the cameras",
            |c| {
                c.rectified = false;
                c.rotation_right_from_left = [0.0, 40f64.to_radians(), 0.0];
            },
            "calibration.stereo.rotation_right_from_left",
        ),
        (
            "missing intrinsics",
            |c| {
                c.left = dsloc_hal::Intrinsics {
                    width: 0,
                    height: 0,
                    fx: 0.0,
                    fy: 0.0,
                    cx: 0.0,
                    cy: 0.0,
                    distortion: [0.0; 5],
                }
            },
            "calibration.stereo.left.width",
        ),
        (
            "NaN rotation",
            |c| {
                c.rectified = false;
                c.rotation_right_from_left[2] = f64::NAN;
            },
            "calibration.stereo.rotation_right_from_left",
        ),
    ];
    for (case, edit, key) in cases {
        let mut c = calib();
        edit(&mut c);
        let (keys, message) = calibration_problems(&c);
        println!("{case}: {message}");
        assert!(keys.iter().any(|k| k == key), "{case}: {key} not in {keys:?}");
        assert!(message.contains(key), "{case}: the message names {key}: {message}");
    }
}
