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
    /// The last view that saw it (views are counted from 0 by `FeatureMap::insert`).
    pub last_seen_view: u64,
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
    /// Features forgotten to keep the map within `feature_max` (the least recently seen).
    pub evicted: usize,
}

type Cell = (i64, i64, i64);

/// Landmarks in the map frame. A landmark within `feature_merge_radius_mm` of a feature whose
/// descriptor is closer than `feature_max_descriptor_distance` is merged into it; each feature
/// takes at most one landmark of a view, the closest descriptors paired first. A spatial hash
/// grid with cells of the merge radius keeps an insert linear in the landmarks.
///
/// The map is local: past `feature_max` features, the least recently seen (then the least
/// observed) are forgotten, down to 90 % of the bound so that eviction runs seldom.
#[derive(Debug, Clone)]
pub struct FeatureMap {
    radius_mm: f64,
    max_distance: f64,
    max_features: usize,
    views: u64,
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
            max_features: if params.feature_max > 0 { params.feature_max } else { d.feature_max },
            views: 0,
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
        let this_view = self.views;
        self.views += 1;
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
            self.merge(f, &placed[l].0, &placed[l].1.descriptor, this_view);
            update.merged += 1;
        }
        for ((position, lm), used) in placed.iter().zip(landmark_used) {
            if !used {
                self.add(MapFeature {
                    position_mm: *position,
                    descriptor: lm.descriptor,
                    observations: 1,
                    last_seen_view: this_view,
                });
                update.added += 1;
            }
        }
        if self.features.len() > self.max_features {
            update.evicted = self.evict(self.max_features - self.max_features / 10);
        }
        update
    }

    /// Keep the `keep` most recently seen features (ties: the most observed); rebuild the grid.
    fn evict(&mut self, keep: usize) -> usize {
        let before = self.features.len();
        if keep >= before {
            return 0;
        }
        // Newest first: the features sorted by this key, the first `keep` stay.
        let key = |f: &MapFeature| std::cmp::Reverse((f.last_seen_view, f.observations));
        let mut keys: Vec<_> = self.features.iter().map(key).collect();
        keys.select_nth_unstable(keep);
        let cutoff = keys[keep];
        // Features strictly newer than the cutoff stay; of those equal to it, as many as fit.
        let mut room = keep - keys[..keep].iter().filter(|k| **k < cutoff).count();
        self.features.retain(|f| match key(f).cmp(&cutoff) {
            std::cmp::Ordering::Less => true,
            std::cmp::Ordering::Equal if room > 0 => {
                room -= 1;
                true
            }
            _ => false,
        });
        let cells: Vec<_> = self.features.iter().map(|f| self.cell(&f.position_mm)).collect();
        self.grid.clear();
        for (i, cell) in cells.into_iter().enumerate() {
            if let Some(cell) = cell {
                self.grid.entry(cell).or_default().push(i);
            }
        }
        before - self.features.len()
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

    /// The most features the map keeps (`map.feature_max`).
    pub fn max_features(&self) -> usize {
        self.max_features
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
    fn merge(&mut self, f: usize, position: &Vector3<f64>, descriptor: &Descriptor, view: u64) {
        let Some(feature) = self.features.get_mut(f) else { return };
        let before = feature.position_mm;
        feature.last_seen_view = view;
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
