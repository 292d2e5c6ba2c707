//! Laser path timing on a 640 × 480 frame of the lab world: stripe extraction plus
//! triangulation (target ≤ 1 ms in release), and profile building on its own.

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc::laser::profile::{build_profile, ProfileParams};
use dsloc::laser::stripe::{extract_stripe, StripeParams};
use dsloc::laser::triangulate::{triangulate, TriangulationParams};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::Pose2;
use std::hint::black_box;
use std::path::PathBuf;

fn laser_extract(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("config/worlds/lab.toml");
    let Ok(world) = World::load(&path) else { return };
    let rig = dsloc_hal::sim::default_rig();
    let pose = Pose2::new(1200.0, 0.0, 60f64.to_radians());
    let (on, off) = render_laser(&world, &rig.laser, &LaserSimParams::default(), &pose, 0);
    let (sp, tp, pp) =
        (StripeParams::default(), TriangulationParams::default(), ProfileParams::default());

    c.bench_function("laser_stripe_and_triangulate", |b| {
        b.iter(|| {
            let peaks = extract_stripe(black_box(&on), off.as_ref(), &sp).unwrap_or_default();
            triangulate(&peaks, &rig.laser, &tp).unwrap_or_default()
        })
    });
    let peaks = extract_stripe(&on, off.as_ref(), &sp).unwrap_or_default();
    c.bench_function("laser_stripe_only", |b| {
        b.iter(|| extract_stripe(black_box(&on), off.as_ref(), &sp).unwrap_or_default())
    });
    let points = triangulate(&peaks, &rig.laser, &tp).unwrap_or_default();
    c.bench_function("laser_build_profile", |b| {
        b.iter(|| build_profile(black_box(points.clone()), &pp))
    });
}

criterion_group!(benches, laser_extract);
criterion_main!(benches);
