//! `dsloc calibrate extrinsics-sequence` on sequences the simulator renders: a chessboard
//! standing still in an empty world, the robot turning in place both ways and moving straight
//! (`default_sequence_moves`: R15, R−30, R15, T300, R15, R−30), one image after each move and
//! the odometry in poses.csv. The recovered mounts of the left camera and of the (distorted)
//! laser camera match the simulator's rig; bad input gives typed errors naming the file, line
//! or count.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, temp_dir, TestDir};

use crate::support::calibration::{base_config_table, load_config_table, merge_fragment};
use dsloc::calibrate::{
    calibrate_sequence_dir, calibration_exposure, default_sequence_board, default_sequence_moves,
    render_sequence, sequence_fragment, write_sequence, ExtrinsicsCamera, SequenceError,
    SequenceParams, SequenceReport, SequenceSimCamera, SequenceSimParams, POSES_FILE,
};
use dsloc_hal::sim::laser::LaserSimParams;
use dsloc_hal::sim::stereo::StereoSimParams;
use dsloc_hal::{Mount, Move};
use nalgebra::Vector3;
use std::path::Path;
use std::sync::OnceLock;

/// Tolerances on the recovered mount with exact odometry (7 images, refined with the poses
/// held exact). Measured: left camera 0.14 mm, 0.0023°; the left camera turned and tilted
/// (yaw 4°, pitch 6°, roll −2°) 0.17 mm, 0.0035°; the distorted laser camera 0.11 mm, 0.0039°
/// (the closed form alone: 0.26–2.8 mm, 0.11–0.94°). The tolerances leave a factor 3.
const POSITION_MM_TOL: f64 = 0.5;
const ANGLE_DEG_TOL: f64 = 0.012;
/// With odometry noise σ = 1 mm (Z and Y) and 0.2° per move, refined with that σ: measured
/// over seeds 1–5 at most 4.3 mm and 0.51° (the yaw: a 1 mm sideways error over the 300 mm
/// straight move alone is 0.19°); pitch and roll stay within 0.003°. A factor 2.3.
const NOISY_POSITION_MM_TOL: f64 = 10.0;
const NOISY_ANGLE_DEG_TOL: f64 = 1.2;
const IMAGES: usize = 7;

fn sim_params(camera: ExtrinsicsCamera, moves: Vec<Move>, noise: (f64, f64)) -> SequenceSimParams {
    SequenceSimParams {
        board: default_sequence_board(camera),
        moves,
        odometry_sigma_mm: noise.0,
        odometry_sigma_deg: noise.1,
        seed: 7,
    }
}

fn left_camera(mount: Mount) -> SequenceSimCamera {
    let mut calib = dsloc_hal::sim::default_rig().stereo;
    calib.left_mount = mount;
    SequenceSimCamera::Left { calib, sim: StereoSimParams::default() }
}

fn laser_camera() -> SequenceSimCamera {
    let calib = dsloc_hal::sim::default_rig().laser;
    SequenceSimCamera::Laser { calib, sim: calibration_exposure(&LaserSimParams::default()) }
}

fn render(name: &str, camera: &SequenceSimCamera, params: &SequenceSimParams) -> TestDir {
    let frames = render_sequence(camera, params).unwrap();
    let dir = temp_dir(name);
    write_sequence(&dir, camera.camera(), &frames).unwrap();
    dir
}

/// The default rig's left camera through `moves`, exact odometry, written to `name`.
fn render_left(name: &str, moves: Vec<Move>) -> TestDir {
    let camera = left_camera(dsloc_hal::sim::default_rig().stereo.left_mount);
    render(name, &camera, &sim_params(ExtrinsicsCamera::Left, moves, (0.0, 0.0)))
}

/// The default rig's left camera through the default moves, exact odometry; written once.
fn left_dir() -> &'static Path {
    static DIR: OnceLock<TestDir> = OnceLock::new();
    DIR.get_or_init(|| render_left("left", default_sequence_moves()))
}

fn params(camera: ExtrinsicsCamera, truth: &Mount) -> SequenceParams {
    let rig = dsloc_hal::sim::default_rig();
    let (square, k) = match camera {
        ExtrinsicsCamera::Left => (50.0, rig.stereo.left),
        ExtrinsicsCamera::Laser => (30.0, rig.laser.intrinsics),
    };
    let mut p = SequenceParams::new(9, 6, square, k, truth.position_mm[2]);
    p.odometry_sigma = (0.0, 0.0); // the simulator's odometry is exact unless noise is added
    p
}

/// Distance (mm) and angle (degrees) between two mounts.
fn mount_error(a: &Mount, b: &Mount) -> (f64, f64) {
    let mm = (Vector3::from(a.position_mm) - Vector3::from(b.position_mm)).norm();
    let deg = a.robot_from_camera().rotation.angle_to(&b.robot_from_camera().rotation);
    (mm, deg.to_degrees())
}

/// The default rig's left camera calibrated on `dir` with the default parameters.
fn calibrate_left(dir: &Path) -> Result<SequenceReport, SequenceError> {
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    calibrate_sequence_dir(dir, ExtrinsicsCamera::Left, &params(ExtrinsicsCamera::Left, &truth))
}

