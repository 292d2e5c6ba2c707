//! Assignment and decision (paper, Steps 2–5): candidate poses around the estimates, a mass
//! function per sensor from its error model and U, Dempster's rule, the candidate of highest
//! mass (or plausibility, with consonant evidence). Paper mode fuses Tz and θ on candidate
//! lines of their own and combines Ty; joint mode uses one grid over (Tz, Ty, θ).

use super::consonant::{self, joint_contour, Consonant};
use super::dempster::{combine_all, CombineError, MassError, MassFunction};
use super::params::{Assignment, ErrorModel, FusionMode, FusionParams, MoveKind, SensorModel};
use dsloc_hal::Pose2;
use nalgebra::Matrix3;

/// Where a piece of evidence came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    Laser,
    Vision,
    Odometry,
}

/// One source's estimate of the move and its uncertainty U (1: no evidence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evidence {
    pub source: Source,
    pub motion: Pose2,
    pub uncertainty: f64,
}

/// The fusion on one axis (paper mode), or on the joint grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// Mass of the winning candidate; with consonant evidence, its plausibility.
    pub winner_mass: f64,
    /// Dempster's conflict K of the combination.
    pub conflict: f64,
    /// Mass left on the whole frame Θ: how uncertain the fused result is.
    pub frame_mass: f64,
    /// Candidates on the axis (or in the grid).
    pub candidates: usize,
}

/// The fused move.
#[derive(Debug, Clone, PartialEq)]
pub struct FusedEstimate {
    pub motion: Pose2,
    /// Paper mode: the Tz and θ decisions; joint mode: the same grid decision twice.
    pub tz: Decision,
    pub theta: Decision,
    /// The evidence that took part (U < 1), in the order given.
    pub sources: Vec<Evidence>,
    /// Covariance of (Tz mm, Ty mm, θ rad) from the fused masses.
    pub covariance: Matrix3<f64>,
}

