//! One trial: a route walked under one sensor seed. At every stop the simulator renders what
//! the sensors see from the true pose; both paths start from the same odometry guess, and
//! the previous full profile and view are always the models.

use super::route::OdometryNoise;
use super::ExperimentError;
use crate::config::Config;
use crate::laser::tricp::{trimmed_icp, IcpEstimate, ModelTree};
use crate::laser::uncertainty::icp_uncertainty;
use crate::laser::{laser_step, LaserEvidence, LaserParams, Profile};
use crate::vision::{
    vision_step, EgomotionError, Rectifier, StereoView, VisionEvidence, VisionFailure, VisionParams,
};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::rig::SimRig;
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, LaserFrame, Pose2, Stamp, StereoFrame};
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// Everything a trial depends on.
#[derive(Debug, Clone)]
pub struct WalkParams {
    pub rig: SimRig,
    pub laser_sim: LaserSimParams,
    pub stereo_sim: StereoSimParams,
    pub laser: LaserParams,
    pub vision: VisionParams,
    /// The true start pose in the world.
    pub start: Pose2,
    /// The true motion of each move.
    pub moves: Vec<Pose2>,
    pub odometry: OdometryNoise,
    /// Sensor seed (both simulated cameras); the odometry's noise is seeded from it too.
    pub seed: u64,
    pub use_laser: bool,
    pub use_vision: bool,
    /// Besides the full profile, TrICP on the middle share of each current profile.
    pub laser_shares: Vec<f64>,
    /// Keep each step's profile and view in its record (the maps need them).
    pub keep_maps: bool,
}

impl Default for WalkParams {
    fn default() -> Self {
        WalkParams {
            rig: dsloc_hal::sim::default_rig(),
            laser_sim: LaserSimParams::default(),
            stereo_sim: StereoSimParams::default(),
            laser: LaserParams::default(),
            vision: VisionParams::default(),
            start: Pose2::default(),
            moves: Vec::new(),
            odometry: OdometryNoise::default(),
            seed: 0,
            use_laser: true,
            use_vision: true,
            laser_shares: Vec::new(),
            keep_maps: false,
        }
    }
}

impl WalkParams {
    /// The sensors, the simulator and the start pose of `config`, walking `moves`.
    pub fn from_config(config: &Config, moves: Vec<Pose2>) -> WalkParams {
        let calibration = &config.calibration;
        WalkParams {
            rig: SimRig { laser: calibration.laser, stereo: calibration.stereo },
            laser_sim: config.sim.laser.clone(),
            stereo_sim: config.sim.stereo.clone(),
            laser: config.laser.clone(),
            vision: config.vision.clone(),
            start: config.sim.start_pose.to_pose(),
            moves,
            ..WalkParams::default()
        }
    }
}

/// A sensor's estimate of one move and its U.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    pub motion: Pose2,
    pub uncertainty: f64,
}

impl Reading {
    /// The estimate when it is evidence (U < 1).
    pub fn evidence(r: Option<Reading>) -> Option<Pose2> {
        r.filter(|r| r.uncertainty < 1.0).map(|r| r.motion)
    }
}

/// TrICP on one move.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaserOutcome {
    /// `None` when TrICP gave no estimate (it may give one with U = 1).
    pub reading: Option<Reading>,
    /// Points of the current profile (or of its window) matched.
    pub points: usize,
    /// Pairs TrICP kept: the overlapping points.
    pub overlap_points: usize,
    /// Corners of the current profile (or window) and the overlap length x, mm: Table 1's
    /// inputs (0 without an estimate).
    pub corners: usize,
    pub overlap_length_mm: f64,
    /// The estimate converged and constrains every direction: Table 1 applies to it.
    pub usable: bool,
}

