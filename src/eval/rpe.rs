//! The relative pose error over pairs of poses that are one step-wise move apart.
//!
//! Pair selection, on the reference: for i < j, the travel d(i, j) is the path length from
//! pose i to pose j (the sum of the distances between consecutive poses) and the turn r(i, j)
//! the sum of the absolute heading changes between consecutive poses. A pair is kept when
//! neither exceeds its maximum and at least one reaches its minimum:
//!
//! ```text
//! d ≤ max_travel  and  r ≤ max_rotation  and  (d ≥ min_travel  or  r ≥ min_rotation)
//! ```
//!
//! i.e. a translation of 0.3–0.8 m that turns at most 40°, or a rotation of 10–40° that moves
//! at most 0.8 m (with the defaults). Path quantities, not the displacement, so that a return
//! to an earlier place (a loop) is not a short pair. The error of a pair is
//! `(ref_i⁻¹ ref_j)⁻¹ (est_i⁻¹ est_j)`: its translation in m and its rotation in degrees.

use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::Pose2;

/// Which reference pairs the error is measured over (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairSelection {
    /// Shortest travel of a translation pair, m.
    pub min_travel_m: f64,
    /// Longest travel of any pair, m.
    pub max_travel_m: f64,
    /// Smallest turn of a rotation pair, degrees.
    pub min_rotation_deg: f64,
    /// Largest turn of any pair, degrees.
    pub max_rotation_deg: f64,
}

impl Default for PairSelection {
    /// The paper's moves: 0.3–0.8 m translations, 10–40° rotations.
    fn default() -> Self {
        PairSelection {
            min_travel_m: 0.3,
            max_travel_m: 0.8,
            min_rotation_deg: 10.0,
            max_rotation_deg: 40.0,
        }
    }
}

/// Summary of a set of errors. Quantiles interpolate linearly between order statistics
/// (position q·(n − 1), as numpy's default); all NaN when `count` is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    pub count: usize,
    pub mean: f64,
    pub median: f64,
    pub rmse: f64,
    pub p90: f64,
}

/// The RPE of an estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct RpeReport {
    /// Pairs selected.
    pub pairs: usize,
    /// Of them, pairs whose travel reaches `min_travel_m`.
    pub translation_pairs: usize,
    /// Of them, pairs whose turn reaches `min_rotation_deg` (a pair may be both).
    pub rotation_pairs: usize,
    /// Translation error, m.
    pub translation_m: ErrorStats,
    /// Rotation error, degrees.
    pub rotation_deg: ErrorStats,
}

/// The pairs (i, j), i < j, selected on `reference` (see the module docs).
pub fn select_pairs(reference: &[Pose2], sel: &PairSelection) -> Vec<(usize, usize)> {
    let (max_d, max_r) = (sel.max_travel_m * 1000.0, sel.max_rotation_deg.to_radians());
    let (min_d, min_r) = (sel.min_travel_m * 1000.0, sel.min_rotation_deg.to_radians());
    let mut pairs = Vec::new();
    for i in 0..reference.len() {
        let (mut d, mut r) = (0.0, 0.0);
        for j in i + 1..reference.len() {
            let step = reference[j - 1].between(&reference[j]);
            d += step.z_mm.hypot(step.y_mm);
            r += wrap_angle(step.theta_rad).abs();
            if d > max_d || r > max_r {
                break;
            }
            if d >= min_d || r >= min_r {
                pairs.push((i, j));
            }
        }
    }
    pairs
}

/// The RPE of `estimate` against `reference` (associated: same length, same order).
pub fn relative_pose_error(
    reference: &[Pose2],
    estimate: &[Pose2],
    sel: &PairSelection,
) -> RpeReport {
    let n = reference.len().min(estimate.len());
    let pairs = select_pairs(&reference[..n], sel);
    let (mut t_err, mut r_err) = (Vec::with_capacity(pairs.len()), Vec::new());
    let (mut translation_pairs, mut rotation_pairs) = (0, 0);
    for &(i, j) in &pairs {
        let truth = reference[i].between(&reference[j]);
        let est = estimate[i].between(&estimate[j]);
        let e = truth.between(&est);
        t_err.push(e.z_mm.hypot(e.y_mm) / 1000.0);
        r_err.push(wrap_angle(e.theta_rad).abs().to_degrees());
        let (d, r) = travel(&reference[i..=j]);
        translation_pairs += usize::from(d >= sel.min_travel_m * 1000.0);
        rotation_pairs += usize::from(r >= sel.min_rotation_deg.to_radians());
    }
    RpeReport {
        pairs: pairs.len(),
        translation_pairs,
        rotation_pairs,
        translation_m: error_stats(&t_err),
        rotation_deg: error_stats(&r_err),
    }
}

/// Path length (mm) and total turn (rad) along `poses`.
fn travel(poses: &[Pose2]) -> (f64, f64) {
    poses.windows(2).fold((0.0, 0.0), |(d, r), w| {
        let s = w[0].between(&w[1]);
        (d + s.z_mm.hypot(s.y_mm), r + wrap_angle(s.theta_rad).abs())
    })
}

/// Count, mean, median, RMSE and 90th percentile of `values`.
pub fn error_stats(values: &[f64]) -> ErrorStats {
    let n = values.len();
    if n == 0 {
        let nan = f64::NAN;
        return ErrorStats { count: 0, mean: nan, median: nan, rmse: nan, p90: nan };
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        let pos = q * (n - 1) as f64;
        let (lo, hi) = (pos.floor() as usize, (pos.ceil() as usize).min(n - 1));
        v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
    };
    ErrorStats {
        count: n,
        mean: v.iter().sum::<f64>() / n as f64,
        median: quantile(0.5),
        rmse: (v.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt(),
        p90: quantile(0.9),
    }
}
