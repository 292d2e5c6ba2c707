//! The fusion's parameters (`[fusion]`): each sensor's error model (paper, Steps 3–4), the
//! candidate grid (Step 2) and the mode.

use super::Source;
use crate::stats::median;
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::problems::Problems;
use dsloc_hal::Pose2;
use serde::{Deserialize, Serialize};

/// The two kinds of step the robot makes (paper, section 2): it translates along Z or turns in
/// place. A sensor errs differently on each: the paper fitted its Tz models on translations
/// and its θ models on rotations, and SIFT's Tz on a turn in place, for one, has a bias of its
/// own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MoveKind {
    Translation,
    Rotation,
}

impl MoveKind {
    /// A move whose odometry turns by this much or more is a rotation: half the smallest the
    /// paper's robot makes (10°), far beyond a translation's heading drift.
    pub const ROTATION_DEG: f64 = 5.0;

    /// The kind of the move whose odometry (or command) is `motion`.
    pub fn of(motion: &Pose2) -> MoveKind {
        if motion.theta_rad.to_degrees().abs() >= Self::ROTATION_DEG {
            MoveKind::Rotation
        } else {
            MoveKind::Translation
        }
    }
}

/// σ of a Gaussian over its median absolute deviation.
const MAD_TO_SIGMA: f64 = 1.4826;

/// A Gaussian model of a sensor's error on one axis: estimate − truth ~ N(mean, sigma).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorModel {
    /// The bias: the error's mean.
    pub mean: f64,
    /// The error's standard deviation.
    pub sigma: f64,
}

impl ErrorModel {
    pub const fn new(mean: f64, sigma: f64) -> Self {
        ErrorModel { mean, sigma }
    }

    /// Unnormalised density of the error `estimate − candidate`.
    pub fn density(&self, estimate: f64, candidate: f64) -> f64 {
        let z = (estimate - candidate - self.mean) / self.sigma;
        (-0.5 * z * z).exp()
    }

    /// The model of measured errors (estimate − truth), as the paper fits its curves from
    /// experiments, robustly: the bias is their median and σ their median absolute deviation
    /// × 1.4826 (the standard deviation, for Gaussian errors), at least `min_sigma`. The errors
    /// of a matcher have a heavy tail (a wrong minimum now and then), which the fusion's U
    /// accounts for; a mean and standard deviation would shift every estimate by the tail.
    /// `None` for fewer than two finite errors.
    pub fn fit(errors: &[f64], min_sigma: f64) -> Option<ErrorModel> {
        let finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
        if finite.len() < 2 {
            return None;
        }
        let centre = median(&finite);
        let deviations: Vec<f64> = finite.iter().map(|e| (e - centre).abs()).collect();
        let spread = median(&deviations);
        Some(ErrorModel { mean: centre, sigma: (MAD_TO_SIGMA * spread).max(min_sigma) })
    }

    /// The candidate this model alone would choose: the estimate less the bias.
    pub fn unbiased(&self, estimate: f64) -> f64 {
        estimate - self.mean
    }

    fn check(&self, p: &mut Problems, key: &str) {
        p.check(&format!("{key}.mean"), self.mean.is_finite(), "must be a finite number");
        let s = self.sigma;
        p.check(&format!("{key}.sigma"), s.is_finite() && s > 0.0, "must be > 0");
    }
}

/// `estimate − reference` on the error models' axes: [Tz mm, Ty mm, θ °], θ wrapped.
pub fn axis_difference(estimate: &Pose2, reference: &Pose2) -> [f64; 3] {
    let dtheta = wrap_angle(estimate.theta_rad - reference.theta_rad).to_degrees();
    [estimate.z_mm - reference.z_mm, estimate.y_mm - reference.y_mm, dtheta]
}

/// One sensor's error model on the three axes: Tz and Ty in mm, θ in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorModel {
    pub tz_mm: ErrorModel,
    pub ty_mm: ErrorModel,
    pub theta_deg: ErrorModel,
}

impl SensorModel {
    fn check(&self, p: &mut Problems, key: &str) {
        self.tz_mm.check(p, &format!("{key}.tz_mm"));
        self.ty_mm.check(p, &format!("{key}.ty_mm"));
        self.theta_deg.check(p, &format!("{key}.theta_deg"));
    }
}

