//! The board's corners under a mount and a board pose: what the refinement minimises and the
//! report's per-image consistency.

use super::sequence_solve::Observation;
use dsloc_hal::Intrinsics;
use nalgebra::{Isometry3, Point3, Vector3};

/// The board's inner corners in the board frame (origin at the grid centre), in the corner
/// order of `orient_corners` (as `extrinsics_pose` places them).
pub(crate) fn board_points(cols: u32, rows: u32, square_mm: f64) -> Vec<Vector3<f64>> {
    let (ci, cj) = (f64::from(cols - 1) / 2.0, f64::from(rows - 1) / 2.0);
    (0..rows)
        .flat_map(|j| {
            (0..cols).map(move |i| {
                Vector3::new((f64::from(i) - ci) * square_mm, (f64::from(j) - cj) * square_mm, 0.0)
            })
        })
        .collect()
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_board_points_are_centred() {
        let p = board_points(9, 6, 50.0);
        assert_eq!(p.len(), 54);
        assert!(p.iter().map(|v| v.x + v.y).sum::<f64>().abs() < 1e-9);
        assert_eq!(p[1].x - p[0].x, 50.0);
    }
}
