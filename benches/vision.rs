//! The vision path on a simulated 640×480 lab pair: SIFT on both images (in parallel) + stereo
//! matching + triangulation, and the ego-motion (view matching + RANSAC + refinement) between
//! the views before and after a 500 mm move. Also SIFT alone, sequential, for the ratio.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc::vision::{
    estimate_motion, match_views, sift, stereo_view, Rectifier, Side, StereoView, VisionParams,
};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, Pose2, Stamp, StereoFrame};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn frame(world: &World, pose: &Pose2, seq: u64) -> StereoFrame {
    let calib = dsloc_hal::sim::default_rig().stereo;
    let (left, right) =
        render_stereo(world, &calib, &StereoSimParams::default(), pose, seq).unwrap();
    StereoFrame { meta: FrameMeta::default(), right_stamp: Stamp(0), left, right }
}

fn bench(c: &mut Criterion) {
    // As the daemon runs (src/heap.rs).
    assert!(dsloc::heap::keep_freed_memory());
    let world =
        World::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/worlds/lab.toml")).unwrap();
    let params = VisionParams::default();
    let rectifier = Rectifier::new(&dsloc_hal::sim::default_rig().stereo, &params.rectify).unwrap();
    let motion = Pose2::new(500.0, 0.0, 0.0);
    let before = frame(&world, &Pose2::default(), 0);
    let after = frame(&world, &motion, 1);
    let view = |f: &StereoFrame| -> StereoView { stereo_view(f, &rectifier, &params).unwrap() };
    let (a, b) = (view(&before), view(&after));
    eprintln!(
        "features {} / {}, landmarks {}; after the move: {} / {}, landmarks {}",
        a.left_features,
        a.right_features,
        a.landmarks.len(),
        b.left_features,
        b.right_features,
        b.landmarks.len()
    );
    let mut g = c.benchmark_group("vision");
    g.sample_size(20).measurement_time(Duration::from_secs(6));
    g.bench_function("stereo_view", |bch| bch.iter(|| view(black_box(&before))));
    g.bench_function("sift_both_sequential", |bch| {
        bch.iter(|| {
            let l = rectifier.rectify(Side::Left, black_box(&before.left)).unwrap();
            let r = rectifier.rectify(Side::Right, black_box(&before.right)).unwrap();
            (sift::detect(&l, &params.sift).unwrap(), sift::detect(&r, &params.sift).unwrap())
        })
    });
    g.finish();
    let rig = rectifier.rig();
    let guess = Pose2::new(510.0, 10.0, 0.01);
    let matches = match_views(&a, &b, guess, rig, &params.tracking);
    let est = estimate_motion(&a.landmarks, &b.landmarks, &matches, rig, &params.egomotion);
    eprintln!("{est:?}");
    c.bench_function("vision/egomotion", |bch| {
        bch.iter(|| {
            let m = match_views(black_box(&a), black_box(&b), guess, rig, &params.tracking);
            estimate_motion(&a.landmarks, &b.landmarks, &m, rig, &params.egomotion).unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
