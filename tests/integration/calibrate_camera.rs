//! `dsloc calibrate camera` on images the simulator renders: the distorted laser camera from
//! the laser-off views of a chessboard, a stereo camera from ChArUco views; the recovered
//! intrinsics match the truth, the fragment loads; bad input gives errors naming the folder,
//! file or count.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{temp_dir, TestDir};

use crate::support::calibration::{
    base_config_path, base_config_table, load_config_table, merge_fragment,
};
use dsloc::calibrate::{
    calibrate_camera_dir, calibration_exposure, camera_fragment, default_board_poses,
    default_laser_board_poses, render_board_views, render_laser_board_views, write_laser_views,
    write_pairs, CalibratedCamera, CameraCalibError, CameraCalibParams, Dictionary, FolderError,
    Pattern, Target,
};
use dsloc::config::Config;
use dsloc_hal::sim::board::BoardSpec;
use dsloc_hal::sim::laser::LaserSimParams;
use dsloc_hal::sim::stereo::StereoSimParams;
use dsloc_hal::{GrayImage, Intrinsics};
use std::path::Path;
use std::sync::OnceLock;

fn board(square_mm: f64, marker_mm: Option<f64>) -> BoardSpec {
    BoardSpec { marker_mm, ..BoardSpec::chessboard(9, 6, square_mm) }
}

/// The laser camera's laser-off/on views of the default laser poses, written once.
fn laser_dir() -> &'static Path {
    static DIR: OnceLock<TestDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let rig = dsloc_hal::sim::default_rig().laser;
        let params = calibration_exposure(&LaserSimParams::default());
        let views = render_laser_board_views(
            &rig,
            &board(30.0, None),
            &default_laser_board_poses(),
            &params,
        )
        .unwrap();
        let dir = temp_dir("laser");
        write_laser_views(&dir, &views).unwrap();
        dir
    })
}

fn laser_params() -> CameraCalibParams {
    CameraCalibParams::new(Target::chessboard(9, 6, 30.0))
}

fn check(got: &Intrinsics, want: &Intrinsics, [focal, principal, k1, k2]: [f64; 4]) {
    println!(
        "fx {:.3}/{} fy {:.3}/{} cx {:.3}/{} cy {:.3}/{} k1 {:.4}/{} k2 {:.4}/{}",
        got.fx,
        want.fx,
        got.fy,
        want.fy,
        got.cx,
        want.cx,
        got.cy,
        want.cy,
        got.distortion[0],
        want.distortion[0],
        got.distortion[1],
        want.distortion[1]
    );
    assert_eq!((got.width, got.height), (want.width, want.height));
    assert!((got.fx / want.fx - 1.0).abs() < focal && (got.fy / want.fy - 1.0).abs() < focal);
    assert!((got.cx - want.cx).abs() < principal && (got.cy - want.cy).abs() < principal);
    assert!((got.distortion[0] - want.distortion[0]).abs() < k1, "k1");
    assert!((got.distortion[1] - want.distortion[1]).abs() < k2, "k2");
}

/// Measured on the eight laser views (board 0.6–1.0 m away, tilted ±15–35°): fx, fy within
/// 0.05 %, cx, cy within 1.5 px, k1 within 0.005, k2 within 0.015 (k2 is weakly held by
/// eight views that leave the image corners empty). Bounds: about 3× those.
#[test]
fn recovers_the_laser_cameras_intrinsics_from_its_laser_off_views() {
    let report = calibrate_camera_dir(&laser_dir().join("off"), &laser_params()).unwrap();
    let want = dsloc_hal::sim::default_rig().laser.intrinsics;
    check(&report.intrinsics, &want, [0.005, 4.0, 0.015, 0.045]);
    // The focal length's bound above is 10× what is measured (2026-12-23: fx −0.051 %, fy
    // −0.015 %; cx −1.47 px, k1 0.0042, k2 0.014 off, whose bounds are about 3× already):
    // a regression bound at 3×.
    check(&report.intrinsics, &want, [0.0015, 4.0, 0.015, 0.045]);
    assert_eq!(report.views.len(), 8, "{:?}", report.rejected);
    assert!(report.rms_px < 0.2, "RMS {} px", report.rms_px);
    assert!(report.sigma_px.iter().all(|s| s.is_finite() && *s > 0.0 && *s < 5.0));
}

