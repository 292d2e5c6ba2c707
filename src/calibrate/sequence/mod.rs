//! `dsloc calibrate extrinsics-sequence`: a camera's mount on the robot from images of a
//! chessboard standing anywhere (unmeasured, still), taken while the robot turns in place both
//! ways and makes a straight move, with the robot's odometry pose for each image
//! (`DIR/poses.csv`, [`poses`]). Planar hand-eye calibration: the closed form
//! of `solve`, then a refinement on the corners' pixels
//! (`refine`). The camera's height is not observable from planar motion:
//! it is a parameter.

mod error;
mod fragment;
mod params;
pub mod poses;
mod project;
mod refine;
mod report;
mod simulate;
mod solve;

pub use error::SequenceError;
pub use fragment::sequence_fragment;
pub use params::SequenceParams;
pub use poses::{read_poses, write_poses, PoseLine, POSES_FILE, POSES_HEADER};
pub use report::{SequencePair, SequenceReport, SequenceView};
pub use simulate::{
    default_sequence_board, default_sequence_moves, render_sequence, sequence_poses,
    write_sequence, SequenceFrame, SequenceSimCamera, SequenceSimParams,
};

use super::core::{find_corners, RejectedView, Target};
use super::extrinsics::pose::{
    board_points_centred, camera_from_board, mount_from_isometry, orient_corners,
};
use super::extrinsics::{read_camera_images, reprojection_problem, ExtrinsicsCamera};
use dsloc_hal::{GrayImage, Pose2};
use refine::{refine, OdometrySigma, Refined};
use report::{build_report, Solution};
use solve::{board_in_world, closed_form, pair_motions, Limits, Observation, SolveFailure};
use std::path::{Path, PathBuf};

/// One image of a sequence with the robot's odometry pose when it was taken.
#[derive(Debug, Clone)]
pub struct SequenceImage {
    /// The image's file name.
    pub name: String,
    /// Its path, for messages.
    pub path: PathBuf,
    /// The image.
    pub image: GrayImage,
    /// The robot's pose (world_from_robot, map or odometry frame).
    pub pose: Pose2,
}

/// The images of `camera`'s folder of `dir` with their poses from `dir/poses.csv`: every image
/// needs a pose and every pose an image.
pub fn read_sequence(
    dir: &Path,
    camera: ExtrinsicsCamera,
) -> Result<Vec<SequenceImage>, SequenceError> {
    let images = read_camera_images(dir, camera)?;
    let poses_path = dir.join(POSES_FILE);
    let poses = read_poses(&poses_path)?;
    let folder = dir.join(camera.folder());
    if let Some(p) = poses.iter().find(|p| !images.iter().any(|(n, _, _)| *n == p.name)) {
        return Err(SequenceError::PoseWithoutImage {
            poses: poses_path,
            line: p.line,
            name: p.name.clone(),
            image: folder.join(&p.name),
        });
    }
    images
        .into_iter()
        .map(|(name, path, image)| match poses.iter().find(|p| p.name == name) {
            Some(p) => Ok(SequenceImage { pose: p.pose, name, path, image }),
            None => Err(SequenceError::ImageWithoutPose { image: path, poses: poses_path.clone() }),
        })
        .collect()
}

/// Calibrate `camera`'s mount from the sequence in `dir` (its folder and `poses.csv`).
pub fn calibrate_sequence_dir(
    dir: &Path,
    camera: ExtrinsicsCamera,
    params: &SequenceParams,
) -> Result<SequenceReport, SequenceError> {
    params.check()?;
    let images = read_sequence(dir, camera)?;
    calibrate_sequence(&dir.join(camera.folder()), &images, params)
}

