//! The localizer: its state between steps (the models, the pose, the maps) and one step.

use super::covariance::propagate;
use super::frames::{FrameError, Frames};
use super::judge::{judge, StepEvidence};
use super::options::{LocalizeOptions, Reference};
use super::paths::{self, PathOut};
use crate::config::Config;
use crate::fusion::{FusedEstimate, FusionError, FusionParams, Gated};
use crate::laser::tricp::ModelTree;
use crate::laser::{LaserEvidence, LaserFailure, LaserParams, Profile};
use crate::map::{FeatureMap, LaserMap, MapParams};
use crate::safety::{trusted, Refusal, SafetyParams};
use crate::vision::{CalibrationError, Rectifier, StereoView, VisionEvidence, VisionParams};
use dsloc_hal::{
    LaserCameraCalibration, LaserFrame, Odometry, Pose2, StereoCalibration, StereoFrame,
};
use nalgebra::Matrix3;
use std::time::{Duration, Instant};

/// Everything a localizer depends on.
#[derive(Debug, Clone)]
pub struct LocalizerParams {
    pub laser_calibration: LaserCameraCalibration,
    pub stereo_calibration: StereoCalibration,
    pub laser: LaserParams,
    pub vision: VisionParams,
    pub fusion: FusionParams,
    pub safety: SafetyParams,
    pub map: MapParams,
    pub options: LocalizeOptions,
}

impl LocalizerParams {
    /// The robot's localizer of `config`.
    pub fn from_config(config: &Config) -> LocalizerParams {
        LocalizerParams {
            laser_calibration: config.calibration.laser,
            stereo_calibration: config.calibration.stereo,
            laser: config.laser.clone(),
            vision: config.vision.clone(),
            fusion: config.fusion.clone(),
            safety: config.safety.clone(),
            map: config.map.clone(),
            options: LocalizeOptions::default(),
        }
    }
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
    /// The odometry the sensors started from: the motion since the step matched against (the
    /// last accepted one, or with the frame-to-frame reference the previous one).
    pub guess: Pose2,
    /// The profile of this step (robot frame), when the laser gave one.
    pub profile: Option<Profile>,
    /// What the stereo pair of this step gave, when it gave a view.
    pub view: Option<ViewCounts>,
    pub laser_time: Duration,
    pub vision_time: Duration,
    pub fusion_time: Duration,
}

/// The size of a step's stereo view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewCounts {
    /// SIFT keypoints in the left and right images.
    pub left_features: usize,
    pub right_features: usize,
    pub landmarks: usize,
}

impl ViewCounts {
    fn of(view: &StereoView) -> ViewCounts {
        ViewCounts {
            left_features: view.left_features,
            right_features: view.right_features,
            landmarks: view.landmarks.len(),
        }
    }
}

/// The localizer's state between steps: the previous views, the pose and the maps.
pub struct Localizer {
    params: LocalizerParams,
    rectifier: Rectifier,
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
            .field("options", &self.params.options)
            .finish()
    }
}

impl Localizer {
    /// The robot's localizer of `config`, at the origin of the map frame (the start pose).
    pub fn new(config: &Config) -> Result<Localizer, CalibrationError> {
        Localizer::with_params(LocalizerParams::from_config(config))
    }

    /// A localizer at the origin of the map frame.
    pub fn with_params(params: LocalizerParams) -> Result<Localizer, CalibrationError> {
        let rectifier = Rectifier::new(&params.stereo_calibration, &params.vision.rectify)?;
        Ok(Localizer {
            rectifier,
            model: None,
            view: None,
            since_accepted: Pose2::default(),
            started: false,
            pose: Pose2::default(),
            covariance: Matrix3::zeros(),
            trajectory: vec![Pose2::default()],
            laser_map: LaserMap::new(&params.map),
            feature_map: FeatureMap::new(&params.map),
            params,
        })
    }

    /// The base moved: `odometry` is what its encoders measured.
    pub fn moved(&mut self, odometry: &Odometry) {
        let step = Pose2::new(odometry.dz_mm, odometry.dy_mm, odometry.dtheta_rad);
        self.moved_by(step);
    }

    /// The base moved by `step` (its odometry, in the robot frame before the move).
    pub fn moved_by(&mut self, step: Pose2) {
        self.since_accepted = self.since_accepted.compose(&step);
    }

