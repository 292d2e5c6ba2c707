//! The board's corners under a mount and a board pose: what the refinement minimises and the
//! report's per-image consistency.

use super::solve::Observation;
use dsloc_hal::Intrinsics;
use nalgebra::{Isometry3, Point3, Vector3};

/// Behind-the-camera corners count as this far off, px: large, finite, so that a solver
/// still compares costs.
pub(crate) const BEHIND_PX: f64 = 1e4;

/// The corners' reprojection errors (u, v per corner, px) of `o` under X and W.
pub(crate) fn reprojection_errors(
    o: &Observation,
    board: &[Vector3<f64>],
    k: &Intrinsics,
    x: &Isometry3<f64>,
    w: &Isometry3<f64>,
) -> Vec<f64> {
    let camera_from_board = (o.pose.to_isometry3() * x).inverse() * w;
    board
        .iter()
        .zip(&o.corners)
        .flat_map(|(p, c)| match k.project(&(camera_from_board * Point3::from(*p)).coords) {
            Some(q) => [q.x - c[0], q.y - c[1]],
            None => [BEHIND_PX, BEHIND_PX],
        })
        .collect()
}

/// RMS of the corners' reprojection errors of `o` under X and W, px.
pub(crate) fn reprojection_rms(
    o: &Observation,
    board: &[Vector3<f64>],
    k: &Intrinsics,
    x: &Isometry3<f64>,
    w: &Isometry3<f64>,
) -> f64 {
    let e = reprojection_errors(o, board, k, x, w);
    (e.iter().map(|v| v * v).sum::<f64>() / (e.len() / 2).max(1) as f64).sqrt()
}
