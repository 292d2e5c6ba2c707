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
        p.check("search_radius_px", r.is_finite() && r > 0.0, "must be > 0");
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
        let (mut max_u, mut max_v) = (1.0f64, 1.0f64);
        for l in &view.landmarks {
            max_u = max_u.max(l.left_px[0]);
            max_v = max_v.max(l.left_px[1]);
        }
        let cols = ((max_u / cell) as usize + 1).min(4096);
        let rows = ((max_v / cell) as usize + 1).min(4096);
        let mut cells = vec![Vec::new(); cols * rows];
        for (j, l) in view.landmarks.iter().enumerate() {
            if let Some(c) =
                cells.get_mut(Self::index(cell, cols, rows, l.left_px[0], l.left_px[1]))
            {
                c.push(j);
            }
        }
        Grid { cell, cols, rows, cells }
    }

    fn index(cell: f64, cols: usize, rows: usize, u: f64, v: f64) -> usize {
        let c = ((u / cell).max(0.0) as usize).min(cols - 1);
        let r = ((v / cell).max(0.0) as usize).min(rows - 1);
        r * cols + c
    }

    /// Every landmark in the cells around `(u, v)`.
    fn near(&self, u: f64, v: f64, mut f: impl FnMut(usize)) {
        if !(u.is_finite() && v.is_finite()) {
            return;
        }
        let c = (u / self.cell).floor() as i64;
        let r = (v / self.cell).floor() as i64;
        for rr in (r - 1)..=(r + 1) {
            for cc in (c - 1)..=(c + 1) {
                if rr < 0 || cc < 0 || rr as usize >= self.rows || cc as usize >= self.cols {
                    continue;
                }
                if let Some(cell) = self.cells.get(rr as usize * self.cols + cc as usize) {
                    cell.iter().copied().for_each(&mut f);
                }
            }
        }
    }
}