/// Calibrate a camera's mount from the sequence `images` of its folder `dir`.
pub fn calibrate_sequence(
    dir: &Path,
    images: &[SequenceImage],
    params: &SequenceParams,
) -> Result<SequenceReport, SequenceError> {
    params.check()?;
    let k = &params.intrinsics;
    let (mut obs, mut names, mut pnp_rms, mut rejected) = (vec![], vec![], vec![], vec![]);
    let mut found = 0usize;
    for s in images {
        if (s.image.width(), s.image.height()) != (k.width, k.height) {
            return Err(SequenceError::WrongSize {
                path: s.path.clone(),
                size: (s.image.width(), s.image.height()),
                expected: (k.width, k.height),
            });
        }
        let Some(corners) = find_corners(&s.image, params.cols, params.rows)? else {
            let board = Target::chessboard(params.cols, params.rows, params.square_mm);
            let reason = format!("no {} found in {}", board.describe(), s.path.display());
            rejected.push(RejectedView { name: s.name.clone(), reason });
            continue;
        };
        found += 1;
        let raw: Vec<[f64; 2]> = corners.iter().map(|c| [f64::from(c.x), f64::from(c.y)]).collect();
        let oriented = orient_corners(&raw, &s.image, params.cols as usize, params.rows as usize);
        let (c, rms) =
            camera_from_board(&oriented, k, (params.cols, params.rows, params.square_mm))?;
        if let Some(reason) = reprojection_problem(&s.path, rms, params.max_rms_px) {
            rejected.push(RejectedView { name: s.name.clone(), reason });
            continue;
        }
        obs.push(Observation { pose: s.pose, camera_from_board: c, corners: oriented });
        names.push(s.name.clone());
        pnp_rms.push(rms);
    }
    if found == 0 {
        let board = Target::chessboard(params.cols, params.rows, params.square_mm).describe();
        let images = images.len();
        return Err(SequenceError::NoBoardFound { dir: dir.to_path_buf(), board, images });
    }
    if obs.len() < params.min_views {
        return Err(SequenceError::TooFewViews {
            dir: dir.to_path_buf(),
            usable: obs.len(),
            min: params.min_views,
            rejected: rejected.len(),
        });
    }
    let pairs = pair_motions(&obs);
    let limits = Limits {
        min_turn_rad: params.min_turn_deg.to_radians(),
        min_sensitivity_mm: params.min_sensitivity_mm,
        height_mm: params.height_mm,
    };
    let x0 = closed_form(&pairs, &limits).map_err(|f| match f {
        SolveFailure::NoTurns { largest_deg } => SequenceError::NoTurns {
            dir: dir.to_path_buf(),
            largest_deg,
            min_deg: params.min_turn_deg,
        },
        SolveFailure::NoStraightMove { largest_mm, sensitivity_mm } => {
            SequenceError::NoStraightMove {
                dir: dir.to_path_buf(),
                largest_mm,
                sensitivity_mm,
                min_sensitivity_mm: params.min_sensitivity_mm,
            }
        }
        SolveFailure::Scale { ratio } => SequenceError::Inconsistent {
            dir: dir.to_path_buf(),
            reason: format!(
                "the images show the camera moving {:.2} times as far as the odometry says (the \
                 board moved during the sequence, --square is wrong, or the odometry's scale is \
                 off)",
                1.0 / ratio
            ),
        },
    })?;
    let board = board_points_centred(params.cols, params.rows, params.square_mm);
    let w0 = board_in_world(&obs, &x0);
    let (mm, deg) = params.odometry_sigma;
    let sigma = (mm > 0.0).then_some(OdometrySigma { mm, rad: deg.to_radians() });
    let refined = match params.refine {
        true => refine(&obs, &board, k, (&x0, &w0), sigma),
        false => Refined {
            robot_from_camera: x0,
            world_from_board: w0,
            poses: obs.iter().map(|o| o.pose).collect(),
        },
    };
    let solution = Solution {
        obs: &obs,
        names: &names,
        pnp_rms_px: &pnp_rms,
        pairs: &pairs,
        board: &board,
        intrinsics: k,
        result: refined,
        closed_form: mount_from_isometry(&x0),
        height_mm: params.height_mm,
        refined: params.refine,
    };
    Ok(build_report(&solution, rejected))
}