fn check(report: &SequenceReport, truth: &Mount, what: &str, tol: (f64, f64)) {
    let (mm, deg) = mount_error(&report.mount, truth);
    let (cmm, cdeg) = mount_error(&report.closed_form, truth);
    println!(
        "{what}: measured {mm:.3} mm, {deg:.4}° (closed form {cmm:.3} mm, {cdeg:.4}°); pairs \
         {:.3} mm {:.4}°; corners {:.3} px RMS; {:?}",
        report.pair_rms_mm, report.pair_rms_deg, report.rms_px, report.mount
    );
    assert_eq!(report.views.len(), IMAGES, "{what}: every image used: {:?}", report.rejected);
    assert!(mm < tol.0 && deg < tol.1, "{what}: {mm} mm, {deg}°");
}

#[test]
fn the_left_cameras_mount_is_recovered() {
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    let report = calibrate_left(left_dir()).unwrap();
    check(&report, &truth, "left", (POSITION_MM_TOL, ANGLE_DEG_TOL));
    assert!(report.views.iter().all(|v| v.rms_px < 0.5), "{:?}", report.views);
}

#[test]
fn a_turned_and_tilted_left_camera_is_recovered() {
    let truth =
        Mount { position_mm: [80.0, 40.0, 650.0], yaw_deg: 4.0, pitch_deg: 6.0, roll_deg: -2.0 };
    let sim = sim_params(ExtrinsicsCamera::Left, default_sequence_moves(), (0.0, 0.0));
    let dir = render("tilted", &left_camera(truth), &sim);
    let p = params(ExtrinsicsCamera::Left, &truth);
    let report = calibrate_sequence_dir(&dir, ExtrinsicsCamera::Left, &p).unwrap();
    check(&report, &truth, "tilted left", (POSITION_MM_TOL, ANGLE_DEG_TOL));
}

#[test]
fn the_laser_cameras_mount_is_recovered() {
    let truth = dsloc_hal::sim::default_rig().laser.mount;
    let sim = sim_params(ExtrinsicsCamera::Laser, default_sequence_moves(), (0.0, 0.0));
    let dir = render("laser", &laser_camera(), &sim);
    let p = params(ExtrinsicsCamera::Laser, &truth);
    let report = calibrate_sequence_dir(&dir, ExtrinsicsCamera::Laser, &p).unwrap();
    check(&report, &truth, "laser", (POSITION_MM_TOL, ANGLE_DEG_TOL));
}

/// Five sequences whose odometry errs by σ = 1 mm (Z and Y) and 0.2° per move, calibrated
/// with that σ: the refinement corrects each image's pose within it.
#[test]
fn noisy_odometry_stays_within_the_looser_tolerance() {
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    let mut p = params(ExtrinsicsCamera::Left, &truth);
    p.odometry_sigma = (1.0, 0.2);
    for seed in 1..=5 {
        let sim = SequenceSimParams {
            seed,
            ..sim_params(ExtrinsicsCamera::Left, default_sequence_moves(), (1.0, 0.2))
        };
        let dir = render(&format!("noisy-{seed}"), &left_camera(truth), &sim);
        let report = calibrate_sequence_dir(&dir, ExtrinsicsCamera::Left, &p).unwrap();
        let worst = report.views.iter().map(|v| v.correction_deg.abs()).fold(0.0, f64::max);
        println!("seed {seed}: odometry corrected by up to {worst:.3}°");
        check(
            &report,
            &truth,
            &format!("noisy left {seed}"),
            (NOISY_POSITION_MM_TOL, NOISY_ANGLE_DEG_TOL),
        );
    }
}

#[test]
fn turns_without_a_straight_move_are_refused() {
    let r = |deg: f64| Move::Rotate { rad: deg.to_radians() };
    let moves = vec![r(15.0), r(-30.0), r(15.0), r(10.0), r(-20.0)];
    let err = calibrate_left(&render_left("turns", moves)).unwrap_err();
    assert!(matches!(err, SequenceError::NoStraightMove { .. }), "{err}");
    assert!(err.to_string().contains("straight forward move"), "{err}");
}

#[test]
fn a_straight_move_without_turns_is_refused() {
    let moves = vec![
        Move::Translate { mm: 150.0 },
        Move::Translate { mm: 150.0 },
        Move::Translate { mm: 100.0 },
    ];
    let err = calibrate_left(&render_left("straight", moves)).unwrap_err();
    assert!(matches!(err, SequenceError::NoTurns { .. }), "{err}");
}

/// A copy of the left sequence whose poses file is `poses` (None: no poses file).
fn with_poses(name: &str, poses: Option<&str>) -> TestDir {
    let dir = temp_dir(name);
    std::fs::create_dir_all(dir.join("left")).unwrap();
    for entry in std::fs::read_dir(left_dir().join("left")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join("left").join(path.file_name().unwrap())).unwrap();
    }
    if let Some(text) = poses {
        std::fs::write(dir.join(POSES_FILE), text).unwrap();
    }
    dir
}

fn original_poses() -> String {
    std::fs::read_to_string(left_dir().join(POSES_FILE)).unwrap()
}

