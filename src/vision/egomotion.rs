//! Ego-motion from matched landmarks (paper, 4.3): RANSAC over minimal sets of two matches
//! for the planar motion (Tz, Ty, θ), then least squares on the inliers' stereo reprojection
//! error, both ways (previous landmarks into the current pair and current into the previous).
//!
//! Why reprojection and not 3-D distances: stereo depth error grows with the square of the
//! depth (about 16 mm per 0.2 px at 2 m for a 110 mm baseline), while the image positions are
//! good to a fraction of a pixel; weighting every landmark by what its pixels really say is
//! what brings the motion below a millimetre.

use super::track::{move_point, ViewMatch};
use super::{Landmark, RectifiedRig};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::problems::Problems;
use dsloc_hal::Pose2;
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// Ego-motion estimation (`[vision.egomotion]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EgomotionParams {
    /// Most RANSAC hypotheses; fewer when the inlier share allows (see `confidence`).
    pub ransac_iterations: u32,
    /// Stop sampling once an all-inlier sample was drawn with this probability.
    pub confidence: f64,
    /// A match is an inlier when its reprojection error is below this, px.
    pub inlier_threshold_px: f64,
    /// The two landmarks of a sample must lie at least this far apart on the floor plane, mm.
    pub min_sample_spread_mm: f64,
    /// Fewer inliers than this is no estimate.
    pub min_inliers: u32,
    /// Gauss–Newton iterations of the refinement.
    pub refine_iterations: u32,
    /// Huber threshold of the refinement's robust weights, px.
    pub huber_px: f64,
    /// Seed of RANSAC's sampling: the same input gives the same estimate.
    pub seed: u64,
}

impl Default for EgomotionParams {
    fn default() -> Self {
        EgomotionParams {
            ransac_iterations: 500,
            confidence: 0.999,
            inlier_threshold_px: 2.0,
            min_sample_spread_mm: 100.0,
            min_inliers: 3,
            refine_iterations: 10,
            huber_px: 1.0,
            seed: 1,
        }
    }
}

impl EgomotionParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let pos = |v: f64| v.is_finite() && v > 0.0;
        p.check("ransac_iterations", self.ransac_iterations >= 1, "must be >= 1");
        p.check("confidence", self.confidence > 0.0 && self.confidence < 1.0, "must be in (0, 1)");
        p.check("inlier_threshold_px", pos(self.inlier_threshold_px), "must be > 0");
        p.check("min_sample_spread_mm", self.min_sample_spread_mm >= 0.0, "must be >= 0");
        p.check("min_inliers", self.min_inliers >= 2, "must be >= 2 (two matches fix the motion)");
        p.check("huber_px", pos(self.huber_px), "must be > 0");
        p.into_vec()
    }
}

/// The vision path's estimate of the last move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiftEstimate {
    /// The current pose in the previous pose's frame.
    pub motion: Pose2,
    /// Landmarks matched between the two views.
    pub matched: usize,
    /// Matches that agree with `motion`.
    pub inliers: usize,
    /// Root-mean-square reprojection error of the inliers, px.
    pub residual_px: f64,
}

/// Why there is no motion estimate.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EgomotionError {
    /// Fewer than two matches: the motion is not determined.
    #[error("{matched} landmarks matched between the views; two at least are needed")]
    TooFewMatches { matched: usize },
    /// No motion is supported by enough of the matches.
    #[error("{inliers} of {matched} matches agree on a motion; {needed} are needed")]
    TooFewInliers { matched: usize, inliers: usize, needed: u32 },
    /// The agreeing matches bunch together on the floor plane: they fix a position, not the
    /// rotation (repeated texture can do this).
    #[error("the {inliers} agreeing matches lie within {spread_mm:.0} mm of each other")]
    Bunched { inliers: usize, spread_mm: f64 },
}

/// One match as the estimator sees it.
struct Pair {
    prev: Vector3<f64>,
    cur: Vector3<f64>,
    /// Observed `[u_left, v, u_right]` in the previous and the current pair.
    prev_obs: [f64; 3],
    cur_obs: [f64; 3],
}

impl Pair {
    /// Reprojection residuals both ways under `motion`; `None` if a point leaves the view.
    fn residuals(&self, rig: &RectifiedRig, motion: &Pose2) -> Option<[f64; 6]> {
        let c = rig.project(&move_point(motion, &self.prev))?;
        let [z, y] = motion.transform_point([self.cur.x, self.cur.y]);
        let p = rig.project(&Vector3::new(z, y, self.cur.z))?;
        let (o, q) = (self.cur_obs, self.prev_obs);
        Some([c[0] - o[0], c[1] - o[1], c[2] - o[2], p[0] - q[0], p[1] - q[1], p[2] - q[2]])
    }

    /// Mean squared reprojection error of the two ways, px².
    fn error2(&self, rig: &RectifiedRig, motion: &Pose2) -> f64 {
        self.residuals(rig, motion)
            .map_or(f64::INFINITY, |r| r.iter().map(|e| e * e).sum::<f64>() / 2.0)
    }
}

