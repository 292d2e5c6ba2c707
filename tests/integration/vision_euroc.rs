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
use dsloc::vision::{vision_step, Descriptor, Rectifier, StereoView, VisionParams};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::sim::raycast::RayCaster;
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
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
    // The same scene through the simulator's rectified pair (the default rig, used as it
    // arrives) and through the distorted EuRoC-like pair (remapped by the rectifier): both see
    // the landmarks where the world has them, and a landmark both pairs see (the same SIFT
    // descriptor) is at the same place in both.
    let world = World::load(&repo().join("config/worlds/lab.toml")).unwrap();
    let sim = StereoSimParams { noise_sigma: 0.0, ..StereoSimParams::default() };
    let params = VisionParams::default();
    let pose = Pose2::new(100.0, 0.0, 0.2);
    let distorted = euroc_like_rig();
    let rectified = dsloc_hal::sim::default_rig().stereo;
    assert!(rectified.rectified && !distorted.rectified);
    let to_map = |p: &Vector3<f64>| {
        let [z, y] = pose.transform_point([p.x, p.y]);
        Vector3::new(z, y, p.z)
    };
    // A pair's landmarks in the map frame, and each one's range error against the ray cast of
    // its direction from the rectified left camera's centre, relative to the range.
    let landmarks = |calib: &StereoCalibration, remaps: bool| {
        let rectifier = Rectifier::new(calib, &params.rectify).unwrap();
        assert_eq!(rectifier.remaps(), remaps);
        let (left, right) = if calib.rectified {
            render_stereo(&world, calib, &sim, &pose, 0).unwrap()
        } else {
            render_unrectified_stereo(&world, calib, &sim, &pose, 0).unwrap()
        };
        let frame = dsloc_hal::StereoFrame {
            meta: Default::default(),
            right_stamp: Default::default(),
            left,
            right,
        };
        let view = dsloc::vision::stereo_view(&frame, &rectifier, &params).unwrap();
        let origin = to_map(&rectifier.rig().robot_from_rectified.translation.vector);
        let caster = RayCaster::new(&world, origin);
        let mut rel = Vec::new();
        for l in &view.landmarks {
            let p = to_map(&l.position_mm);
            let Some(hit) = caster.cast(&(p - origin).normalize()) else { continue };
            rel.push(((p - origin).norm() - hit.distance_mm).abs() / hit.distance_mm);
        }
        let seen: Vec<(Vector3<f64>, Descriptor)> =
            view.landmarks.iter().map(|l| (to_map(&l.position_mm), l.descriptor)).collect();
        (seen, rel, origin)
    };
    let (d_seen, d_rel, origin) = landmarks(&distorted, true);
    let (r_seen, r_rel, _) = landmarks(&rectified, false);
    let (d50, r50) = (quantile(&d_rel, 0.5), quantile(&r_rel, 0.5));
    println!(
        "distorted pair: {} landmarks, relative range error p50 {d50:.4}; rectified pair: {} \
         landmarks, p50 {r50:.4}",
        d_seen.len(),
        r_seen.len()
    );
    // Measured 2026-12-23: 734 landmarks, range error p50 0.0016 of the range through the
    // distorted pair; 549, p50 0.0008 through the rectified one.
    assert!(d_rel.len() > 100 && d50 < 0.005, "distorted: {} landmarks, p50 {d50}", d_rel.len());
    assert!(r_rel.len() > 100 && r50 < 0.005, "rectified: {} landmarks, p50 {r50}", r_rel.len());
    // The landmarks both see: each distorted-pair landmark's nearest rectified-pair descriptor,
    // when it passes Lowe's ratio test (0.7), and how far apart the two positions are,
    // relative to the range.
    let dist2 = |a: &Descriptor, b: &Descriptor| -> f32 {
        a.iter().zip(b.iter()).map(|(x, y)| (x - y) * (x - y)).sum()
    };
    let mut apart = Vec::new();
    for (p, d) in &d_seen {
        let mut best = [(f32::INFINITY, 0usize); 2];
        for (j, (_, e)) in r_seen.iter().enumerate() {
            let d2 = dist2(d, e);
            if d2 < best[0].0 {
                best = [(d2, j), best[0]];
            } else if d2 < best[1].0 {
                best[1] = (d2, j);
            }
        }
        if best[0].0 < 0.49 * best[1].0 {
            let q = r_seen[best[0].1].0;
            apart.push((p - q).norm() / (p - origin).norm());
        }
    }
    let (a50, a90) = (quantile(&apart, 0.5), quantile(&apart, 0.9));
    println!(
        "{} landmarks in both pairs (by descriptor): apart by {a50:.4} (p50), {a90:.4} (p90) of \
         the range",
        apart.len()
    );
    // Measured 2026-12-23: 329 landmarks in both, 0.0020 (p50) and 0.0082 (p90) of the range
    // apart (at 2 m: 4 mm).
    assert!(apart.len() >= 100, "{} landmarks in both pairs", apart.len());
    assert!(a50 < 0.006, "the same landmarks {a50} of the range apart (p50)");
}