impl LaserOutcome {
    fn of(estimate: Option<&IcpEstimate>, uncertainty: f64, points: usize) -> LaserOutcome {
        LaserOutcome {
            reading: estimate.map(|e| Reading { motion: e.motion, uncertainty }),
            points,
            overlap_points: estimate.map_or(0, |e| e.kept_pairs),
            corners: estimate.map_or(0, |e| e.corner_count),
            overlap_length_mm: estimate.map_or(0.0, |e| e.overlap_length_mm),
            usable: estimate.is_some_and(|e| e.converged && !e.degeneracy.is_degenerate()),
        }
    }

    fn from_evidence(ev: &LaserEvidence, profile: Option<&Profile>) -> LaserOutcome {
        let points = profile.map_or(0, |p| p.points.len());
        LaserOutcome::of(ev.estimate.as_ref().ok(), ev.uncertainty, points)
    }
}

/// SIFT on one move.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VisionOutcome {
    pub reading: Option<Reading>,
    /// SIFT features per image of the current pair (mean of left and right).
    pub features: f64,
    pub landmarks: usize,
    /// Landmarks matched with the previous view, and those that agree with the motion.
    pub matched: usize,
    pub inliers: usize,
}

impl VisionOutcome {
    /// What the vision path made of a move: `view` is the current pair's.
    pub fn new(view: Option<&StereoView>, ev: &VisionEvidence) -> VisionOutcome {
        let (mut features, landmarks) = view.map_or((0.0, 0), |v| {
            ((v.left_features + v.right_features) as f64 / 2.0, v.landmarks.len())
        });
        let (matched, inliers) = match &ev.estimate {
            Ok(e) => (e.matched, e.inliers),
            Err(VisionFailure::NoFeatures { left, right })
            | Err(VisionFailure::NoLandmarks { left, right }) => {
                features = (left + right) as f64 / 2.0;
                (0, 0)
            }
            Err(VisionFailure::Egomotion(EgomotionError::TooFewMatches { matched })) => {
                (*matched, 0)
            }
            Err(VisionFailure::Egomotion(EgomotionError::TooFewInliers {
                matched,
                inliers,
                ..
            })) => (*matched, *inliers),
            Err(_) => (0, 0),
        };
        let reading = ev
            .estimate
            .as_ref()
            .ok()
            .map(|e| Reading { motion: e.motion, uncertainty: ev.uncertainty });
        VisionOutcome { reading, features, landmarks, matched, inliers }
    }
}

/// One move of a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    pub truth: Pose2,
    /// The odometry: both sensors' starting guess, and the motion a robot without an
    /// estimate moves on.
    pub guess: Pose2,
    /// TrICP on the full current profile (`None` without the laser).
    pub laser: Option<LaserOutcome>,
    /// TrICP on the middle of the current profile, one per `laser_shares`.
    pub windows: Vec<LaserOutcome>,
    pub vision: Option<VisionOutcome>,
    /// The current profile and view, with `keep_maps`.
    pub profile: Option<Profile>,
    pub view: Option<StereoView>,
}

/// A walked route: every move, and (with `keep_maps`) what the sensors saw at the start.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Walk {
    pub first_profile: Option<Profile>,
    pub first_view: Option<StereoView>,
    pub steps: Vec<StepRecord>,
}

/// The middle `share` of `profile`'s points, with the corners seen in that window only.
pub fn profile_window(profile: &Profile, share: f64) -> Profile {
    let n = profile.points.len();
    if n == 0 {
        return profile.clone();
    }
    let keep = ((n as f64 * share) as usize).clamp(1, n);
    let from = (n - keep) / 2;
    let mut out = profile.clone();
    out.points = profile.points[from..from + keep].to_vec();
    // Segments index the full profile; a window has none of its own.
    out.segments.clear();
    let bearing = |z: f64, y: f64| y.atan2(z);
    let (lo, hi) = (&out.points[0], &out.points[keep - 1]);
    let (b0, b1) = (bearing(lo.z_mm, lo.y_mm), bearing(hi.z_mm, hi.y_mm));
    let (bmin, bmax) = (b0.min(b1), b0.max(b1));
    out.corners.retain(|c| (bmin..=bmax).contains(&bearing(c.z_mm, c.y_mm)));
    out
}

