//! Consonant evidence on one axis: a sensor's Gaussian error model as nested focal intervals
//! (its level sets) instead of masses on the candidates.
//!
//! With masses on singletons, Dempster's rule weighs the two sensors' agreement m1(c)·m2(c)
//! against the cross terms m1(c)·U2 by a factor of the candidate spacing over σ: on a fine
//! line the cross terms win and the fused move is one sensor's estimate, never a value
//! between them. The consonant mass function of the same model (Shafer's likelihood-based
//! belief function) has contour pl(x) = U + (1 − U)·g(x), g the model's density scaled to a
//! peak of 1; Dempster's rule multiplies contours, so the decision no longer depends on the
//! spacing. Sensors that agree within their σ pull the winner between them, nearly as the
//! precision-weighted mean; a sensor far off is outvoted by the one with the lower U, as before.

/// One source on the axis: its bias-corrected estimate, its model's σ and its U.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Consonant {
    pub centre: f64,
    pub sigma: f64,
    pub uncertainty: f64,
}

/// Levels each source's focal intervals are taken at when the conflict is summed.
const LEVELS: usize = 48;

impl Consonant {
    /// The contour (plausibility of the single value `x`): U + (1 − U)·exp(−z²/2).
    pub fn contour(&self, x: f64) -> f64 {
        let z = (x - self.centre) / self.sigma;
        self.uncertainty + (1.0 - self.uncertainty) * (-0.5 * z * z).exp()
    }

    /// d/dx and d²/dx² of ln contour at `x`: how sharply this source holds the fused value.
    fn log_derivatives(&self, x: f64) -> (f64, f64) {
        let z = (x - self.centre) / self.sigma;
        let g = (1.0 - self.uncertainty) * (-0.5 * z * z).exp();
        let c = self.uncertainty + g;
        let slope = -z / self.sigma * g / c;
        (slope, (z * z - 1.0) / (self.sigma * self.sigma) * g / c - slope * slope)
    }
}

