//! The simulator's world files and renderers, checked against the geometry.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::geometry::{LaserCameraCalibration, Pose2, StereoCalibration};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams, SimLaserCamera};
use dsloc_hal::sim::stereo::{render_stereo, SimStereoCamera, StereoSimParams};
use dsloc_hal::sim::topview::render_top_view;
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::sim::world::{World, WorldError};
use dsloc_hal::{GrayImage, LaserLineCamera, StereoCamera};
use nalgebra::Point3;
use std::path::PathBuf;
use std::sync::Arc;

/// The test calibration: the simulator's default rig (laser camera 300 mm up, pitched 15°,
/// mild distortion, laser plane 150 mm up; stereo 600 mm up, baseline 120 mm).
fn rig() -> (LaserCameraCalibration, StereoCalibration) {
    let r = dsloc_hal::sim::default_rig();
    (r.laser, r.stereo)
}

fn worlds_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/worlds")
}

/// A world with one straight wall across the view at `z = d`, plus `extra` TOML.
fn wall_world(d: f64, texture: &str, extra: &str) -> World {
    let text = format!(
        "name = \"wall\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\nclosed = false\n\
         polygon = [[{d}, 6000], [{d}, -6000]]\ntop_mm = 2400\ntexture = {texture}\n{extra}"
    );
    World::from_toml_str(&text, "wall.toml").unwrap()
}

fn quiet_laser() -> LaserSimParams {
    LaserSimParams { noise_sigma: 0.0, ..Default::default() }
}

fn brightest_row(img: &GrayImage, x: u32) -> (u32, u8) {
    (0..img.height())
        .map(|y| (y, img.get(x, y).unwrap()))
        .max_by_key(|&(y, v)| (v, std::cmp::Reverse(y)))
        .unwrap()
}

/// Where the laser line on the wall `z = d` appears in column `u`: the line is
/// `(d, y, 150)` in the robot frame; find its `y` for column `u` by bisection of the exact
/// projection (with distortion), then take that point's row.
fn analytic_stripe_row(calib: &LaserCameraCalibration, d: f64, u: f64) -> f64 {
    let cam_from_robot = calib.mount.robot_from_camera().inverse();
    let px = |y: f64| {
        calib.intrinsics.project(&(cam_from_robot * Point3::new(d, y, 150.0)).coords).unwrap()
    };
    let (mut lo, mut hi) = (-d, d); // u decreases as y (left) grows
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if px(mid).x > u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    px(0.5 * (lo + hi)).y
}

#[test]
fn parse_errors_name_file_key_and_line() {
    let text = "name = \"t\"\n\n[[objects]]\nname = \"a\"\nkind = \"box\"\npolygon = [[0,0],[100,0],[0,100]]\ntop_mm = 10\n\n[[objects]]\nname = \"b\"\nkind = \"box\"\npolygon = \"oops\"\ntop_mm = 10\n";
    match World::from_toml_str(text, "bad.toml") {
        Err(WorldError::Parse { path, key, line, message }) => {
            assert_eq!(path, PathBuf::from("bad.toml"));
            assert_eq!(key, "objects[1].polygon");
            assert_eq!(line, 12, "{message}");
        }
        other => panic!("{other:?}"),
    }
    let e = World::from_toml_str("name = \"t\"\n[[objects]]\nname = \"a\"\nkind = \"box\"\npolygon = [[0,0],[100,0],[0,100]]\ntop_mm = 10\ntexture = { pattern = \"stripes\" }\n", "p.toml").unwrap_err();
    assert!(
        matches!(&e, WorldError::Parse { key, line: 7, .. } if key == "objects[0].texture.pattern"),
        "{e}"
    );
    let e = World::from_toml_str("name = \"t\"\ncolour = 3\n", "u.toml").unwrap_err();
    assert!(matches!(&e, WorldError::Parse { line: 2, .. }), "{e}");
    assert!(e.to_string().starts_with("u.toml:2:"), "{e}");
    let e = World::from_toml_str("name = \n", "s.toml").unwrap_err();
    assert!(matches!(&e, WorldError::Parse { line: 1, .. }), "{e}");
    let e = World::load(&worlds_dir().join("no-such-world.toml")).unwrap_err();
    assert!(matches!(e, WorldError::Read { .. }), "{e}");
}

