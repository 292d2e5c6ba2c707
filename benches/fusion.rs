//! The fusion of one step's two estimates: paper mode (Tz and θ lines, singletons or
//! consonant evidence) and joint mode (one (Tz, Ty, θ) grid), with the paper's error models.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc::fusion::{fuse, Assignment, Evidence, FusionMode, FusionParams, MoveKind, Source};
use dsloc_hal::Pose2;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let laser = Evidence {
        source: Source::Laser,
        motion: Pose2::new(716.0, 4.0, 0.5f64.to_radians()),
        uncertainty: 0.2,
    };
    let vision = Evidence {
        source: Source::Vision,
        motion: Pose2::new(709.0, -2.0, 0.3f64.to_radians()),
        uncertainty: 0.4,
    };
    let evidence = [laser, vision];
    let cases = [
        ("paper", FusionMode::Paper, Assignment::Singletons),
        ("paper_consonant", FusionMode::Paper, Assignment::Consonant),
        ("joint", FusionMode::Joint, Assignment::Singletons),
    ];
    for (name, mode, assignment) in cases {
        let params = FusionParams { mode, assignment, ..FusionParams::default() };
        let f = fuse(&evidence, MoveKind::Translation, &params).unwrap();
        eprintln!(
            "{name}: {:?}, {} + {} candidates, K {:.3}",
            f.motion, f.tz.candidates, f.theta.candidates, f.tz.conflict
        );
        let name = format!("fusion/{name}");
        c.bench_function(&name, |b| {
            b.iter(|| fuse(black_box(&evidence), MoveKind::Translation, &params).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