/// d/dx and d²/dx² of ln Π pl_s at `x`.
fn log_derivatives(sources: &[Consonant], x: f64) -> (f64, f64) {
    sources.iter().map(|s| s.log_derivatives(x)).fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// The peak of the combined contour near `x` (a candidate's neighbourhood of ± `reach`):
/// Newton steps on ln Π pl_s, which is not a parabola once U > 0.
pub fn refine(sources: &[Consonant], x: f64, reach: f64) -> f64 {
    let mut at = x;
    for _ in 0..8 {
        let (slope, curvature) = log_derivatives(sources, at);
        // Not peaked here (or NaN): stay where the candidate line put it.
        if curvature.is_nan() || curvature >= 0.0 || !slope.is_finite() {
            break;
        }
        let next = (at - slope / curvature).clamp(x - reach, x + reach);
        if (next - at).abs() < 1e-12 * (1.0 + at.abs()) {
            return next;
        }
        at = next;
    }
    at
}

/// The combined contour Π pl_s(x), before the normalisation by 1 − K.
pub fn joint_contour(sources: &[Consonant], x: f64) -> f64 {
    sources.iter().map(|s| s.contour(x)).product()
}

/// Variance of the fused value at `x` from the curvature of ln Π pl_s there (the Laplace
/// approximation); `None` where the combined contour is not peaked at `x`.
pub fn variance_at(sources: &[Consonant], x: f64) -> Option<f64> {
    let (_, curvature) = log_derivatives(sources, x);
    (curvature < 0.0 && curvature.is_finite()).then(|| -1.0 / curvature)
}

/// Dempster's conflict K of the sources over the frame [lo, hi]: the mass of the tuples of
/// focal sets, one per source, whose intersection is empty. A source's focal set is Θ with
/// mass U and otherwise the level set {x : g(x) ≥ α} = centre ± σ·√(−2 ln α), α uniform on
/// (0, 1], taken at `LEVELS` midpoints. Intervals on a line have a common point when they
/// intersect as they are added, so a running intersection decides it.
pub fn conflict(sources: &[Consonant], lo: f64, hi: f64) -> f64 {
    let radii: Vec<f64> =
        (0..LEVELS).map(|j| (-2.0 * ((j as f64 + 0.5) / LEVELS as f64).ln()).sqrt()).collect();
    disjoint(sources, &radii, lo, hi).clamp(0.0, 1.0)
}

/// The mass of the tuples of the remaining sources whose focal sets miss [lo, hi] or each
/// other: a sum of the conflicting terms only, so that it is exactly 0 without conflict.
fn disjoint(sources: &[Consonant], radii: &[f64], lo: f64, hi: f64) -> f64 {
    let Some((first, rest)) = sources.split_first() else {
        return 0.0;
    };
    // Θ leaves the running intersection as it is.
    let mut sum = first.uncertainty * disjoint(rest, radii, lo, hi);
    let share = (1.0 - first.uncertainty) / radii.len() as f64;
    if share > 0.0 {
        for r in radii {
            let (a, b) = (first.centre - r * first.sigma, first.centre + r * first.sigma);
            let (a, b) = (a.max(lo), b.min(hi));
            sum += share * if a <= b { disjoint(rest, radii, a, b) } else { 1.0 };
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(centre: f64, sigma: f64, uncertainty: f64) -> Consonant {
        Consonant { centre, sigma, uncertainty }
    }

    #[test]
    fn conflict_grows_with_the_distance_between_the_sources() {
        let ks: Vec<f64> = [0.0, 1.0, 3.0, 10.0, 100.0]
            .iter()
            .map(|d| conflict(&[source(0.0, 1.0, 0.2), source(*d, 1.0, 0.3)], -1e3, 1e3))
            .collect();
        assert!(ks[0] < 0.01, "{ks:?}");
        assert!(ks.windows(2).all(|w| w[0] <= w[1]), "{ks:?}");
        // Far apart only Θ meets the other source: K = (1 − U1)(1 − U2).
        assert!((ks[4] - 0.8 * 0.7).abs() < 1e-12, "{ks:?}");
    }

    #[test]
    fn conflict_is_symmetric_and_zero_with_a_vacuous_source() {
        let (a, b) = (source(0.0, 1.0, 0.2), source(2.0, 0.5, 0.4));
        let (ab, ba) = (conflict(&[a, b], -50.0, 50.0), conflict(&[b, a], -50.0, 50.0));
        assert!((ab - ba).abs() < 1e-12 && ab > 0.0, "{ab} {ba}");
        assert_eq!(conflict(&[a, source(30.0, 1.0, 1.0)], -50.0, 50.0), 0.0);
        assert_eq!(conflict(&[a], -50.0, 50.0), 0.0);
        // Exactly: m(Θ) = U / (1 − K) must not creep past a limit equal to U.
        assert_eq!(conflict(&[source(1.0, 0.3, 0.6)], -50.0, 50.0), 0.0);
    }

    #[test]
    fn the_peak_of_two_confident_sources_is_their_weighted_mean() {
        let s = [source(0.0, 1.0, 0.01), source(1.0, 2.0, 0.01)];
        let best = (0..=2000)
            .map(|i| i as f64 / 1000.0 - 0.5)
            .max_by(|a, b| joint_contour(&s, *a).total_cmp(&joint_contour(&s, *b)))
            .unwrap();
        // Precision-weighted: (0·1 + 1·¼)/(1 + ¼) = 0.2.
        assert!((best - 0.2).abs() < 0.01, "{best}");
        let var = variance_at(&s, best).unwrap();
        assert!((var - 0.8).abs() < 0.05, "{var}: 1/(1 + ¼)");
    }

    #[test]
    fn an_uncertain_source_widens_the_variance() {
        let sure = variance_at(&[source(0.0, 1.0, 0.0)], 0.0).unwrap();
        let unsure = variance_at(&[source(0.0, 1.0, 0.5)], 0.0).unwrap();
        assert!((sure - 1.0).abs() < 1e-12 && (unsure - 2.0).abs() < 1e-12, "{sure} {unsure}");
        assert_eq!(variance_at(&[source(0.0, 1.0, 0.5)], 5.0), None);
    }
}
