//! `dsloc calibrate extrinsics` on images the simulator renders of a chessboard at a known pose
//! in front of the robot (standing at the origin): the recovered mounts of the left camera and
//! of the (distorted) laser camera match the simulator's rig; bad input gives errors naming the
//! directory, parameter or count.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, temp_dir, TestDir};

use crate::support::calibration::{base_config_table, load_config_table, merge_fragment};
use dsloc::calibrate::{
    calibrate_extrinsics_dir, calibration_exposure, extrinsics_fragment, render_board_views,
    render_laser_board_views, write_laser_views, write_pairs, ExtrinsicsCamera, ExtrinsicsError,
    ExtrinsicsParams, ExtrinsicsReport,
};
use dsloc::calibrate::{BoardPose, DetectionError, Dictionary, Pattern};
use dsloc_hal::sim::board::BoardSpec;
use dsloc_hal::sim::laser::LaserSimParams;
use dsloc_hal::sim::stereo::StereoSimParams;
use dsloc_hal::{GrayImage, Mount};
use std::path::Path;
use std::sync::OnceLock;

/// Tolerances on the recovered mount. Measured on these images (4 per camera): left camera
/// 0.59 mm, 0.031° off (spread 0.07 mm, 0.004°; corners 0.05 px RMS); distorted laser camera
/// 0.83 mm, 0.059° off (spread 0.37 mm, 0.03°; corners 0.07 px RMS), a systematic error of the
/// PnP on a single board along the line of sight. The tolerances leave a factor 2.4 and 3.4.
const POSITION_MM_TOL: f64 = 2.0;
const ANGLE_DEG_TOL: f64 = 0.2;
const VIEWS: usize = 4;

/// The left camera's board: 9x6, 50 mm squares, 1 m ahead, a little turned and tilted.
const LEFT_POSE: BoardPose =
    BoardPose { center_mm: [1000.0, 40.0, 620.0], yaw_deg: 8.0, pitch_deg: -5.0, roll_deg: 3.0 };
/// The laser camera's board: 9x6, 30 mm squares, 0.8 m ahead, facing the camera pitched down.
const LASER_POSE: BoardPose =
    BoardPose { center_mm: [800.0, 0.0, 120.0], yaw_deg: -5.0, pitch_deg: 15.0, roll_deg: 2.0 };

fn board(square_mm: f64) -> BoardSpec {
    BoardSpec::chessboard(9, 6, square_mm)
}

/// Stereo pairs of the unmoved board (noise differs between them), written once.
fn left_dir() -> &'static Path {
    static DIR: OnceLock<TestDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let calib = dsloc_hal::sim::default_rig().stereo;
        let poses = vec![LEFT_POSE; VIEWS];
        let views =
            render_board_views(&calib, &board(50.0), &poses, &StereoSimParams::default()).unwrap();
        let dir = temp_dir("left");
        write_pairs(&dir, &views).unwrap();
        dir
    })
}

/// Laser-off/on views of the unmoved board, written once.
fn laser_dir() -> &'static Path {
    static DIR: OnceLock<TestDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let calib = dsloc_hal::sim::default_rig().laser;
        let params = calibration_exposure(&LaserSimParams::default());
        let poses = vec![LASER_POSE; VIEWS];
        let views = render_laser_board_views(&calib, &board(30.0), &poses, &params).unwrap();
        let dir = temp_dir("laser");
        write_laser_views(&dir, &views).unwrap();
        dir
    })
}

fn params(camera: ExtrinsicsCamera) -> ExtrinsicsParams {
    let rig = dsloc_hal::sim::default_rig();
    match camera {
        ExtrinsicsCamera::Left => ExtrinsicsParams::new(9, 6, 50.0, LEFT_POSE, rig.stereo.left),
        ExtrinsicsCamera::Laser => {
            ExtrinsicsParams::new(9, 6, 30.0, LASER_POSE, rig.laser.intrinsics)
        }
    }
}

/// Position error (mm) and the largest angle error (degrees) of `got` against `truth`.
fn mount_error(got: &Mount, truth: &Mount) -> (f64, f64) {
    let d = got.position_mm.iter().zip(truth.position_mm).map(|(a, b)| (a - b).powi(2));
    let angles = [
        got.yaw_deg - truth.yaw_deg,
        got.pitch_deg - truth.pitch_deg,
        got.roll_deg - truth.roll_deg,
    ];
    (d.sum::<f64>().sqrt(), angles.iter().fold(0.0f64, |m, a| m.max(a.abs())))
}

