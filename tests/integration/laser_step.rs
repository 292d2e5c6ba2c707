//! The laser path as the localizer calls it: failures become typed outcomes with U_icp = 1,
//! never a confident pose.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use dsloc::laser::profile::LaserError;
use dsloc::laser::stripe::StripeError;
use dsloc::laser::tricp::ModelTree;
use dsloc::laser::{laser_step, LaserFailure, LaserParams};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Pose2};

fn lab_frame(pose: &Pose2, seq: u64) -> LaserFrame {
    let world = World::load(&repo().join("config/worlds/lab.toml")).unwrap();
    let rig = dsloc_hal::sim::default_rig();
    let (on, off) = render_laser(&world, &rig.laser, &LaserSimParams::default(), pose, seq);
    LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: off }
}

fn frame(on: GrayImage) -> LaserFrame {
    LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: None }
}

#[test]
fn a_good_step_is_evidence_and_its_profile_the_next_model() {
    let params = LaserParams::default();
    let calib = dsloc_hal::sim::default_rig().laser;
    let (first, evidence) =
        laser_step(None, &lab_frame(&Pose2::default(), 0), &calib, Pose2::default(), &params);
    assert!(matches!(evidence.estimate, Err(LaserFailure::NoModel)));
    assert_eq!(evidence.uncertainty, 1.0);
    let model = ModelTree::from_profile(&first.unwrap(), &params.tricp).unwrap();
    let moved = Pose2::new(700.0, 0.0, 0.0);
    let guess = Pose2::new(690.0, 12.0, 0.01);
    let (_, evidence) = laser_step(Some(&model), &lab_frame(&moved, 1), &calib, guess, &params);
    let est = evidence.estimate.unwrap();
    assert!((est.motion.z_mm - 700.0).abs() < 5.0, "{est:?}");
    assert!(evidence.uncertainty < 1.0);
}

#[test]
fn bad_frames_are_no_evidence_with_a_reason() {
    let params = LaserParams::default();
    let calib = dsloc_hal::sim::default_rig().laser;
    let cases = [
        (GrayImage::filled(640, 480, 0), "blank"),
        (GrayImage::filled(640, 480, 255), "saturated"),
        (GrayImage::filled(320, 240, 0), "wrong size"),
    ];
    for (image, what) in cases {
        let (profile, evidence) =
            laser_step(None, &frame(image), &calib, Pose2::default(), &params);
        assert!(profile.is_none(), "{what}");
        assert_eq!(evidence.uncertainty, 1.0, "{what}");
        let e = evidence.estimate.unwrap_err();
        assert!(matches!(e, LaserFailure::Profile(_)), "{what}: {e}");
        if what == "blank" {
            assert!(
                matches!(e, LaserFailure::Profile(LaserError::Stripe(StripeError::Blank { .. }))),
                "{e}"
            );
        }
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn a_non_finite_guess_is_refused_not_used() {
    let params = LaserParams::default();
    let calib = dsloc_hal::sim::default_rig().laser;
    let (first, _) =
        laser_step(None, &lab_frame(&Pose2::default(), 0), &calib, Pose2::default(), &params);
    let model = ModelTree::from_profile(&first.unwrap(), &params.tricp).unwrap();
    let guess = Pose2::new(f64::NAN, 0.0, 0.0);
    let (_, evidence) = laser_step(
        Some(&model),
        &lab_frame(&Pose2::new(300.0, 0.0, 0.0), 1),
        &calib,
        guess,
        &params,
    );
    assert!(matches!(evidence.estimate, Err(LaserFailure::Icp(_))), "{:?}", evidence.estimate);
    assert_eq!(evidence.uncertainty, 1.0);
}

#[test]
fn a_single_straight_wall_is_flagged_unobservable_along_it() {
    let world = World::load(&repo().join("config/worlds/corridor.toml")).unwrap();
    let rig = dsloc_hal::sim::default_rig();
    let params = LaserParams::default();
    let render = |pose: &Pose2, seq| {
        let (on, off) = render_laser(&world, &rig.laser, &LaserSimParams::default(), pose, seq);
        LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: off }
    };
    let (first, _) = laser_step(
        None,
        &render(&Pose2::new(2000.0, 500.0, 0.0), 0),
        &rig.laser,
        Pose2::default(),
        &params,
    );
    let model = ModelTree::from_profile(&first.unwrap(), &params.tricp).unwrap();
    let guess = Pose2::new(320.0, 5.0, 0.01);
    let (_, evidence) = laser_step(
        Some(&model),
        &render(&Pose2::new(2300.0, 500.0, 0.0), 1),
        &rig.laser,
        guess,
        &params,
    );
    let est = evidence.estimate.unwrap();
    let dsloc::laser::tricp::Degeneracy::Unobservable { direction } = est.degeneracy else {
        panic!("a straight wall must leave the translation along it open: {est:?}")
    };
    assert!(direction[0].abs() > 0.9, "unobservable direction {direction:?} is not along the wall");
    assert_eq!(evidence.uncertainty, 1.0, "no evidence from a degenerate match");
}
