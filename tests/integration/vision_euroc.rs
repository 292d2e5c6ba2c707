//! The vision path on a generated EuRoC / ASL folder: distorted, slightly rotated cameras
//! (EuRoC-like intrinsics and distortion) rendered by the simulator, written in the folder
//! format, read back, rectified by OpenCV and run through the whole path. Checks that the
//! rectified rows of stereo matches agree to a fraction of a pixel, that there are hundreds of
//! landmarks, and that the motion between pairs is right to the millimetre.
//!
//! `cargo test --test vision_euroc -- --nocapture` prints the figures.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::repo;
use dsloc::dataset::euroc::{write_folder, EurocStereo};
use dsloc::stats::quantile;
use dsloc::vision::{vision_step, Rectifier, StereoView, VisionParams};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::sim::raycast::RayCaster;
use dsloc_hal::sim::stereo::StereoSimParams;
use dsloc_hal::sim::unrectified::render_unrectified_stereo;
use dsloc_hal::sim::world::World;
use dsloc_hal::{Intrinsics, Pose2, StereoCalibration};
use nalgebra::{UnitQuaternion, Vector3};

/// A EuRoC-like pair: 752×480, f ≈ 458 px, strong barrel distortion, 0.8° between the cameras,
/// 110 mm baseline.
fn euroc_like_rig() -> StereoCalibration {
    let sim = dsloc_hal::sim::default_rig().stereo;
    let cam = |fx: f64, cx: f64, cy: f64| Intrinsics {
        width: 752,
        height: 480,
        fx,
        fy: fx - 1.3,
        cx,
        cy,
        distortion: [-0.2834, 0.0740, 0.00019, 0.000018, 0.0],
    };
    let rotation = [-0.0141, 0.00036, -0.0023];
    let r = UnitQuaternion::from_scaled_axis(Vector3::from(rotation));
    // The right camera's centre 110 mm along the left camera's x axis: T = −R·c.
    let t = -(r * Vector3::new(110.0, 0.0, 0.0));
    StereoCalibration {
        left: cam(458.654, 367.215, 248.375),
        right: cam(457.587, 379.999, 255.238),
        rotation_right_from_left: rotation,
        translation_right_from_left_mm: [t.x, t.y, t.z],
        left_mount: sim.left_mount,
        rectified: false,
    }
}

#[test]
fn a_generated_euroc_folder_rectifies_and_gives_the_motion() {
    let world = World::load(&repo().join("config/worlds/lab.toml")).unwrap();
    let calib = euroc_like_rig();
    // Standing still twice (different sensor noise), then 300 mm forward, then 20 mm more.
    let poses = [
        Pose2::default(),
        Pose2::default(),
        Pose2::new(300.0, 0.0, 0.0),
        Pose2::new(320.0, 0.0, 0.0),
    ];
    let sim = StereoSimParams::default();
    let frames: Vec<_> = poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (l, r) = render_unrectified_stereo(&world, &calib, &sim, p, i as u64).unwrap();
            (1_000_000_000 + i as u64 * 50_000_000, l, r)
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    write_folder(dir.path(), &calib, &frames).unwrap();

    let data = EurocStereo::open(dir.path()).unwrap();
    assert_eq!(data.pairs.len(), poses.len());
    let params = VisionParams::default();
    let rectifier = Rectifier::new(&data.calibration, &params.rectify).unwrap();
    assert!(rectifier.remaps());
    assert!((rectifier.rig().baseline_mm - 110.0).abs() < 0.01, "{:?}", rectifier.rig());

    let mut previous: Option<StereoView> = None;
    let mut errors = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        let frame = data.load_pair(i).unwrap();
        let truth = if i == 0 { Pose2::default() } else { poses[i - 1].between(pose) };
        let (view, evidence) = vision_step(previous.as_ref(), &frame, &rectifier, truth, &params);
        let view = view.unwrap();
        let dv: Vec<f64> =
            view.landmarks.iter().map(|l| (l.left_px[1] - l.right_px[1]).abs()).collect();
        let (p50, p90) = (quantile(&dv, 0.5), quantile(&dv, 0.9));
        println!(
            "pair {i}: {} / {} features, {} landmarks, rectified rows differ by {p50:.3} px (p50), {p90:.3} px (p90)",
            view.left_features,
            view.right_features,
            view.landmarks.len()
        );
        assert!(view.landmarks.len() >= 200, "pair {i}: {} landmarks", view.landmarks.len());
        assert!(p50 < 0.2 && p90 < 0.5, "pair {i}: rows differ by {p50} / {p90} px");
        if i > 0 {
            let est = evidence.estimate.unwrap();
            let e = truth.inverse().compose(&est.motion);
            let (dt, dth) = (e.z_mm.hypot(e.y_mm), wrap_angle(e.theta_rad).abs().to_degrees());
            println!(
                "  motion {:.2} mm {:.2} mm {:.4}° (true {:.0} mm): error {dt:.3} mm {dth:.4}°, {} of {} inliers",
                est.motion.z_mm,
                est.motion.y_mm,
                est.motion.theta_rad.to_degrees(),
                truth.z_mm,
                est.inliers,
                est.matched
            );
            assert!(est.inliers >= 100, "pair {i}: {} inliers", est.inliers);
            errors.push((dt, dth));
        }
        previous = Some(view);
    }
    for (i, &(dt, dth)) in errors.iter().enumerate() {
        assert!(dt < 1.0 && dth < 0.03, "move {}: error {dt} mm, {dth}°", i + 1);
    }
}

#[test]
fn the_rectified_and_the_distorted_cameras_agree_on_the_landmarks() {
    // The same scene through the simulator's rectified pair and through the distorted
    // EuRoC-like pair: after rectification both see the landmarks at the same places.
    let world = World::load(&repo().join("config/worlds/lab.toml")).unwrap();
    let sim = StereoSimParams { noise_sigma: 0.0, ..StereoSimParams::default() };
    let calib = euroc_like_rig();
    let params = VisionParams::default();
    let rectifier = Rectifier::new(&calib, &params.rectify).unwrap();
    let pose = Pose2::new(100.0, 0.0, 0.2);
    let (left, right) = render_unrectified_stereo(&world, &calib, &sim, &pose, 0).unwrap();
    let frame = dsloc_hal::StereoFrame {
        meta: Default::default(),
        right_stamp: Default::default(),
        left,
        right,
    };
    let view = dsloc::vision::stereo_view(&frame, &rectifier, &params).unwrap();
    // Each landmark's depth against the ray cast of the same left pixel's ray in the world.
    let to_map = |p: &Vector3<f64>| {
        let [z, y] = pose.transform_point([p.x, p.y]);
        Vector3::new(z, y, p.z)
    };
    let origin = to_map(&rectifier.rig().robot_from_rectified.translation.vector);
    let caster = RayCaster::new(&world, origin);
    let mut rel = Vec::new();
    for l in &view.landmarks {
        let p = to_map(&l.position_mm);
        let Some(hit) = caster.cast(&(p - origin).normalize()) else { continue };
        rel.push(((p - origin).norm() - hit.distance_mm).abs() / hit.distance_mm);
    }
    let p50 = quantile(&rel, 0.5);
    println!("{} landmarks, relative range error p50 {:.4}", view.landmarks.len(), p50);
    assert!(rel.len() > 100 && p50 < 0.01, "{} landmarks, p50 {p50}", rel.len());
}