fn check(report: &ExtrinsicsReport, truth: &Mount, what: &str) {
    let (mm, deg) = mount_error(&report.mount, truth);
    println!(
        "{what}: {:?} vs truth {truth:?}: {mm:.3} mm, {deg:.4}°; spread {:.3} mm {:.4}°; RMS px {:?}",
        report.mount,
        report.spread_mm,
        report.spread_deg,
        report.views.iter().map(|v| v.rms_px).collect::<Vec<_>>()
    );
    assert_eq!(report.views.len(), VIEWS, "{:?}", report.rejected);
    assert!(mm < POSITION_MM_TOL && deg < ANGLE_DEG_TOL, "{what}: {mm} mm, {deg}°");
    assert!(report.views.iter().all(|v| v.rms_px < 0.5), "{:?}", report.views);
}

#[test]
fn the_left_cameras_mount_is_recovered() {
    let report = calibrate_extrinsics_dir(
        left_dir(),
        ExtrinsicsCamera::Left,
        &params(ExtrinsicsCamera::Left),
    )
    .unwrap();
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    check(&report, &truth, "left");
    // The angle's tolerance is 6× what is measured for the left camera (0.031°): a regression
    // bound at 3× (2026-12-23: 0.59 mm, 0.031°; the position's tolerance is 3.4× already).
    let (mm, deg) = mount_error(&report.mount, &truth);
    assert!(deg < 0.1, "left: {mm} mm, {deg}°");
}

#[test]
fn the_laser_cameras_mount_is_recovered() {
    let camera = ExtrinsicsCamera::Laser;
    let report = calibrate_extrinsics_dir(laser_dir(), camera, &params(camera)).unwrap();
    check(&report, &dsloc_hal::sim::default_rig().laser.mount, "laser");
}

#[test]
fn the_fragment_loads_as_the_configurations_mount() {
    let camera = ExtrinsicsCamera::Laser;
    let report = calibrate_extrinsics_dir(laser_dir(), camera, &params(camera)).unwrap();
    let text = extrinsics_fragment(&report, camera, "views").unwrap();
    let mut config = base_config_table();
    merge_fragment(&mut config, &text, &["calibration", "laser", "mount"]);
    let loaded = load_config_table(&config);
    let (mm, deg) = mount_error(&loaded.calibration.laser.mount, &report.mount);
    assert!(mm < 1e-2 && deg < 1e-5, "{mm} {deg}");

    let report = calibrate_extrinsics_dir(
        left_dir(),
        ExtrinsicsCamera::Left,
        &params(ExtrinsicsCamera::Left),
    )
    .unwrap();
    let text = extrinsics_fragment(&report, ExtrinsicsCamera::Left, "views").unwrap();
    merge_fragment(&mut config, &text, &["calibration", "stereo", "left_mount"]);
    let loaded = load_config_table(&config);
    let (mm, deg) = mount_error(&loaded.calibration.stereo.left_mount, &report.mount);
    assert!(mm < 1e-2 && deg < 1e-5, "{mm} {deg}");
}

#[test]
fn images_without_the_board_are_an_error_naming_the_folder() {
    let dir = temp_dir("blank");
    let blank = vec![(GrayImage::filled(640, 480, 90), GrayImage::filled(640, 480, 90)); 3];
    write_pairs(&dir, &blank).unwrap();
    let camera = ExtrinsicsCamera::Left;
    let err = calibrate_extrinsics_dir(&dir, camera, &params(camera)).unwrap_err();
    assert!(matches!(err, ExtrinsicsError::NoBoardFound { images: 3, .. }), "{err}");
    assert!(err.to_string().contains(&dir.join("left").display().to_string()), "{err}");
}

#[test]
fn too_few_images_are_an_error_with_the_counts() {
    let camera = ExtrinsicsCamera::Left;
    let mut p = params(camera);
    p.min_views = VIEWS + 1;
    let err = calibrate_extrinsics_dir(left_dir(), camera, &p).unwrap_err();
    assert!(matches!(err, ExtrinsicsError::TooFewViews { usable: VIEWS, .. }), "{err}");
    assert!(err.to_string().contains(&format!("only {VIEWS} usable images")), "{err}");
}

#[test]
fn a_missing_directory_is_named() {
    let parent = temp_dir("missing");
    let dir = parent.join("nowhere");
    let camera = ExtrinsicsCamera::Laser;
    let err = calibrate_extrinsics_dir(&dir, camera, &params(camera)).unwrap_err();
    assert!(err.to_string().contains(&dir.join("off").display().to_string()), "{err}");
}

