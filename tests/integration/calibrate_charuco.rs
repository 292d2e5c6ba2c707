//! ChArUco boards: the simulator draws OpenCV's markers where OpenCV puts them, the detected
//! corners lie on the true ones, `dsloc calibrate stereo` recovers the rig from ChArUco views,
//! and a board partly out of view still gives a view (a chessboard's does not).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::temp_dir;

use dsloc::calibrate::{
    calibrate_stereo_dir, default_board_poses, detect, render_board_views, write_pairs, BoardPose,
    DetectionError, Dictionary, Pattern, StereoCalibError, StereoCalibParams, Target,
};
use dsloc_hal::sim::aruco::{marker_cell_dark, DICT_4X4_50, MARKER_CELLS};
use dsloc_hal::sim::board::BoardSpec;
use dsloc_hal::sim::stereo::StereoSimParams;
use dsloc_hal::{GrayImage, StereoCalibration};
use opencv::prelude::*;

use std::sync::OnceLock;

const COLS: u32 = 9;
const ROWS: u32 = 6;
const SQUARE_MM: f64 = 50.0;
const MARKER_MM: f64 = 37.5;

fn rig() -> StereoCalibration {
    dsloc_hal::sim::default_rig().stereo
}

fn board() -> BoardSpec {
    BoardSpec { marker_mm: Some(MARKER_MM), ..BoardSpec::chessboard(COLS, ROWS, SQUARE_MM) }
}

fn charuco() -> Pattern {
    Pattern::Charuco { marker_mm: MARKER_MM, dictionary: Dictionary::DICT_4X4_50 }
}

fn target() -> Target {
    Target { cols: COLS, rows: ROWS, square_mm: SQUARE_MM, pattern: charuco() }
}

fn views() -> &'static [(GrayImage, GrayImage)] {
    static VIEWS: OnceLock<Vec<(GrayImage, GrayImage)>> = OnceLock::new();
    VIEWS.get_or_init(|| {
        render_board_views(&rig(), &board(), &default_board_poses(), &StereoSimParams::default())
            .unwrap()
    })
}

#[test]
fn the_simulators_markers_are_opencvs_dictionary() {
    let dict = Dictionary::DICT_4X4_50.load().unwrap();
    for id in 0..DICT_4X4_50.len() {
        let mut img = opencv::core::Mat::default();
        opencv::aruco::draw_marker(&dict, id as i32, MARKER_CELLS as i32, &mut img, 1).unwrap();
        for row in 0..MARKER_CELLS {
            for col in 0..MARKER_CELLS {
                let dark = *img.at_2d::<u8>(row as i32, col as i32).unwrap() < 128;
                assert_eq!(dark, marker_cell_dark(id, col, row), "marker {id} cell {col},{row}");
            }
        }
    }
}

/// Measured on the twelve views: every corner found, RMS 0.04 px, worst 0.12 px from the
/// projected true corner.
#[test]
fn detected_corners_are_the_true_corners_with_their_ids() {
    let calib = rig();
    let left_from_map = calib.left_mount.robot_from_camera().inverse(); // robot at the origin
    let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
    for (pose, (left, _)) in default_board_poses().iter().zip(views()) {
        let spec = placed(pose);
        let found = detect(left, &target()).unwrap().expect("board found");
        println!("{} corners of {pose:?}", found.ids.len());
        for (id, p) in found.ids.iter().zip(found.points.iter()) {
            let corner = spec.corner(id % COLS, id / COLS);
            let q = calib.left.project(&(left_from_map * nalgebra::Point3::from(corner)).coords);
            let d = q.map(|q| (q.x - f64::from(p.x)).hypot(q.y - f64::from(p.y))).unwrap();
            sum += d * d;
            n += 1;
            worst = worst.max(d);
        }
    }
    let rms = (sum / n as f64).sqrt();
    let all = default_board_poses().len() * (COLS * ROWS) as usize;
    assert!(n * 10 >= all * 9, "{n} of {all} corners found");
    println!("ChArUco corner error: RMS {rms:.3} px, worst {worst:.3} px over {n} corners");
    assert!(rms < 0.15 && worst < 0.5, "RMS {rms} px, worst {worst} px");
}

fn placed(pose: &BoardPose) -> BoardSpec {
    BoardSpec {
        center_mm: pose.center_mm,
        yaw_deg: pose.yaw_deg,
        pitch_deg: pose.pitch_deg,
        roll_deg: pose.roll_deg,
        ..board()
    }
}

fn params() -> StereoCalibParams {
    StereoCalibParams { pattern: charuco(), ..StereoCalibParams::new(COLS, ROWS, SQUARE_MM) }
}

