//! Dempster–Shafer evidence over a frame Θ of N candidate poses (paper, section 5, Steps 2–5).
//!
//! Each sensor puts mass on the singletons {c_i} and the rest, its uncertainty U, on the whole
//! frame Θ. With only these focal sets Dempster's rule is O(N); the paper's equation (6) is its
//! N = 2 case.

#[cfg(test)]
mod tests;

/// Tolerance on the sum of the masses given to [`MassFunction::new`].
const SUM_TOLERANCE: f64 = 1e-9;

/// Below this normaliser 1 − K the sources are taken to be in total conflict.
const MIN_AGREEMENT: f64 = 1e-12;

/// Mass on each candidate and on Θ.
#[derive(Debug, Clone, PartialEq)]
pub struct MassFunction {
    singletons: Vec<f64>,
    theta: f64,
}

/// Why a mass function could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MassError {
    /// A mass or probability is NaN or infinite.
    #[error("mass {value} of {} is not finite", describe(*index))]
    NotFinite {
        /// The candidate, or `None` for Θ.
        index: Option<usize>,
        /// The offending value.
        value: f64,
    },
    /// A mass or probability is negative.
    #[error("mass {value} of {} is negative", describe(*index))]
    Negative {
        /// The candidate, or `None` for Θ.
        index: Option<usize>,
        /// The offending value.
        value: f64,
    },
    /// The masses do not sum to 1 (within 1e-9).
    #[error("masses sum to {sum}, not 1")]
    DoesNotSumToOne {
        /// Their sum.
        sum: f64,
    },
    /// The uncertainty is not in [0, 1].
    #[error("uncertainty {value} is not in [0, 1]")]
    UncertaintyOutOfRange {
        /// The offending value.
        value: f64,
    },
    /// The probabilities sum to 0 but the uncertainty is below 1: the remaining mass has
    /// nowhere to go (an empty frame is such a case).
    #[error("the probabilities sum to 0 and the uncertainty is below 1")]
    NoProbability,
}

fn describe(index: Option<usize>) -> String {
    index.map_or_else(|| "the frame".to_owned(), |i| format!("candidate {i}"))
}

/// Check that `value` is finite and non-negative.
fn check(index: Option<usize>, value: f64) -> Result<(), MassError> {
    if !value.is_finite() {
        Err(MassError::NotFinite { index, value })
    } else if value < 0.0 {
        Err(MassError::Negative { index, value })
    } else {
        Ok(())
    }
}

impl MassFunction {
    /// Masses on the candidates and on Θ: finite, non-negative, summing to 1 within 1e-9;
    /// they are then divided by their sum.
    pub fn new(singletons: Vec<f64>, theta: f64) -> Result<Self, MassError> {
        for (i, &m) in singletons.iter().enumerate() {
            check(Some(i), m)?;
        }
        check(None, theta)?;
        let sum = singletons.iter().sum::<f64>() + theta;
        if (sum - 1.0).abs() > SUM_TOLERANCE {
            return Err(MassError::DoesNotSumToOne { sum });
        }
        Ok(Self {
            singletons: singletons.into_iter().map(|m| m / sum).collect(),
            theta: theta / sum,
        })
    }

    /// m(c) = (1 − U)·p(c)/Σp, m(Θ) = U (paper, Step 5 / DESIGN.md).
    ///
    /// `p` finite and non-negative (any scale: it is normalised here), U in [0, 1]; Σp must be
    /// positive unless U = 1, which gives the vacuous function.
    pub fn from_probabilities(p: &[f64], uncertainty: f64) -> Result<Self, MassError> {
        if !(0.0..=1.0).contains(&uncertainty) {
            return Err(MassError::UncertaintyOutOfRange { value: uncertainty });
        }
        for (i, &x) in p.iter().enumerate() {
            check(Some(i), x)?;
        }
        // Scale by the largest first, so that Σp cannot overflow.
        let max = p.iter().fold(0.0_f64, |a, &b| a.max(b));
        if max == 0.0 {
            return if uncertainty == 1.0 {
                Ok(Self::vacuous(p.len()))
            } else {
                Err(MassError::NoProbability)
            };
        }
        let sum: f64 = p.iter().map(|x| x / max).sum();
        let scale = (1.0 - uncertainty) / sum;
        Ok(Self { singletons: p.iter().map(|x| x / max * scale).collect(), theta: uncertainty })
    }

    /// The vacuous function over `n` candidates: all mass on Θ (a sensor that knows nothing).
    pub fn vacuous(n: usize) -> Self {
        Self { singletons: vec![0.0; n], theta: 1.0 }
    }

    /// N, the number of candidates in the frame.
    pub fn len(&self) -> usize {
        self.singletons.len()
    }

    /// Whether the frame has no candidates.
    pub fn is_empty(&self) -> bool {
        self.singletons.is_empty()
    }

    /// m(c_i) for each candidate.
    pub fn singletons(&self) -> &[f64] {
        &self.singletons
    }

