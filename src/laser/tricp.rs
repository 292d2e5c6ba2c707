//! Trimmed ICP (Chetverikov et al. 2002/2005) between two consecutive laser profiles (paper,
//! section 3). The model is the previous step's profile, the data the current one; the result is
//! the motion from the previous pose to the current one, with the overlap statistics that
//! Table 1 turns into an uncertainty (see [`super::uncertainty`]).

mod degeneracy;
mod fit;
mod model;
pub mod plane_tree;
mod solve;
pub mod synth;
#[cfg(test)]
mod tests;

use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::problems::Problems;
use dsloc_hal::Pose2;
use serde::{Deserialize, Serialize};

pub use model::ModelTree;
pub use solve::{golden_section_xi, psi};

use super::Profile;

/// The alignment has settled when a step moves no data point by more than this, mm.
const STEP_TOLERANCE_MM: f64 = 0.01;
/// How many past iterates a limit cycle is looked for among. The trim can alternate between
/// two or three sets of pairs for ever, each giving back the other's pose exactly (seen on
/// real scans); the iteration is then as settled as it gets, or never settles.
const CYCLE_MEMORY: usize = 4;

/// Parameters of the trimmed ICP (`[laser.tricp]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TricpParams {
    /// Trim the worst pairs (TrICP). `false` runs plain ICP (ξ = 1, every gated pair), kept for
    /// comparison.
    pub trimmed: bool,
    /// Step by point-to-line least squares (normals from the model's neighbours), which
    /// converges in a few iterations; `false` uses the textbook closed-form point-to-point step,
    /// which crawls along walls. Default true.
    pub point_to_line: bool,
    /// Smallest overlap ratio ξ the search may choose, in (0, 1]. Default 0.4.
    pub xi_min: f64,
    /// Exponent λ of the objective ψ(ξ) = e(ξ) / ξ^(1+λ); larger values favour larger overlaps.
    /// Default 2.0.
    pub lambda: f64,
    /// Iteration cap; an estimate that has not settled by then is returned with
    /// `converged = false`. Default 50.
    pub max_iterations: u32,
    /// Stop when the trimmed MSE changes by less than this fraction between iterations.
    /// Default 1e-4.
    pub relative_change: f64,
    /// Fewest points either profile must have. Default 20.
    pub min_points: usize,
    /// Width of the ξ interval at which the golden-section search stops. Default 1e-3.
    pub golden_tolerance: f64,
    /// Pairs farther apart than this (mm) are never used, whatever ξ says; `inf` switches the
    /// gate off. A gate cuts the tail of rotation failures on real scans. Default 150 mm
    /// (odometry errors of a step are a few centimetres).
    pub max_correspondence_mm: f64,
    /// When measuring the overlap length, consecutive kept points farther apart than this (mm)
    /// are a gap, not profile. Default 30 mm.
    pub overlap_gap_mm: f64,
    /// Radius (mm) of the model neighbourhood that a local normal is fitted to, for the
    /// degeneracy check. Default 40 mm.
    pub normal_radius_mm: f64,
    /// The pose is unobservable along a direction when the smallest eigenvalue of the
    /// point-to-line information matrix is below this fraction of the largest. Default 0.02.
    pub degeneracy_ratio: f64,
}

impl Default for TricpParams {
    fn default() -> Self {
        TricpParams {
            trimmed: true,
            point_to_line: true,
            xi_min: 0.4,
            lambda: 2.0,
            max_iterations: 50,
            relative_change: 1e-4,
            min_points: 20,
            golden_tolerance: 1e-3,
            max_correspondence_mm: 150.0,
            overlap_gap_mm: 30.0,
            normal_radius_mm: 40.0,
            degeneracy_ratio: 0.02,
        }
    }
}

