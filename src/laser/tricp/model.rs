//! The model side of the ICP: the previous profile's points in a k-d tree, built once and
//! reused for every iteration (and every later alignment against the same profile).

use kiddo::{ImmutableKdTree, SquaredEuclidean};

use super::{TricpError, TricpParams};
use crate::laser::{Profile, ProfilePoint};

/// Profile neighbours (by index, each side) looked at when fitting a local normal.
const NORMAL_WINDOW: usize = 16;

/// The previous profile's points, their local normals and their k-d tree.
pub struct ModelTree {
    points: Vec<[f64; 2]>,
    normals: Vec<Option<[f64; 2]>>,
    tree: Option<ImmutableKdTree<f64, 2>>,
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
        let tree =
            if points.is_empty() { None } else { ImmutableKdTree::new_from_slice(&points).ok() };
        let mut model = ModelTree { points, normals: Vec::new(), tree };
        model.normals =
            (0..model.points.len()).map(|i| model.fit_normal(i, params.normal_radius_mm)).collect();
        Ok(model)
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

    /// The nearest model point to `q`: (index, squared distance).
    pub(super) fn nearest(&self, q: &[f64; 2]) -> Option<(usize, f64)> {
        let tree = self.tree.as_ref()?;
        let nn = tree.query(q).nearest_one::<SquaredEuclidean<f64>>().execute();
        Some((nn.item as usize, nn.distance))
    }

    /// The unit normal at model point `i`, if one could be fitted.
    pub(super) fn normal(&self, i: usize) -> Option<[f64; 2]> {
        self.normals.get(i).copied().flatten()
    }

    /// Unit normal of the profile at model point `i`, fitted to the profile neighbours within
    /// `radius` mm; `None` when there are too few of them to say.
    fn fit_normal(&self, i: usize, radius: f64) -> Option<[f64; 2]> {
        let c = *self.points.get(i)?;
        let lo = i.saturating_sub(NORMAL_WINDOW);
        let hi = (i + NORMAL_WINDOW + 1).min(self.points.len());
        let r2 = radius * radius;
        let near = self.points[lo..hi].iter().filter(|p| dist2(p, &c) <= r2);
        let (mut n, mut sz, mut sy) = (0.0, 0.0, 0.0);
        for p in near.clone() {
            n += 1.0;
            sz += p[0];
            sy += p[1];
        }
        if n < 3.0 {
            return None;
        }
        let (mz, my) = (sz / n, sy / n);
        let (mut a, mut b, mut d) = (0.0, 0.0, 0.0);
        for p in near {
            let (dz, dy) = (p[0] - mz, p[1] - my);
            a += dz * dz;
            b += dz * dy;
            d += dy * dy;
        }
        // Principal axis of the 2×2 scatter is the tangent; the normal is perpendicular.
        let phi = 0.5 * (2.0 * b).atan2(a - d);
        let (s, co) = phi.sin_cos();
        Some([-s, co])
    }
}

/// Squared distance between two points.
pub(super) fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    let (dz, dy) = (a[0] - b[0], a[1] - b[1]);
    dz * dz + dy * dy
}
