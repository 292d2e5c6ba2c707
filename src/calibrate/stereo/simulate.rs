//! Stereo calibration images from the simulator: a chessboard moved through poses in front
//! of the standing robot, seen by a stereo pair of any (distorted, unrectified) calibration.

use crate::calibrate::core::simulate::{board_poses, render_at_poses, BoardPose};
use dsloc_hal::sim::board::BoardSpec;
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::unrectified::render_unrectified_stereo;
use dsloc_hal::{GrayImage, StereoCalibration};

/// Twelve poses of a board about 0.5 m wide for the default rig (cameras 600 mm up, 0.8–1.2 m
/// away): spread over the image, tilted both ways about both axes (Zhang's method fails on
/// parallel boards and is weaker with boards turned about one axis only), a little rolled.
pub fn default_board_poses() -> Vec<BoardPose> {
    let table: [([f64; 3], f64, f64, f64); 12] = [
        ([1000.0, 0.0, 600.0], 0.0, 0.0, 0.0),
        ([900.0, 120.0, 680.0], 25.0, -20.0, 5.0),
        ([900.0, -120.0, 680.0], -25.0, -20.0, -5.0),
        ([900.0, 120.0, 520.0], 25.0, 20.0, -5.0),
        ([900.0, -120.0, 520.0], -25.0, 20.0, 5.0),
        ([1200.0, 0.0, 600.0], 0.0, 30.0, 10.0),
        ([1200.0, 0.0, 600.0], 0.0, -30.0, -10.0),
        ([1100.0, 200.0, 600.0], 35.0, 0.0, 0.0),
        ([1100.0, -200.0, 600.0], -35.0, 0.0, 0.0),
        ([800.0, 0.0, 600.0], 15.0, 15.0, 15.0),
        ([1000.0, 80.0, 750.0], -10.0, -30.0, 0.0),
        ([1000.0, -80.0, 450.0], 10.0, 30.0, 0.0),
    ];
    board_poses(&table)
}

/// Render one stereo pair per pose of the board `board` (its own pose ignored) as `calib`
/// sees it from the robot at the origin of an otherwise empty world; rectified calibrations
/// go through the rectified renderer, others through the unrectified one. Frames are
/// numbered by pose, so the noise differs between views.
pub fn render_board_views(
    calib: &StereoCalibration,
    board: &BoardSpec,
    poses: &[BoardPose],
    params: &StereoSimParams,
) -> Result<Vec<(GrayImage, GrayImage)>, String> {
    if let Some((key, reason)) = board.problem("board") {
        return Err(format!("{key}: {reason}"));
    }
    render_at_poses(board, poses, |world, robot, seq| {
        if calib.rectified {
            render_stereo(world, calib, params, robot, seq)
        } else {
            render_unrectified_stereo(world, calib, params, robot, seq)
        }
    })
}
