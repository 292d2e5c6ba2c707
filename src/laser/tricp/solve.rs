//! One TrICP step: closest points, the overlap ratio ξ by golden-section search over
//! ψ(ξ) = e(ξ)/ξ^(1+λ); the rigid fit of the kept pairs is in [`super::fit`].

use super::fit;
use super::model::{dist2, ModelTree};
use super::{TricpError, TricpParams};
use dsloc_hal::Pose2;

/// Fewest pairs a rigid fit is asked to use.
const MIN_PAIRS: usize = 3;

/// No model point (an out-of-range hint, which the search ignores).
const NO_POINT: u32 = u32::MAX;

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

/// A pose's rotation and translation, the sine and cosine taken once.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rigid {
    c: f64,
    s: f64,
    t: [f64; 2],
}

impl Rigid {
    pub fn new(pose: Pose2) -> Self {
        let (s, c) = pose.theta_rad.sin_cos();
        Rigid { c, s, t: [pose.z_mm, pose.y_mm] }
    }

    /// Same as `Pose2::transform_point`.
    #[inline]
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        [self.t[0] + self.c * p[0] - self.s * p[1], self.t[1] + self.s * p[0] + self.c * p[1]]
    }
}

/// Buffers reused across iterations.
#[derive(Debug)]
pub(super) struct Workspace {
    /// Gated pairs, in data order.
    pairs: Vec<Pair>,
    /// Their squared distances, sorted, as bits (non-negative floats sort as integers).
    keys: Vec<u64>,
    prefix: Vec<f64>,
    /// The kept pairs, in data order.
    kept: Vec<Pair>,
    /// Scratch for the fit.
    moved: Vec<[f64; 2]>,
    /// Per data point: its model point in the last step, or `NO_POINT`.
    last: Vec<u32>,
}

impl Workspace {
    pub fn new(n: usize) -> Self {
        Workspace {
            pairs: Vec::with_capacity(n),
            keys: Vec::with_capacity(n),
            prefix: Vec::with_capacity(n + 1),
            kept: Vec::with_capacity(n),
            moved: Vec::with_capacity(n),
            last: vec![NO_POINT; n],
        }
    }

    /// Pair every data point (moved by `motion`) with its closest model point within `gate`
    /// mm, and keep the best ξN pairs.
    pub fn correspond(
        &mut self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        motion: Pose2,
        gate: f64,
        params: &TricpParams,
    ) -> Result<Step, TricpError> {
        let gate2 = gate * gate;
        let r = Rigid::new(motion);
        self.pairs.clear();
        self.keys.clear();
        self.last.resize(pts.len(), NO_POINT);
        let mut prev = NO_POINT;
        for (i, p) in pts.iter().enumerate() {
            // Hints: this point's model point of the last iteration, and the one its profile
            // neighbour was just paired with.
            let hints = [self.last[i], prev];
            let found = model.nearest(&r.apply(*p), gate2, &hints);
            prev = found.map_or(NO_POINT, |f| f.0 as u32);
            self.last[i] = prev;
            if let Some((j, d2)) = found {
                // `d2 ≥ 0` (and not NaN, the points being finite), so its bits sort as it does.
                self.pairs.push(Pair { data: i, model: j, d2 });
                self.keys.push(d2.to_bits());
            }
        }
        self.kept.clear();
        let m = self.pairs.len();
        if m < MIN_PAIRS {
            return Err(TricpError::NoCorrespondences);
        }
        self.keys.sort_unstable();
        self.prefix.clear();
        self.prefix.push(0.0);
        let mut s = 0.0;
        for &d2 in &self.keys {
            s += f64::from_bits(d2);
            self.prefix.push(s);
        }
        let n = pts.len();
        let kept = if params.trimmed {
            let (lo, lambda, tol) = (params.xi_min, params.lambda, params.golden_tolerance);
            let xi = golden_section_xi(&self.prefix, n, lo, lambda, tol);
            ((xi * n as f64).round() as usize).clamp(MIN_PAIRS, m)
        } else {
            m
        };
        // The `kept` smallest: all below the kept-th distance, and enough of its ties.
        let cut = f64::from_bits(self.keys[kept - 1]);
        let mut ties = kept - self.keys.partition_point(|&d2| f64::from_bits(d2) < cut);
        for pr in &self.pairs {
            if pr.d2 < cut || (pr.d2 == cut && ties > 0) {
                ties -= usize::from(pr.d2 == cut);
                self.kept.push(*pr);
            }
        }
        Ok(Step { mse: self.prefix[kept] / kept as f64, kept })
    }

    /// The next estimate from the kept pairs, by the configured step.
    pub fn fit(
        &mut self,
        model: &ModelTree,
        pts: &[[f64; 2]],
        motion: Pose2,
        point_to_line: bool,
    ) -> Option<Pose2> {
        if point_to_line {
            fit::point_to_line(model, pts, &self.kept, motion, &mut self.moved)
        } else {
            fit::point_to_point(model, pts, &self.kept)
        }
    }

    /// The kept pairs, in data order.
    pub fn kept_pairs(&self) -> &[Pair] {
        &self.kept
    }

    /// Data indices of the kept pairs, in profile order.
    pub fn kept_indices(&self) -> Vec<usize> {
        self.kept.iter().map(|p| p.data).collect()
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