    /// Localize on `frames`: the move since the last accepted step, fused; accepted (the pose
    /// and the maps move on) when the fusion is sure enough. The first step only takes the
    /// views (accepted when either sensor saw something).
    pub fn localize(&mut self, frames: &Frames) -> Localized {
        let guess = self.since_accepted;
        let sensors = self.params.options.sensors;
        let (laser_out, vision_out) = match (sensors.laser(), sensors.vision()) {
            (true, true) => std::thread::scope(|s| {
                let laser = s.spawn(|| self.laser_path(&frames.laser, guess));
                let vision = self.vision_path(&frames.stereo, guess);
                (laser.join(), vision)
            }),
            (true, false) => (Ok(self.laser_path(&frames.laser, guess)), paths::vision_off()),
            (false, _) => (Ok(paths::laser_off()), self.vision_path(&frames.stereo, guess)),
        };
        let Ok((profile, laser, laser_time)) = laser_out else {
            // The laser thread panicked: nothing from it, the step fails safe.
            let no = self.params.laser.uncertainty.no_evidence;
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
        (view, vision, vision_time): PathOut<StereoView, VisionEvidence>,
        laser_time: Duration,
    ) -> Localized {
        let t0 = Instant::now();
        let (evidence, fused) = if self.started {
            judge(&laser, &vision, guess, &self.params.fusion)
        } else {
            // The first view (or the first after a re-anchoring): nothing to fuse yet.
            (StepEvidence::default(), Err(FusionError::NoEvidence))
        };
        let fusion_time = t0.elapsed();
        let accepted = if self.started {
            trusted(&fused, &self.params.safety).map(|f| (f.motion, f.covariance))
        } else if profile.is_some() || view.is_some() {
            Ok((Pose2::default(), Matrix3::zeros()))
        } else {
            Err(Refusal::NoLocalization(FusionError::NoEvidence))
        };
        let counts = view.as_ref().map(ViewCounts::of);
        let accepted = match accepted {
            Ok((motion, covariance)) => {
                self.accept(motion, &covariance, profile.as_ref(), view);
                Ok(())
            }
            Err(refusal) => {
                // Frame to frame, a refused move is dead reckoning, before the first views too
                // (the base moved on all the same).
                if self.params.options.reference == Reference::PreviousFrame {
                    self.dead_reckon(profile.as_ref(), view);
                }
                Err(refusal)
            }
        };
        Localized {
            laser,
            vision,
            laser_gated: evidence.laser_gated,
            vision_gated: evidence.vision_gated,
            fused,
            accepted,
            guess,
            profile,
            view: counts,
            laser_time,
            vision_time,
            fusion_time,
        }
    }

    fn laser_path(
        &self,
        frame: &Result<LaserFrame, FrameError>,
        guess: Pose2,
    ) -> PathOut<Profile, LaserEvidence> {
        let model = self.model.as_ref().map(|(_, tree)| tree);
        paths::laser_path(model, frame, guess, &self.params)
    }

    fn vision_path(
        &self,
        frame: &Result<StereoFrame, FrameError>,
        guess: Pose2,
    ) -> PathOut<StereoView, VisionEvidence> {
        paths::vision_path(self.view.as_ref(), frame, guess, &self.rectifier, &self.params.vision)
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
        self.take_models(profile, view);
    }

    /// The frame-to-frame reference's refused step: the pose moves on by the odometry (with
    /// the odometry's error model), this step's views become the models, the maps stay.
    fn dead_reckon(&mut self, profile: Option<&Profile>, view: Option<StereoView>) {
        self.move_by_odometry();
        self.take_models(profile, view);
    }

    fn take_models(&mut self, profile: Option<&Profile>, view: Option<StereoView>) {
        let tricp = &self.params.laser.tricp;
        self.model =
            profile.and_then(|p| ModelTree::from_profile(p, tricp).ok().map(|t| (p.clone(), t)));
        self.view = view;
    }

    /// The pose moves on by the odometry since the last accepted step, its covariance by the
    /// odometry's error model (`[fusion.odometry.model]`).
    fn move_by_odometry(&mut self) {
        let m = &self.params.fusion.odometry.model;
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
    }

    /// Start over from where dead reckoning puts the base: the previous views are dropped,
    /// the next step's views become the models, and the odometry since the last accepted step
    /// is added to the pose, with the odometry's error model added to its covariance. For an
    /// operator's new goal after a lost localization.
    pub fn reanchor(&mut self) {
        self.move_by_odometry();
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

    /// The accepted poses, from the origin (with the frame-to-frame reference, the
    /// dead-reckoned ones of refused steps too).
    pub fn trajectory(&self) -> &[Pose2] {
        &self.trajectory
    }

    /// The view the next step's pair is matched against.
    pub fn view(&self) -> Option<&StereoView> {
        self.view.as_ref()
    }

    /// The rectification of the stereo pair.
    pub fn rectifier(&self) -> &Rectifier {
        &self.rectifier
    }

    pub fn laser_map(&self) -> &LaserMap {
        &self.laser_map
    }

    pub fn feature_map(&self) -> &FeatureMap {
        &self.feature_map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn localizer(reference: Reference) -> Localizer {
        let mut params = LocalizerParams::from_config(&Config::default());
        params.options.reference = reference;
        Localizer::with_params(params).unwrap()
    }

    fn nothing() -> Frames {
        Frames { laser: Err(FrameError::NotUsed), stereo: Err(FrameError::NotUsed) }
    }

    #[test]
    fn a_step_without_frames_is_refused_and_the_references_part_on_what_follows() {
        let step = Pose2::new(500.0, 0.0, 0.0);
        // The robot's: the pose stays, the odometry waits for the next accepted step.
        let mut robot = localizer(Reference::LastAccepted);
        robot.moved_by(step);
        let refused = robot.localize(&nothing());
        assert!(refused.accepted.is_err() && !robot.started());
        assert_eq!((robot.pose().0, robot.dead_reckoning()), (Pose2::default(), step));
        // Frame to frame (a fixed route): the move is dead reckoning, before the first views
        // too, and the next step starts from zero odometry.
        let mut route = localizer(Reference::PreviousFrame);
        route.moved_by(step);
        assert!(route.localize(&nothing()).accepted.is_err());
        assert_eq!((route.pose().0, route.dead_reckoning()), (step, step));
        assert!(route.pose().1[(0, 0)] > 0.0, "the odometry's error model grows the covariance");
        assert_eq!(route.trajectory().last(), Some(&step));
    }
}
