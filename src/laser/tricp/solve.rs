//! One TrICP step: closest points, the overlap ratio ξ by golden-section search over
//! ψ(ξ) = e(ξ)/ξ^(1+λ), and the closed-form rigid fit of the kept pairs.

use dsloc_hal::Pose2;
use nalgebra::{Matrix3, Vector3};

use super::model::{dist2, ModelTree};
use super::{TricpError, TricpParams};

/// Fewest pairs a rigid fit is asked to use.
const MIN_PAIRS: usize = 3;

/// A data point, its closest model point and their squared distance.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub data: usize,
    pub model: usize,
    pub d2: f64,
}

/// What one correspondence step found.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Step {
    /// Trimmed MSE of the kept pairs, mm².
    pub mse: f64,
    /// Number of pairs kept (the best `kept` of the sorted pairs).
    pub kept: usize,
}

/// Buffers reused across iterations.
#[derive(Debug)]
pub(super) struct Workspace {
    pairs: Vec<Pair>,
    prefix: Vec<f64>,
}

impl Workspace {
    pub fn new(n: usize) -> Self {
        Workspace { pairs: Vec::with_capacity(n), prefix: Vec::with_capacity(n + 1) }
    }

    /// Pair every data point (moved by `motion`) with its closest model point, sort, and keep
    /// the best ξN pairs.
    pub fn correspond(
        &mut self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        motion: Pose2,
        params: &TricpParams,
    ) -> Result<Step, TricpError> {
        let gate2 = params.max_correspondence_mm * params.max_correspondence_mm;
        self.pairs.clear();
        for (i, p) in pts.iter().enumerate() {
            let q = motion.transform_point(*p);
            if let Some((j, d2)) = model.nearest(&q) {
                if d2 <= gate2 {
                    self.pairs.push(Pair { data: i, model: j, d2 });
                }
            }
        }
        if self.pairs.len() < MIN_PAIRS {
            return Err(TricpError::NoCorrespondences);
        }
        self.pairs.sort_unstable_by(|a, b| a.d2.total_cmp(&b.d2));
        self.prefix.clear();
        self.prefix.push(0.0);
        let mut s = 0.0;
        for p in &self.pairs {
            s += p.d2;
            self.prefix.push(s);
        }
        let n = pts.len();
        let m = self.pairs.len();
        let kept = if params.trimmed {
            let xi = golden_section_xi(
                &self.prefix,
                n,
                params.xi_min,
                params.lambda,
                params.golden_tolerance,
            );
            ((xi * n as f64).round() as usize).clamp(MIN_PAIRS, m)
        } else {
            m
        };
        Ok(Step { mse: self.prefix[kept] / kept as f64, kept })
    }

    /// The next estimate from the first `kept` pairs, by the configured step.
    pub fn fit(
        &self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        kept: usize,
        motion: Pose2,
        point_to_line: bool,
    ) -> Option<Pose2> {
        if point_to_line {
            self.fit_point_to_line(model, pts, kept, motion)
        } else {
            self.fit_point_to_point(model, pts, kept)
        }
    }

    /// One Gauss-Newton step on point-to-line residuals (point-to-point where the model point
    /// has no normal): converges in a few iterations where point-to-point ICP crawls along
    /// walls. Damped slightly, so an unconstrained direction stays where the guess put it.
    fn fit_point_to_line(
        &self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        kept: usize,
        motion: Pose2,
    ) -> Option<Pose2> {
        let pairs = self.pairs.get(..kept)?;
        let mp = model.points();
        let q: Vec<[f64; 2]> =
            pairs.iter().map(|pr| motion.transform_point(pts[pr.data])).collect();
        let k = q.len() as f64;
        let c = [q.iter().map(|v| v[0]).sum::<f64>() / k, q.iter().map(|v| v[1]).sum::<f64>() / k];
        let spread2: f64 = q.iter().map(|v| dist2(v, &c)).sum();
        // Rotation about the centroid, scaled by the spread: well-conditioned normal equations.
        let ell = (spread2 / k).sqrt().max(1.0);
        let mut h = Matrix3::zeros();
        let mut g = Vector3::zeros();
        let mut row = |j: Vector3<f64>, r: f64| {
            h += j * j.transpose();
            g += j * r;
        };
        for (pr, qi) in pairs.iter().zip(&q) {
            let m = mp[pr.model];
            let (dz, dy) = (qi[0] - c[0], qi[1] - c[1]);
            match model.normal(pr.model) {
                Some(n) => {
                    let r = n[0] * (qi[0] - m[0]) + n[1] * (qi[1] - m[1]);
                    row(Vector3::new(n[0], n[1], (dz * n[1] - dy * n[0]) / ell), r);
                }
                None => {
                    row(Vector3::new(1.0, 0.0, -dy / ell), qi[0] - m[0]);
                    row(Vector3::new(0.0, 1.0, dz / ell), qi[1] - m[1]);
                }
            }
        }
        let damping = 1e-6 * h.trace().max(f64::MIN_POSITIVE);
        let x = (h + Matrix3::identity() * damping).cholesky()?.solve(&(-g));
        let dtheta = x[2] / ell;
        let (s, co) = dtheta.sin_cos();
        // The step rotates about the centroid; as a motion it rotates about the origin.
        let t = [x[0] + c[0] - (co * c[0] - s * c[1]), x[1] + c[1] - (s * c[0] + co * c[1])];
        let next = Pose2::new(t[0], t[1], dtheta).compose(&motion);
        [next.z_mm, next.y_mm, next.theta_rad].iter().all(|v| v.is_finite()).then_some(next)
    }