/// Walk `params.moves` through `world` from `params.start`.
pub fn walk(world: &World, params: &WalkParams) -> Result<Walk, ExperimentError> {
    if let Some(s) =
        params.laser_shares.iter().find(|s| !(s.is_finite() && **s > 0.0 && **s <= 1.0))
    {
        return Err(ExperimentError::BadParameter(format!("profile share {s} must be in (0, 1]")));
    }
    let (rig, lp, vp) = (&params.rig, &params.laser, &params.vision);
    let rectifier = Rectifier::new(&rig.stereo, &vp.rectify)?;
    let laser_sim = LaserSimParams { seed: params.seed, ..params.laser_sim.clone() };
    let stereo_sim = StereoSimParams { seed: params.seed, ..params.stereo_sim.clone() };
    let laser_frame = |pose: &Pose2, seq| {
        let (on, off) = render_laser(world, &rig.laser, &laser_sim, pose, seq);
        LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: off }
    };
    let stereo_frame = |pose: &Pose2, seq| -> Result<StereoFrame, ExperimentError> {
        let (left, right) = render_stereo(world, &rig.stereo, &stereo_sim, pose, seq)
            .map_err(ExperimentError::Render)?;
        Ok(StereoFrame { meta: FrameMeta::default(), right_stamp: Stamp(0), left, right })
    };
    let mut rng = Pcg64::seed_from_u64(params.seed.wrapping_add(1000));
    let mut pose = params.start;
    let (mut model, mut view, mut out) = (None, None, Walk::default());
    if params.use_laser {
        let (first, _) = laser_step(None, &laser_frame(&pose, 0), &rig.laser, pose, lp);
        model = first.as_ref().and_then(|p| ModelTree::from_profile(p, &lp.tricp).ok());
        out.first_profile = first.filter(|_| params.keep_maps);
    }
    if params.use_vision {
        view = vision_step(None, &stereo_frame(&pose, 0)?, &rectifier, pose, vp).0;
        if params.keep_maps {
            out.first_view = view.clone();
        }
    }
    for (k, truth) in params.moves.iter().enumerate() {
        let seq = k as u64 + 1;
        pose = pose.compose(truth);
        let guess = params.odometry.guess(truth, &mut rng);
        let mut record = StepRecord {
            truth: *truth,
            guess,
            laser: None,
            windows: Vec::new(),
            vision: None,
            profile: None,
            view: None,
        };
        if params.use_laser {
            let frame = laser_frame(&pose, seq);
            let (profile, ev) = laser_step(model.as_ref(), &frame, &rig.laser, guess, lp);
            record.laser = Some(LaserOutcome::from_evidence(&ev, profile.as_ref()));
            record.windows = params
                .laser_shares
                .iter()
                .map(|&share| match (model.as_ref(), profile.as_ref()) {
                    (Some(m), Some(p)) => {
                        let w = profile_window(p, share);
                        let est = trimmed_icp(m, &w, guess, &lp.tricp).ok();
                        let u = est.as_ref().map_or(lp.uncertainty.no_evidence, |e| {
                            icp_uncertainty(&lp.uncertainty, e)
                        });
                        LaserOutcome::of(est.as_ref(), u, w.points.len())
                    }
                    _ => LaserOutcome::default(),
                })
                .collect();
            model = profile.as_ref().and_then(|p| ModelTree::from_profile(p, &lp.tricp).ok());
            record.profile = profile.filter(|_| params.keep_maps);
        }
        if params.use_vision {
            let frame = stereo_frame(&pose, seq)?;
            let (next, ev) = vision_step(view.as_ref(), &frame, &rectifier, guess, vp);
            record.vision = Some(VisionOutcome::new(next.as_ref(), &ev));
            view = next;
            if params.keep_maps {
                record.view = view.clone();
            }
        }
        out.steps.push(record);
    }
    Ok(out)
}
