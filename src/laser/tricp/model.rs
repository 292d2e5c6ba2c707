//! The model side of the ICP: the previous profile's points in a k-d tree, built once and
//! reused for every iteration (and every later alignment against the same profile).

use super::plane_tree::PlaneTree;
use super::{TricpError, TricpParams};
use crate::laser::{Profile, ProfilePoint};

/// Profile neighbours (by index, each side) looked at when fitting a local normal.
const NORMAL_WINDOW: usize = 16;

/// Profile neighbours (by index, each side) averaged for the position of the local line.
const OFFSET_WINDOW: usize = 3;

/// The previous profile's points, their local normals and their k-d tree.
pub struct ModelTree {
    points: Vec<[f64; 2]>,
    lines: Vec<Option<Line>>,
    tree: Option<PlaneTree>,
}

impl std::fmt::Debug for ModelTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelTree").field("points", &self.points.len()).finish_non_exhaustive()
    }
}

impl ModelTree {
    /// Build the tree over `points` (in profile order, so that neighbours by index are
    /// neighbours along the profile) and fit their normals within `params.normal_radius_mm`.
    /// Fails on NaN or infinite coordinates.
    pub fn new(points: &[ProfilePoint], params: &TricpParams) -> Result<Self, TricpError> {
        let points: Vec<[f64; 2]> = points.iter().map(|p| [p.z_mm, p.y_mm]).collect();
        if points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(TricpError::NonFinite);
        }
        // An empty tree is left out: too few points is reported by the alignment itself.
        let tree = if points.is_empty() { None } else { Some(PlaneTree::new(&points)) };
        let r = params.normal_radius_mm;
        let gap2 = params.overlap_gap_mm * params.overlap_gap_mm;
        let near = |i: usize, j: Option<usize>| {
            j.and_then(|j| points.get(j)).is_some_and(|q| dist2(&points[i], q) <= gap2)
        };
        let lines = (0..points.len())
            .map(|i| {
                let interior = near(i, i.checked_sub(1)) && near(i, Some(i + 1));
                fit_line(&points, i, r).map(|l| Line { interior, ..l })
            })
            .collect();
        Ok(ModelTree { points, lines, tree })
    }

    /// [`ModelTree::new`] over a profile's points.
    pub fn from_profile(profile: &Profile, params: &TricpParams) -> Result<Self, TricpError> {
        Self::new(&profile.points, params)
    }

    /// Number of model points.
    pub fn len(&self) -> usize {
        if self.tree.is_some() {
            self.points.len()
        } else {
            0
        }
    }

    /// Whether the model has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The model points `[z, y]`, mm, in profile order.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The model point nearest to `q` within squared distance `max_d2` (inclusive): (index,
    /// squared distance). `hints`, model indices likely to be near, speed the search up; see
    /// [`PlaneTree::nearest`].
    #[inline]
    pub(super) fn nearest(&self, q: &[f64; 2], max_d2: f64, hints: &[u32]) -> Option<(usize, f64)> {
        let (item, d2) = self.tree.as_ref()?.nearest(q, max_d2, hints)?;
        Some((item as usize, d2))
    }

    /// The unit normal at model point `i`, if one could be fitted.
    pub(super) fn normal(&self, i: usize) -> Option<[f64; 2]> {
        self.lines.get(i).copied().flatten().map(|l| l.normal)
    }

    /// The local line at model point `i`, if one could be fitted.
    #[inline]
    pub(super) fn line(&self, i: usize) -> Option<Line> {
        self.lines.get(i).copied().flatten()
    }
}

/// A line fitted to a model point's profile neighbours: the points `p` with
/// `normal · p = offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Line {
    /// Unit normal.
    pub normal: [f64; 2],
    /// Signed distance of the line from the origin along `normal`, mm.
    pub offset: f64,
    /// Whether the profile goes on past the point on both sides (no end, no gap): beyond an
    /// end the wall may not go on, so a residual to the line would be a guess.
    pub interior: bool,
}

/// The line through the neighbours of `points[i]` (within `NORMAL_WINDOW` indices and `radius`
/// mm): through their centroid, along the principal axis of their scatter (closed-form 2×2
/// eigenvector); `None` when fewer than three neighbours or no principal axis.
fn fit_line(points: &[[f64; 2]], i: usize, radius: f64) -> Option<Line> {
    let c = *points.get(i)?;
    let lo = i.saturating_sub(NORMAL_WINDOW);
    let hi = (i + NORMAL_WINDOW + 1).min(points.len());
    let r2 = radius * radius;
    // Moments about `c`, one pass.
    let (mut n, mut sz, mut sy, mut szz, mut szy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for p in &points[lo..hi] {
        let (dz, dy) = (p[0] - c[0], p[1] - c[1]);
        if dz * dz + dy * dy <= r2 {
            n += 1.0;
            sz += dz;
            sy += dy;
            szz += dz * dz;
            szy += dz * dy;
            syy += dy * dy;
        }
    }
    if n < 3.0 {
        return None;
    }
    let (mz, my) = (sz / n, sy / n);
    let (a, b, d) = (szz - sz * mz, szy - sz * my, syy - sy * my);
    // The smaller eigenvalue's eigenvector of [[a, b], [b, d]] is the normal.
    let lmin = 0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (u, v) = ([b, lmin - a], [lmin - d, b]);
    let nu = u[0] * u[0] + u[1] * u[1];
    let nv = v[0] * v[0] + v[1] * v[1];
    let (w, nw) = if nu >= nv { (u, nu) } else { (v, nv) };
    if !(nw > 0.0 && nw.is_finite()) {
        return None;
    }
    let s = nw.sqrt().recip();
    let normal = [w[0] * s, w[1] * s];
    // The line's position from the nearest few neighbours only: the whole neighbourhood's
    // centroid sits off the walls near a corner.
    let (lo, hi) = (i.saturating_sub(OFFSET_WINDOW), (i + OFFSET_WINDOW + 1).min(points.len()));
    let (mut k, mut sum) = (0.0, 0.0);
    for p in &points[lo..hi] {
        let (dz, dy) = (p[0] - c[0], p[1] - c[1]);
        if dz * dz + dy * dy <= r2 {
            k += 1.0;
            sum += normal[0] * dz + normal[1] * dy;
        }
    }
    let offset = normal[0] * c[0] + normal[1] * c[1] + sum / k;
    Some(Line { normal, offset, interior: true })
}

/// Squared distance between two points.
pub(super) fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    let (dz, dy) = (a[0] - b[0], a[1] - b[1]);
    dz * dz + dy * dy
}