    /// The rigid motion that best maps the first `kept` pairs' data points onto their model
    /// points (closed-form least squares); `None` if degenerate beyond repair.
    fn fit_point_to_point(
        &self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        kept: usize,
    ) -> Option<Pose2> {
        let pairs = self.pairs.get(..kept)?;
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

    /// The kept pairs (best first).
    pub fn kept_pairs(&self, kept: usize) -> &[Pair] {
        self.pairs.get(..kept).unwrap_or(&self.pairs)
    }

    /// Data indices of the kept pairs, in profile order.
    pub fn kept_indices(&self, kept: usize) -> Vec<usize> {
        let mut idx: Vec<usize> = self.kept_pairs(kept).iter().map(|p| p.data).collect();
        idx.sort_unstable();
        idx
    }
}

/// ψ(ξ) = e(ξ)/ξ^(1+λ), where e(ξ) is the mean of the ξN smallest squared residuals, taken from
/// their prefix sums `prefix` (`prefix[k]` = sum of the k smallest; `prefix[0] = 0`) out of
/// `n` data points. Fractional ξN interpolates linearly, so ψ is continuous. O(1).
pub fn psi(prefix: &[f64], n: usize, xi: f64, lambda: f64) -> f64 {
    let m = prefix.len().saturating_sub(1);
    let x = (xi * n as f64).clamp(f64::MIN_POSITIVE, m as f64);
    let k = (x.floor() as usize).min(m);
    let mut s = prefix.get(k).copied().unwrap_or(0.0);
    if k < m {
        s += (x - k as f64) * (prefix[k + 1] - prefix[k]);
    }
    (s / x) / xi.powf(1.0 + lambda)
}

/// The ξ in [`xi_min`, min(1, m/n)] minimising [`psi`], by golden-section search down to an
/// interval of `tol` (m = number of residuals in `prefix`). When fewer than `xi_min`·n
/// residuals exist, all of them: ξ = m/n.
pub fn golden_section_xi(prefix: &[f64], n: usize, xi_min: f64, lambda: f64, tol: f64) -> f64 {
    let m = prefix.len().saturating_sub(1);
    if n == 0 {
        return 1.0;
    }
    let hi_limit = (m as f64 / n as f64).min(1.0);
    if hi_limit <= xi_min {
        return hi_limit;
    }
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let f = |xi: f64| psi(prefix, n, xi, lambda);
    let (mut a, mut b) = (xi_min, hi_limit);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol.max(1e-9) {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    // The ends are candidates too: ψ is often monotone over the interval.
    let mid = 0.5 * (a + b);
    [(mid, f(mid)), (xi_min, f(xi_min)), (hi_limit, f(hi_limit))]
        .into_iter()
        .fold((mid, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best })
        .0
}

/// Length along the profile covered by the points `kept` (sorted indices into `pts`): the sum
/// of distances between consecutive kept points, skipping steps longer than `gap` mm.
pub(super) fn overlap_length(pts: &[[f64; 2]], kept: &[usize], gap: f64) -> f64 {
    let gap2 = gap * gap;
    kept.windows(2)
        .map(|w| dist2(&pts[w[0]], &pts[w[1]]))
        .filter(|&d2| d2 <= gap2)
        .map(f64::sqrt)
        .sum()
}
