use super::*;

fn evidence(source: Source, z: f64, y: f64, deg: f64, u: f64) -> Evidence {
    Evidence { source, motion: Pose2::new(z, y, deg.to_radians()), uncertainty: u }
}

fn params(mode: FusionMode) -> FusionParams {
    FusionParams { mode, ..FusionParams::default() }
}

fn assigned(assignment: Assignment) -> FusionParams {
    FusionParams { assignment, ..FusionParams::default() }
}

#[test]
fn one_source_passes_through_less_its_bias() {
    for mode in [FusionMode::Paper, FusionMode::Joint] {
        let p = params(mode);
        let laser = evidence(Source::Laser, 516.0, 3.0, 20.2, 0.2);
        let vision = evidence(Source::Vision, 900.0, 0.0, 5.0, 1.0); // no evidence
        let f = fuse(&[laser, vision], MoveKind::Translation, &p).unwrap();
        assert_eq!(f.sources, vec![laser]);
        let step = if mode == FusionMode::Paper { 0.5 } else { 2.0 };
        assert!((f.motion.z_mm - 500.0).abs() <= step, "{mode:?}: {:?}", f.motion);
        assert!((f.motion.y_mm - 3.0).abs() <= step, "{mode:?}: {:?}", f.motion);
        assert!((f.motion.theta_rad.to_degrees() - 20.0).abs() <= 0.05, "{mode:?}: {:?}", f.motion);
        assert!((f.tz.frame_mass - 0.2).abs() < 1e-9 && f.tz.conflict == 0.0);
    }
}

#[test]
fn no_evidence_at_all_is_an_error() {
    let p = FusionParams::default();
    let a = evidence(Source::Laser, 500.0, 0.0, 0.0, 1.0);
    let b = evidence(Source::Vision, 500.0, 0.0, 0.0, 1.0);
    assert_eq!(fuse(&[a, b], MoveKind::Translation, &p), Err(FusionError::NoEvidence));
    assert_eq!(fuse(&[], MoveKind::Translation, &p), Err(FusionError::NoEvidence));
}

#[test]
fn bad_evidence_is_named() {
    let p = FusionParams::default();
    let nan = evidence(Source::Vision, f64::NAN, 0.0, 0.0, 0.2);
    assert!(matches!(
        fuse(&[nan], MoveKind::Translation, &p),
        Err(FusionError::BadEvidence { sensor: Source::Vision, .. })
    ));
    let u = evidence(Source::Laser, 1.0, 0.0, 0.0, 1.5);
    assert!(matches!(
        fuse(&[u], MoveKind::Translation, &p),
        Err(FusionError::BadEvidence { sensor: Source::Laser, .. })
    ));
}

/// The spread is the fused standard deviation against each sensor's fused alone (its model
/// and U, one source). Consonant evidence multiplies the contours: the spread is below both
/// sensors', their precisions added. With singletons the cross terms m1(c)·U2 + U1·m2(c)
/// outweigh the product m1(c)·m2(c) on a fine candidate line, so the combined masses are a
/// mixture of the two sensors' and the spread lies between the sharper's and the wider's
/// (measured 2026-12-23: Tz 8.09 mm against 5.93 and 9.88 mm alone; consonant 5.75 against
/// 6.71 and 11.18): smaller than the wider sensor's only.
#[test]
fn agreeing_sensors_give_the_agreed_move_with_a_smaller_spread_than_the_wider_sensor() {
    for assignment in [Assignment::Singletons, Assignment::Consonant] {
        let p = assigned(assignment);
        // Both estimates carry their paper biases on top of a true 500 mm, 0.3° move.
        let laser = evidence(Source::Laser, 516.0, 0.0, 0.5, 0.2);
        let vision = evidence(Source::Vision, 507.0, 0.0, 0.4, 0.2);
        let f = fuse(&[laser, vision], MoveKind::Translation, &p).unwrap();
        assert!((f.motion.z_mm - 500.0).abs() <= 0.5, "{assignment:?}: {:?}", f.motion);
        assert!((f.motion.theta_rad.to_degrees() - 0.3).abs() <= 0.03, "{:?}", f.motion);
        // m(Θ) = U1·U2/(1 − K): less than either sensor's.
        let k = f.tz.conflict;
        assert!((f.tz.frame_mass - 0.2 * 0.2 / (1.0 - k)).abs() < 1e-12, "{assignment:?}");
        assert!(f.tz.frame_mass < 0.2, "{assignment:?}");
        assert!(f.tz.winner_mass > 0.0 && (0.0..1.0).contains(&k), "{assignment:?}");
        let sd = f.covariance[(0, 0)].sqrt();
        assert!(sd > 1.0 && sd < 10.0, "{assignment:?}: Tz sd {sd} between 1 and 10 mm");
        let alone = |e: Evidence| fuse(&[e], MoveKind::Translation, &p).unwrap().covariance;
        let (cl, cv) = (alone(laser), alone(vision));
        for (k, axis) in [(0, "Tz"), (2, "θ")] {
            let (fused, a, b) = (f.covariance[(k, k)].sqrt(), cl[(k, k)].sqrt(), cv[(k, k)].sqrt());
            let (sharper, wider) = (a.min(b), a.max(b));
            let what = format!("{assignment:?} {axis}: fused sd {fused}, alone {a} and {b}");
            assert!(fused < wider, "{what}");
            let expected = match assignment {
                // Precisions add.
                Assignment::Consonant => {
                    assert!(fused < sharper, "{what}");
                    1.0 / (1.0 / (a * a) + 1.0 / (b * b)).sqrt()
                }
                // A mixture of the two, equally weighted at equal U.
                Assignment::Singletons => {
                    assert!(fused > sharper, "{what}: now below the sharper sensor's");
                    ((a * a + b * b) / 2.0).sqrt()
                }
            };
            assert!((fused / expected - 1.0).abs() < 0.1, "{what}: expected about {expected}");
        }
    }
}

