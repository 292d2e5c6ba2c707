//! TrICP of two ≈ 640-ray profiles of a synthetic room fragment with corners.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc::laser::tricp::plane_tree::PlaneTree;
use dsloc::laser::tricp::synth::{self, Scanner};
use dsloc::laser::tricp::{trimmed_icp, ModelTree, TricpParams};
use dsloc::laser::{Profile, ProfilePoint};
use dsloc_hal::Pose2;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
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

/// One ICP iteration's closest-point queries: every data point, moved by a small step, against
/// the model, by kiddo's exact query and by the ICP's own tree from the last step's answers.
fn closest_points(c: &mut Criterion) {
    let walls = synth::turned(&synth::room_fragment(), -0.3);
    let s = Scanner::default();
    let model: Vec<[f64; 2]> = jitter(synth::scan(&walls, Pose2::default(), &s), 0.0)
        .iter()
        .map(|p| [p.z_mm, p.y_mm])
        .collect();
    let step = Pose2::new(3.0, -2.0, 0.2f64.to_radians());
    let before: Vec<[f64; 2]> = jitter(synth::scan(&walls, Pose2::new(400.0, 20.0, 0.44), &s), 0.5)
        .iter()
        .map(|p| Pose2::new(400.0, 20.0, 0.44).transform_point([p.z_mm, p.y_mm]))
        .collect();
    let after: Vec<[f64; 2]> = before.iter().map(|p| step.transform_point(*p)).collect();
    let gate2 = 150.0f64 * 150.0;
    let kiddo: ImmutableKdTree<f64, 2> = ImmutableKdTree::new_from_slice(&model).unwrap();
    let ours = PlaneTree::new(&model);
    let last: Vec<u32> =
        before.iter().map(|q| ours.nearest(q, gate2, &[]).map_or(u32::MAX, |f| f.0)).collect();
    c.bench_function("tricp/closest_points/kiddo", |b| {
        b.iter(|| {
            after
                .iter()
                .map(|q| kiddo.query(q).nearest_one::<SquaredEuclidean<f64>>().execute())
                .filter(|nn| nn.distance <= gate2)
                .count()
        })
    });
    c.bench_function("tricp/closest_points/plane_tree_hinted", |b| {
        b.iter(|| {
            after.iter().zip(&last).filter_map(|(q, &h)| ours.nearest(q, gate2, &[h])).count()
        })
    });
    c.bench_function("tricp/closest_points/plane_tree_cold", |b| {
        b.iter(|| after.iter().filter_map(|q| ours.nearest(q, gate2, &[])).count())
    });
}

criterion_group!(benches, bench, closest_points);
criterion_main!(benches);
