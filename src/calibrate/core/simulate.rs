//! Calibration images from the simulator: a board moved through poses in front of the
//! standing robot, one frame per pose (each procedure's `simulate` renders its cameras), and
//! the pose of a board, which `calibrate extrinsics` also takes as measured.

use dsloc_hal::sim::board::{Board, BoardSpec};
use dsloc_hal::sim::world::World;
use dsloc_hal::Pose2;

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

/// Board poses from rows `(center_mm, yaw_deg, pitch_deg, roll_deg)`.
pub(crate) fn board_poses(table: &[([f64; 3], f64, f64, f64)]) -> Vec<BoardPose> {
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

/// One frame per pose: `board` (its own pose ignored) put at the pose, alone in an otherwise
/// empty world, and rendered by `render(world, robot, seq)` from the robot at the origin, `seq`
/// the pose's index (so the noise differs between frames). A pose the board cannot take is an
/// error naming it.
pub(crate) fn render_at_poses<T>(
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