fn observation(l: &Landmark) -> [f64; 3] {
    [l.left_px[0], 0.5 * (l.left_px[1] + l.right_px[1]), l.right_px[0]]
}

/// The motion taking the previous view's landmarks to the current view's, from `matches`.
pub fn estimate_motion(
    previous: &[Landmark],
    current: &[Landmark],
    matches: &[ViewMatch],
    rig: &RectifiedRig,
    params: &EgomotionParams,
) -> Result<SiftEstimate, EgomotionError> {
    let pairs: Vec<Pair> = matches
        .iter()
        .filter_map(|m| {
            let (p, c) = (previous.get(m.previous)?, current.get(m.current)?);
            Some(Pair {
                prev: p.position_mm,
                cur: c.position_mm,
                prev_obs: observation(p),
                cur_obs: observation(c),
            })
        })
        .collect();
    let pairs = distinct(pairs);
    let matched = pairs.len();
    if matched < 2 {
        return Err(EgomotionError::TooFewMatches { matched });
    }
    let thr2 = params.inlier_threshold_px * params.inlier_threshold_px;
    let too_few = |inliers: usize| EgomotionError::TooFewInliers {
        matched,
        inliers,
        needed: params.min_inliers,
    };
    // No two matches far enough apart to fix the rotation: say so, not "no agreement".
    let all: Vec<&Pair> = pairs.iter().collect();
    let spread_mm = spread(&all);
    if spread_mm < params.min_sample_spread_mm {
        return Err(EgomotionError::Bunched { inliers: matched, spread_mm });
    }
    let hypothesis = ransac(&pairs, rig, params).ok_or(too_few(0))?;
    let mut motion = hypothesis;
    // Refine on the inliers, then take the inliers of the refined motion and refine again.
    for _ in 0..2 {
        let inliers: Vec<&Pair> = pairs.iter().filter(|p| p.error2(rig, &motion) <= thr2).collect();
        if inliers.len() < params.min_inliers as usize {
            return Err(too_few(inliers.len()));
        }
        motion = refine(&inliers, rig, motion, params);
    }
    let inliers: Vec<&Pair> = pairs.iter().filter(|p| p.error2(rig, &motion) <= thr2).collect();
    if inliers.len() < params.min_inliers as usize {
        return Err(too_few(inliers.len()));
    }
    let spread_mm = spread(&inliers);
    if spread_mm < params.min_sample_spread_mm {
        return Err(EgomotionError::Bunched { inliers: inliers.len(), spread_mm });
    }
    let sum2: f64 = inliers.iter().map(|p| p.error2(rig, &motion)).sum();
    let residual_px = (sum2 / (3.0 * inliers.len() as f64)).sqrt();
    Ok(SiftEstimate { motion, matched, inliers: inliers.len(), residual_px })
}

/// One match per observation: OpenCV's SIFT reports a keypoint once per dominant orientation,
/// so one scene point can give several landmarks, and several matches that are one.
fn distinct(pairs: Vec<Pair>) -> Vec<Pair> {
    let key = |o: &[f64; 3]| o.map(|x| (x * 100.0).round() as i64);
    let mut seen = std::collections::HashSet::new();
    pairs.into_iter().filter(|p| seen.insert((key(&p.prev_obs), key(&p.cur_obs)))).collect()
}

/// Largest floor-plane distance between two of the pairs' current landmarks, within a factor
/// of two: twice the largest distance from their centroid.
fn spread(pairs: &[&Pair]) -> f64 {
    let n = pairs.len().max(1) as f64;
    let (cz, cy) = pairs.iter().fold((0.0, 0.0), |(z, y), p| (z + p.cur.x / n, y + p.cur.y / n));
    2.0 * pairs.iter().map(|p| (p.cur.x - cz).hypot(p.cur.y - cy)).fold(0.0, f64::max)
}

/// The planar motion `m` with `prev = m ⊕ cur` for two landmarks, on the floor plane.
fn from_two(a: &Pair, b: &Pair, min_spread: f64) -> Option<Pose2> {
    let (pa, pb) = ([a.prev.x, a.prev.y], [b.prev.x, b.prev.y]);
    let (ca, cb) = ([a.cur.x, a.cur.y], [b.cur.x, b.cur.y]);
    let dp = [pb[0] - pa[0], pb[1] - pa[1]];
    let dc = [cb[0] - ca[0], cb[1] - ca[1]];
    if dp[0].hypot(dp[1]) < min_spread || dc[0].hypot(dc[1]) < min_spread {
        return None;
    }
    let theta = (dc[0] * dp[1] - dc[1] * dp[0]).atan2(dc[0] * dp[0] + dc[1] * dp[1]);
    let (s, c) = theta.sin_cos();
    let mid_p = [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0];
    let mid_c = [(ca[0] + cb[0]) / 2.0, (ca[1] + cb[1]) / 2.0];
    Some(Pose2::new(
        mid_p[0] - (c * mid_c[0] - s * mid_c[1]),
        mid_p[1] - (s * mid_c[0] + c * mid_c[1]),
        theta,
    ))
}