#[test]
fn consonant_evidence_averages_sensors_that_agree() {
    // Unbiased 500 (σ 6) and 505 mm (σ 10), both sure: near the precision-weighted mean
    // 501.3 (a little short of it: U's floor flattens each contour's tails); singletons on a
    // 0.5 mm line stay nearer the sharper sensor.
    let laser = evidence(Source::Laser, 516.0, 0.0, 0.2, 0.1);
    let vision = evidence(Source::Vision, 512.0, 0.0, 0.1, 0.1);
    let weighted = (500.0 / 36.0 + 505.0 / 100.0) / (1.0 / 36.0 + 1.0 / 100.0);
    let c = fuse(&[laser, vision], MoveKind::Translation, &assigned(Assignment::Consonant));
    let c = c.unwrap();
    assert!(c.motion.z_mm > 501.0 && c.motion.z_mm < weighted, "{:?} vs {weighted}", c.motion);
    assert!(c.tz.conflict < 0.2, "{}", c.tz.conflict);
    let s = fuse(&[laser, vision], MoveKind::Translation, &assigned(Assignment::Singletons));
    let s = s.unwrap();
    let off = |f: &FusedEstimate| (f.motion.z_mm - weighted).abs();
    assert!(off(&s) > off(&c) + 0.2, "{:?} {:?}", s.motion, c.motion);
    // The fused σ is below the sharper sensor's 6 mm / √(1 − U).
    let sd = c.covariance[(0, 0)].sqrt();
    assert!(sd < 6.0 / 0.9f64.sqrt() && sd > 4.0, "{sd}");
}

#[test]
fn consonant_evidence_does_not_depend_on_the_candidate_spacing() {
    let laser = evidence(Source::Laser, 516.0, 0.0, 20.2, 0.3);
    let vision = evidence(Source::Vision, 509.0, 0.0, 20.5, 0.4);
    let at = |mm: f64, deg: f64| {
        let p = FusionParams {
            resolution_mm: mm,
            resolution_deg: deg,
            ..assigned(Assignment::Consonant)
        };
        fuse(&[laser, vision], MoveKind::Rotation, &p).unwrap()
    };
    let (coarse, fine) = (at(1.0, 0.1), at(0.01, 0.001));
    assert!((coarse.motion.z_mm - fine.motion.z_mm).abs() < 1e-6, "{coarse:?} {fine:?}");
    let dth = (coarse.motion.theta_rad - fine.motion.theta_rad).to_degrees().abs();
    assert!(dth < 1e-6, "{dth}");
    assert!((coarse.tz.conflict - fine.tz.conflict).abs() < 1e-3);
}

#[test]
fn the_surer_sensor_wins_a_disagreement() {
    // Far apart, the cross terms m1(c)·U2 + U1·m2(c) of equation (6) outweigh the product
    // m1(c)·m2(c) under either assignment: the winner is the peak of the surer sensor.
    for assignment in [Assignment::Singletons, Assignment::Consonant] {
        the_surer_sensor_wins(assigned(assignment));
    }
}