impl TricpParams {
    /// Problems of this table, each as (full key path, reason); empty when usable.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let x = self.xi_min;
        p.check("xi_min", x > 0.0 && x <= 1.0, "must be in (0, 1]");
        p.check("lambda", self.lambda.is_finite() && self.lambda >= 0.0, "must be ≥ 0");
        p.check("max_iterations", self.max_iterations >= 1, "must be ≥ 1");
        let rc = self.relative_change;
        p.check("relative_change", rc.is_finite() && rc >= 0.0, "must be ≥ 0");
        p.check("min_points", self.min_points >= 3, "must be ≥ 3");
        let g = self.golden_tolerance;
        p.check("golden_tolerance", g > 0.0 && g < 1.0, "must be in (0, 1)");
        let gate = self.max_correspondence_mm;
        p.check("max_correspondence_mm", gate > 0.0, "must be > 0 (inf: no gate)");
        let gap = self.overlap_gap_mm;
        p.check("overlap_gap_mm", gap > 0.0 && gap.is_finite(), "must be > 0");
        let r = self.normal_radius_mm;
        p.check("normal_radius_mm", r > 0.0 && r.is_finite(), "must be > 0");
        let d = self.degeneracy_ratio;
        p.check("degeneracy_ratio", (0.0..1.0).contains(&d), "must be in [0, 1)");
        p.into_vec()
    }
}

/// Why the trimmed ICP could not produce an estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TricpError {
    /// A profile has fewer points than `min_points`.
    #[error("too few points: model {model}, data {data}, need {needed} each")]
    TooFewPoints {
        /// Points in the model (previous) profile.
        model: usize,
        /// Points in the data (current) profile.
        data: usize,
        /// The configured minimum.
        needed: usize,
    },
    /// A point or the initial guess holds NaN or infinity.
    #[error("non-finite coordinate in the profiles or the initial guess")]
    NonFinite,
    /// No data point came within the correspondence gate of the model.
    #[error("no correspondences within the gate")]
    NoCorrespondences,
}

/// Whether the kept pairs pin the pose down in every direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Degeneracy {
    /// All three directions are constrained.
    WellConstrained,
    /// The fit cost barely changes along `direction`: a small rigid perturbation `(dz mm,
    /// dy mm, dθ rad)` of the aligned data, in the previous (model) frame, scaled so that the
    /// same perturbation about the data centroid, `(dz, dy, ℓ·dθ)` with ℓ the rms spread of the
    /// points, is a unit vector. A single straight wall gives a translation along the wall.
    Unobservable {
        /// The weakest eigenvector, see above.
        direction: [f64; 3],
    },
}

impl Degeneracy {
    /// Whether some direction is unobservable.
    pub fn is_degenerate(&self) -> bool {
        matches!(self, Degeneracy::Unobservable { .. })
    }
}

/// The result of [`trimmed_icp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpEstimate {
    /// Motion from the previous pose to the current one (a current-frame point `p` lies at
    /// `motion.transform_point(p)` in the previous frame).
    pub motion: Pose2,
    /// Overlap ratio ξ: the fraction of data points kept.
    pub overlap_ratio: f64,
    /// Length along the current profile covered by kept points, mm: the sum of distances
    /// between consecutive kept points in profile order, skipping gaps > `overlap_gap_mm`.
    /// This is Table 1's x.
    pub overlap_length_mm: f64,
    /// Mean squared distance of the kept pairs, mm².
    pub trimmed_mse_mm2: f64,
    /// Correspondence steps run.
    pub iterations: u32,
    /// Whether the estimate settled before `max_iterations`: the trimmed MSE changed by less
    /// than `relative_change`, a step moved no data point by more than 0.01 mm, or the
    /// iterates came back to a pose of the last few within the fit's rms residual (a limit
    /// cycle of the trim; a wider cycle ends the iteration unsettled).
    pub converged: bool,
    /// Number of pairs kept in the last step.
    pub kept_pairs: usize,
    /// Corners of the current profile.
    pub corner_count: usize,
    /// Smallest over largest eigenvalue of the point-to-line information matrix (0..1).
    pub observability: f64,
    /// Unobservable directions, if any.
    pub degeneracy: Degeneracy,
}

