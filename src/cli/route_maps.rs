//! The maps of a simulated route, one per method (fusion, TrICP only, SIFT only), as in the
//! paper's Fig. 9, with the simulator's ground truth.

use crate::daemon::step_evidence;
use crate::fusion::{fuse, FusionParams};
use crate::laser::{LaserEvidence, Profile};
use crate::map::{write_picture, FeatureMap, LaserMap, MapParams, Panel, PictureStyle};
use crate::vision::{StereoView, VisionEvidence};
use anyhow::Context;
use dsloc_hal::Pose2;
use std::path::Path;

/// One method's trajectory and maps.
struct Track {
    title: &'static str,
    pose: Pose2,
    trajectory: Vec<Pose2>,
    laser: LaserMap,
    features: FeatureMap,
}

impl Track {
    fn new(title: &'static str, start: Pose2, params: &MapParams) -> Track {
        Track {
            title,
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
pub(super) struct RouteMaps {
    tracks: [Track; 3],
    truth: Vec<Pose2>,
}

/// What the fusion made of one step, for the table.
pub(super) enum FusedStep {
    Fused(Pose2),
    /// No estimate: why (the robot would not move on it).
    Failed(String),
}

impl RouteMaps {
    pub(super) fn new(start: Pose2, truth_start: Pose2, params: &MapParams) -> RouteMaps {
        RouteMaps {
            tracks: [
                Track::new("fusion", start, params),
                Track::new("TrICP only", start, params),
                Track::new("SIFT only", start, params),
            ],
            truth: vec![truth_start],
        }
    }

    /// The first view, from the start pose.
    pub(super) fn start(&mut self, profile: Option<&Profile>, view: Option<&StereoView>) {
        for t in &mut self.tracks {
            t.step(Pose2::default(), profile, view);
            t.trajectory.pop();
        }
    }

    /// Fuse one move's evidence, advance each method (a method without an estimate falls
    /// back on the odometry), and map what was seen.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step(
        &mut self,
        odometry: Pose2,
        truth: Pose2,
        laser: &LaserEvidence,
        vision: &VisionEvidence,
        profile: Option<&Profile>,
        view: Option<&StereoView>,
        params: &FusionParams,
    ) -> FusedStep {
        // An estimate with U = 1 is no evidence: the method falls back on the odometry.
        let laser_motion =
            laser.estimate.as_ref().ok().filter(|_| laser.uncertainty < 1.0).map(|e| e.motion);
        let vision_motion =
            vision.estimate.as_ref().ok().filter(|_| vision.uncertainty < 1.0).map(|e| e.motion);
        let evidence = step_evidence(laser, vision, odometry, params).evidence;
        let fused = fuse(&evidence, params);
        let [f, l, s] = &mut self.tracks;
        f.step(fused.as_ref().map_or(odometry, |e| e.motion), profile, view);
        l.step(laser_motion.unwrap_or(odometry), profile, view);
        s.step(vision_motion.unwrap_or(odometry), profile, view);
        self.truth.push(truth);
        match fused {
            Ok(e) => FusedStep::Fused(e.motion),
            Err(e) => FusedStep::Failed(e.to_string()),
        }
    }

    /// Each method's final pose against the true one: (name, |ΔZ, ΔY| mm, |Δθ| °).
    pub(super) fn drift(&self) -> Vec<(&'static str, f64, f64)> {
        let Some(end) = self.truth.last() else { return Vec::new() };
        let start = self.truth.first().copied().unwrap_or_default();
        self.tracks
            .iter()
            .map(|t| {
                // Trajectories start at the origin; the truth at the start pose.
                let e = start.compose(&t.pose).between(end);
                (t.title, e.z_mm.hypot(e.y_mm), e.theta_rad.abs().to_degrees())
            })
            .collect()
    }

    /// maps.png, maps.svg and each method's PLY files in `dir`.
    pub(super) fn write(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
        let start = self.truth.first().copied().unwrap_or_default();
        // The truth in the frame of the start pose, like the estimated trajectories.
        let truth: Vec<Pose2> = self.truth.iter().map(|p| start.between(p)).collect();
        let panels: Vec<Panel> = self
            .tracks
            .iter()
            .map(|t| Panel {
                title: t.title.to_string(),
                laser: &t.laser,
                features: Some(&t.features),
                trajectory: t.trajectory.clone(),
            })
            .collect();
        for name in ["maps.png", "maps.svg"] {
            write_picture(&dir.join(name), &panels, Some(&truth), &PictureStyle::default())?;
        }
        for t in &self.tracks {
            let stem = t.title.replace(' ', "_").to_lowercase();
            let height = dsloc_hal::sim::rig::DEFAULT_LASER_HEIGHT_MM;
            t.laser.write_ply(&dir.join(format!("{stem}_laser.ply")), height)?;
            t.features.write_ply(&dir.join(format!("{stem}_features.ply")))?;
        }
        Ok(())
    }
}
