//! The laser map: profile points placed in the map frame, kept one per grid cell.

use super::{cell_index, MapParams};
use crate::laser::Profile;
use dsloc_hal::Pose2;
use std::collections::HashMap;

/// One cell's representative: the mean of the points that fell in the cell, map frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserPoint {
    pub z_mm: f64,
    pub y_mm: f64,
    /// How many profile points the cell received.
    pub count: u64,
}

/// Profile points in the map frame, downsampled on a square grid: memory grows with the area
/// seen, not with the number of profiles inserted. Points come back in the order their cells
/// were first hit, so the same inputs give the same output.
#[derive(Debug, Clone)]
pub struct LaserMap {
    cell_mm: f64,
    cells: HashMap<(i64, i64), usize>,
    points: Vec<LaserPoint>,
}

impl LaserMap {
    /// An empty map with grid cells of `params.laser_cell_mm` (1 mm if that is not a positive
    /// number: `MapParams::validate` reports it).
    pub fn new(params: &MapParams) -> Self {
        Self::with_cell(params.laser_cell_mm)
    }

    /// An empty map with grid cells of `cell_mm`.
    pub fn with_cell(cell_mm: f64) -> Self {
        let cell_mm = if cell_mm.is_finite() && cell_mm > 0.0 { cell_mm } else { 1.0 };
        LaserMap { cell_mm, cells: HashMap::new(), points: Vec::new() }
    }

    /// Side of the grid cells, mm.
    pub fn cell_mm(&self) -> f64 {
        self.cell_mm
    }

    /// Place `profile` (robot frame at capture) in the map by the robot's map pose `pose`.
    /// Points that are not finite, and every point of a pose that is not, are left out.
    pub fn insert(&mut self, pose: &Pose2, profile: &Profile) {
        let pose_ok = [pose.z_mm, pose.y_mm, pose.theta_rad].iter().all(|v| v.is_finite());
        if !pose_ok {
            return;
        }
        for p in &profile.points {
            self.insert_map_point(pose.transform_point([p.z_mm, p.y_mm]));
        }
    }

    /// Add one point already in the map frame `[z, y]`, mm.
    pub fn insert_map_point(&mut self, [z, y]: [f64; 2]) {
        let (Some(i), Some(j)) = (cell_index(z, self.cell_mm), cell_index(y, self.cell_mm)) else {
            return;
        };
        match self.cells.get(&(i, j)).and_then(|&k| self.points.get_mut(k)) {
            Some(cell) => {
                // Running mean; the mean of points inside a cell stays inside it.
                cell.count = cell.count.saturating_add(1);
                let w = 1.0 / cell.count as f64;
                cell.z_mm += (z - cell.z_mm) * w;
                cell.y_mm += (y - cell.y_mm) * w;
            }
            None => {
                self.cells.insert((i, j), self.points.len());
                self.points.push(LaserPoint { z_mm: z, y_mm: y, count: 1 });
            }
        }
    }

    /// The cells' representatives, in the order the cells were first hit.
    pub fn points(&self) -> impl ExactSizeIterator<Item = &LaserPoint> + '_ {
        self.points.iter()
    }

    /// Number of occupied cells.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        self.cells.clear();
        self.points.clear();
    }
}

impl Default for LaserMap {
    fn default() -> Self {
        Self::new(&MapParams::default())
    }
}
