//! One laser calibration view: the board's pose from its corners (PnP), the stripe from the
//! pipeline's extractor, and the stripe pixels on the board as 3-D points in the camera frame.

use super::{LaserCalibError, LaserCalibParams};
use crate::calibrate::core::solve::solve_pnp;
use crate::calibrate::core::{find_corners, ImagePair, Target};
use crate::laser::stripe::{extract_stripe, StripePeak};
use nalgebra::{Rotation3, Vector3};
use opencv::core::{Point2f, Point3f, Vector};

/// What one view gave.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ViewOutcome {
    /// Stripe points on the board, camera frame, mm.
    Points(Vec<Vector3<f64>>),
    /// The view is unusable: why, and whether its board was found.
    Rejected {
        /// The board's corners were found.
        board_found: bool,
        /// Why the view is left out, naming the file.
        reason: String,
    },
}

/// The board's pose in the camera frame: `X_cam = rotation · X_board + translation`, the
/// board frame's origin at corner (0, 0), z its normal.
#[derive(Debug, Clone, Copy)]
struct BoardPose {
    rotation: Rotation3<f64>,
    translation: Vector3<f64>,
}

/// The stripe points on the board of `view` (laser off, laser on), or why there are none.
pub(crate) fn board_points_in_view(
    view: &ImagePair,
    params: &LaserCalibParams,
) -> Result<ViewOutcome, LaserCalibError> {
    let rejected = |board_found, reason| Ok(ViewOutcome::Rejected { board_found, reason });
    let ([off, on], [off_path, on_path]) = (&view.images, &view.paths);
    let corners = find_corners(off, params.cols, params.rows)?;
    let Some(corners) = corners else {
        return rejected(false, format!("no board found in {}", off_path.display()));
    };
    let pose = board_pose(&corners, params)?;
    let peaks = match extract_stripe(on, Some(off), &params.stripe) {
        Ok(peaks) => peaks,
        Err(e) => {
            let reason = format!("no laser stripe in {}: {e}", on_path.display());
            return rejected(true, reason);
        }
    };
    let points = points_on_board(&peaks, &pose, params);
    if points.len() < params.min_points {
        let reason = format!(
            "only {} stripe points on the board in {} (at least {})",
            points.len(),
            on_path.display(),
            params.min_points
        );
        return rejected(true, reason);
    }
    Ok(ViewOutcome::Points(points))
}

fn board_pose(
    corners: &Vector<Point2f>,
    params: &LaserCalibParams,
) -> Result<BoardPose, LaserCalibError> {
    let board = Target::chessboard(params.cols, params.rows, params.square_mm);
    let object: Vector<Point3f> =
        (0..params.cols * params.rows).map(|id| board.corner_point(id)).collect();
    let (r, t) = solve_pnp(&object, corners, &params.intrinsics)?;
    Ok(BoardPose { rotation: Rotation3::from_scaled_axis(r), translation: t })
}

/// Each peak's undistorted ray met with the board plane, kept when it lands inside the
/// square pattern (the board's known area; the margin's width is not given).
fn points_on_board(
    peaks: &[StripePeak],
    pose: &BoardPose,
    params: &LaserCalibParams,
) -> Vec<Vector3<f64>> {
    let n = pose.rotation * Vector3::z();
    let d = n.dot(&pose.translation);
    let s = params.square_mm;
    let (x_max, y_max) = (f64::from(params.cols) * s, f64::from(params.rows) * s);
    let inv = pose.rotation.inverse();
    peaks
        .iter()
        .filter_map(|p| {
            let xy = params.intrinsics.unproject(f64::from(p.column), p.row)?;
            let ray = Vector3::new(xy.x, xy.y, 1.0);
            let denom = n.dot(&ray);
            if denom.abs() < 1e-9 {
                return None;
            }
            let point = ray * (d / denom);
            let q = inv * (point - pose.translation);
            let inside = (-s..=x_max).contains(&q.x) && (-s..=y_max).contains(&q.y);
            (point.z > 0.0 && inside).then_some(point)
        })
        .collect()
}