#[test]
fn invalid_worlds_name_the_key() {
    let obj = |poly: &str, extra: &str| {
        format!("name = \"t\"\n[[objects]]\nname = \"a\"\nkind = \"box\"\npolygon = {poly}\ntop_mm = 10\n{extra}")
    };
    let key_of = |text: String| match World::from_toml_str(&text, "v.toml") {
        Err(WorldError::Invalid { key, .. }) => key,
        other => panic!("{other:?}"),
    };
    assert_eq!(key_of(obj("[[0,0],[100,0],[0,100]]", "bottom_mm = 10")), "objects[0].top_mm");
    assert_eq!(key_of(obj("[[0,0],[100,100],[100,0],[0,100]]", "")), "objects[0].polygon");
    assert_eq!(key_of(obj("[[0,0],[100,0],[200,0]]", "")), "objects[0].polygon");
    assert_eq!(key_of(obj("[[0,0]]", "closed = false")), "objects[0].polygon");
    assert_eq!(key_of(obj("[[0,0],[0,0],[0,100]]", "")), "objects[0].polygon[1]");
    assert_eq!(
        key_of(obj("[[0,0],[100,0],[0,100]]", "texture = { base = 300 }")),
        "objects[0].texture.base"
    );
    assert_eq!(
        key_of(obj("[[0,0],[100,0],[0,100]]", "faces = [{ edge = 3, texture = {} }]")),
        "objects[0].faces[0].edge"
    );
    assert_eq!(
        key_of(obj("[[0,0],[100,0],[0,100]]", "top_mm = nan").replace("top_mm = 10\n", "")),
        "objects[0].top_mm"
    );
}

#[test]
fn shipped_worlds_load_and_leave_the_start_free() {
    let lab = World::load(&worlds_dir().join("lab.toml")).unwrap();
    assert!(lab.objects.len() > 25 && lab.faces.len() > 100);
    assert!(lab.clearance_mm([0.0, 0.0]) > 400.0);
    let corridor = World::load(&worlds_dir().join("corridor.toml")).unwrap();
    assert!(corridor.clearance_mm([0.0, 0.0]) > 400.0);
}

#[test]
fn stripe_row_matches_the_geometry() {
    let (calib, _) = rig();
    for d in [700.0, 1200.0, 1600.0] {
        let world = wall_world(d, "{ pattern = \"blobs\", features_per_m2 = 100 }", "");
        let (on, off) = render_laser(&world, &calib, &quiet_laser(), &Pose2::default(), 0);
        assert!(off.is_some());
        for u in (280..=360).step_by(8) {
            let (row, value) = brightest_row(&on, u);
            let expect = analytic_stripe_row(&calib, d, f64::from(u));
            assert!(value > 150, "d {d} column {u}: peak {value}");
            assert!(
                (f64::from(row) - expect).abs() <= 0.5,
                "d {d} column {u}: row {row}, geometry {expect:.2}"
            );
        }
    }
}

#[test]
fn no_stripe_beyond_max_range() {
    let (calib, _) = rig();
    let world = wall_world(2300.0, "{ pattern = \"blobs\", features_per_m2 = 100 }", "");
    let (on, off) = render_laser(&world, &calib, &quiet_laser(), &Pose2::default(), 0);
    assert_eq!(on, off.unwrap());
}

#[test]
fn occluded_stripe_points_are_absent() {
    let (calib, _) = rig();
    // A slab floating above the laser plane hides the middle of the wall's stripe from the
    // camera but lets the light pass underneath.
    let slab = "[[objects]]\nname = \"slab\"\nkind = \"box\"\npolygon = [[700, -200], [800, -200], [800, 200], [700, 200]]\nbottom_mm = 180\ntop_mm = 600\n";
    let world = wall_world(1500.0, "{ pattern = \"plain\", base = 150 }", slab);
    let (on, off) = render_laser(&world, &calib, &quiet_laser(), &Pose2::default(), 0);
    let off = off.unwrap();
    let cam_from_robot = calib.mount.robot_from_camera().inverse();
    let column = |y: f64| {
        calib
            .intrinsics
            .project(&(cam_from_robot * Point3::new(1500.0, y, 150.0)).coords)
            .unwrap()
            .x
            .round() as u32
    };
    let stripe = |x: u32| {
        (0..on.height())
            .map(|y| on.get(x, y).unwrap().saturating_sub(off.get(x, y).unwrap()))
            .max()
            .unwrap()
    };
    for y in [-300.0, -150.0, 0.0, 150.0, 300.0] {
        assert_eq!(stripe(column(y)), 0, "y {y}: stripe seen through the slab");
    }
    for y in [-800.0, -650.0, 650.0, 800.0] {
        assert!(stripe(column(y)) > 100, "y {y}: stripe missing");
    }
}

