//! The rigid fit of one TrICP step over the kept pairs: a Gauss-Newton step on point-to-line
//! residuals (default) or the textbook closed-form point-to-point fit.

use dsloc_hal::Pose2;
use nalgebra::{Matrix3, Vector3};

use super::model::ModelTree;
use super::solve::{Pair, Rigid};

/// One Gauss-Newton step from `motion` on point-to-line residuals of `pairs` (point-to-point
/// where the model point has no line or is an end of the profile). The line at a model point passes through the centroid
/// of its neighbours, so the residual is free of that point's own noise: with nearest-point
/// pairing, raw points would shrink every step towards the current estimate. Damped slightly,
/// so an unconstrained direction stays where the guess put it. `q` is scratch space.
pub(super) fn point_to_line(
    model: &ModelTree,
    pts: &[[f64; 2]],
    pairs: &[Pair],
    motion: Pose2,
    q: &mut Vec<[f64; 2]>,
) -> Option<Pose2> {
    if pairs.is_empty() {
        return None;
    }
    let r = Rigid::new(motion);
    q.clear();
    q.extend(pairs.iter().map(|pr| r.apply(pts[pr.data])));
    let k = q.len() as f64;
    let (sz, sy) = q.iter().fold((0.0, 0.0), |s, v| (s.0 + v[0], s.1 + v[1]));
    let c = [sz / k, sy / k];
    let spread2: f64 = q.iter().map(|v| (v[0] - c[0]).powi(2) + (v[1] - c[1]).powi(2)).sum();
    // Rotation about the centroid, scaled by the spread: well-conditioned normal equations.
    let ell = (spread2 / k).sqrt().max(1.0);
    // Upper triangle of H = Σ j jᵀ, and g = Σ j r.
    let mut h = [0.0; 6];
    let mut g = [0.0; 3];
    let mut row = |j: [f64; 3], res: f64| {
        h[0] += j[0] * j[0];
        h[1] += j[0] * j[1];
        h[2] += j[0] * j[2];
        h[3] += j[1] * j[1];
        h[4] += j[1] * j[2];
        h[5] += j[2] * j[2];
        g[0] += j[0] * res;
        g[1] += j[1] * res;
        g[2] += j[2] * res;
    };
    let mp = model.points();
    for (pr, qi) in pairs.iter().zip(q.iter()) {
        let (dz, dy) = ((qi[0] - c[0]) / ell, (qi[1] - c[1]) / ell);
        match model.line(pr.model).filter(|l| l.interior) {
            Some(l) => {
                let n = l.normal;
                let res = n[0] * qi[0] + n[1] * qi[1] - l.offset;
                row([n[0], n[1], dz * n[1] - dy * n[0]], res);
            }
            None => {
                let m = mp[pr.model];
                row([1.0, 0.0, -dy], qi[0] - m[0]);
                row([0.0, 1.0, dz], qi[1] - m[1]);
            }
        }
    }
    let h = Matrix3::new(h[0], h[1], h[2], h[1], h[3], h[4], h[2], h[4], h[5]);
    let damping = 1e-6 * h.trace().max(f64::MIN_POSITIVE);
    let x = (h + Matrix3::identity() * damping).cholesky()?.solve(&-Vector3::from(g));
    let dtheta = x[2] / ell;
    let (s, co) = dtheta.sin_cos();
    // The step rotates about the centroid; as a motion it rotates about the origin.
    let t = [x[0] + c[0] - (co * c[0] - s * c[1]), x[1] + c[1] - (s * c[0] + co * c[1])];
    let next = Pose2::new(t[0], t[1], dtheta).compose(&motion);
    [next.z_mm, next.y_mm, next.theta_rad].iter().all(|v| v.is_finite()).then_some(next)
}

/// The rigid motion that best maps the data points of `pairs` onto their model points
/// (closed-form least squares); `None` if degenerate beyond repair.
pub(super) fn point_to_point(model: &ModelTree, pts: &[[f64; 2]], pairs: &[Pair]) -> Option<Pose2> {
    if pairs.is_empty() {
        return None;
    }
    let mp = model.points();
    let k = pairs.len() as f64;
    let (mut pz, mut py, mut mz, mut my) = (0.0, 0.0, 0.0, 0.0);
    for pr in pairs {
        pz += pts[pr.data][0];
        py += pts[pr.data][1];
        mz += mp[pr.model][0];
        my += mp[pr.model][1];
    }
    let (pz, py, mz, my) = (pz / k, py / k, mz / k, my / k);
    let (mut dot, mut cross) = (0.0, 0.0);
    for pr in pairs {
        let (az, ay) = (pts[pr.data][0] - pz, pts[pr.data][1] - py);
        let (bz, by) = (mp[pr.model][0] - mz, mp[pr.model][1] - my);
        dot += az * bz + ay * by;
        cross += az * by - ay * bz;
    }
    let theta = cross.atan2(dot);
    let (s, c) = theta.sin_cos();
    let est = Pose2::new(mz - (c * pz - s * py), my - (s * pz + c * py), theta);
    [est.z_mm, est.y_mm, est.theta_rad].iter().all(|v| v.is_finite()).then_some(est)
}