/// How the candidates are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FusionMode {
    /// The paper: Tz and θ fused on candidate lines of their own, Ty combined from both
    /// sensors weighted by 1 − U.
    #[default]
    Paper,
    /// One candidate grid over (Tz, Ty, θ).
    Joint,
}

/// How a sensor's error model is turned into evidence on a candidate line (paper mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Assignment {
    /// The paper (Steps 3–4): each candidate gets the model's probability, times 1 − U. On a
    /// line finer than the σ the fused move is one sensor's estimate, the sharper one's.
    #[default]
    Singletons,
    /// The model's level sets as nested focal intervals (module `consonant`): the decision no
    /// longer depends on the spacing, and agreeing sensors are averaged.
    Consonant,
}

/// The wheel odometry as an optional third source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OdometrySource {
    pub enabled: bool,
    /// Its uncertainty U: odometry slips, so it is weak evidence.
    pub uncertainty: f64,
    pub model: SensorModel,
}

/// `[fusion]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusionParams {
    pub mode: FusionMode,
    /// Paper mode: how each model becomes evidence on the candidate lines (the joint grid
    /// always takes singletons).
    pub assignment: Assignment,
    /// Candidate spacing on Tz and Ty, mm.
    pub resolution_mm: f64,
    /// Candidate spacing on θ, degrees.
    pub resolution_deg: f64,
    /// Candidates reach this many σ beyond the outermost estimate.
    pub margin_sigmas: f64,
    /// Joint mode: the grid is coarsened until it has at most this many candidates.
    pub max_joint_candidates: usize,
    /// An estimate farther than this many σ of the odometry's error model from the move's
    /// odometry, on any axis, is taken for a false match and left out (0: no gate).
    pub gate_sigmas: f64,
    /// Two sensors' estimates farther apart than this many σ of their models combined, on
    /// any axis, cannot both be right: the one the Us and the odometry give 3 : 1 odds of
    /// being wrong is left out (`fusion::arbitrate`; 0: off).
    pub disagreement_sigmas: f64,
    /// TrICP's error model (paper, Step 3: Tz μ 16 mm σ 6 mm, θ μ 0.2° σ 2°).
    pub laser: SensorModel,
    /// SIFT's error model (paper, Step 4: Tz μ 7 mm σ 10 mm, θ μ 0.1° σ 1.7°).
    pub vision: SensorModel,
    /// TrICP's error model on rotations, when it differs from `laser` (which then holds on
    /// translations); `None`: `laser` on every move.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laser_on_rotation: Option<SensorModel>,
    /// SIFT's error model on rotations, as `laser_on_rotation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vision_on_rotation: Option<SensorModel>,
    pub odometry: OdometrySource,
}

impl Default for FusionParams {
    fn default() -> Self {
        FusionParams {
            mode: FusionMode::Paper,
            assignment: Assignment::Singletons,
            resolution_mm: 0.5,
            resolution_deg: 0.02,
            margin_sigmas: 3.0,
            max_joint_candidates: 100_000,
            gate_sigmas: 5.0,
            disagreement_sigmas: 5.0,
            laser: SensorModel {
                tz_mm: ErrorModel::new(16.0, 6.0),
                ty_mm: ErrorModel::new(0.0, 6.0),
                theta_deg: ErrorModel::new(0.2, 2.0),
            },
            vision: SensorModel {
                tz_mm: ErrorModel::new(7.0, 10.0),
                ty_mm: ErrorModel::new(0.0, 10.0),
                theta_deg: ErrorModel::new(0.1, 1.7),
            },
            laser_on_rotation: None,
            vision_on_rotation: None,
            odometry: OdometrySource {
                enabled: false,
                uncertainty: 0.7,
                model: SensorModel {
                    tz_mm: ErrorModel::new(0.0, 20.0),
                    ty_mm: ErrorModel::new(0.0, 20.0),
                    theta_deg: ErrorModel::new(0.0, 2.0),
                },
            },
        }
    }
}

