//! What one localizer made of one move, in the experiments' terms: each sensor's reading and
//! its inputs to the U tables, and the move the robot moved on.

use crate::laser::tricp::IcpEstimate;
use crate::laser::{window_len, LaserEvidence, Profile};
use crate::localize::ViewCounts;
use crate::vision::{EgomotionError, VisionEvidence, VisionFailure};
use dsloc_hal::Pose2;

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

    /// The laser path's outcome on a profile of which the middle `share` was matched.
    pub fn new(ev: &LaserEvidence, profile: Option<&Profile>, share: f64) -> LaserOutcome {
        let points = profile.map_or(0, |p| window_len(p.points.len(), share));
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
    pub fn new(view: Option<ViewCounts>, ev: &VisionEvidence) -> VisionOutcome {
        let (mut features, landmarks) = view
            .map_or((0.0, 0), |v| ((v.left_features + v.right_features) as f64 / 2.0, v.landmarks));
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
