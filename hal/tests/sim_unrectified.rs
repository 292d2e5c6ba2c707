//! The unrectified stereo renderer, checked against the rectified one and the real camera model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::geometry::{Intrinsics, Pose2, StereoCalibration};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::unrectified::{render_unrectified_stereo, virtual_rectified};
use dsloc_hal::sim::world::World;
use dsloc_hal::GrayImage;
use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};
use std::fmt::Write as _;
use std::path::Path;

fn lab() -> World {
    World::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml")).unwrap()
}

fn mean_abs_diff(a: &GrayImage, b: &GrayImage) -> f64 {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let sum: u64 =
        a.as_slice().iter().zip(b.as_slice()).map(|(x, y)| u64::from(x.abs_diff(*y))).sum();
    sum as f64 / a.as_slice().len() as f64
}

/// A EuRoC-like pair: fx ≈ fy ≈ 480 with strong barrel distortion, the right camera rotated by
/// the Rodrigues vector (0.5°, 0.3°, 0.2°) and centred 120 mm to the left camera's right.
fn distorted_rig() -> StereoCalibration {
    let mut calib = dsloc_hal::sim::default_rig().stereo;
    let distortion = [-0.28, 0.07, 0.0002, 0.00002, 0.0];
    calib.left =
        Intrinsics { fx: 480.0, fy: 481.0, cx: 318.5, cy: 243.0, distortion, ..calib.left };
    calib.right =
        Intrinsics { fx: 478.0, fy: 479.5, cx: 322.0, cy: 238.5, distortion, ..calib.left };
    let r = Vector3::new(0.5f64, 0.3, 0.2).map(f64::to_radians);
    let t = -(UnitQuaternion::from_scaled_axis(r) * Vector3::new(120.0, 0.0, 0.0));
    calib.rotation_right_from_left = r.into();
    calib.translation_right_from_left_mm = t.into();
    calib.rectified = false;
    calib
}

#[test]
fn rectified_calibration_reproduces_render_stereo() {
    let world = lab();
    let calib = dsloc_hal::sim::default_rig().stereo;
    let virt = virtual_rectified(&calib).unwrap();
    println!("virtual camera for the default rig: {:?}", virt.left);
    for (noise, limit) in [(0.0, 0.05), (1.5, 3.0)] {
        let params = StereoSimParams { noise_sigma: noise, ..Default::default() };
        for pose in [Pose2::default(), Pose2::new(600.0, 300.0, 0.9)] {
            let (l0, r0) = render_stereo(&world, &calib, &params, &pose, 3).unwrap();
            let (l1, r1) = render_unrectified_stereo(&world, &calib, &params, &pose, 3).unwrap();
            let (dl, dr) = (mean_abs_diff(&l0, &l1), mean_abs_diff(&r0, &r1));
            println!("noise {noise}, pose {pose:?}: mean |diff| left {dl:.3}, right {dr:.3}");
            assert!(dl < limit && dr < limit, "noise {noise}: {dl}, {dr}");
        }
    }
}

/// Dark 40 mm squares floating at 1000 mm depth in front of the left camera, facing it, before
/// a bright wall; returns the world and the squares' centres in the left camera frame.
fn squares_world(calib: &StereoCalibration) -> (World, Vec<Vector3<f64>>) {
    let robot_from_left = calib.left_mount.robot_from_camera();
    let mut text = String::from(
        "name = \"squares\"\nsky = 230\n[floor]\nbase = 230\n[[objects]]\nname = \"wall\"\n\
         kind = \"wall\"\nclosed = false\npolygon = [[4000, 8000], [4000, -8000]]\ntop_mm = 4000\n\
         texture = { base = 230 }\n",
    );
    let mut centres = Vec::new();
    for v in [40.0, 140.0, 240.0, 340.0, 430.0] {
        for u in [40.0, 160.0, 280.0, 400.0, 520.0, 600.0] {
            let n = calib.left.unproject(u, v).unwrap();
            let c = Vector3::new(n.x, n.y, 1.0) * 1000.0;
            let p = robot_from_left * Point3::from(c);
            let (z, y, h) = (p.x, p.y, p.z);
            write!(
                text,
                "[[objects]]\nname = \"sq\"\nkind = \"panel\"\nclosed = false\n\
                 polygon = [[{z}, {}], [{z}, {}]]\nbottom_mm = {}\ntop_mm = {}\n\
                 texture = {{ base = 10 }}\n",
                y - 20.0,
                y + 20.0,
                h - 20.0,
                h + 20.0
            )
            .unwrap();
            centres.push(c);
        }
    }
    (World::from_toml_str(&text, "squares.toml").unwrap(), centres)
}