    /// m(Θ), the uncertainty.
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// Index and mass of the candidate of highest mass (first on ties); None when all mass is
    /// on Θ or n = 0.
    pub fn best(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, &m) in self.singletons.iter().enumerate() {
            if m > best.map_or(0.0, |(_, b)| b) {
                best = Some((i, m));
            }
        }
        best
    }

    /// Belief of a set of candidates (indices; repeats and indices outside the frame are
    /// ignored): Bel(A) = Σ m(c ∈ A), plus m(Θ) when A is the whole frame (then Bel = 1).
    pub fn belief(&self, set: &[usize]) -> f64 {
        let (sum, count) = self.members(set);
        if count > 0 && count == self.len() {
            sum + self.theta
        } else {
            sum
        }
    }

    /// Plausibility of a set of candidates (as for [`Self::belief`]): Pl(A) = Bel(A) + m(Θ)
    /// for a non-empty proper subset, 1 for the whole frame, 0 for the empty set.
    pub fn plausibility(&self, set: &[usize]) -> f64 {
        let (sum, count) = self.members(set);
        if count == 0 {
            0.0
        } else {
            sum + self.theta
        }
    }

    /// Σ m(c) over the distinct candidates of `set` in the frame, and how many they are.
    fn members(&self, set: &[usize]) -> (f64, usize) {
        let mut seen = vec![false; self.len()];
        let (mut sum, mut count) = (0.0, 0);
        for &i in set {
            if let (Some(s), Some(&m)) = (seen.get_mut(i), self.singletons.get(i)) {
                if !*s {
                    *s = true;
                    sum += m;
                    count += 1;
                }
            }
        }
        (sum, count)
    }

    /// The pignistic distribution BetP(c) = m(c) + m(Θ)/N: a probability over the candidates
    /// (for a mean and covariance of the fused pose). Empty when N = 0.
    pub fn pignistic(&self) -> Vec<f64> {
        let share = self.theta / self.len() as f64;
        self.singletons.iter().map(|m| m + share).collect()
    }
}

/// The combination and its conflict K (mass that fell on the empty set before normalising).
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    /// The combined, normalised mass function.
    pub mass: MassFunction,
    /// K in [0, 1]: 0 when the sources agree or one is vacuous, near 1 when they contradict.
    pub conflict: f64,
}

/// Why sources could not be combined.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CombineError {
    /// No source was given.
    #[error("no sources to combine")]
    NoSources,
    /// The sources are over frames of different sizes.
    #[error("frames differ: {left} candidates against {right}")]
    FrameMismatch {
        /// Candidates in the left (accumulated) source.
        left: usize,
        /// Candidates in the right source.
        right: usize,
    },
    /// The sources contradict each other entirely (1 − K below 1e-12): nothing to normalise.
    #[error("total conflict between the sources (K = {conflict})")]
    TotalConflict {
        /// K, the (total) conflict.
        conflict: f64,
    },
}

/// Dempster's rule for two sources over the same frame. O(N): with only singletons and Θ,
/// m12(c) = [m1(c)m2(c) + m1(c)m2(Θ) + m1(Θ)m2(c)] / (1 − K), m12(Θ) = m1(Θ)m2(Θ)/(1 − K),
/// K = Σ_{c≠d} m1(c)m2(d).
///
/// Both 1 − K (the sum of the numerators) and K (Σ_c m1(c)·Σ_{d<c} m2(d) + m2(c)·Σ_{d<c} m1(d))
/// are sums of non-negative terms, so neither suffers cancellation; the result is bitwise
/// symmetric in `a` and `b`.
pub fn combine(a: &MassFunction, b: &MassFunction) -> Result<Combination, CombineError> {
    combine_step(a, b).map(|(mass, conflict)| Combination { mass, conflict })
}

/// Any number of sources, folded left; the reported conflict is the total: 1 − Π(1 − K_i).
pub fn combine_all(sources: &[MassFunction]) -> Result<Combination, CombineError> {
    let (first, rest) = sources.split_first().ok_or(CombineError::NoSources)?;
    let mut mass = first.clone();
    // ln Π(1 − K_i), accumulated with ln_1p so that small conflicts keep their precision.
    let mut log_agreement = 0.0_f64;
    for source in rest {
        match combine_step(&mass, source) {
            Ok((m, conflict)) => {
                mass = m;
                log_agreement += (-conflict).ln_1p();
            }
            Err(CombineError::TotalConflict { conflict }) => {
                let total = -(log_agreement + (-conflict).ln_1p()).exp_m1();
                return Err(CombineError::TotalConflict { conflict: total.clamp(0.0, 1.0) });
            }
            Err(e) => return Err(e),
        }
    }
    // `+ 0.0` turns the −0 of a conflict-free combination into 0.
    Ok(Combination { mass, conflict: (-log_agreement.exp_m1()).clamp(0.0, 1.0) + 0.0 })
}

/// The combination and its conflict K.
fn combine_step(a: &MassFunction, b: &MassFunction) -> Result<(MassFunction, f64), CombineError> {
    if a.len() != b.len() {
        return Err(CombineError::FrameMismatch { left: a.len(), right: b.len() });
    }
    let (ta, tb) = (a.theta, b.theta);
    let (mut prefix_a, mut prefix_b, mut conflict) = (0.0, 0.0, 0.0);
    let mut numerators = Vec::with_capacity(a.len());
    for (&ma, &mb) in a.singletons.iter().zip(&b.singletons) {
        conflict += ma * prefix_b + mb * prefix_a;
        prefix_a += ma;
        prefix_b += mb;
        numerators.push(ma * mb + (ma * tb + ta * mb));
    }
    let theta = ta * tb;
    let agreement = numerators.iter().sum::<f64>() + theta;
    let conflict = f64::min(conflict, 1.0);
    if agreement < MIN_AGREEMENT {
        return Err(CombineError::TotalConflict { conflict });
    }
    for m in &mut numerators {
        *m /= agreement;
    }
    Ok((MassFunction { singletons: numerators, theta: theta / agreement }, conflict))
}
