#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use dsloc::laser::profile::{build_profile, ProfileParams};
use dsloc::laser::stripe::{extract_stripe, StripeParams};
use dsloc::laser::triangulate::{triangulate, TriangulationParams};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::Pose2;

const WALL: &str = r#"
name = "wall"
[[objects]]
name = "wall"
kind = "wall"
closed = false
polygon = [[1000, 3000], [1000, -3000]]
top_mm = 2400
texture = { pattern = "blobs", features_per_m2 = 120, seed = 11, base = 165, contrast = 75 }
"#;

#[test]
fn explore() {
    let world = World::from_toml_str(WALL, "wall").unwrap();
    let rig = dsloc_hal::sim::default_rig();
    for seed in 0..3u64 {
        let sim = LaserSimParams { seed, ..Default::default() };
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let (on, off) = render_laser(&world, &rig.laser, &sim, &pose, seed);
        let peaks = extract_stripe(&on, off.as_ref(), &StripeParams::default()).unwrap();
        let pts = triangulate(&peaks, &rig.laser, &TriangulationParams::default()).unwrap();
        let mut err: Vec<f64> = pts.iter().map(|p| (p.z_mm - 1000.0).abs()).collect();
        err.sort_by(f64::total_cmp);
        let prof = build_profile(pts.clone(), &ProfileParams::default());
        println!(
            "seed {seed}: peaks {} pts {} median {:.2} p95 {:.2} max {:.2} segs {:?} corners {:?}",
            peaks.len(),
            pts.len(),
            err[err.len() / 2],
            err[err.len() * 95 / 100],
            err[err.len() - 1],
            prof.segments,
            prof.corners
        );
    }
}

const BOX: &str = r#"
name = "box"
[[objects]]
name = "box"
kind = "box"
polygon = [[800, 0], [1100, 300], [1400, 0], [1100, -300]]
top_mm = 500
texture = { pattern = "blobs", features_per_m2 = 120, seed = 11, base = 165, contrast = 75 }
[[objects]]
name = "wall"
kind = "wall"
closed = false
polygon = [[1600, 3000], [1600, -3000]]
top_mm = 2400
texture = { pattern = "blobs", features_per_m2 = 120, seed = 11, base = 165, contrast = 75 }
"#;

fn run(world: &World, pose: Pose2, seed: u64) -> dsloc::laser::Profile {
    let rig = dsloc_hal::sim::default_rig();
    let sim = LaserSimParams { seed, ..Default::default() };
    let (on, off) = render_laser(world, &rig.laser, &sim, &pose, seed);
    let t = std::time::Instant::now();
    let peaks = extract_stripe(&on, off.as_ref(), &StripeParams::default()).unwrap();
    let pts = triangulate(&peaks, &rig.laser, &TriangulationParams::default()).unwrap();
    let e = t.elapsed();
    let prof = build_profile(pts.clone(), &ProfileParams::default());
    println!(
        "  peaks {} pts {} kept {} segs {} corners {:?} t {:?}",
        peaks.len(),
        pts.len(),
        prof.points.len(),
        prof.segments.len(),
        prof.corners
            .iter()
            .map(|c| (c.z_mm.round(), c.y_mm.round(), c.angle_rad.to_degrees().round()))
            .collect::<Vec<_>>(),
        e
    );
    prof
}

#[test]
fn explore2() {
    let world = World::from_toml_str(BOX, "box").unwrap();
    for seed in 0..4u64 {
        let pose = Pose2::new(
            -(seed as f64) * 100.0,
            (seed as f64 - 1.5) * 60.0,
            (seed as f64 - 1.5) * 0.1,
        );
        println!("box pose {pose:?}");
        run(&world, pose, seed);
    }
    let lab = World::load(
        &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("config/worlds/lab.toml"),
    )
    .unwrap();
    for (i, pose) in [
        Pose2::new(0.0, 0.0, 0.0),
        Pose2::new(1200.0, 0.0, 60f64.to_radians()),
        Pose2::new(700.0, 0.0, 0.0),
        Pose2::new(1200.0, 1000.0, 3.0),
    ]
    .iter()
    .enumerate()
    {
        println!("lab pose {pose:?}");
        run(&lab, *pose, i as u64);
    }
}