fn sad_disparity(left: &GrayImage, right: &GrayImage, x: u32, y: u32, r: i64) -> (u32, f64) {
    let px = |img: &GrayImage, x: i64, y: i64| f64::from(img.get(x as u32, y as u32).unwrap());
    let cost = |d: i64| {
        let mut s = 0.0;
        for dy in -r..=r {
            for dx in -r..=r {
                s += (px(left, x as i64 + dx, y as i64 + dy)
                    - px(right, x as i64 + dx - d, y as i64 + dy))
                .abs();
            }
        }
        s
    };
    let mean = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .map(|(dx, dy)| px(left, x as i64 + dx, y as i64 + dy))
        .sum::<f64>()
        / ((2 * r + 1) * (2 * r + 1)) as f64;
    let spread = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .map(|(dx, dy)| (px(left, x as i64 + dx, y as i64 + dy) - mean).abs())
        .sum::<f64>();
    let best = (0..=80).min_by(|&a, &b| cost(a).total_cmp(&cost(b))).unwrap();
    (best as u32, spread)
}

#[test]
fn stereo_disparity_matches_depth() {
    let (_, stereo) = rig();
    let z = 1500.0; // from the left camera, which sits 50 mm forward
    let world =
        wall_world(z + 50.0, "{ pattern = \"blobs\", features_per_m2 = 150, contrast = 80 }", "");
    let (left, right) =
        render_stereo(&world, &stereo, &StereoSimParams::default(), &Pose2::default(), 0).unwrap();
    let expect = stereo.left.fx * stereo.baseline_mm() / z;
    let mut checked = 0;
    for y in (60..420).step_by(40) {
        for x in (160..600).step_by(40) {
            let (d, spread) = sad_disparity(&left, &right, x, y, 7);
            if spread < 225.0 * 4.0 {
                continue; // too little texture in this patch to match
            }
            checked += 1;
            assert!(
                (f64::from(d) - expect).abs() <= 1.0,
                "({x},{y}): disparity {d}, expected {expect}"
            );
        }
    }
    assert!(checked > 40, "only {checked} textured patches");
}

#[test]
fn featureless_wall_gives_near_constant_images() {
    let (_, stereo) = rig();
    let world = wall_world(
        1550.0,
        "{ pattern = \"plain\", base = 160 }",
        "[floor]\npattern = \"plain\"\nbase = 90\n",
    );
    let quiet = StereoSimParams { noise_sigma: 0.0, ..Default::default() };
    let (left, _) = render_stereo(&world, &stereo, &quiet, &Pose2::default(), 0).unwrap();
    // Rows 0..430 see the wall only (the floor starts near row 440).
    for y in 0..430 {
        let row = left.row(y).unwrap();
        for w in row.windows(2) {
            assert!(w[0].abs_diff(w[1]) <= 1, "row {y}: step {} -> {}", w[0], w[1]);
        }
        let (lo, hi) = (row.iter().min().unwrap(), row.iter().max().unwrap());
        assert!(hi - lo <= 10, "row {y}: {lo}..{hi}");
    }
}

#[test]
fn renders_are_deterministic_and_noise_changes_with_seq() {
    let (laser, stereo) = rig();
    let world = World::load(&worlds_dir().join("lab.toml")).unwrap();
    let pose = Pose2::new(300.0, -100.0, 0.2);
    let a = render_laser(&world, &laser, &LaserSimParams::default(), &pose, 5);
    let b = render_laser(&world, &laser, &LaserSimParams::default(), &pose, 5);
    assert_eq!(a, b);
    let c = render_laser(&world, &laser, &LaserSimParams::default(), &pose, 6);
    assert_ne!(a.0, c.0);
    let mean_diff = |x: &GrayImage, y: &GrayImage| {
        x.as_slice().iter().zip(y.as_slice()).map(|(p, q)| f64::from(p.abs_diff(*q))).sum::<f64>()
            / x.as_slice().len() as f64
    };
    assert!(mean_diff(&a.0, &c.0) < 4.0);
    assert_ne!(a.0, a.1.clone().unwrap());
    let s1 = render_stereo(&world, &stereo, &StereoSimParams::default(), &pose, 5).unwrap();
    let s2 = render_stereo(&world, &stereo, &StereoSimParams::default(), &pose, 5).unwrap();
    let s3 = render_stereo(&world, &stereo, &StereoSimParams::default(), &pose, 6).unwrap();
    assert_eq!(s1, s2);
    assert_ne!(s1.0, s3.0);
    assert!(mean_diff(&s1.0, &s3.0) < 3.0);
}

