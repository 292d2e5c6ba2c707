#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The laser path from rendered frames to profiles, on the simulator: accuracy on a wall, a
//! box corner, the lab route, bad frames and ambient subtraction.

use crate::support::repo;
use dsloc::laser::profile::{profile_from_frame, LaserError, ProfileParams};
use dsloc::laser::stripe::{extract_stripe, StripeError, StripeParams};
use dsloc::laser::triangulate::{TriangulationError, TriangulationParams};
use dsloc::laser::Profile;
use dsloc::stats::quantile;
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Pose2};

fn wall_world(distance_mm: f64) -> World {
    let text = format!(
        r#"
name = "wall"
[[objects]]
name = "wall"
kind = "wall"
closed = false
polygon = [[{distance_mm}, 4000], [{distance_mm}, -4000]]
top_mm = 2400
texture = {{ pattern = "blobs", features_per_m2 = 120, seed = 11, base = 165, contrast = 75 }}
"#
    );
    World::from_toml_str(&text, "wall").unwrap()
}

/// A square box standing on a vertex: its nearest corner at map (800, 0), faces at ±45°.
const BOX: &str = r#"
name = "box"
[[objects]]
name = "box"
kind = "box"
polygon = [[800, 0], [1100, 300], [1400, 0], [1100, -300]]
top_mm = 500
texture = { pattern = "blobs", features_per_m2 = 120, seed = 21, base = 150, contrast = 70 }
"#;

fn frame(world: &World, sim: &LaserSimParams, pose: &Pose2, seq: u64) -> LaserFrame {
    let rig = dsloc_hal::sim::default_rig();
    let (laser_on, laser_off) = render_laser(world, &rig.laser, sim, pose, seq);
    LaserFrame { meta: FrameMeta { seq, ..Default::default() }, laser_on, laser_off }
}

fn profile(world: &World, pose: &Pose2, seed: u64) -> Result<Profile, LaserError> {
    let sim = LaserSimParams { seed, ..Default::default() };
    let f = frame(world, &sim, pose, seed);
    let rig = dsloc_hal::sim::default_rig();
    let (s, t, p) =
        (StripeParams::default(), TriangulationParams::default(), ProfileParams::default());
    let prof = profile_from_frame(&f, &rig.laser, &s, &t, &p)?;
    for q in &prof.points {
        assert!(q.z_mm.is_finite() && q.y_mm.is_finite() && q.row.is_finite());
    }
    for c in &prof.corners {
        assert!(c.z_mm.is_finite() && c.y_mm.is_finite() && c.angle_rad.is_finite());
    }
    Ok(prof)
}

#[test]
fn wall_points_lie_on_the_wall_and_make_no_corner() {
    for (i, &d) in [600.0, 1000.0, 1500.0].iter().enumerate() {
        let world = wall_world(d);
        let mut errors = Vec::new();
        for seed in 0..4u64 {
            let pose = Pose2::new(0.0, 40.0 * seed as f64 - 60.0, (seed as f64 - 1.5) * 0.12);
            let prof = profile(&world, &pose, seed + 10 * i as u64).unwrap();
            assert!(prof.points.len() > 300, "wall at {d}: {} points", prof.points.len());
            assert!(prof.corners.is_empty(), "wall at {d}, seed {seed}: {:?}", prof.corners);
            errors.extend(prof.points.iter().map(|p| {
                let [z, _] = pose.transform_point([p.z_mm, p.y_mm]);
                (z - d).abs()
            }));
        }
        let (median, p99) = (quantile(&errors, 0.5), quantile(&errors, 0.99));
        println!("wall at {d} mm: median error {median:.2} mm, p99 {p99:.2} mm");
        assert!(median < 3.0 && p99 < 12.0, "wall at {d}: median {median}, p99 {p99}");
    }
}

#[test]
fn a_box_corner_gives_one_corner_where_it_is() {
    let world = World::from_toml_str(BOX, "box").unwrap();
    let mut misses = Vec::new();
    for seed in 0..6u64 {
        let s = seed as f64;
        let pose = Pose2::new(-60.0 * s, 50.0 * (s - 2.5), 0.06 * (s - 2.5));
        let prof = profile(&world, &pose, seed).unwrap();
        assert_eq!(prof.corners.len(), 1, "seed {seed}: {:?}", prof.corners);
        let c = prof.corners[0];
        let [z, y] = pose.transform_point([c.z_mm, c.y_mm]);
        misses.push((z - 800.0).hypot(y));
        assert!((c.angle_rad.to_degrees() - 90.0).abs() < 5.0, "{c:?}");
    }
    println!("box corner misses (mm): {misses:.2?}");
    assert!(quantile(&misses, 0.5) < 5.0 && quantile(&misses, 1.0) < 10.0);
}