fn the_surer_sensor_wins(p: FusionParams) {
    let laser = |u| evidence(Source::Laser, 516.0, 0.0, 0.2, u); // unbiased 500 mm
    let vision = |u| evidence(Source::Vision, 547.0, 0.0, 0.1, u); // unbiased 540 mm
    let f = fuse(&[laser(0.2), vision(0.9)], MoveKind::Translation, &p).unwrap();
    assert!((f.motion.z_mm - 500.0).abs() <= 0.5, "{:?}: {:?}", p.assignment, f.motion);
    let g = fuse(&[laser(0.5), vision(0.05)], MoveKind::Translation, &p).unwrap();
    assert!((g.motion.z_mm - 540.0).abs() <= 0.5, "{:?}: {:?}", p.assignment, g.motion);
    // Far apart the sources conflict: K near (1 − U1)(1 − U2).
    assert!(g.tz.conflict > 0.4, "{:?}: K {}", p.assignment, g.tz.conflict);
}

#[test]
fn joint_and_paper_modes_agree_on_a_plain_case() {
    let laser = evidence(Source::Laser, 716.0, 12.0, 30.2, 0.2);
    let vision = evidence(Source::Vision, 709.0, 8.0, 30.3, 0.4);
    let a = fuse(&[laser, vision], MoveKind::Translation, &params(FusionMode::Paper)).unwrap();
    let b = fuse(&[laser, vision], MoveKind::Translation, &params(FusionMode::Joint)).unwrap();
    assert!(b.tz.candidates <= FusionParams::default().max_joint_candidates);
    assert!((a.motion.z_mm - b.motion.z_mm).abs() < 2.5, "{:?} vs {:?}", a.motion, b.motion);
    assert!((a.motion.y_mm - b.motion.y_mm).abs() < 4.0, "{:?} vs {:?}", a.motion, b.motion);
    let dth = (a.motion.theta_rad - b.motion.theta_rad).to_degrees().abs();
    assert!(dth < 0.1, "{dth}");
    let c = b.covariance;
    assert!(c[(0, 0)] > 0.0 && c[(1, 1)] > 0.0 && c[(2, 2)] > 0.0);
    assert!((c - c.transpose()).amax() < 1e-9);
}

#[test]
fn the_odometry_fuses_as_a_source_of_its_own() {
    // Whether it takes part is the localizer's business (`[fusion.odometry] enabled`, tested
    // in src/localize/judge.rs); given as evidence, it is fused by its own model.
    let p = FusionParams::default();
    let odo = evidence(Source::Odometry, 500.0, 0.0, 0.0, p.odometry.uncertainty);
    let f = fuse(&[odo], MoveKind::Translation, &p).unwrap();
    assert_eq!(f.sources.len(), 1);
    assert!((f.motion.z_mm - 500.0).abs() <= 0.5);
}

#[test]
fn the_winner_is_placed_between_candidates() {
    // One Gaussian source off the candidate lattice: the fused value is its unbiased estimate,
    // not the nearest candidate.
    let p = FusionParams { resolution_mm: 0.5, resolution_deg: 0.02, ..FusionParams::default() };
    let laser = evidence(Source::Laser, 516.13, 0.0, 20.207, 0.2);
    let f = fuse(&[laser], MoveKind::Rotation, &p).unwrap();
    assert!((f.motion.z_mm - 500.13).abs() < 1e-6, "{:?}", f.motion);
    assert!((f.motion.theta_rad.to_degrees() - 20.007).abs() < 1e-6, "{:?}", f.motion);
}

#[test]
fn on_a_rotation_each_sensor_is_taken_by_its_rotation_model() {
    let mut p = FusionParams { resolution_mm: 0.1, ..FusionParams::default() };
    let turn = SensorModel {
        tz_mm: ErrorModel::new(-2.0, 6.0),
        ty_mm: ErrorModel::new(0.0, 6.0),
        theta_deg: ErrorModel::new(0.0, 2.0),
    };
    p.laser_on_rotation = Some(turn);
    let laser = evidence(Source::Laser, 3.0, 0.0, 30.0, 0.2);
    let on_turn = fuse(&[laser], MoveKind::Rotation, &p).unwrap();
    let on_straight = fuse(&[laser], MoveKind::Translation, &p).unwrap();
    // Less the rotation model's bias (−2 mm) on a turn, the translation model's (16 mm) else.
    assert!((on_turn.motion.z_mm - 5.0).abs() < 1e-6, "{:?}", on_turn.motion);
    assert!((on_straight.motion.z_mm + 13.0).abs() < 1e-6, "{:?}", on_straight.motion);
}

#[test]
fn consonant_evidence_in_total_conflict_is_an_error() {
    let p = assigned(Assignment::Consonant);
    let laser = evidence(Source::Laser, 516.0, 0.0, 0.2, 0.0);
    let vision = evidence(Source::Vision, 900.0, 0.0, 0.1, 0.0);
    let e = fuse(&[laser, vision], MoveKind::Translation, &p).unwrap_err();
    assert!(matches!(e, FusionError::Combine(CombineError::TotalConflict { .. })), "{e:?}");
}
