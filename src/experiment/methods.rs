//! The ways of estimating a move that the experiments compare: each sensor alone (its
//! evidence, U < 1, as in the paper) and their Dempster–Shafer fusion as the daemon runs it
//! (validation gate around the odometry, Dempster's rule, then the safety check of `[safety]`:
//! the daemon never moves on a fused move too uncertain or too conflicting). A method without
//! an estimate leaves the robot on its odometry.

use super::walk::{Reading, StepRecord};
use crate::localize::gated_evidence;
use crate::fusion::{fuse, FusedEstimate, FusionParams, MoveKind};
use crate::safety::{trusted, Refusal, SafetyParams};
use dsloc_hal::Pose2;

/// How the methods estimate a move: the fusion's parameters and the daemon's safety limits.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodParams {
    pub fusion: FusionParams,
    pub safety: SafetyParams,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    Tricp,
    Sift,
    Fusion,
}

impl Method {
    /// The name in CSV files.
    pub fn key(self) -> &'static str {
        match self {
            Method::Tricp => "tricp",
            Method::Sift => "sift",
            Method::Fusion => "fusion",
        }
    }

    /// The name in tables and plots.
    pub fn title(self) -> &'static str {
        match self {
            Method::Tricp => "TrICP only",
            Method::Sift => "SIFT only",
            Method::Fusion => "fusion",
        }
    }
}

/// A method's result for one move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodEstimate {
    /// `None`: no evidence, the robot moves on the odometry.
    pub motion: Option<Pose2>,
    /// The sensor's U, or the fused mass left on the whole frame Θ (Tz line); 1 for none.
    pub uncertainty: f64,
}

impl MethodEstimate {
    const NONE: MethodEstimate = MethodEstimate { motion: None, uncertainty: 1.0 };

    /// The motion the robot moves on.
    pub fn used(&self, odometry: Pose2) -> Pose2 {
        self.motion.unwrap_or(odometry)
    }
}

/// One sensor's reading as a method's estimate.
pub fn single(reading: Option<Reading>) -> MethodEstimate {
    match reading {
        Some(r) if r.uncertainty < 1.0 => {
            MethodEstimate { motion: Some(r.motion), uncertainty: r.uncertainty }
        }
        _ => MethodEstimate::NONE,
    }
}

/// The fusion of the two readings of a move whose odometry is `odometry`.
pub fn fused(
    laser: Option<Reading>,
    vision: Option<Reading>,
    odometry: Pose2,
    params: &MethodParams,
) -> MethodEstimate {
    match judged(laser, vision, odometry, params) {
        Ok(f) => MethodEstimate { motion: Some(f.motion), uncertainty: f.tz.frame_mass },
        Err(_) => MethodEstimate::NONE,
    }
}

/// The fused move as the daemon judges it: the gate, Dempster's rule, the safety check.
pub fn judged(
    laser: Option<Reading>,
    vision: Option<Reading>,
    odometry: Pose2,
    params: &MethodParams,
) -> Result<FusedEstimate, Refusal> {
    let pair = |r: Option<Reading>| r.map(|r| (r.motion, r.uncertainty));
    let fusion = &params.fusion;
    let evidence = gated_evidence(pair(laser), pair(vision), odometry, fusion).evidence;
    let fused = fuse(&evidence, MoveKind::of(&odometry), fusion);
    trusted(&fused, &params.safety).cloned()
}

/// `method` on `step`, with `laser` standing for the laser's reading (the full profile's or
/// a window's).
pub fn estimate(
    method: Method,
    step: &StepRecord,
    laser: Option<Reading>,
    params: &MethodParams,
) -> MethodEstimate {
    let vision = step.vision.and_then(|v| v.reading);
    match method {
        Method::Tricp => single(laser),
        Method::Sift => single(vision),
        Method::Fusion => fused(laser, vision, step.guess, params),
    }
}
