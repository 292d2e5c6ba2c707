//! The maps of a route, one per method (fusion, TrICP only, SIFT only), as in the paper's
//! Fig. 9, with the simulator's ground truth.

use super::methods::Method;
use crate::localize::Localizer;
use crate::map::{write_picture, MapError, Panel, PictureStyle};
use dsloc_hal::Pose2;
use std::path::{Path, PathBuf};

/// The methods' localizers after a route, side by side, and the truth.
#[derive(Debug)]
pub struct RouteMaps {
    tracks: Vec<(Method, Localizer)>,
    truth: Vec<Pose2>,
}

/// One method's final pose against the true one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    pub method: Method,
    /// |ΔZ, ΔY|, mm.
    pub position_mm: f64,
    /// |Δθ|, degrees.
    pub heading_deg: f64,
}

impl RouteMaps {
    /// Each method's localizer at the end of the route, and the true poses along it (the
    /// start first; the localizers' map frame is the start pose).
    pub fn new(tracks: Vec<(Method, Localizer)>, truth: Vec<Pose2>) -> RouteMaps {
        RouteMaps { tracks, truth }
    }

    /// Each method's final pose against the true one.
    pub fn drift(&self) -> Vec<Drift> {
        let Some(end) = self.truth.last() else { return Vec::new() };
        let start = self.truth.first().copied().unwrap_or_default();
        self.tracks
            .iter()
            .map(|(method, l)| {
                // Trajectories start at the origin; the truth at the start pose.
                let e = start.compose(&l.dead_reckoning()).between(end);
                Drift {
                    method: *method,
                    position_mm: e.z_mm.hypot(e.y_mm),
                    heading_deg: e.theta_rad.abs().to_degrees(),
                }
            })
            .collect()
    }

    /// The three maps side by side with the truth, PNG or SVG by `path`'s extension.
    pub fn picture(&self, path: &Path) -> Result<(), MapError> {
        let start = self.truth.first().copied().unwrap_or_default();
        // The truth in the frame of the start pose, like the estimated trajectories.
        let truth: Vec<Pose2> = self.truth.iter().map(|p| start.between(p)).collect();
        let panels: Vec<Panel> = self
            .tracks
            .iter()
            .map(|(method, l)| Panel {
                title: method.title().to_string(),
                laser: l.laser_map(),
                features: Some(l.feature_map()),
                trajectory: trajectory(l),
            })
            .collect();
        write_picture(path, &panels, Some(&truth), &PictureStyle::default())
    }

    /// maps.png, maps.svg and each method's PLY files in `dir` (created when missing).
    /// Returns the files written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, MapError> {
        std::fs::create_dir_all(dir).map_err(|e| MapError::Io { path: dir.into(), source: e })?;
        let mut written = Vec::new();
        for name in ["maps.png", "maps.svg"] {
            self.picture(&dir.join(name))?;
            written.push(dir.join(name));
        }
        for (method, l) in &self.tracks {
            let stem = method.title().replace(' ', "_").to_lowercase();
            let height = dsloc_hal::sim::rig::DEFAULT_LASER_HEIGHT_MM;
            let (laser, features) =
                (dir.join(format!("{stem}_laser.ply")), dir.join(format!("{stem}_features.ply")));
            l.laser_map().write_ply(&laser, height)?;
            l.feature_map().write_ply(&features)?;
            written.extend([laser, features]);
        }
        Ok(written)
    }
}

/// The localizer's poses, ending where it believes the base stands.
fn trajectory(l: &Localizer) -> Vec<Pose2> {
    let mut poses = l.trajectory().to_vec();
    let end = l.dead_reckoning();
    if poses.last() != Some(&end) {
        poses.push(end);
    }
    poses
}
