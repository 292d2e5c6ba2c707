//! Laser calibration images from the simulator: a chessboard moved through poses in front of
//! the standing robot, crossed by the laser line, seen by the laser camera with the laser off
//! and on.

use crate::calibrate::core::simulate::{board_poses, render_at_poses, BoardPose};
use dsloc_hal::sim::board::BoardSpec;
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::{GrayImage, LaserCameraCalibration};

/// Eight poses of a board about 0.4 m wide for the default laser camera (300 mm up, pitched
/// 15° down, laser plane 150 mm above the floor): 0.6–1.0 m away, each crossing the laser
/// plane inside its square pattern, tilted both ways about both axes so that the stripes on
/// them span the plane in two directions and in depth.
pub fn default_laser_board_poses() -> Vec<BoardPose> {
    let table: [([f64; 3], f64, f64, f64); 8] = [
        ([800.0, 0.0, 170.0], 0.0, 0.0, 0.0),
        ([700.0, 120.0, 150.0], 25.0, 15.0, 5.0),
        ([700.0, -120.0, 190.0], -25.0, -15.0, -5.0),
        ([1000.0, 0.0, 140.0], 10.0, 30.0, 0.0),
        ([1000.0, 80.0, 200.0], -15.0, -30.0, 10.0),
        ([900.0, -150.0, 160.0], -35.0, 10.0, 0.0),
        ([900.0, 150.0, 160.0], 35.0, -10.0, -10.0),
        ([600.0, 0.0, 180.0], 5.0, 20.0, 0.0),
    ];
    board_poses(&table)
}

/// `params` with the exposure of a calibration session: through the band-pass filter the
/// board is too dim for the corner detector, so the scene is lit brighter (white squares near
/// 100 gray levels), rendered at full resolution, and the laser dimmed so that stripe plus
/// board stays below saturation.
pub fn calibration_exposure(params: &LaserSimParams) -> LaserSimParams {
    LaserSimParams {
        ambient_level: 64.0,
        ambient_subsample: 1,
        peak_intensity: 120.0,
        laser_off_frame: true,
        ..params.clone()
    }
}

/// Render one `(laser-off, laser-on)` pair per pose of the board `board` (its own pose
/// ignored) as the laser camera `calib` sees it, its laser on the plane `calib.laser_plane`,
/// from the robot at the origin of an otherwise empty world. Frames are numbered by pose, so
/// the noise differs between views.
pub fn render_laser_board_views(
    calib: &LaserCameraCalibration,
    board: &BoardSpec,
    poses: &[BoardPose],
    params: &LaserSimParams,
) -> Result<Vec<(GrayImage, GrayImage)>, String> {
    if let Some((key, reason)) = board.problem("board") {
        return Err(format!("{key}: {reason}"));
    }
    let problems = params.validate("sim.laser");
    if let Some((key, reason)) = problems.first() {
        return Err(format!("{key}: {reason}"));
    }
    let params = LaserSimParams { laser_off_frame: true, ..params.clone() };
    render_at_poses(board, poses, |world, robot, seq| {
        let (on, off) = render_laser(world, calib, &params, robot, seq);
        let off = off.ok_or("the laser renderer gave no laser-off frame")?;
        Ok((off, on))
    })
}
