//! Calibration images from the simulator: a chessboard moved through poses in front of the
//! standing robot, seen by a stereo pair of any (distorted, unrectified) calibration.

use dsloc_hal::sim::board::{Board, BoardSpec};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::unrectified::render_unrectified_stereo;
use dsloc_hal::sim::world::World;
use dsloc_hal::{GrayImage, Pose2, StereoCalibration};

/// Where the board is for one view: map frame, the robot standing at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardPose {
    /// Centre of the inner-corner grid, map `[z, y, up]`, mm.
    pub center_mm: [f64; 3],
    /// Turn of the board's normal to the left, degrees.
    pub yaw_deg: f64,
    /// Tilt of the board's normal downwards, degrees.
    pub pitch_deg: f64,
    /// Turn of the pattern about its normal, degrees.
    pub roll_deg: f64,
}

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

/// Board poses from rows `(center_mm, yaw_deg, pitch_deg, roll_deg)`.
pub(super) fn board_poses(table: &[([f64; 3], f64, f64, f64)]) -> Vec<BoardPose> {
    table
        .iter()
        .map(|&(center_mm, yaw_deg, pitch_deg, roll_deg)| BoardPose {
            center_mm,
            yaw_deg,
            pitch_deg,
            roll_deg,
        })
        .collect()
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

/// One frame per pose: `board` (its own pose ignored) put at the pose, alone in an otherwise
/// empty world, and rendered by `render(world, robot, seq)` from the robot at the origin, `seq`
/// the pose's index (so the noise differs between frames). A pose the board cannot take is an
/// error naming it.
pub(super) fn render_at_poses<T>(
    board: &BoardSpec,
    poses: &[BoardPose],
    mut render: impl FnMut(&World, &Pose2, u64) -> Result<T, String>,
) -> Result<Vec<T>, String> {
    let mut world = World::from_toml_str("name = \"calibration\"\n", "calibration")
        .map_err(|e| e.to_string())?;
    let robot = Pose2::new(0.0, 0.0, 0.0);
    let mut out = Vec::with_capacity(poses.len());
    for (seq, p) in poses.iter().enumerate() {
        let spec = BoardSpec {
            center_mm: p.center_mm,
            yaw_deg: p.yaw_deg,
            pitch_deg: p.pitch_deg,
            roll_deg: p.roll_deg,
            ..board.clone()
        };
        if let Some((key, reason)) = spec.problem(&format!("poses[{seq}]")) {
            return Err(format!("{key}: {reason}"));
        }
        world.boards = vec![Board::new(spec)];
        out.push(render(&world, &robot, seq as u64)?);
    }
    Ok(out)
}