#[test]
fn the_fragment_loads_as_the_laser_cameras_intrinsics() {
    let report = calibrate_camera_dir(&laser_dir().join("off"), &laser_params()).unwrap();
    let text = camera_fragment(&report, CalibratedCamera::Laser, "off").unwrap();
    let mut config = base_config_table();
    merge_fragment(&mut config, &text, &["calibration", "laser", "intrinsics"]);
    let loaded = load_config_table(&config);
    assert_eq!(loaded.calibration.laser.intrinsics, report.intrinsics);
    // Or, as written, through the configuration's `include`.
    let base = base_config_path();
    let dir = temp_dir("include");
    std::fs::write(dir.join("laser-intrinsics.toml"), &text).unwrap();
    let world = base.parent().unwrap().join("worlds/lab.toml");
    let main = std::fs::read_to_string(&base)
        .unwrap()
        .replacen("include = []", "include = [\"laser-intrinsics.toml\"]", 1)
        .replacen("\"worlds/lab.toml\"", &format!("{:?}", world.display().to_string()), 1);
    std::fs::write(dir.join("dsloc.toml"), main).unwrap();
    let loaded = Config::load(&dir.join("dsloc.toml")).unwrap();
    assert_eq!(loaded.calibration.laser.intrinsics, report.intrinsics);
    assert_eq!(loaded.calibration.laser.mount, Config::default().calibration.laser.mount);
}

/// Measured: fx, fy within 0.2 %, cx, cy within 0.2 px, k1, k2 within 0.002 of the rectified
/// left camera (bounded at the outer tolerances of the chessboard, then at about 3×).
#[test]
fn recovers_a_stereo_camera_from_charuco_views() {
    let rig = dsloc_hal::sim::default_rig().stereo;
    let views = render_board_views(
        &rig,
        &board(50.0, Some(37.5)),
        &default_board_poses(),
        &StereoSimParams::default(),
    )
    .unwrap();
    let dir = temp_dir("charuco");
    write_pairs(&dir, &views).unwrap();
    let pattern = Pattern::Charuco { marker_mm: 37.5, dictionary: Dictionary::DICT_4X4_50 };
    let params = CameraCalibParams::new(Target { pattern, ..Target::chessboard(9, 6, 50.0) });
    let report = calibrate_camera_dir(&dir.join("left"), &params).unwrap();
    check(&report.intrinsics, &rig.left, [0.005, 3.0, 0.01, 0.03]);
    // Regression bounds at about 3× what is measured (2026-12-23: fx −0.157 %, fy −0.180 %,
    // cx 0.02 px, cy −0.12 px, k1 −0.0016, k2 −0.0015).
    check(&report.intrinsics, &rig.left, [0.005, 0.4, 0.005, 0.005]);
    assert_eq!(report.views.len(), 12, "{:?}", report.rejected);
}

#[test]
fn bad_folders_and_views_give_errors_naming_them() {
    let missing = std::env::temp_dir().join("dsloc-camera-no-such-dir");
    let e = calibrate_camera_dir(&missing, &laser_params()).unwrap_err();
    assert!(matches!(e, CameraCalibError::Images(FolderError::MissingDirectory { .. })), "{e}");
    assert!(e.to_string().contains("dsloc-camera-no-such-dir"), "{e}");

    let empty = temp_dir("empty");
    let e = calibrate_camera_dir(&empty, &laser_params()).unwrap_err();
    assert!(matches!(e, CameraCalibError::Images(FolderError::NoImages { .. })), "{e}");

    let mixed = temp_dir("mixed");
    GrayImage::filled(640, 480, 100).save_png(&mixed.join("a.png")).unwrap();
    GrayImage::filled(320, 240, 100).save_png(&mixed.join("b.png")).unwrap();
    let e = calibrate_camera_dir(&mixed, &laser_params()).unwrap_err();
    assert!(e.to_string().contains("b.png") && e.to_string().contains("one size"), "{e}");

    let blank = temp_dir("blank");
    for i in 0..3 {
        GrayImage::filled(640, 480, 120).save_png(&blank.join(format!("{i}.png"))).unwrap();
    }
    let e = calibrate_camera_dir(&blank, &laser_params()).unwrap_err();
    assert!(matches!(e, CameraCalibError::NoBoardFound { images: 3, .. }), "{e}");
    assert!(e.to_string().contains("9×6 chessboard"), "{e}");

    // Eight views with a blank one among them, asked for nine: the blank one is named.
    let few = temp_dir("few");
    for name in ["000.png", "001.png", "002.png", "003.png", "004.png", "005.png", "006.png"] {
        std::fs::copy(laser_dir().join("off").join(name), few.join(name)).unwrap();
    }
    GrayImage::filled(640, 480, 120).save_png(&few.join("007.png")).unwrap();
    let params = CameraCalibParams { min_views: 9, ..laser_params() };
    let e = calibrate_camera_dir(&few, &params).unwrap_err();
    let CameraCalibError::TooFewViews { usable: 7, min: 9, rejected: 1, .. } = e else {
        panic!("{e}")
    };
    let report = calibrate_camera_dir(&few, &laser_params()).unwrap();
    assert_eq!(report.rejected.len(), 1);
    assert!(report.rejected[0].reason.contains("007.png"), "{:?}", report.rejected);
}