/// Align `data` (the current profile) to `model` (the previous one), starting from `guess`
/// (odometry of the move). Returns the motion with its overlap statistics.
pub fn trimmed_icp(
    model: &ModelTree,
    data: &Profile,
    guess: Pose2,
    params: &TricpParams,
) -> Result<IcpEstimate, TricpError> {
    let pts: Vec<[f64; 2]> = data.points.iter().map(|p| [p.z_mm, p.y_mm]).collect();
    let guess_ok = [guess.z_mm, guess.y_mm, guess.theta_rad].iter().all(|v| v.is_finite());
    if !guess_ok || pts.iter().flatten().any(|v| !v.is_finite()) {
        return Err(TricpError::NonFinite);
    }
    let needed = params.min_points.max(3);
    if model.len() < needed || pts.len() < needed {
        return Err(TricpError::TooFewPoints { model: model.len(), data: pts.len(), needed });
    }
    // How far the farthest data point lies from the origin: a rotation moves it the most.
    let reach = pts.iter().map(|p| p[0].hypot(p[1])).fold(1.0, f64::max);
    let mut work = solve::Workspace::new(pts.len());
    let mut motion = guess;
    let mut prev_e = f64::NAN;
    let mut converged = false;
    let mut iterations = 0;
    let mut step = solve::Step::default();
    let gate = params.max_correspondence_mm;
    // How far apart two poses put the data: the farthest point's displacement, bounded.
    let apart = |a: &Pose2, b: &Pose2| {
        (a.z_mm - b.z_mm).hypot(a.y_mm - b.y_mm)
            + reach * wrap_angle(a.theta_rad - b.theta_rad).abs()
    };
    let mut recent: std::collections::VecDeque<(Pose2, f64)> = Default::default();
    while iterations < params.max_iterations.max(1) {
        iterations += 1;
        step = work.correspond(model, &pts, motion, gate, params)?;
        let change = (prev_e - step.mse).abs() / prev_e.max(f64::MIN_POSITIVE);
        if step.mse <= 1e-12 || change < params.relative_change {
            converged = true;
            break;
        }
        prev_e = step.mse;
        let next = work.fit(model, &pts, motion, params.point_to_line).unwrap_or(motion);
        let moved = apart(&next, &motion);
        recent.push_back((motion, objective(&step, pts.len(), params.lambda)));
        if recent.len() > CYCLE_MEMORY {
            recent.pop_front();
        }
        if moved < STEP_TOLERANCE_MM {
            // The pairs would not change: they are the last step's.
            motion = next;
            converged = true;
            break;
        }
        if let Some(start) = recent.iter().position(|(m, _)| apart(m, &next) < STEP_TOLERANCE_MM) {
            // A limit cycle: keep its pose of least trimmed objective, with its pairs. It has
            // settled when its poses lie closer together than the fit's own rms residual (the
            // data cannot tell them apart); a wider cycle is two alignments, no estimate.
            let cycle = recent.range(start..).map(|c| c.0).collect::<Vec<_>>();
            let best = recent.range(start..).min_by(|a, b| a.1.total_cmp(&b.1)).map(|c| c.0);
            motion = best.unwrap_or(motion);
            step = work.correspond(model, &pts, motion, gate, params)?;
            let spread = cycle
                .iter()
                .flat_map(|a| cycle.iter().map(move |b| (a, b)))
                .map(|(a, b)| apart(a, b))
                .fold(0.0, f64::max);
            converged = spread <= step.mse.sqrt();
            break;
        }
        motion = next;
    }
    let kept = work.kept_indices();
    let overlap_length_mm = solve::overlap_length(&pts, &kept, params.overlap_gap_mm);
    let (observability, degeneracy) = degeneracy::assess(model, &work, &pts, motion, params);
    let est = IcpEstimate {
        motion,
        overlap_ratio: step.kept as f64 / pts.len() as f64,
        overlap_length_mm,
        trimmed_mse_mm2: step.mse,
        iterations,
        converged,
        kept_pairs: step.kept,
        corner_count: data.corners.len(),
        observability,
        degeneracy,
    };
    tracing::debug!(?est, "trimmed ICP");
    Ok(est)
}

/// TrICP's objective ψ = e / ξ^(1+λ) of one correspondence step (ξ = kept / data points).
fn objective(step: &solve::Step, points: usize, lambda: f64) -> f64 {
    let xi = step.kept as f64 / points.max(1) as f64;
    step.mse / xi.max(f64::MIN_POSITIVE).powf(1.0 + lambda)
}
