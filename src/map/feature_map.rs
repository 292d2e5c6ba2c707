//! The SIFT feature map: stereo landmarks with descriptors in the map frame, the same landmark
//! seen again merged into one feature.

use super::{cell_index, MapParams};
use crate::vision::{Descriptor, Landmark, StereoView};
use dsloc_hal::Pose2;
use nalgebra::Vector3;
use std::collections::HashMap;

/// One feature of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapFeature {
    /// Mean of the observed positions, map frame, mm `[z forward, y left, up]`.
    pub position_mm: Vector3<f64>,
    /// Mean of the observed descriptors.
    pub descriptor: Descriptor,
    /// How many views saw it (at most one observation per view).
    pub observations: u32,
}

/// What one `FeatureMap::insert` did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FeatureUpdate {
    /// Landmarks merged into existing features.
    pub merged: usize,
    /// Landmarks added as new features.
    pub added: usize,
    /// Landmarks left out (a position or descriptor value that is not finite).
    pub rejected: usize,
}

type Cell = (i64, i64, i64);

/// Landmarks in the map frame. A landmark within `feature_merge_radius_mm` of a feature whose
/// descriptor is closer than `feature_max_descriptor_distance` is merged into it; each feature
/// takes at most one landmark of a view, the closest descriptors paired first. A spatial hash
/// grid with cells of the merge radius keeps an insert linear in the landmarks.
#[derive(Debug, Clone)]
pub struct FeatureMap {
    radius_mm: f64,
    max_distance: f64,
    grid: HashMap<Cell, Vec<usize>>,
    features: Vec<MapFeature>,
}

impl FeatureMap {
    /// An empty map; parameters that are not positive numbers fall back to the defaults
    /// (`MapParams::validate` reports them).
    pub fn new(params: &MapParams) -> Self {
        let d = MapParams::default();
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let r = params.feature_merge_radius_mm;
        let m = params.feature_max_descriptor_distance;
        FeatureMap {
            radius_mm: if ok(r) { r } else { d.feature_merge_radius_mm },
            max_distance: if ok(m) { m } else { d.feature_max_descriptor_distance },
            grid: HashMap::new(),
            features: Vec::new(),
        }
    }

    /// Add the landmarks of `view`, seen from the robot's map pose `pose`.
    pub fn insert(&mut self, pose: &Pose2, view: &StereoView) -> FeatureUpdate {
        let mut update = FeatureUpdate::default();
        if ![pose.z_mm, pose.y_mm, pose.theta_rad].iter().all(|v| v.is_finite()) {
            update.rejected = view.landmarks.len();
            return update;
        }
        let placed: Vec<(Vector3<f64>, &Landmark)> = view
            .landmarks
            .iter()
            .filter(|lm| {
                let ok = lm.position_mm.iter().all(|v| v.is_finite())
                    && lm.descriptor.iter().all(|v| v.is_finite());
                update.rejected += usize::from(!ok);
                ok
            })
            .map(|lm| {
                let p = lm.position_mm;
                let [z, y] = pose.transform_point([p.x, p.y]);
                (Vector3::new(z, y, p.z), lm)
            })
            .collect();

        // Every (descriptor distance, spatial distance, landmark, feature) within the limits.
        let mut pairs = Vec::new();
        for (l, (position, lm)) in placed.iter().enumerate() {
            self.near(position, |f, feature| {
                let spatial = (feature.position_mm - position).norm();
                if spatial > self.radius_mm {
                    return;
                }
                let d = descriptor_distance(&feature.descriptor, &lm.descriptor);
                if d < self.max_distance {
                    pairs.push((d, spatial, l, f));
                }
            });
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut landmark_used = vec![false; placed.len()];
        let mut feature_used = vec![false; self.features.len()];
        for &(_, _, l, f) in &pairs {
            if landmark_used[l] || feature_used[f] {
                continue;
            }
            landmark_used[l] = true;
            feature_used[f] = true;
            self.merge(f, &placed[l].0, &placed[l].1.descriptor);
            update.merged += 1;
        }
        for ((position, lm), used) in placed.iter().zip(landmark_used) {
            if !used {
                self.add(MapFeature {
                    position_mm: *position,
                    descriptor: lm.descriptor,
                    observations: 1,
                });
                update.added += 1;
            }
        }
        update
    }

    /// The features, in the order they were first seen.
    pub fn features(&self) -> impl ExactSizeIterator<Item = &MapFeature> + '_ {
        self.features.iter()
    }

    pub fn len(&self) -> usize {
        self.features.len()
    }

    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        self.grid.clear();
        self.features.clear();
    }

    fn cell(&self, p: &Vector3<f64>) -> Option<Cell> {
        let r = self.radius_mm;
        Some((cell_index(p.x, r)?, cell_index(p.y, r)?, cell_index(p.z, r)?))
    }

    /// Visit the features in the 27 cells around `p`: all those within the merge radius.
    fn near(&self, p: &Vector3<f64>, mut visit: impl FnMut(usize, &MapFeature)) {
        let Some((i, j, k)) = self.cell(p) else { return };
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    let key = (i.saturating_add(di), j.saturating_add(dj), k.saturating_add(dk));
                    for &f in self.grid.get(&key).into_iter().flatten() {
                        if let Some(feature) = self.features.get(f) {
                            visit(f, feature);
                        }
                    }
                }
            }
        }
    }

    fn add(&mut self, feature: MapFeature) {
        if let Some(key) = self.cell(&feature.position_mm) {
            self.grid.entry(key).or_default().push(self.features.len());
            self.features.push(feature);
        }
    }

    /// Fold one observation into feature `f` (running means); move it to its new cell.
    fn merge(&mut self, f: usize, position: &Vector3<f64>, descriptor: &Descriptor) {
        let Some(feature) = self.features.get_mut(f) else { return };
        let before = feature.position_mm;
        feature.observations = feature.observations.saturating_add(1);
        let w = 1.0 / f64::from(feature.observations);
        feature.position_mm += (position - feature.position_mm) * w;
        for (mean, &v) in feature.descriptor.iter_mut().zip(descriptor) {
            *mean += (v - *mean) * w as f32;
        }
        let after = feature.position_mm;
        let (Some(old), Some(new)) = (self.cell(&before), self.cell(&after)) else { return };
        if old != new {
            if let Some(list) = self.grid.get_mut(&old) {
                list.retain(|&g| g != f);
                if list.is_empty() {
                    self.grid.remove(&old);
                }
            }
            self.grid.entry(new).or_default().push(f);
        }
    }
}

impl Default for FeatureMap {
    fn default() -> Self {
        Self::new(&MapParams::default())
    }
}

/// Euclidean distance between two descriptors.
pub fn descriptor_distance(a: &Descriptor, b: &Descriptor) -> f64 {
    a.iter().zip(b).map(|(&x, &y)| f64::from(x - y).powi(2)).sum::<f64>().sqrt()
}
