//! One localization step, as the paper runs it: the laser path (TrICP) and the vision path
//! (stereo SIFT) on the frames, in parallel, fused with Dempster–Shafer evidence; the maps
//! grow with each trusted step. Pure over the frames and the odometry: the daemon feeds it from
//! the devices, `dsloc replay` from a recording, with the same result.

use crate::config::Config;
use crate::fusion::{
    arbitrate, fuse, gate, Evidence, FusedEstimate, FusionError, FusionParams, Gated, MoveKind,
    Source,
};
use crate::laser::tricp::ModelTree;
use crate::laser::{laser_step, LaserEvidence, LaserFailure, LaserParams, Profile};
use crate::map::{FeatureMap, LaserMap};
use crate::safety::{trusted, Refusal, SafetyParams};
use crate::vision::{
    vision_step, CalibrationError, Rectifier, StereoView, VisionEvidence, VisionFailure,
    VisionParams,
};
use dsloc_hal::{LaserCameraCalibration, LaserFrame, Odometry, Pose2, StereoFrame};
use nalgebra::Matrix3;
use std::time::{Duration, Instant};

/// The frames of one step; a camera that failed gives why (its sensor has U = 1).
#[derive(Debug, Clone)]
pub struct Frames {
    pub laser: Result<LaserFrame, String>,
    pub stereo: Result<StereoFrame, String>,
}

/// What one step gave.
#[derive(Debug)]
pub struct Localized {
    pub laser: LaserEvidence,
    pub vision: VisionEvidence,
    /// Estimates left out because the odometry makes them implausible (false matches).
    pub laser_gated: Option<Gated>,
    pub vision_gated: Option<Gated>,
    /// The fusion of the evidence (with the odometry, when `[fusion.odometry]` is on).
    pub fused: Result<FusedEstimate, FusionError>,
    /// `Ok` when the pose moved on by the fused estimate; why not otherwise (the robot must
    /// not move, and the next step re-localizes from the same place).
    pub accepted: Result<(), Refusal>,
    /// The odometry the sensors started from: the motion since the last accepted step.
    pub guess: Pose2,
    /// The profile of this step (robot frame), when the laser gave one.
    pub profile: Option<Profile>,
    pub laser_time: Duration,
    pub vision_time: Duration,
    pub fusion_time: Duration,
}

/// The localizer's state between steps: the previous views, the pose and the maps.
pub struct Localizer {
    laser_calib: LaserCameraCalibration,
    laser_params: LaserParams,
    rectifier: Rectifier,
    vision_params: VisionParams,
    fusion_params: FusionParams,
    safety: SafetyParams,
    model: Option<(Profile, ModelTree)>,
    view: Option<StereoView>,
    /// Odometry since the last accepted step.
    since_accepted: Pose2,
    started: bool,
    pose: Pose2,
    covariance: Matrix3<f64>,
    trajectory: Vec<Pose2>,
    laser_map: LaserMap,
    feature_map: FeatureMap,
}

impl std::fmt::Debug for Localizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Localizer")
            .field("pose", &self.pose)
            .field("started", &self.started)
            .finish()
    }
}

impl Localizer {
    /// A localizer at the origin of the map frame (the start pose).
    pub fn new(config: &Config) -> Result<Localizer, CalibrationError> {
        Ok(Localizer {
            laser_calib: config.calibration.laser,
            laser_params: config.laser.clone(),
            rectifier: Rectifier::new(&config.calibration.stereo, &config.vision.rectify)?,
            vision_params: config.vision.clone(),
            fusion_params: config.fusion.clone(),
            safety: config.safety.clone(),
            model: None,
            view: None,
            since_accepted: Pose2::default(),
            started: false,
            pose: Pose2::default(),
            covariance: Matrix3::zeros(),
            trajectory: vec![Pose2::default()],
            laser_map: LaserMap::new(&config.map),
            feature_map: FeatureMap::new(&config.map),
        })
    }

    /// The base moved: `odometry` is what its encoders measured.
    pub fn moved(&mut self, odometry: &Odometry) {
        let step = Pose2::new(odometry.dz_mm, odometry.dy_mm, odometry.dtheta_rad);
        self.since_accepted = self.since_accepted.compose(&step);
    }

    /// Localize on `frames`: the move since the last accepted step, fused; accepted (the pose
    /// and the maps move on) when the fusion is sure enough. The first step only takes the
    /// views (accepted when either sensor saw something).
    pub fn localize(&mut self, frames: &Frames) -> Localized {
        let guess = self.since_accepted;
        let (laser_out, vision_out) = std::thread::scope(|s| {
            let laser = s.spawn(|| self.laser_path(&frames.laser, guess));
            let vision = self.vision_path(&frames.stereo, guess);
            (laser.join(), vision)
        });
        let Ok((profile, laser, laser_time)) = laser_out else {
            // The laser thread panicked: nothing from it, the step fails safe.
            let no = self.laser_params.uncertainty.no_evidence;
            let laser = LaserEvidence {
                estimate: Err(LaserFailure::NoFrame("the laser path's thread panicked".into())),
                uncertainty: no,
            };
            return self.finish(guess, None, laser, vision_out, Duration::ZERO);
        };
        self.finish(guess, profile, laser, vision_out, laser_time)
    }

