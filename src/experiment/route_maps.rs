//! The maps of a route, one per method (fusion, TrICP only, SIFT only), as in the paper's
//! Fig. 9, with the simulator's ground truth.

use super::methods::{judged, single, Method, MethodParams};
use super::walk::Reading;
use crate::laser::Profile;
use crate::map::{write_picture, FeatureMap, LaserMap, MapError, MapParams, Panel, PictureStyle};
use crate::vision::StereoView;
use dsloc_hal::Pose2;
use std::path::{Path, PathBuf};

/// One method's trajectory and maps.
#[derive(Debug)]
struct Track {
    method: Method,
    pose: Pose2,
    trajectory: Vec<Pose2>,
    laser: LaserMap,
    features: FeatureMap,
}

impl Track {
    fn new(method: Method, start: Pose2, params: &MapParams) -> Track {
        Track {
            method,
            pose: start,
            trajectory: vec![start],
            laser: LaserMap::new(params),
            features: FeatureMap::new(params),
        }
    }

    /// Move by `motion` (or, without an estimate, by the odometry) and map what was seen.
    fn step(&mut self, motion: Pose2, profile: Option<&Profile>, view: Option<&StereoView>) {
        self.pose = self.pose.compose(&motion);
        self.trajectory.push(self.pose);
        if let Some(p) = profile {
            self.laser.insert(&self.pose, p);
        }
        if let Some(v) = view {
            self.features.insert(&self.pose, v);
        }
    }
}

/// The three methods side by side, and the truth.
#[derive(Debug)]
pub struct RouteMaps {
    tracks: [Track; 3],
    truth: Vec<Pose2>,
}

/// What the fusion made of one step.
#[derive(Debug, Clone, PartialEq)]
pub enum FusedStep {
    Fused(Pose2),
    /// No estimate: why (the robot would not move on it).
    Failed(String),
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

/// The sensors' readings of one move, and what they saw.
#[derive(Debug, Clone, Copy)]
pub struct MoveSeen<'a> {
    /// The move's odometry: the fallback of a method without an estimate.
    pub odometry: Pose2,
    /// The true pose after the move.
    pub truth: Pose2,
    /// Each sensor's estimate and U, where it has one.
    pub laser: Option<Reading>,
    pub vision: Option<Reading>,
    pub profile: Option<&'a Profile>,
    pub view: Option<&'a StereoView>,
}

impl RouteMaps {
    pub fn new(start: Pose2, truth_start: Pose2, params: &MapParams) -> RouteMaps {
        RouteMaps {
            tracks: [
                Track::new(Method::Fusion, start, params),
                Track::new(Method::Tricp, start, params),
                Track::new(Method::Sift, start, params),
            ],
            truth: vec![truth_start],
        }
    }

    /// The first view, from the start pose.
    pub fn start(&mut self, profile: Option<&Profile>, view: Option<&StereoView>) {
        for t in &mut self.tracks {
            t.step(Pose2::default(), profile, view);
            t.trajectory.pop();
        }
    }

    /// Fuse one move's evidence as the daemon does (module `methods`), advance each method
    /// (one without an estimate, or refused, falls back on the odometry), and map what was
    /// seen.
    pub fn step(&mut self, seen: &MoveSeen<'_>, params: &MethodParams) -> FusedStep {
        let fused = judged(seen.laser, seen.vision, seen.odometry, params);
        let odometry = seen.odometry;
        let [f, l, s] = &mut self.tracks;
        let (profile, view) = (seen.profile, seen.view);
        f.step(fused.as_ref().map_or(odometry, |e| e.motion), profile, view);
        l.step(single(seen.laser).used(odometry), profile, view);
        s.step(single(seen.vision).used(odometry), profile, view);
        self.truth.push(seen.truth);
        match fused {
            Ok(e) => FusedStep::Fused(e.motion),
            Err(e) => FusedStep::Failed(e.to_string()),
        }
    }

    /// Each method's final pose against the true one.
    pub fn drift(&self) -> Vec<Drift> {
        let Some(end) = self.truth.last() else { return Vec::new() };
        let start = self.truth.first().copied().unwrap_or_default();
        self.tracks
            .iter()
            .map(|t| {
                // Trajectories start at the origin; the truth at the start pose.
                let e = start.compose(&t.pose).between(end);
                Drift {
                    method: t.method,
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
            .map(|t| Panel {
                title: t.method.title().to_string(),
                laser: &t.laser,
                features: Some(&t.features),
                trajectory: t.trajectory.clone(),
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
        for t in &self.tracks {
            let stem = t.method.title().replace(' ', "_").to_lowercase();
            let height = dsloc_hal::sim::rig::DEFAULT_LASER_HEIGHT_MM;
            let (laser, features) =
                (dir.join(format!("{stem}_laser.ply")), dir.join(format!("{stem}_features.ply")));
            t.laser.write_ply(&laser, height)?;
            t.features.write_ply(&features)?;
            written.extend([laser, features]);
        }
        Ok(written)
    }
}
