//! Local map alignment (paper, Step 5 and Fig. 9): the laser map (profile points placed in the
//! `map` frame by the fused pose) and the SIFT feature map (landmarks with descriptors), both
//! bounded in memory however long the run, exported as PLY and drawn as pictures.
//!
//! Map frame: Z forward from the start pose, Y left, "up" vertical; millimetres. In the PLY
//! files and pictures x = map Z, y = map Y, z = up.

mod feature_map;
mod frame;
mod laser_map;
mod picture;
mod ply;

pub use feature_map::{descriptor_distance, FeatureMap, FeatureUpdate, MapFeature};
pub use laser_map::{LaserMap, LaserPoint};
pub(crate) use picture::font_available;
pub use picture::{write_picture, Panel, PictureStyle};

use dsloc_hal::problems::Problems;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Parameters of the maps (`[map]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapParams {
    /// Side of the laser map's grid cells, mm: one point (the mean) is kept per cell.
    pub laser_cell_mm: f64,
    /// A landmark this close to a map feature (3-D distance, mm) may be merged into it.
    pub feature_merge_radius_mm: f64,
    /// ... and only if their descriptors are this close (L2 over the 128 SIFT values).
    pub feature_max_descriptor_distance: f64,
    /// The most features the SIFT map keeps; past it the least recently seen are forgotten.
    pub feature_max: usize,
}

impl Default for MapParams {
    fn default() -> Self {
        MapParams {
            laser_cell_mm: 20.0,
            feature_merge_radius_mm: 50.0,
            feature_max_descriptor_distance: 250.0,
            feature_max: 20_000,
        }
    }
}

impl MapParams {
    /// Every problem, keys under `key_prefix` (e.g. `"map"`).
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let c = self.laser_cell_mm;
        p.check(
            "laser_cell_mm",
            c.is_finite() && (1.0..=1000.0).contains(&c),
            "must be in 1..=1000",
        );
        let r = self.feature_merge_radius_mm;
        let ok = r.is_finite() && r > 0.0 && r <= 1000.0;
        p.check("feature_merge_radius_mm", ok, "must be in (0, 1000]");
        let d = self.feature_max_descriptor_distance;
        p.check("feature_max_descriptor_distance", d.is_finite() && d > 0.0, "must be > 0");
        let n = self.feature_max;
        p.check("feature_max", (100..=10_000_000).contains(&n), "must be in 100..=10000000");
        p.into_vec()
    }
}

/// Why a map could not be exported or drawn; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    #[error("cannot write {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot draw {}: {reason}", path.display())]
    Picture { path: PathBuf, reason: String },
}

impl MapError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        MapError::Io { path: path.to_path_buf(), source }
    }

    pub(crate) fn picture(path: &Path, reason: impl std::fmt::Display) -> Self {
        MapError::Picture { path: path.to_path_buf(), reason: reason.to_string() }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            MapError::Io { path, .. } | MapError::Picture { path, .. } => path,
        }
    }
}

/// Grid cell of a coordinate: `None` for a value that is not finite.
pub(crate) fn cell_index(v: f64, cell: f64) -> Option<i64> {
    // `as` saturates far out; such points share the edge cells rather than wrapping round.
    v.is_finite().then(|| (v / cell).floor() as i64)
}

#[cfg(test)]
mod tests;