#[test]
fn a_malformed_poses_line_is_named_by_file_and_line() {
    let text = original_poses().replacen("002.png,", "002.png,12;", 1);
    let dir = with_poses("badline", Some(&text));
    let err = calibrate_left(&dir).unwrap_err();
    assert!(matches!(err, SequenceError::PosesLine { line: 4, .. }), "{err}");
    let want = format!("{}:4: z_mm", dir.join(POSES_FILE).display());
    assert!(err.to_string().contains(&want), "{err}");
}

#[test]
fn an_image_without_a_pose_is_named() {
    let text: String = original_poses()
        .lines()
        .filter(|l| !l.starts_with("003.png"))
        .map(|l| format!("{l}\n"))
        .collect();
    let dir = with_poses("nopose", Some(&text));
    let err = calibrate_left(&dir).unwrap_err();
    assert!(matches!(err, SequenceError::ImageWithoutPose { .. }), "{err}");
    assert!(err.to_string().contains(&dir.join("left/003.png").display().to_string()), "{err}");
}

#[test]
fn a_pose_without_an_image_and_a_missing_poses_file_are_named() {
    let text = format!("{}999.png,0,0,0\n", original_poses());
    let dir = with_poses("noimage", Some(&text));
    let err = calibrate_left(&dir).unwrap_err();
    assert!(matches!(err, SequenceError::PoseWithoutImage { line: 9, .. }), "{err}");
    assert!(err.to_string().contains("999.png"), "{err}");

    let dir = with_poses("nofile", None);
    let err = calibrate_left(&dir).unwrap_err();
    assert!(matches!(err, SequenceError::MissingPoses { .. }), "{err}");
    assert!(err.to_string().contains(&dir.join(POSES_FILE).display().to_string()), "{err}");
}

#[test]
fn too_few_images_are_an_error_with_the_counts() {
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    let mut p = params(ExtrinsicsCamera::Left, &truth);
    p.min_views = IMAGES + 1;
    let err = calibrate_sequence_dir(left_dir(), ExtrinsicsCamera::Left, &p).unwrap_err();
    assert!(matches!(err, SequenceError::TooFewViews { usable: IMAGES, .. }), "{err}");
    assert!(err.to_string().contains(&format!("only {IMAGES} usable images")), "{err}");
}

#[test]
fn the_fragment_loads_as_the_configurations_mount() {
    let report = calibrate_left(left_dir()).unwrap();
    let text = sequence_fragment(&report, ExtrinsicsCamera::Left, "views").unwrap();
    assert!(text.contains("not observable"), "{text}");
    let mut config = base_config_table();
    merge_fragment(&mut config, &text, &["calibration", "stereo", "left_mount"]);
    let loaded = load_config_table(&config);
    let (mm, deg) = mount_error(&loaded.calibration.stereo.left_mount, &report.mount);
    assert!(mm < 1e-2 && deg < 1e-5, "{mm} {deg}");
}

#[test]
fn the_cli_renders_a_laser_sequence_and_writes_the_mount() {
    let dir = temp_dir("cli");
    let seq = dir.join("seq");
    let out =
        dsloc(&["calibrate", "sim-sequence", "--out", seq.to_str().unwrap(), "--camera", "laser"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(seq.join("off/006.png").is_file() && seq.join(POSES_FILE).is_file());
    let fragment = dir.join("mount.toml");
    let out = dsloc(&[
        "calibrate",
        "extrinsics-sequence",
        "--images",
        seq.to_str().unwrap(),
        "--board",
        "9x6",
        "--square",
        "30",
        "--camera",
        "laser",
        "--out",
        fragment.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("006.png") && stdout.contains("mount:") && stdout.contains("height"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&fragment).unwrap();
    assert!(text.contains("[calibration.laser.mount]"), "{text}");

    let out =
        dsloc(&["calibrate", "sim-sequence", "--out", seq.to_str().unwrap(), "--moves", "R15,X3"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("X3"));
}

#[test]
fn an_image_without_the_board_is_rejected_by_name_and_a_wrong_square_is_inconsistent() {
    let text = format!("{}007.png,300,0,0\n", original_poses());
    let dir = with_poses("blank", Some(&text));
    dsloc_hal::GrayImage::filled(640, 480, 90).save_png(&dir.join("left/007.png")).unwrap();
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    let p = params(ExtrinsicsCamera::Left, &truth);
    let report = calibrate_sequence_dir(&dir, ExtrinsicsCamera::Left, &p).unwrap();
    assert_eq!(report.views.len(), IMAGES);
    assert_eq!(report.rejected.len(), 1);
    let reason = &report.rejected[0].reason;
    assert!(reason.contains(&dir.join("left/007.png").display().to_string()), "{reason}");

    let mut p = params(ExtrinsicsCamera::Left, &truth);
    p.square_mm = 30.0;
    let err = calibrate_sequence_dir(left_dir(), ExtrinsicsCamera::Left, &p).unwrap_err();
    assert!(matches!(err, SequenceError::Inconsistent { .. }), "{err}");
    assert!(err.to_string().contains("0.60 times"), "{err}");
}