/// Tolerances as for the chessboard (tests/calibrate_stereo.rs): measured here (2026-12-23)
/// fx, fy within 0.19 %, the principal point within 0.8 px, the baseline 119.747 mm (0.21 %);
/// the bounds are 2.4–3.1× those.
#[test]
fn recovers_the_rig_from_charuco_views() {
    let dir = temp_dir("good");
    write_pairs(&dir, views()).unwrap();
    let report = calibrate_stereo_dir(&dir, &params()).unwrap();
    let (got, want) = (&report.calibration, rig());
    for (g, w) in [(&got.left, &want.left), (&got.right, &want.right)] {
        println!(
            "fx {:.3}/{} fy {:.3}/{} cx {:.3}/{} cy {:.3}/{}",
            g.fx, w.fx, g.fy, w.fy, g.cx, w.cx, g.cy, w.cy
        );
        assert!((g.fx / w.fx - 1.0).abs() < 0.005 && (g.fy / w.fy - 1.0).abs() < 0.005);
        assert!((g.cx - w.cx).abs() < 2.5 && (g.cy - w.cy).abs() < 2.5);
    }
    let (b, b_true) = (got.baseline_mm(), want.baseline_mm());
    println!("baseline {b:.4} / {b_true:.4} mm, stereo RMS {:.3} px", report.rms_stereo_px);
    assert!((b / b_true - 1.0).abs() < 0.005, "baseline {b} vs {b_true}");
    assert_eq!(report.views.len(), default_board_poses().len(), "{:?}", report.rejected);
    assert!(report.rms_stereo_px < 0.3 && report.rectified_row_rms_px < 0.3, "{report:?}");
}

/// Boards pushed to the image border: the chessboard detector needs every corner and gives
/// nothing, the ChArUco detector keeps the corners it sees, and the calibration uses them.
#[test]
fn a_board_partly_out_of_view_still_gives_a_view() {
    let shifted: Vec<BoardPose> = default_board_poses()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut p = *p;
            if i % 3 == 1 {
                // Centred on the left border of the left camera's view (±32.6°).
                p.center_mm[1] = 0.6 * p.center_mm[0];
            }
            p
        })
        .collect();
    let views =
        render_board_views(&rig(), &board(), &shifted, &StereoSimParams::default()).unwrap();
    let chess = Target { pattern: Pattern::Chessboard, ..target() };
    let mut partial = 0;
    for (i, (left, _)) in views.iter().enumerate().filter(|(i, _)| i % 3 == 1) {
        assert!(detect(left, &chess).unwrap().is_none(), "view {i}: a cut chessboard");
        let found = detect(left, &target()).unwrap().expect("part of the ChArUco board");
        let n = found.ids.len();
        println!("view {i}: {n} of {} corners", COLS * ROWS);
        assert!((6..(COLS * ROWS) as usize).contains(&n), "view {i}: {n} corners");
        partial += 1;
    }
    assert_eq!(partial, 4);
    let dir = temp_dir("partial");
    write_pairs(&dir, &views).unwrap();
    let report = calibrate_stereo_dir(&dir, &params()).unwrap();
    let (b, b_true) = (report.calibration.baseline_mm(), rig().baseline_mm());
    assert!((b / b_true - 1.0).abs() < 0.005, "baseline {b} vs {b_true}");
    assert_eq!(report.views.len(), default_board_poses().len(), "{:?}", report.rejected);
}

#[test]
fn bad_charuco_boards_are_refused_naming_the_key() {
    let dir = temp_dir("bad");
    write_pairs(&dir, &views()[..2]).unwrap();
    let with = |marker_mm: f64, dictionary: &str, cols: u32| StereoCalibParams {
        pattern: Pattern::Charuco { marker_mm, dictionary: Dictionary::parse(dictionary).unwrap() },
        ..StereoCalibParams::new(cols, ROWS, SQUARE_MM)
    };
    let key = |p: StereoCalibParams| match calibrate_stereo_dir(&dir, &p) {
        Err(StereoCalibError::InvalidParams { key, reason }) => format!("{key}: {reason}"),
        other => panic!("{other:?}"),
    };
    assert!(key(with(50.0, "4x4_50", COLS)).starts_with("charuco: marker side 50"));
    // 12 × 7 squares carry 42 markers: fine; 14 × 7 carry 49; 16 × 7 carry 56 > 50.
    assert!(key(with(30.0, "4x4_50", 15)).starts_with("dictionary: DICT_4X4_50 has 50"));
    let e = calibrate_stereo_dir(&dir, &StereoCalibParams { min_views: 3, ..params() });
    assert!(matches!(e, Err(StereoCalibError::TooFewViews { usable: 2, .. })), "{e:?}");
    // Without --charuco the board passes for a chessboard with pulled corners: refused.
    let e = calibrate_stereo_dir(&dir, &StereoCalibParams::new(COLS, ROWS, SQUARE_MM));
    let Err(e @ StereoCalibError::Detection(DetectionError::MarkersOnChessboard { .. })) = &e
    else {
        panic!("{e:?}")
    };
    assert!(e.to_string().starts_with("--charuco: "), "{e}");
}
