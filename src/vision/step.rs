//! One step of the vision path, as the localizer runs it: the current pair's landmarks, and
//! the evidence they give about the last move against the previous view's.

use super::egomotion::{estimate_motion, EgomotionError, SiftEstimate};
use super::landmarks::stereo_landmarks;
use super::rectify::{Rectifier, Side};
use super::sift::{detect, Features};
use super::track::match_views;
use super::{StereoView, ViewTiming, VisionParams};
use dsloc_hal::{GrayImage, Pose2, StereoFrame};
use std::time::{Duration, Instant};

/// Why the vision path has no estimate for a step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VisionFailure {
    /// An image is not the size the calibration is for.
    #[error("stereo images are {left:?} (left) and {right:?} (right); the calibration is for {expected:?}")]
    ImageSize { left: (u32, u32), right: (u32, u32), expected: (u32, u32) },
    /// OpenCV failed on the images.
    #[error("OpenCV {operation}: {message}")]
    OpenCv { operation: &'static str, message: String },
    /// An image gave no SIFT features: blank, saturated, out of focus, or a featureless scene.
    #[error("no SIFT features: {left} in the left image, {right} in the right")]
    NoFeatures { left: usize, right: usize },
    /// Features, but none matched between the two images of the pair.
    #[error("no stereo landmarks from {left} left and {right} right features")]
    NoLandmarks { left: usize, right: usize },
    /// The cameras gave no pair for the step (the capture's error).
    #[error("no stereo pair: {0}")]
    NoFrame(String),
    /// There is no previous view to match against (the first step).
    #[error("no previous stereo view to match against")]
    NoPreviousView,
    /// The landmarks do not give a motion.
    #[error(transparent)]
    Egomotion(#[from] EgomotionError),
}

/// What the vision path hands to the fusion for one move.
#[derive(Debug, Clone)]
pub struct VisionEvidence {
    /// The estimate of the move, or why there is none.
    pub estimate: Result<SiftEstimate, VisionFailure>,
    /// U_sift (paper, Table 2); `no_evidence` (1) when there is no estimate.
    pub uncertainty: f64,
    /// Time spent matching the views and estimating the motion.
    pub motion_time: Duration,
}

/// SIFT on one camera's image, rectified first when the calibration needs it.
fn features(
    rectifier: &Rectifier,
    side: Side,
    image: &GrayImage,
    params: &VisionParams,
) -> Result<Features, VisionFailure> {
    let cv =
        |operation| move |e: opencv::Error| VisionFailure::OpenCv { operation, message: e.message };
    let mat = rectifier.rectify(side, image).map_err(cv("remap"))?;
    detect(&mat, &params.sift).map_err(cv("SIFT"))
}

/// The stereo view of one pair: both images rectified and SIFT'ed in parallel, then matched.
pub fn stereo_view(
    frame: &StereoFrame,
    rectifier: &Rectifier,
    params: &VisionParams,
) -> Result<StereoView, VisionFailure> {
    let rig = rectifier.rig();
    let size = |i: &GrayImage| (i.width(), i.height());
    let expected = (rig.width, rig.height);
    if size(&frame.left) != expected || size(&frame.right) != expected {
        return Err(VisionFailure::ImageSize {
            left: size(&frame.left),
            right: size(&frame.right),
            expected,
        });
    }
    let start = Instant::now();
    let (left, right) = std::thread::scope(|s| {
        let right = s.spawn(|| features(rectifier, Side::Right, &frame.right, params));
        let left = features(rectifier, Side::Left, &frame.left, params);
        let right = right.join().unwrap_or_else(|_| {
            Err(VisionFailure::OpenCv {
                operation: "SIFT",
                message: "the right image's thread panicked".into(),
            })
        });
        (left, right)
    });
    let (left, right) = (left?, right?);
    if left.is_empty() || right.is_empty() {
        return Err(VisionFailure::NoFeatures { left: left.len(), right: right.len() });
    }
    let features_time = start.elapsed();
    let landmarks = stereo_landmarks(&left, &right, rig, &params.stereo);
    if landmarks.is_empty() {
        return Err(VisionFailure::NoLandmarks { left: left.len(), right: right.len() });
    }
    let timing = ViewTiming { features: features_time, stereo: start.elapsed() - features_time };
    Ok(StereoView { landmarks, left_features: left.len(), right_features: right.len(), timing })
}

/// Run the vision path on `frame`: its view (the model of the next step, when there is one)
/// and the evidence about the move from `previous` to it, searching around `guess` (the
/// move's odometry).
pub fn vision_step(
    previous: Option<&StereoView>,
    frame: &StereoFrame,
    rectifier: &Rectifier,
    guess: Pose2,
    params: &VisionParams,
) -> (Option<StereoView>, VisionEvidence) {
    let no_evidence = params.uncertainty.no_evidence;
    let view = match stereo_view(frame, rectifier, params) {
        Ok(v) => v,
        Err(e) => {
            let evidence = VisionEvidence {
                estimate: Err(e),
                uncertainty: no_evidence,
                motion_time: Duration::ZERO,
            };
            return (None, evidence);
        }
    };
    let start = Instant::now();
    let estimate = match previous {
        None => Err(VisionFailure::NoPreviousView),
        Some(prev) => {
            let matches = match_views(prev, &view, guess, rectifier.rig(), &params.tracking);
            estimate_motion(
                &prev.landmarks,
                &view.landmarks,
                &matches,
                rectifier.rig(),
                &params.egomotion,
            )
            .map_err(VisionFailure::from)
        }
    };
    let uncertainty = match &estimate {
        Ok(e) => params.uncertainty.of(e),
        Err(_) => no_evidence,
    };
    (Some(view), VisionEvidence { estimate, uncertainty, motion_time: start.elapsed() })
}