#[test]
fn lab_route_poses_see_corners_within_range() {
    let path = repo().join("config/worlds/lab.toml");
    let world = World::load(&path).unwrap();
    let cam = dsloc_hal::sim::default_rig().laser.mount.position_mm;
    let poses = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(1200.0, 0.0, 60f64.to_radians())];
    for (k, pose) in poses.iter().enumerate() {
        for seed in 0..3u64 {
            let prof = profile(&world, pose, seed + 5 * k as u64).unwrap();
            println!(
                "pose {k} seed {seed}: {} points, {} corners",
                prof.points.len(),
                prof.corners.len()
            );
            assert!(prof.corners.len() >= 2, "pose {k}: {:?}", prof.corners);
            assert!(prof.points.len() >= 200, "pose {k}: {} points", prof.points.len());
            let far = prof.points.iter().map(|p| (p.z_mm - cam[0]).hypot(p.y_mm - cam[1]));
            assert!(far.fold(0.0, f64::max) <= 1700.0 + 1e-6);
        }
    }
}

#[test]
fn bad_frames_give_errors_not_profiles() {
    let rig = dsloc_hal::sim::default_rig();
    let (s, t, p) =
        (StripeParams::default(), TriangulationParams::default(), ProfileParams::default());
    let run = |on: GrayImage, off: Option<GrayImage>| {
        let f = LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: off };
        profile_from_frame(&f, &rig.laser, &s, &t, &p)
    };
    let e = run(GrayImage::filled(640, 480, 0), None).unwrap_err();
    assert!(matches!(e, LaserError::Stripe(StripeError::Blank { .. })), "{e}");
    let e = run(GrayImage::filled(640, 480, 255), None).unwrap_err();
    assert!(matches!(e, LaserError::Stripe(StripeError::Saturated { .. })), "{e}");
    // Striped noise: a real frame with bright bars across every column every 60 rows.
    let world = wall_world(1000.0);
    let f = frame(&world, &LaserSimParams::default(), &Pose2::default(), 0);
    let mut px = f.laser_on.clone().into_vec();
    for (i, v) in px.iter_mut().enumerate() {
        if (i / 640) % 60 < 2 {
            *v = 250;
        }
    }
    let striped = GrayImage::from_vec(640, 480, px).unwrap();
    let e = run(striped, f.laser_off.clone()).unwrap_err();
    assert!(matches!(e, LaserError::Stripe(StripeError::Noise { .. })), "{e}");
    let e = run(GrayImage::filled(320, 240, 0), None).unwrap_err();
    assert!(
        matches!(e, LaserError::Triangulation(TriangulationError::MismatchedCalibration { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("320x240") && e.to_string().contains("640x480"), "{e}");
    // Nothing in range: the stripe fades out before the wall.
    let e = profile(&wall_world(2600.0), &Pose2::default(), 0).unwrap_err();
    assert!(matches!(e, LaserError::Stripe(StripeError::NoStripe { .. })), "{e}");
}

#[test]
fn ambient_subtraction_keeps_bright_texture_out() {
    // A bright, contrasty wall under strong ambient light, and a weak laser.
    let world = World::from_toml_str(
        r#"
name = "bright"
[[objects]]
name = "wall"
kind = "wall"
closed = false
polygon = [[1300, 4000], [1300, -4000]]
top_mm = 2400
texture = { pattern = "blobs", features_per_m2 = 300, seed = 5, base = 200, contrast = 110 }
"#,
        "bright",
    )
    .unwrap();
    let rig = dsloc_hal::sim::default_rig();
    let params = StripeParams::default();
    let (mut with_false, mut without_false) = (0, 0);
    for seed in 0..3u64 {
        let pose = Pose2::new(0.0, 0.0, 0.1 * seed as f64);
        // The stripe alone, noiseless, in the dark: where the peaks belong.
        let weak = LaserSimParams { peak_intensity: 90.0, seed, ..Default::default() };
        let dark = LaserSimParams { ambient_level: 0.0, noise_sigma: 0.0, ..weak.clone() };
        let (truth_on, _) = render_laser(&world, &rig.laser, &dark, &pose, seed);
        let truth = extract_stripe(&truth_on, None, &params).unwrap();
        let row_of = |c: u32| truth.iter().find(|p| p.column == c).map(|p| p.row);
        let bright = LaserSimParams { ambient_level: 60.0, ..weak };
        let (on, off) = render_laser(&world, &rig.laser, &bright, &pose, seed);
        let false_peaks = |peaks: &[dsloc::laser::stripe::StripePeak]| {
            peaks
                .iter()
                .filter(|p| row_of(p.column).is_none_or(|r| (p.row - r).abs() > 1.0))
                .count()
        };
        let with = extract_stripe(&on, off.as_ref(), &params).unwrap();
        assert!(with.len() > 600, "{} peaks", with.len());
        with_false += false_peaks(&with);
        let raw = StripeParams { ambient_subtraction: false, ..params.clone() };
        // Without it the texture either wins columns or drowns the frame in ambiguity.
        match extract_stripe(&on, None, &raw) {
            Ok(p) => without_false += false_peaks(&p),
            Err(e) => {
                println!("without the off frame: {e}");
                without_false += 640;
            }
        }
    }
    println!("false peaks: {with_false} with the off frame, {without_false} without");
    assert_eq!(with_false, 0);
    assert!(without_false > with_false);
}