    fn finish(
        &mut self,
        guess: Pose2,
        profile: Option<Profile>,
        laser: LaserEvidence,
        (view, vision, vision_time): (Option<StereoView>, VisionEvidence, Duration),
        laser_time: Duration,
    ) -> Localized {
        let t0 = Instant::now();
        let (evidence, fused) = if self.started {
            let evidence = step_evidence(&laser, &vision, guess, &self.fusion_params);
            let fused = fuse(&evidence.evidence, MoveKind::of(&guess), &self.fusion_params);
            (evidence, fused)
        } else {
            // The first view (or the first after a re-anchoring): nothing to fuse yet.
            (StepEvidence::default(), Err(FusionError::NoEvidence))
        };
        let fusion_time = t0.elapsed();
        let accepted = if self.started {
            trusted(&fused, &self.safety).map(|f| (f.motion, f.covariance))
        } else if profile.is_some() || view.is_some() {
            Ok((Pose2::default(), Matrix3::zeros()))
        } else {
            Err(Refusal::NoLocalization(FusionError::NoEvidence))
        };
        let accepted = accepted.map(|(motion, covariance)| {
            self.accept(motion, &covariance, profile.as_ref(), view);
        });
        Localized {
            laser,
            vision,
            laser_gated: evidence.laser_gated,
            vision_gated: evidence.vision_gated,
            fused,
            accepted,
            guess,
            profile,
            laser_time,
            vision_time,
            fusion_time,
        }
    }

    fn laser_path(
        &self,
        frame: &Result<LaserFrame, String>,
        guess: Pose2,
    ) -> (Option<Profile>, LaserEvidence, Duration) {
        let t0 = Instant::now();
        let frame = match frame {
            Ok(f) => f,
            Err(why) => {
                let evidence = LaserEvidence {
                    estimate: Err(LaserFailure::NoFrame(why.clone())),
                    uncertainty: self.laser_params.uncertainty.no_evidence,
                };
                return (None, evidence, t0.elapsed());
            }
        };
        let model = self.model.as_ref().map(|(_, tree)| tree);
        let (profile, evidence) =
            laser_step(model, frame, &self.laser_calib, guess, &self.laser_params);
        (profile, evidence, t0.elapsed())
    }

    fn vision_path(
        &self,
        frame: &Result<StereoFrame, String>,
        guess: Pose2,
    ) -> (Option<StereoView>, VisionEvidence, Duration) {
        let t0 = Instant::now();
        let frame = match frame {
            Ok(f) => f,
            Err(why) => {
                let evidence = VisionEvidence {
                    estimate: Err(VisionFailure::NoFrame(why.clone())),
                    uncertainty: self.vision_params.uncertainty.no_evidence,
                    motion_time: Duration::ZERO,
                };
                return (None, evidence, t0.elapsed());
            }
        };
        let (view, evidence) =
            vision_step(self.view.as_ref(), frame, &self.rectifier, guess, &self.vision_params);
        (view, evidence, t0.elapsed())
    }

    /// Move on by `motion`: the new views become the models (a sensor without one rejoins a
    /// step later), the maps take what was seen.
    fn accept(
        &mut self,
        motion: Pose2,
        step_covariance: &Matrix3<f64>,
        profile: Option<&Profile>,
        view: Option<StereoView>,
    ) {
        self.covariance = propagate(&self.pose, &motion, &self.covariance, step_covariance);
        self.pose = self.pose.compose(&motion);
        if self.started {
            self.trajectory.push(self.pose);
        }
        self.started = true;
        self.since_accepted = Pose2::default();
        if let Some(p) = profile {
            self.laser_map.insert(&self.pose, p);
        }
        if let Some(v) = &view {
            self.feature_map.insert(&self.pose, v);
        }
        self.model = profile.and_then(|p| {
            ModelTree::from_profile(p, &self.laser_params.tricp).ok().map(|t| (p.clone(), t))
        });
        self.view = view;
    }

    /// Start over from where dead reckoning puts the base: the previous views are dropped,
    /// the next step's views become the models, and the odometry since the last accepted step
    /// is added to the pose, with the odometry's error model (`[fusion.odometry.model]`) added
    /// to its covariance. For an operator's new goal after a lost localization.
    pub fn reanchor(&mut self) {
        let m = &self.fusion_params.odometry.model;
        let step = Matrix3::from_diagonal(&nalgebra::Vector3::new(
            m.tz_mm.sigma.powi(2),
            m.ty_mm.sigma.powi(2),
            m.theta_deg.sigma.to_radians().powi(2),
        ));
        let moved = self.since_accepted;
        self.covariance = propagate(&self.pose, &moved, &self.covariance, &step);
        self.pose = self.pose.compose(&moved);
        self.trajectory.push(self.pose);
        self.since_accepted = Pose2::default();
        self.model = None;
        self.view = None;
        self.started = false;
    }

