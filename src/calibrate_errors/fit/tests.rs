//! Tests of `fit`.

#![allow(clippy::unwrap_used)]
use super::*;
use crate::calibrate_errors::{LaserSample, VisionSample};

fn count(samples: usize) -> Count {
    Count { samples, outliers: 0 }
}

#[test]
fn the_chain_pools_violators_and_clamps_kept_values() {
    let c = [count(10), count(30), count(10)];
    let out = non_increasing(&[0.9, 0.9, 0.9], &[Some(0.2), Some(0.6), Some(0.1)], &c);
    assert!((out[0] - 0.5).abs() < 1e-12 && (out[1] - 0.5).abs() < 1e-12, "{out:?}");
    assert_eq!(out[2], 0.1);
    // A kept value stays when in order, and is clamped into its neighbours when not.
    let out = non_increasing(&[0.9, 0.4, 0.9], &[Some(0.8), None, Some(0.1)], &c);
    assert_eq!(out, [0.8, 0.4, 0.1]);
    let out = non_increasing(&[0.9, 0.95, 0.0], &[Some(0.8), None, Some(0.1)], &c);
    assert_eq!(out, [0.8, 0.8, 0.1]);
    let out = non_increasing(&[0.3, 0.9], &[None, Some(0.6)], &c);
    assert_eq!(out, [0.6, 0.6]);
}

#[test]
fn bins_follow_the_rule() {
    let rule = Rule::default();
    let sample = |e: f64, corners, x, nominal| LaserSample {
        error: [e, 0.0, 0.0],
        corners,
        overlap_mm: x,
        nominal,
        gated: e.abs() > 50.0,
        kind: MoveKind::Translation,
    };
    // 40 nominal well-overlapped samples of ±0.3 mm, 10 one-corner ones, half 5 mm off.
    let mut s = Samples { laser_moves: 41, vision_moves: 3, ..Samples::default() };
    for k in 0..40 {
        s.laser.push(sample(if k % 2 == 0 { 0.3 } else { -0.3 }, 3, 800.0, true));
    }
    // A wrong match the gate refuses: evidence, left out of the model and the bins.
    s.laser.push(sample(60.0, 3, 800.0, true));
    for k in 0..10 {
        s.laser.push(sample(if k < 5 { 5.0 } else { 0.0 }, 1, 800.0, false));
    }
    let v = |e, inliers| VisionSample {
        error: [e, 0.0, 0.0],
        inliers,
        nominal: true,
        gated: false,
        kind: MoveKind::Translation,
    };
    s.vision = vec![v(0.5, 50), v(-0.5, 60), v(0.0, 2)];
    let cal = calibrate(&s, &UncertaintyTable::default(), &Default::default(), &rule).unwrap();
    assert_eq!((cal.laser.moves, cal.laser.evidence, cal.laser.fitted), (41, 41, 40));
    // Median 0, median absolute deviation 0.3: σ = 1.4826 × 0.3.
    assert!((cal.laser.model.tz_mm.sigma - 0.4448).abs() < 1e-3, "{:?}", cal.laser.model);
    let bins = &cal.laser_bins;
    assert_eq!((bins[1].samples, bins[1].outliers), (10, 5));
    assert!((cal.laser_table.one_corner - 6.0 / 12.0).abs() < 1e-12);
    assert_eq!((bins[3].samples, bins[3].outliers), (40, 0));
    // 1/42, floored at 0.05; the 0-corner and short-overlap bins are kept.
    assert!((cal.laser_table.well_overlapped - 0.05).abs() < 1e-12);
    assert!(bins[0].kept() && bins[2].kept() && !bins[3].kept());
    assert_eq!(cal.laser_table.no_corner, 0.8);
    assert_eq!(cal.laser_table.half_overlap_factor, 0.5);
    // Every SIFT band has too few samples: Table 2 as it was.
    assert_eq!(cal.vision_table, SiftUncertaintyTable::default());
    assert_eq!(cal.vision_bins.len(), 6);
    s.vision.truncate(1);
    let e = calibrate(&s, &UncertaintyTable::default(), &Default::default(), &rule);
    assert!(e.unwrap_err().to_string().contains("SIFT: 1 of 3 moves"));
}

#[test]
fn each_kind_of_move_gets_its_model_when_there_are_enough() {
    let rule = Rule::default();
    let v = |e: f64, kind| VisionSample {
        error: [e, 0.0, 0.0],
        inliers: 50,
        nominal: true,
        gated: false,
        kind,
    };
    let (t, r) = (MoveKind::Translation, MoveKind::Rotation);
    let mut s = Samples { laser_moves: 2, vision_moves: 40, ..Samples::default() };
    let laser = LaserSample {
        error: [0.0; 3],
        corners: 3,
        overlap_mm: 800.0,
        nominal: true,
        gated: false,
        kind: t,
    };
    s.laser = vec![laser, LaserSample { error: [0.2, 0.0, 0.0], ..laser }];
    // SIFT: ±0.3 mm on 20 translations, −1.5 ± 0.3 mm on 20 rotations.
    for k in 0..20 {
        let e = if k % 2 == 0 { 0.3 } else { -0.3 };
        s.vision.push(v(e, t));
        s.vision.push(v(-1.5 + e, r));
    }
    let cal = calibrate(&s, &UncertaintyTable::default(), &Default::default(), &rule).unwrap();
    let (on_turns, n) = cal.vision.on_rotation.unwrap();
    assert_eq!((cal.vision.fitted, n), (20, 20));
    assert!(cal.vision.model.tz_mm.mean.abs() < 1e-12, "{:?}", cal.vision.model);
    assert!((on_turns.tz_mm.mean + 1.5).abs() < 1e-12, "{on_turns:?}");
    // Each error is within 3 σ of its own kind's model: no outlier in the band.
    assert_eq!(cal.vision_bins.iter().map(|b| b.outliers).sum::<usize>(), 0);
    // Two TrICP samples: one model for all, none on rotations.
    assert!(cal.laser.on_rotation.is_none() && cal.laser.fitted == 2);
    let text = super::super::fragment(&cal, &s, "2026-12-13");
    assert!(text.contains("[fusion.vision_on_rotation]"), "{text}");
    assert!(!text.contains("[fusion.laser_on_rotation]"), "{text}");
    // The fragment loads as the configuration's [fusion] tables.
    let fusion: toml::Value = toml::from_str(&text).unwrap();
    let params: crate::fusion::FusionParams = fusion["fusion"].clone().try_into().unwrap();
    let loaded = params.vision_on_rotation.unwrap();
    assert!((loaded.tz_mm.mean + 1.5).abs() < 1e-3, "{loaded:?}");
    assert!((loaded.tz_mm.sigma - on_turns.tz_mm.sigma).abs() < 1e-3, "{loaded:?}");
}
