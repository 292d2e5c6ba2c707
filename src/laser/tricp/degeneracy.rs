//! Observability of the aligned pose: the 3×3 information matrix of point-to-line residuals
//! over the kept pairs (normals from the model's neighbours). Point-to-point residuals would
//! hide the problem: a straight wall constrains them along the wall only through sampling.

use dsloc_hal::Pose2;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::model::ModelTree;
use super::solve::Workspace;
use super::{Degeneracy, TricpParams};

/// (λ_min/λ_max, verdict) for the kept pairs of `work`, data moved by `motion`.
pub(super) fn assess(
    model: &ModelTree,
    work: &Workspace,
    pts: &[[f64; 2]],
    motion: Pose2,
    params: &TricpParams,
) -> (f64, Degeneracy) {
    let rows: Vec<([f64; 2], [f64; 2])> = work
        .kept_pairs()
        .iter()
        .filter_map(|pr| {
            let n = model.normal(pr.model)?;
            Some((motion.transform_point(pts[pr.data]), n))
        })
        .collect();
    information(&rows, params.degeneracy_ratio)
}

/// The verdict for aligned points with their model normals: `(q, n)` rows.
pub(super) fn information(rows: &[([f64; 2], [f64; 2])], threshold: f64) -> (f64, Degeneracy) {
    let unknown = Degeneracy::Unobservable { direction: [1.0, 0.0, 0.0] };
    if rows.len() < 3 {
        return (0.0, unknown);
    }
    let k = rows.len() as f64;
    let cz = rows.iter().map(|r| r.0[0]).sum::<f64>() / k;
    let cy = rows.iter().map(|r| r.0[1]).sum::<f64>() / k;
    // Rotation about the centroid, scaled by the spread, so the three columns share a unit (mm).
    let spread2 = rows.iter().map(|r| (r.0[0] - cz).powi(2) + (r.0[1] - cy).powi(2)).sum::<f64>();
    let ell = (spread2 / k).sqrt().max(1.0);
    let mut h = Matrix3::zeros();
    for (q, n) in rows {
        let rot = ((q[0] - cz) * n[1] - (q[1] - cy) * n[0]) / ell;
        let j = Vector3::new(n[0], n[1], rot);
        h += j * j.transpose();
    }
    let eig = SymmetricEigen::new(h);
    let (mut lo, mut hi) = (0, 0);
    for i in 1..3 {
        if eig.eigenvalues[i] < eig.eigenvalues[lo] {
            lo = i;
        }
        if eig.eigenvalues[i] > eig.eigenvalues[hi] {
            hi = i;
        }
    }
    let top = eig.eigenvalues[hi];
    let ratio = if top > 0.0 { (eig.eigenvalues[lo] / top).max(0.0) } else { 0.0 };
    if !ratio.is_finite() {
        return (0.0, unknown);
    }
    if ratio >= threshold {
        return (ratio, Degeneracy::WellConstrained);
    }
    let v = eig.eigenvectors.column(lo);
    // Back from "rotate about the centroid" to "rotate about the origin".
    let dtheta = v[2] / ell;
    let direction = [v[0] + dtheta * cy, v[1] - dtheta * cz, dtheta];
    (ratio, Degeneracy::Unobservable { direction })
}