/// Why there is no fused estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// Every source is without evidence (U = 1, or no estimate): the robot must not move on it.
    #[error("no source has evidence about the move")]
    NoEvidence,
    /// A source's estimate or uncertainty is not a number.
    #[error("{sensor:?}: {reason}")]
    BadEvidence { sensor: Source, reason: String },
    /// The sources contradict each other completely.
    #[error(transparent)]
    Combine(#[from] CombineError),
    /// A mass function could not be formed (no candidate has any probability).
    #[error(transparent)]
    Mass(#[from] MassError),
}

/// Fuse the evidence about one move of `kind` (each sensor's error model on such moves).
pub fn fuse(
    evidence: &[Evidence],
    kind: MoveKind,
    params: &FusionParams,
) -> Result<FusedEstimate, FusionError> {
    let mut used = Vec::new();
    for e in evidence {
        let m = e.motion;
        if !(m.z_mm.is_finite() && m.y_mm.is_finite() && m.theta_rad.is_finite()) {
            let reason = "the estimate is not a finite pose".into();
            return Err(FusionError::BadEvidence { sensor: e.source, reason });
        }
        if !(0.0..=1.0).contains(&e.uncertainty) {
            let reason = format!("uncertainty {} is outside [0, 1]", e.uncertainty);
            return Err(FusionError::BadEvidence { sensor: e.source, reason });
        }
        if e.uncertainty < 1.0 {
            used.push(*e);
        }
    }
    if used.is_empty() {
        return Err(FusionError::NoEvidence);
    }
    let sources: Vec<(Evidence, SensorModel)> =
        used.iter().map(|e| (*e, params.model(e.source, kind))).collect();
    let (motion, tz, theta, covariance) = match params.mode {
        FusionMode::Paper => paper(&sources, params)?,
        FusionMode::Joint => joint(&sources, params)?,
    };
    Ok(FusedEstimate { motion, tz, theta, sources: used, covariance })
}

/// Evenly spaced candidates covering every source's unbiased estimate ± margin·σ, on the
/// lattice of multiples of the step.
struct Axis {
    start: f64,
    step: f64,
    count: usize,
}

impl Axis {
    fn new(estimates: &[(f64, ErrorModel)], resolution: f64, margin: f64, most: usize) -> Axis {
        let lo = estimates.iter().map(|(e, m)| m.unbiased(*e) - margin * m.sigma);
        let hi = estimates.iter().map(|(e, m)| m.unbiased(*e) + margin * m.sigma);
        let (lo, hi) = (lo.fold(f64::INFINITY, f64::min), hi.fold(f64::NEG_INFINITY, f64::max));
        let step = resolution.max((hi - lo).max(0.0) / most.max(2) as f64);
        // On the lattice of multiples of the step, so that where the winner falls does not
        // depend on how far the margin reaches.
        let start = (lo / step).floor() * step;
        let count = ((hi - start) / step).ceil().max(0.0) as usize + 1;
        Axis { start, step, count }
    }

    fn value(&self, i: usize) -> f64 {
        self.start + self.step * i as f64
    }
}

type Outcome = (Pose2, Decision, Decision, Matrix3<f64>);

/// Dempster over one axis: the winning candidate, the decision and the variance of the
/// fused value.
fn fuse_axis(
    sources: &[(Evidence, SensorModel)],
    value: impl Fn(&Evidence) -> f64,
    model: impl Fn(&SensorModel) -> ErrorModel,
    resolution: f64,
    params: &FusionParams,
) -> Result<(f64, Decision, f64), FusionError> {
    let estimates: Vec<(f64, ErrorModel)> =
        sources.iter().map(|(e, m)| (value(e), model(m))).collect();
    let axis = Axis::new(&estimates, resolution, params.margin_sigmas, 200_000);
    match params.assignment {
        Assignment::Singletons => singletons_axis(sources, &estimates, &axis),
        Assignment::Consonant => consonant_axis(sources, &estimates, &axis),
    }
}

/// Masses on the candidates (paper, Steps 3–5); the variance is the spread of the combined
/// singleton masses about the winner.
fn singletons_axis(
    sources: &[(Evidence, SensorModel)],
    estimates: &[(f64, ErrorModel)],
    axis: &Axis,
) -> Result<(f64, Decision, f64), FusionError> {
    let masses = sources
        .iter()
        .zip(estimates)
        .map(|((e, _), (est, m))| {
            let p: Vec<f64> = (0..axis.count).map(|i| m.density(*est, axis.value(i))).collect();
            MassFunction::from_probabilities(&p, e.uncertainty)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let combined = combine_all(&masses)?;
    let (winner, winner_mass) = combined.mass.best().ok_or(FusionError::NoEvidence)?;
    let singles = combined.mass.singletons();
    let best = axis.value(winner) + axis.step * peak_offset(singles, winner);
    let total: f64 = singles.iter().sum();
    let spread: f64 =
        singles.iter().enumerate().map(|(i, m)| m * (axis.value(i) - best).powi(2)).sum();
    let variance = spread / total.max(f64::MIN_POSITIVE) + axis.step * axis.step / 12.0;
    let decision = Decision {
        winner_mass,
        conflict: combined.conflict,
        frame_mass: combined.mass.theta(),
        candidates: axis.count,
    };
    Ok((best, decision, variance))
}

/// Consonant evidence (module `consonant`): the candidate of highest combined plausibility;
/// the variance from the curvature of the combined contour there.
fn consonant_axis(
    sources: &[(Evidence, SensorModel)],
    estimates: &[(f64, ErrorModel)],
    axis: &Axis,
) -> Result<(f64, Decision, f64), FusionError> {
    let line: Vec<Consonant> = sources
        .iter()
        .zip(estimates)
        .map(|((e, _), (est, m))| Consonant {
            centre: m.unbiased(*est),
            sigma: m.sigma,
            uncertainty: e.uncertainty,
        })
        .collect();
    let contour: Vec<f64> = (0..axis.count).map(|i| joint_contour(&line, axis.value(i))).collect();
    let winner = (0..contour.len()).fold(0, |b, i| if contour[i] > contour[b] { i } else { b });
    let best = consonant::refine(&line, axis.value(winner), axis.step);
    let conflict = consonant::conflict(&line, axis.value(0), axis.value(axis.count - 1));
    let agreement = 1.0 - conflict;
    // Sensors sure of themselves (U = 0) and far apart: nothing to normalise, as with singletons.
    if agreement < 1e-12 {
        return Err(CombineError::TotalConflict { conflict }.into());
    }
    let theta: f64 = line.iter().map(|s| s.uncertainty).product();
    let widest = line.iter().map(|s| s.sigma * s.sigma).fold(0.0, f64::max);
    let variance = consonant::variance_at(&line, best).unwrap_or(widest);
    let decision = Decision {
        // The winner's plausibility: no single candidate holds mass of its own here.
        winner_mass: (joint_contour(&line, best) / agreement).min(1.0),
        conflict,
        frame_mass: (theta / agreement).min(1.0),
        candidates: axis.count,
    };
    Ok((best, decision, variance + axis.step * axis.step / 12.0))
}

/// Where between its neighbours the mass peaks at candidate `i`, in steps (−½..½): the vertex
/// of the parabola through the three log masses, exact for a Gaussian peak. The grid's spacing
/// would otherwise round every fused estimate to a candidate.
fn peak_offset(masses: &[f64], i: usize) -> f64 {
    let at = |k: Option<usize>| k.and_then(|k| masses.get(k)).copied().filter(|m| *m > 0.0);
    let (Some(a), Some(b), Some(c)) = (at(i.checked_sub(1)), at(Some(i)), at(i.checked_add(1)))
    else {
        return 0.0;
    };
    let (la, lb, lc) = (a.ln(), b.ln(), c.ln());
    let curvature = la - 2.0 * lb + lc;
    if curvature < 0.0 {
        (0.5 * (la - lc) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

fn paper(
    sources: &[(Evidence, SensorModel)],
    params: &FusionParams,
) -> Result<Outcome, FusionError> {
    let (tz, tz_decision, tz_var) =
        fuse_axis(sources, |e| e.motion.z_mm, |m| m.tz_mm, params.resolution_mm, params)?;
    let (deg, theta_decision, deg_var) = fuse_axis(
        sources,
        |e| e.motion.theta_rad.to_degrees(),
        |m| m.theta_deg,
        params.resolution_deg,
        params,
    )?;
    // Ty is combined, not fused (paper, Step 2): weighted by 1 − U.
    let weights: Vec<f64> = sources.iter().map(|(e, _)| 1.0 - e.uncertainty).collect();
    let w_sum: f64 = weights.iter().sum();
    let ty = sources
        .iter()
        .zip(&weights)
        .map(|((e, m), w)| w * m.ty_mm.unbiased(e.motion.y_mm))
        .sum::<f64>()
        / w_sum;
    let ty_var =
        sources.iter().zip(&weights).map(|((_, m), w)| (w * m.ty_mm.sigma).powi(2)).sum::<f64>()
            / (w_sum * w_sum);
    let rad_var = deg_var * (1f64.to_radians()).powi(2);
    let covariance = Matrix3::from_diagonal(&nalgebra::Vector3::new(tz_var, ty_var, rad_var));
    Ok((Pose2::new(tz, ty, deg.to_radians()), tz_decision, theta_decision, covariance))
}

fn joint(
    sources: &[(Evidence, SensorModel)],
    params: &FusionParams,
) -> Result<Outcome, FusionError> {
    let axis_of = |value: &dyn Fn(&Evidence) -> f64,
                   model: &dyn Fn(&SensorModel) -> ErrorModel,
                   res: f64,
                   most: usize| {
        let est: Vec<(f64, ErrorModel)> =
            sources.iter().map(|(e, m)| (value(e), model(m))).collect();
        Axis::new(&est, res, params.margin_sigmas, most)
    };
    let z_of = |e: &Evidence| e.motion.z_mm;
    let y_of = |e: &Evidence| e.motion.y_mm;
    let t_of = |e: &Evidence| e.motion.theta_rad.to_degrees();
    // Coarsen all three axes alike until the grid fits.
    let mut scale = 1.0;
    let (za, ya, ta) = loop {
        let most = 1_000_000;
        let za = axis_of(&z_of, &|m| m.tz_mm, params.resolution_mm * scale, most);
        let ya = axis_of(&y_of, &|m| m.ty_mm, params.resolution_mm * scale, most);
        let ta = axis_of(&t_of, &|m| m.theta_deg, params.resolution_deg * scale, most);
        if za.count * ya.count * ta.count <= params.max_joint_candidates || scale > 1e6 {
            break (za, ya, ta);
        }
        scale *= 1.25;
    };
    let n = za.count * ya.count * ta.count;
    let masses = sources
        .iter()
        .map(|(e, m)| {
            let dz: Vec<f64> =
                (0..za.count).map(|i| m.tz_mm.density(z_of(e), za.value(i))).collect();
            let dy: Vec<f64> =
                (0..ya.count).map(|i| m.ty_mm.density(y_of(e), ya.value(i))).collect();
            let dt: Vec<f64> =
                (0..ta.count).map(|i| m.theta_deg.density(t_of(e), ta.value(i))).collect();
            let mut p = Vec::with_capacity(n);
            for a in &dz {
                for b in &dy {
                    p.extend(dt.iter().map(|c| a * b * c));
                }
            }
            MassFunction::from_probabilities(&p, e.uncertainty)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let combined = combine_all(&masses)?;
    let (winner, winner_mass) = combined.mass.best().ok_or(FusionError::NoEvidence)?;
    let at = |i: usize| {
        let (iz, rest) = (i / (ya.count * ta.count), i % (ya.count * ta.count));
        nalgebra::Vector3::new(
            za.value(iz),
            ya.value(rest / ta.count),
            ta.value(rest % ta.count).to_radians(),
        )
    };
    let best = at(winner);
    let singles = combined.mass.singletons();
    let total: f64 = singles.iter().sum();
    let mut covariance = Matrix3::zeros();
    for (i, m) in singles.iter().enumerate().filter(|(_, m)| **m > 0.0) {
        let d = at(i) - best;
        covariance += *m * d * d.transpose();
    }
    covariance /= total.max(f64::MIN_POSITIVE);
    let cell = nalgebra::Vector3::new(za.step, ya.step, ta.step.to_radians());
    for k in 0..3 {
        covariance[(k, k)] += cell[k] * cell[k] / 12.0;
    }
    let decision = Decision {
        winner_mass,
        conflict: combined.conflict,
        frame_mass: combined.mass.theta(),
        candidates: n,
    };
    Ok((Pose2::new(best.x, best.y, best.z), decision, decision, covariance))
}

#[cfg(test)]
mod tests;