/// The darkness-weighted centroid of `img` within `r` pixels of `at` (background 230).
fn dark_centroid(img: &GrayImage, at: Vector2<f64>, r: i64) -> Vector2<f64> {
    let (mut sum, mut w) = (Vector2::zeros(), 0.0);
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (at.x.round() as i64 + dx, at.y.round() as i64 + dy);
            let v = img.get(x as u32, y as u32).unwrap();
            let weight = (230.0 - f64::from(v)).max(0.0);
            sum += Vector2::new(x as f64, y as f64) * weight;
            w += weight;
        }
    }
    assert!(w > 100.0 * 220.0, "no square near {at}");
    sum / w
}

#[test]
fn features_land_where_the_distorted_rotated_model_puts_them() {
    let calib = distorted_rig();
    let (world, centres) = squares_world(&calib);
    let params = StereoSimParams {
        incidence_shading: 0.0,
        distance_falloff_mm: f64::INFINITY,
        noise_sigma: 0.0,
        ..Default::default()
    };
    println!("virtual camera: {:?}", virtual_rectified(&calib).unwrap().left);
    let (left, right) =
        render_unrectified_stereo(&world, &calib, &params, &Pose2::default(), 0).unwrap();
    let rfl = calib.right_from_left();
    let c_r = rfl.inverse() * Point3::origin();
    // The predictions the test must tell apart from the truth: no distortion, rotation inverted.
    let pinhole = |k: &Intrinsics, p: &Vector3<f64>| {
        Intrinsics { distortion: [0.0; 5], ..*k }.project(p).unwrap()
    };
    let (mut worst, mut n) = ([0.0f64; 2], [0; 2]);
    let (mut off_pinhole, mut off_flipped) = (0.0f64, 0.0f64);
    for c in &centres {
        let in_right = rfl * Point3::from(*c);
        let flipped = rfl.rotation.inverse() * (Point3::from(*c) - c_r);
        let cases =
            [(&left, &calib.left, *c, *c), (&right, &calib.right, in_right.coords, flipped)];
        for (i, (img, k, p, wrong)) in cases.into_iter().enumerate() {
            let expect = k.project(&p).unwrap();
            let inside = |q: f64, size: u32| q > 25.0 && q < f64::from(size) - 26.0;
            if !(inside(expect.x, k.width) && inside(expect.y, k.height)) {
                continue;
            }
            let got = dark_centroid(img, expect, 20);
            let err = (got - expect).norm();
            assert!(err < 1.0, "camera {i}: square at {expect} seen at {got}");
            worst[i] = worst[i].max(err);
            n[i] += 1;
            off_pinhole = off_pinhole.max((got - pinhole(k, &p)).norm());
            if i == 1 {
                off_flipped = off_flipped.max((got - k.project(&wrong).unwrap()).norm());
            }
        }
    }
    println!("squares checked {n:?}, worst error (px) left {:.3}, right {:.3}", worst[0], worst[1]);
    println!(
        "largest miss of the pinhole model {off_pinhole:.1} px, of R inverted {off_flipped:.1} px"
    );
    assert!(n[0] >= 25 && n[1] >= 20, "{n:?}");
    assert!(off_pinhole > 20.0 && off_flipped > 5.0, "the check would not notice those errors");
}

#[test]
fn unusable_calibrations_are_refused_with_a_reason() {
    let world = lab();
    let params = StereoSimParams::default();
    let render = |c: &StereoCalibration| {
        render_unrectified_stereo(&world, c, &params, &Pose2::default(), 0).unwrap_err()
    };
    let good = distorted_rig();
    let mut c = good;
    c.translation_right_from_left_mm = [-120.0, 10.0, 0.0];
    let e = render(&StereoCalibration { rotation_right_from_left: [0.0; 3], ..c });
    assert!(e.contains("+x axis"), "{e}");
    let e = render(&c); // R·c_r no longer along x either
    assert!(e.contains("+x axis"), "{e}");
    let e = render(&StereoCalibration {
        rotation_right_from_left: [0.0; 3],
        translation_right_from_left_mm: [120.0, 0.0, 0.0],
        ..good
    });
    assert!(e.contains("+x axis"), "right camera on the left: {e}");
    let e = render(&StereoCalibration { left: Intrinsics { fx: 0.0, ..good.left }, ..good });
    assert!(e.contains("left.fx"), "{e}");
    let folds = Intrinsics { distortion: [-0.6, 0.0, 0.0, 0.0, 0.0], ..good.right };
    let e = render(&StereoCalibration { right: folds, ..good });
    assert!(e.contains("right.distortion"), "{e}");
    // A fish-eye field of view does not fit a pinhole image.
    let wide = Intrinsics { fx: 20.0, fy: 20.0, distortion: [0.0; 5], ..good.left };
    let e = render(&StereoCalibration { left: wide, ..good });
    assert!(e.contains("virtual camera"), "{e}");
}