#[test]
fn a_symmetric_board_is_refused() {
    let camera = ExtrinsicsCamera::Left;
    let mut p = params(camera);
    p.cols = 8;
    let err = calibrate_extrinsics_dir(left_dir(), camera, &p).unwrap_err();
    assert!(err.to_string().contains("8x6"), "{err}");
}

#[test]
fn the_cli_writes_the_laser_cameras_mount_and_names_a_bad_board_pose() {
    let out_dir = temp_dir("cli");
    let out_file = out_dir.join("mount.toml");
    let images = laser_dir().to_str().unwrap();
    let base = ["calibrate", "extrinsics", "--images", images, "--board", "9x6", "--square", "30"];
    let run = |pose: &str| {
        let mut args = base.to_vec();
        args.extend(["--board-pose", pose, "--camera", "laser", "--out"]);
        args.push(out_file.to_str().unwrap());
        dsloc(&args)
    };
    let out = run("800,0,120,-5,15,2");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("000.png") && stdout.contains("spread"), "{stdout}");
    let text = std::fs::read_to_string(&out_file).unwrap();
    assert!(text.contains("[calibration.laser.mount]"), "{text}");

    let out = run("800,0,120,-5,15");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--board-pose 800,0,120,-5,15") && stderr.contains("5 values"),
        "{stderr}"
    );
}

/// OpenCV may start the corner grid at any corner of the board: turned boards (a quarter and
/// a half turn, turned away) still give the board frame of the world format.
#[test]
fn turned_boards_give_the_same_mount() {
    let calib = dsloc_hal::sim::default_rig().stereo;
    for (i, roll) in [90.0, 180.0, -90.0].into_iter().enumerate() {
        let pose = BoardPose { roll_deg: roll, yaw_deg: -25.0, ..LEFT_POSE };
        let views =
            render_board_views(&calib, &board(50.0), &[pose; 2], &StereoSimParams::default())
                .unwrap();
        let dir = temp_dir(&format!("turned-{i}"));
        write_pairs(&dir, &views).unwrap();
        let mut p = params(ExtrinsicsCamera::Left);
        p.board_pose = pose;
        p.min_views = 2;
        let report = calibrate_extrinsics_dir(&dir, ExtrinsicsCamera::Left, &p).unwrap();
        let (mm, deg) = mount_error(&report.mount, &calib.left_mount);
        assert!(mm < POSITION_MM_TOL && deg < ANGLE_DEG_TOL, "roll {roll}: {mm} mm, {deg}°");
    }
}

/// A ChArUco board at the same pose (a square board would do: the ids fix the orientation).
/// Measured: 1.1 mm and 0.05° (the chessboard: 0.6 mm and 0.03°), under the same tolerances.
#[test]
fn the_left_cameras_mount_is_recovered_from_a_charuco_board() {
    let calib = dsloc_hal::sim::default_rig().stereo;
    let charuco = BoardSpec { marker_mm: Some(37.5), ..board(50.0) };
    let views =
        render_board_views(&calib, &charuco, &[LEFT_POSE; VIEWS], &StereoSimParams::default())
            .unwrap();
    let dir = temp_dir("charuco");
    write_pairs(&dir, &views).unwrap();
    let camera = ExtrinsicsCamera::Left;
    let pattern = Pattern::Charuco { marker_mm: 37.5, dictionary: Dictionary::DICT_4X4_50 };
    let charuco_params = ExtrinsicsParams { pattern, ..params(camera) };
    let report = calibrate_extrinsics_dir(&dir, camera, &charuco_params).unwrap();
    check(&report, &calib.left_mount, "left, ChArUco");
    // Regression bound on the angle at 3× what is measured (2026-12-23: 0.05°).
    let (mm, deg) = mount_error(&report.mount, &calib.left_mount);
    assert!(deg < 0.15, "left, ChArUco: {mm} mm, {deg}°");
    // Taken for a chessboard it is found, its corners pulled by the markers (0.88 px RMS, the
    // mount 7 mm and 0.45° off, within the 1 px limit): refused instead, naming the option.
    let e = calibrate_extrinsics_dir(&dir, camera, &params(camera)).unwrap_err();
    let ExtrinsicsError::Detection(DetectionError::MarkersOnChessboard { .. }) = &e else {
        panic!("{e}")
    };
    assert!(e.to_string().starts_with("--charuco: ") && e.to_string().contains("ChArUco"), "{e}");
}