#[test]
fn sim_cameras_capture_from_the_true_pose() {
    let (laser, stereo) = rig();
    let world = Arc::new(World::load(&worlds_dir().join("lab.toml")).unwrap());
    let truth = GroundTruth::new(Pose2::default());
    let mut cam =
        SimLaserCamera::new(world.clone(), laser, LaserSimParams::default(), truth.clone())
            .unwrap();
    assert_eq!(cam.name(), "sim:laser");
    let f0 = cam.capture().unwrap();
    truth.set(Pose2::new(500.0, 0.0, 0.3));
    let f1 = cam.capture().unwrap();
    assert_eq!((f0.meta.seq, f1.meta.seq), (0, 1));
    assert!(f1.meta.stamp >= f0.meta.stamp && f0.laser_off.is_some());
    assert_eq!(
        f1.laser_on,
        render_laser(&world, &laser, &LaserSimParams::default(), &truth.get(), 1).0
    );
    let mut st =
        SimStereoCamera::new(world.clone(), stereo, StereoSimParams::default(), truth.clone())
            .unwrap();
    assert_eq!(st.name(), "sim:stereo");
    let p = st.capture().unwrap();
    assert_eq!((p.meta.seq, p.left.width(), p.left.height()), (0, 640, 480));
    assert!(p.right_stamp >= p.meta.stamp);
    // In the simulator both exposures happen at one instant (the render time is no skew).
    assert_eq!(p.right_stamp, p.meta.stamp);
    let bad = StereoCalibration { rectified: false, ..stereo };
    let e = SimStereoCamera::new(world.clone(), bad, StereoSimParams::default(), truth.clone())
        .unwrap_err();
    assert!(e.to_string().contains("rectified"), "{e}");
    let mut distorted = stereo;
    distorted.left.distortion[0] = -0.1;
    distorted.right = distorted.left;
    assert!(SimStereoCamera::new(
        world.clone(),
        distorted,
        StereoSimParams::default(),
        truth.clone()
    )
    .is_err());
    let bad_params = LaserSimParams { stripe_sigma_px: 0.0, ..Default::default() };
    let e = SimLaserCamera::new(world, laser, bad_params, truth).unwrap_err();
    assert!(e.to_string().contains("stripe_sigma_px"), "{e}");
}

#[test]
fn top_view_draws_the_lab() {
    let (laser, stereo) = rig();
    let world = World::load(&worlds_dir().join("lab.toml")).unwrap();
    let img = render_top_view(
        &world,
        &Pose2::default(),
        &laser,
        &LaserSimParams::default(),
        &stereo,
        100.0,
    );
    assert!(img.width() > 500 && img.height() > 600);
    let red = img.pixels().filter(|p| p.0 == [220, 0, 0]).count();
    assert!(red > 50, "laser hits drawn: {red}");
}

/// Writes renders of the lab to /tmp/dsloc_sim for eyes: `cargo test -- --ignored`.
#[test]
#[ignore]
fn write_pngs() {
    let (laser, stereo) = rig();
    let world = World::load(&worlds_dir().join("lab.toml")).unwrap();
    let dir = PathBuf::from("/tmp/dsloc_sim");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, pose) in [
        Pose2::default(),
        Pose2::new(800.0, 300.0, 0.6),
        Pose2::new(1500.0, -300.0, -0.5),
        Pose2::new(200.0, 0.0, std::f64::consts::PI),
    ]
    .iter()
    .enumerate()
    {
        let (on, off) = render_laser(&world, &laser, &LaserSimParams::default(), pose, 0);
        on.save_png(&dir.join(format!("laser_on_{i}.png"))).unwrap();
        off.unwrap().save_png(&dir.join(format!("laser_off_{i}.png"))).unwrap();
        let (l, r) = render_stereo(&world, &stereo, &StereoSimParams::default(), pose, 0).unwrap();
        l.save_png(&dir.join(format!("left_{i}.png"))).unwrap();
        r.save_png(&dir.join(format!("right_{i}.png"))).unwrap();
        render_top_view(&world, pose, &laser, &LaserSimParams::default(), &stereo, 100.0)
            .save(dir.join(format!("top_{i}.png")))
            .unwrap();
    }
}
