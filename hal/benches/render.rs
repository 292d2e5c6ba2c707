//! Rendering cost of one simulated capture: the stereo pair and the laser frame (laser-on and
//! laser-off), 640 × 480, in the lab world at the start pose.
#![allow(clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc_hal::geometry::Pose2;
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::world::World;
use std::hint::black_box;
use std::path::PathBuf;

fn bench_render(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml");
    let world = World::load(&path).expect("the lab world loads");
    let rig = dsloc_hal::sim::default_rig();
    let (laser, stereo) = (LaserSimParams::default(), StereoSimParams::default());
    let pose = Pose2::default();
    let mut seq = 0;
    c.bench_function("render stereo pair + laser frame 640x480", |b| {
        b.iter(|| {
            seq += 1;
            let pair = render_stereo(&world, &rig.stereo, &stereo, &pose, seq).expect("rectified");
            let frame = render_laser(&world, &rig.laser, &laser, &pose, seq);
            black_box((pair, frame))
        })
    });
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
