//! Landmarks of the current view matched to the previous view's (paper, 4.3): each previous
//! landmark is moved by the odometry of the last move and projected into the current pair;
//! only current landmarks inside that predicted region are candidates.

use super::matcher::{mutual_matches, MatchRule};
use super::{RectifiedRig, StereoView};
use dsloc_hal::problems::Problems;
use dsloc_hal::Pose2;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// View-to-view matching (`[vision.tracking]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackParams {
    /// Radius of the predicted region around a previous landmark's projection, px, in the
    /// left image and in disparity: covers the odometry's error (1° turns the view by f·π/180,
    /// about 9 px at f = 500).
    pub search_radius_px: f64,
    /// Lowe's ratio test among the candidates of the region.
    pub ratio: f64,
    /// Largest descriptor distance accepted.
    pub max_descriptor_distance: f64,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams { search_radius_px: 60.0, ratio: 0.8, max_descriptor_distance: 300.0 }
    }
}

impl TrackParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let r = self.search_radius_px;
        p.check("search_radius_px", (1.0..=2000.0).contains(&r), "must be in 1..=2000 px");
        p.check("ratio", self.ratio > 0.0 && self.ratio <= 1.0, "must be in (0, 1]");
        let d = self.max_descriptor_distance;
        p.check("max_descriptor_distance", d.is_finite() && d > 0.0, "must be > 0");
        p.into_vec()
    }
}

/// A landmark of the previous view and the same landmark in the current view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewMatch {
    pub previous: usize,
    pub current: usize,
}

/// A robot-frame point of the previous pose, seen from the pose `motion` reached.
pub(crate) fn move_point(motion: &Pose2, p: &Vector3<f64>) -> Vector3<f64> {
    let [z, y] = motion.inverse().transform_point([p.x, p.y]);
    Vector3::new(z, y, p.z)
}

/// Match `current` against `previous`, the robot having moved by about `guess` between them.
pub fn match_views(
    previous: &StereoView,
    current: &StereoView,
    guess: Pose2,
    rig: &RectifiedRig,
    params: &TrackParams,
) -> Vec<ViewMatch> {
    let r = params.search_radius_px;
    let grid = Grid::new(current, r);
    let mut candidates = Vec::new();
    for (i, lm) in previous.landmarks.iter().enumerate() {
        let Some([u, v, ur]) = rig.project(&move_point(&guess, &lm.position_mm)) else {
            continue;
        };
        grid.near(u, v, |j| {
            let Some(c) = current.landmarks.get(j) else { return };
            let [cu, cv] = c.left_px;
            let disparity_change = (u - ur) - (cu - c.right_px[0]);
            if (cu - u).hypot(cv - v) <= r && disparity_change.abs() <= r {
                candidates.push((i, j));
            }
        });
    }
    let prev_desc: Vec<_> = previous.landmarks.iter().map(|l| l.descriptor).collect();
    let cur_desc: Vec<_> = current.landmarks.iter().map(|l| l.descriptor).collect();
    let rule = MatchRule {
        ratio: params.ratio as f32,
        max_distance: params.max_descriptor_distance as f32,
    };
    mutual_matches(&prev_desc, &cur_desc, &candidates, rule)
        .into_iter()
        .map(|(previous, current, _)| ViewMatch { previous, current })
        .collect()
}

/// Current landmarks bucketed by left pixel, cells one search radius wide.
struct Grid {
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<usize>>,
}

impl Grid {
    fn new(view: &StereoView, cell: f64) -> Grid {
        let cell = cell.max(1.0);
        let extent =
            |f: fn(&super::Landmark) -> f64| view.landmarks.iter().map(f).fold(1.0f64, f64::max);
        // At most 4096 cells a side, whatever the landmarks' pixels say.
        let side = |max: f64| ((max / cell).clamp(0.0, 4095.0) as usize) + 1;
        let (cols, rows) = (side(extent(|l| l.left_px[0])), side(extent(|l| l.left_px[1])));
        let mut grid = Grid { cell, cols, rows, cells: vec![Vec::new(); cols * rows] };
        for (j, l) in view.landmarks.iter().enumerate() {
            let (c, r) = (grid.col(l.left_px[0]), grid.row(l.left_px[1]));
            if let Some(bucket) = grid.cells.get_mut(r * cols + c) {
                bucket.push(j);
            }
        }
        grid
    }

    /// The column of `u`, clamped to the grid (as every landmark was when filed).
    fn col(&self, u: f64) -> usize {
        ((u / self.cell).max(0.0) as usize).min(self.cols - 1)
    }

    fn row(&self, v: f64) -> usize {
        ((v / self.cell).max(0.0) as usize).min(self.rows - 1)
    }

    /// Every landmark in the cells around `(u, v)`.
    fn near(&self, u: f64, v: f64, mut f: impl FnMut(usize)) {
        if !(u.is_finite() && v.is_finite()) {
            return;
        }
        let (c, r) = (self.col(u), self.row(v));
        for rr in r.saturating_sub(1)..=(r + 1).min(self.rows - 1) {
            for cc in c.saturating_sub(1)..=(c + 1).min(self.cols - 1) {
                if let Some(cell) = self.cells.get(rr * self.cols + cc) {
                    cell.iter().copied().for_each(&mut f);
                }
            }
        }
    }
}
