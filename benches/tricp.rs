//! TrICP of two ≈ 640-ray profiles of a synthetic room fragment with corners.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc::laser::tricp::synth::{self, Scanner};
use dsloc::laser::tricp::{trimmed_icp, ModelTree, TricpParams};
use dsloc::laser::{Profile, ProfilePoint};
use dsloc_hal::Pose2;
use std::hint::black_box;

/// Deterministic ±2 mm jitter, so the bench needs no random generator.
fn jitter(mut pts: Vec<ProfilePoint>, phase: f64) -> Vec<ProfilePoint> {
    for (i, p) in pts.iter_mut().enumerate() {
        let x = i as f64 * 0.618 + phase;
        p.z_mm += 2.0 * (x * 12.9898).sin();
        p.y_mm += 2.0 * (x * 78.233).cos();
    }
    pts
}

fn bench(c: &mut Criterion) {
    let walls = synth::turned(&synth::room_fragment(), -0.3);
    let s = Scanner::default();
    let truth = Pose2::new(400.0, 20.0, 25f64.to_radians());
    let model = jitter(synth::scan(&walls, Pose2::default(), &s), 0.0);
    let data =
        Profile { points: jitter(synth::scan(&walls, truth, &s), 0.5), ..Default::default() };
    let guess = Pose2::new(412.0, 8.0, 26.5f64.to_radians());
    let p = TricpParams::default();
    eprintln!("model {} points, data {} points", model.len(), data.points.len());
    c.bench_function("tricp/build_tree", |b| {
        b.iter(|| ModelTree::new(black_box(&model), &p).unwrap())
    });
    let tree = ModelTree::new(&model, &p).unwrap();
    eprintln!("{:?}", trimmed_icp(&tree, &data, guess, &p).unwrap());
    c.bench_function("tricp/align", |b| {
        b.iter(|| trimmed_icp(black_box(&tree), black_box(&data), guess, &p).unwrap())
    });
    c.bench_function("tricp/build_and_align", |b| {
        b.iter(|| {
            let tree = ModelTree::new(black_box(&model), &p).unwrap();
            trimmed_icp(&tree, black_box(&data), guess, &p).unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