impl FusionParams {
    /// The error model of `source` on a move of `kind`.
    pub fn model(&self, source: Source, kind: MoveKind) -> SensorModel {
        let on_rotation = |m: Option<SensorModel>| m.filter(|_| kind == MoveKind::Rotation);
        match source {
            Source::Laser => on_rotation(self.laser_on_rotation).unwrap_or(self.laser),
            Source::Vision => on_rotation(self.vision_on_rotation).unwrap_or(self.vision),
            Source::Odometry => self.odometry.model,
        }
    }

    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let pos = |v: f64| v.is_finite() && v > 0.0;
        p.check("resolution_mm", pos(self.resolution_mm), "must be > 0");
        p.check("resolution_deg", pos(self.resolution_deg), "must be > 0");
        p.check("margin_sigmas", pos(self.margin_sigmas), "must be > 0");
        p.check("max_joint_candidates", self.max_joint_candidates >= 8, "must be >= 8");
        let g = self.gate_sigmas;
        p.check("gate_sigmas", g == 0.0 || (g.is_finite() && g >= 2.0), "must be 0 (off) or >= 2");
        let d = self.disagreement_sigmas;
        let ok = d == 0.0 || (d.is_finite() && d >= 2.0);
        p.check("disagreement_sigmas", ok, "must be 0 (off) or >= 2");
        self.laser.check(&mut p, "laser");
        self.vision.check(&mut p, "vision");
        if let Some(m) = &self.laser_on_rotation {
            m.check(&mut p, "laser_on_rotation");
        }
        if let Some(m) = &self.vision_on_rotation {
            m.check(&mut p, "vision_on_rotation");
        }
        let u = self.odometry.uncertainty;
        p.check("odometry.uncertainty", (0.0..=1.0).contains(&u), "must be in [0, 1]");
        self.odometry.model.check(&mut p, "odometry.model");
        p.into_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitting_gives_median_and_robust_deviation_with_a_floor() {
        let m = ErrorModel::fit(&[1.0, 3.0, f64::NAN, 2.0], 0.1).unwrap();
        assert!((m.mean - 2.0).abs() < 1e-12 && (m.sigma - 1.4826).abs() < 1e-12, "{m:?}");
        // One wild error moves neither.
        let m = ErrorModel::fit(&[1.0, 3.0, 2.0, 2.5, 1.5, 400.0], 0.1).unwrap();
        assert!((m.mean - 2.25).abs() < 1e-12 && m.sigma < 1.5, "{m:?}");
        assert_eq!(ErrorModel::fit(&[5.0, 5.0], 0.5), Some(ErrorModel::new(5.0, 0.5)));
        assert_eq!(ErrorModel::fit(&[1.0], 0.1), None);
        assert!(FusionParams::default().validate("fusion").is_empty());
    }

    #[test]
    fn a_rotation_model_holds_on_rotations_only() {
        let mut p = FusionParams::default();
        let turn = Pose2::new(0.0, 0.0, 30f64.to_radians());
        let straight = Pose2::new(500.0, 3.0, 1f64.to_radians());
        assert_eq!(MoveKind::of(&turn), MoveKind::Rotation);
        assert_eq!(MoveKind::of(&straight), MoveKind::Translation);
        assert_eq!(MoveKind::of(&Pose2::new(0.0, 0.0, -10f64.to_radians())), MoveKind::Rotation);
        // Without one, the sensor's model holds on both kinds.
        assert_eq!(p.model(Source::Vision, MoveKind::Rotation), p.vision);
        let on_rotation = SensorModel {
            tz_mm: ErrorModel::new(-0.5, 0.5),
            ty_mm: ErrorModel::new(0.0, 1.0),
            theta_deg: ErrorModel::new(0.0, 0.02),
        };
        p.vision_on_rotation = Some(on_rotation);
        assert_eq!(p.model(Source::Vision, MoveKind::Rotation), on_rotation);
        assert_eq!(p.model(Source::Vision, MoveKind::Translation), p.vision);
        assert_eq!(p.model(Source::Laser, MoveKind::Rotation), p.laser);
        p.vision_on_rotation =
            Some(SensorModel { tz_mm: ErrorModel::new(0.0, 0.0), ..on_rotation });
        let problems = p.validate("fusion");
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].0, "fusion.vision_on_rotation.tz_mm.sigma");
    }
}
