//! The vision path (paper, section 4): stereo pair → rectified images → SIFT on both → stereo
//! landmarks under the epipolar constraint → matches against the previous view inside the
//! region the odometry predicts → ego-motion (RANSAC, then least squares on the stereo
//! reprojection error) → estimate and U_sift (Table 2).
//!
//! Only this module touches OpenCV (SIFT and rectification); the matching and the motion are
//! plain Rust over plain parameter structs, with no I/O.

pub mod egomotion;
pub mod landmarks;
mod matcher;
pub mod rectify;
pub mod sift;
mod step;
pub mod track;
pub mod uncertainty;

pub use egomotion::{estimate_motion, EgomotionError, SiftEstimate};
pub use landmarks::stereo_landmarks;
pub use rectify::{CalibrationError, RectifiedRig, Rectifier, Side};
pub use sift::{Features, Keypoint, SIFT_DESCRIPTOR_LEN};
pub use step::{stereo_view, vision_step, VisionEvidence, VisionFailure};
pub use track::{match_views, ViewMatch};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A SIFT descriptor (128 floats; OpenCV scales them to a norm of about 512).
pub type Descriptor = [f32; SIFT_DESCRIPTOR_LEN];

/// A point of the scene seen by both cameras: where, and what it looks like.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmark {
    /// Rectified left-image pixel `[u, v]`.
    pub left_px: [f64; 2],
    /// Rectified right-image pixel `[u, v]`.
    pub right_px: [f64; 2],
    /// Position in the robot frame at capture time, mm `[forward, left, up]`.
    pub position_mm: Vector3<f64>,
    /// The left image's descriptor.
    pub descriptor: Descriptor,
    /// SIFT scale (keypoint diameter) in the left image, px.
    pub size: f32,
}

/// One view of the stereo pair: its landmarks, and how many features each image gave.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StereoView {
    pub landmarks: Vec<Landmark>,
    /// SIFT keypoints found in the left and right images.
    pub left_features: usize,
    pub right_features: usize,
    /// Where the time went.
    pub timing: ViewTiming,
}

/// Time spent on one view.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewTiming {
    /// Rectification and SIFT, the two images in parallel (wall time).
    pub features: std::time::Duration,
    /// Stereo matching and triangulation.
    pub stereo: std::time::Duration,
}

/// Parameters of the vision path (`[vision]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct VisionParams {
    pub rectify: rectify::RectifyParams,
    pub sift: sift::SiftParams,
    pub stereo: landmarks::StereoMatchParams,
    pub tracking: track::TrackParams,
    pub egomotion: egomotion::EgomotionParams,
    pub uncertainty: uncertainty::SiftUncertaintyTable,
}

impl VisionParams {
    /// Every problem as (full key path, reason), keys under `key_prefix` (e.g. `"vision"`).
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let key = |k: &str| format!("{key_prefix}.{k}");
        let mut out = self.rectify.validate(&key("rectify"));
        out.extend(self.sift.validate(&key("sift")));
        out.extend(self.stereo.validate(&key("stereo")));
        out.extend(self.tracking.validate(&key("tracking")));
        out.extend(self.egomotion.validate(&key("egomotion")));
        out.extend(self.uncertainty.validate(&key("uncertainty")));
        out
    }
}