    /// Whether the previous views are set: false before the first accepted step and after a
    /// re-anchoring, when a step only takes the views and estimates no move.
    pub fn started(&self) -> bool {
        self.started
    }

    /// The pose in the map frame (mm, rad) and its covariance (mm², rad²).
    pub fn pose(&self) -> (Pose2, Matrix3<f64>) {
        (self.pose, self.covariance)
    }

    /// Where the base is believed to stand now: the pose and the odometry since.
    pub fn dead_reckoning(&self) -> Pose2 {
        self.pose.compose(&self.since_accepted)
    }

    /// The accepted poses, from the origin.
    pub fn trajectory(&self) -> &[Pose2] {
        &self.trajectory
    }

    pub fn laser_map(&self) -> &LaserMap {
        &self.laser_map
    }

    pub fn feature_map(&self) -> &FeatureMap {
        &self.feature_map
    }
}

/// The evidence of one step for the fusion, and the estimates the gate left out.
#[derive(Debug, Clone, Default)]
pub struct StepEvidence {
    pub evidence: Vec<Evidence>,
    pub laser_gated: Option<Gated>,
    pub vision_gated: Option<Gated>,
}

/// Each sensor's estimate with U < 1 that passes the gate around the odometry and, when the
/// two disagree, the odometry's arbitration; and the odometry itself when it takes part.
pub fn step_evidence(
    laser: &LaserEvidence,
    vision: &VisionEvidence,
    odometry: Pose2,
    params: &FusionParams,
) -> StepEvidence {
    let laser_motion = laser.estimate.as_ref().ok().map(|e| (e.motion, laser.uncertainty));
    let vision_motion = vision.estimate.as_ref().ok().map(|e| (e.motion, vision.uncertainty));
    gated_evidence(laser_motion, vision_motion, odometry, params)
}

/// [`step_evidence`] from each sensor's estimate and U, where it has an estimate.
pub fn gated_evidence(
    laser_motion: Option<(Pose2, f64)>,
    vision_motion: Option<(Pose2, f64)>,
    odometry: Pose2,
    params: &FusionParams,
) -> StepEvidence {
    let mut out = StepEvidence::default();
    for (source, motion) in [(Source::Laser, laser_motion), (Source::Vision, vision_motion)] {
        let Some((motion, uncertainty)) = motion.filter(|(_, u)| *u < 1.0) else { continue };
        match gate(&motion, &odometry, params) {
            Ok(()) => out.evidence.push(Evidence { source, motion, uncertainty }),
            Err(g) if source == Source::Laser => out.laser_gated = Some(g),
            Err(g) => out.vision_gated = Some(g),
        }
    }
    let outvoted = match out.evidence.as_slice() {
        [l, v] => arbitrate(l, v, &odometry, params),
        _ => None,
    };
    if let Some((source, why)) = outvoted {
        out.evidence.retain(|e| e.source != source);
        match source {
            Source::Laser => out.laser_gated = Some(why),
            _ => out.vision_gated = Some(why),
        }
    }
    if params.odometry.enabled {
        let u = params.odometry.uncertainty;
        out.evidence.push(Evidence { source: Source::Odometry, motion: odometry, uncertainty: u });
    }
    out
}

/// First-order covariance of `pose ⊕ motion` (Z, Y mm; θ rad).
fn propagate(
    pose: &Pose2,
    motion: &Pose2,
    pose_cov: &Matrix3<f64>,
    motion_cov: &Matrix3<f64>,
) -> Matrix3<f64> {
    let (s, c) = pose.theta_rad.sin_cos();
    let (dz, dy) = (motion.z_mm, motion.y_mm);
    // z' = z + c·dz − s·dy, y' = y + s·dz + c·dy, θ' = θ + dθ
    let j_pose = Matrix3::new(1.0, 0.0, -s * dz - c * dy, 0.0, 1.0, c * dz - s * dy, 0.0, 0.0, 1.0);
    let j_motion = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    j_pose * pose_cov * j_pose.transpose() + j_motion * motion_cov * j_motion.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covariance_grows_and_rotates_with_the_heading() {
        let step = Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 1.0, 1e-4));
        let facing_left = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let c = propagate(&facing_left, &Pose2::new(500.0, 0.0, 0.0), &Matrix3::zeros(), &step);
        // Facing +Y, the forward uncertainty (4 mm²) lies along the map's Y.
        assert!((c[(1, 1)] - 4.0).abs() < 1e-9 && (c[(0, 0)] - 1.0).abs() < 1e-9);
        // A heading error then moves the next step sideways: Z grows by 500² · σθ².
        let c2 = propagate(&Pose2::default(), &Pose2::new(500.0, 0.0, 0.0), &c, &Matrix3::zeros());
        assert!(c2[(1, 1)] > c[(1, 1)] + 500.0 * 500.0 * 1e-4 - 1e-6);
    }
}