/// MSAC: the hypothesis of least truncated reprojection cost.
fn ransac(pairs: &[Pair], rig: &RectifiedRig, params: &EgomotionParams) -> Option<Pose2> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(params.seed);
    let thr2 = params.inlier_threshold_px * params.inlier_threshold_px;
    let n = pairs.len();
    let mut best: Option<(f64, Pose2)> = None;
    let mut needed = u64::from(params.ransac_iterations);
    let mut drawn = 0u64;
    while drawn < needed {
        drawn += 1;
        let i = rng.random_range(0..n);
        let j = (i + rng.random_range(1..n)) % n;
        let (Some(a), Some(b)) = (pairs.get(i), pairs.get(j)) else { continue };
        let Some(m) = from_two(a, b, params.min_sample_spread_mm) else { continue };
        let mut cost = 0.0;
        let mut inliers = 0usize;
        for p in pairs {
            let e2 = p.error2(rig, &m);
            inliers += usize::from(e2 <= thr2);
            cost += e2.min(thr2);
        }
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, m));
            let w = inliers as f64 / n as f64;
            let all_inlier = w * w;
            if all_inlier > 0.0 && all_inlier < 1.0 {
                let k = ((1.0 - params.confidence).ln() / (1.0 - all_inlier).ln()).ceil();
                needed = needed.min(k.max(1.0) as u64).max(drawn);
            } else if all_inlier >= 1.0 {
                needed = drawn;
            }
        }
    }
    best.map(|(_, m)| m)
}

/// The Huber cost of the reprojection residuals; points that leave the view cost nothing
/// (as in the Gauss–Newton steps, which skip them).
fn cost(inliers: &[&Pair], rig: &RectifiedRig, m: &Pose2, huber: f64) -> f64 {
    let rho = |r: f64| if r.abs() <= huber { 0.5 * r * r } else { huber * (r.abs() - 0.5 * huber) };
    inliers.iter().filter_map(|p| p.residuals(rig, m)).flat_map(|r| r.map(rho)).sum()
}

/// Gauss–Newton with Huber weights on the stereo reprojection error of `inliers`.
fn refine(inliers: &[&Pair], rig: &RectifiedRig, start: Pose2, params: &EgomotionParams) -> Pose2 {
    let mut m = start;
    let steps = [1e-3, 1e-3, 1e-6];
    for _ in 0..params.refine_iterations {
        let mut jtj = Matrix3::<f64>::zeros();
        let mut jtr = Vector3::<f64>::zeros();
        for p in inliers {
            let Some(r0) = p.residuals(rig, &m) else { continue };
            let mut jac = [[0.0; 3]; 6];
            let mut ok = true;
            for (k, h) in steps.iter().enumerate() {
                let mut plus = m;
                let mut minus = m;
                match k {
                    0 => (plus.z_mm, minus.z_mm) = (m.z_mm + h, m.z_mm - h),
                    1 => (plus.y_mm, minus.y_mm) = (m.y_mm + h, m.y_mm - h),
                    _ => (plus.theta_rad, minus.theta_rad) = (m.theta_rad + h, m.theta_rad - h),
                }
                let (Some(rp), Some(rm)) = (p.residuals(rig, &plus), p.residuals(rig, &minus))
                else {
                    ok = false;
                    break;
                };
                for (row, (a, b)) in jac.iter_mut().zip(rp.iter().zip(&rm)) {
                    row[k] = (a - b) / (2.0 * h);
                }
            }
            if !ok {
                continue;
            }
            for (row, r) in jac.iter().zip(&r0) {
                let w = if r.abs() <= params.huber_px { 1.0 } else { params.huber_px / r.abs() };
                let j = Vector3::new(row[0], row[1], row[2]);
                jtj += w * j * j.transpose();
                jtr += w * j * *r;
            }
        }
        let Some(inv) = (jtj + Matrix3::identity() * 1e-9).try_inverse() else { break };
        let delta = -(inv * jtr);
        if !delta.iter().all(|d| d.is_finite()) {
            break;
        }
        let next =
            Pose2::new(m.z_mm + delta.x, m.y_mm + delta.y, wrap_angle(m.theta_rad + delta.z));
        // Keep only steps that lower the robust cost: Gauss–Newton can overshoot.
        if cost(inliers, rig, &next, params.huber_px) > cost(inliers, rig, &m, params.huber_px) {
            break;
        }
        m = next;
        if delta.x.abs() < 1e-4 && delta.y.abs() < 1e-4 && delta.z.abs() < 1e-8 {
            break;
        }
    }
    m
}

#[cfg(test)]
mod tests;
