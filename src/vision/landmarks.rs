//! Stereo landmarks (paper, 4.2): left and right SIFT features matched under the epipolar
//! constraint of the rectified pair, then triangulated into the robot frame.

use super::matcher::{mutual_matches, MatchRule};
use super::sift::Features;
use super::{Landmark, RectifiedRig};
use dsloc_hal::problems::Problems;
use serde::{Deserialize, Serialize};

/// Stereo matching (`[vision.stereo]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StereoMatchParams {
    /// A right feature is a candidate when its rectified row is within this of the left one's.
    pub row_tolerance_px: f64,
    /// Disparities accepted, px (positive: the right image sees the point farther left).
    pub min_disparity_px: f64,
    pub max_disparity_px: f64,
    /// Lowe's ratio test: best descriptor distance below this × the second best.
    pub ratio: f64,
    /// Largest descriptor distance accepted (OpenCV SIFT descriptors have a norm near 512).
    pub max_descriptor_distance: f64,
    /// The two keypoints' scales may differ by at most this factor.
    pub max_scale_ratio: f64,
    /// Landmarks nearer or farther than this (along the optical axis) are dropped, mm.
    pub min_depth_mm: f64,
    pub max_depth_mm: f64,
}

impl Default for StereoMatchParams {
    fn default() -> Self {
        StereoMatchParams {
            row_tolerance_px: 1.5,
            min_disparity_px: 1.0,
            max_disparity_px: 250.0,
            ratio: 0.8,
            max_descriptor_distance: 300.0,
            max_scale_ratio: 1.5,
            min_depth_mm: 250.0,
            max_depth_mm: 8000.0,
        }
    }
}

impl StereoMatchParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let pos = |v: f64| v.is_finite() && v > 0.0;
        p.check("row_tolerance_px", pos(self.row_tolerance_px), "must be > 0");
        p.check("min_disparity_px", self.min_disparity_px >= 0.0, "must be >= 0");
        p.check(
            "max_disparity_px",
            self.max_disparity_px > self.min_disparity_px,
            "must exceed min_disparity_px",
        );
        p.check("ratio", self.ratio > 0.0 && self.ratio <= 1.0, "must be in (0, 1]");
        p.check("max_descriptor_distance", pos(self.max_descriptor_distance), "must be > 0");
        p.check("max_scale_ratio", self.max_scale_ratio >= 1.0, "must be >= 1");
        p.check("min_depth_mm", self.min_depth_mm >= 0.0, "must be >= 0");
        p.check("max_depth_mm", self.max_depth_mm > self.min_depth_mm, "must exceed min_depth_mm");
        p.into_vec()
    }
}

/// Landmarks from the features of a rectified pair: candidates on the same row (within the
/// tolerance) at a disparity in range and of similar scale, matched by descriptor (ratio test,
/// mutual), triangulated, and kept within the depth range.
pub fn stereo_landmarks(
    left: &Features,
    right: &Features,
    rig: &RectifiedRig,
    params: &StereoMatchParams,
) -> Vec<Landmark> {
    // Right keypoints by row, so each left keypoint scans only its band.
    let mut by_row: Vec<(f64, usize)> =
        right.keypoints.iter().enumerate().map(|(i, k)| (k.v, i)).collect();
    by_row.sort_by(|a, b| a.0.total_cmp(&b.0));
    let offset = rig.cx_left - rig.cx_right;
    let tol = params.row_tolerance_px;
    let mut candidates = Vec::new();
    for (i, kl) in left.keypoints.iter().enumerate() {
        let start = by_row.partition_point(|&(v, _)| v < kl.v - tol);
        for &(v, j) in by_row.get(start..).unwrap_or_default() {
            if v > kl.v + tol {
                break;
            }
            let Some(kr) = right.keypoints.get(j) else { continue };
            let disparity = kl.u - kr.u - offset;
            let scale = f64::from(kl.size.max(kr.size) / kl.size.min(kr.size).max(1e-3));
            if (params.min_disparity_px..=params.max_disparity_px).contains(&disparity)
                && scale <= params.max_scale_ratio
            {
                candidates.push((i, j));
            }
        }
    }
    let rule = MatchRule {
        ratio: params.ratio as f32,
        max_distance: params.max_descriptor_distance as f32,
    };
    let matches = mutual_matches(&left.descriptors, &right.descriptors, &candidates, rule);
    let mut out = Vec::with_capacity(matches.len());
    for (i, j, _) in matches {
        let (Some(kl), Some(kr), Some(d)) =
            (left.keypoints.get(i), right.keypoints.get(j), left.descriptors.get(i))
        else {
            continue;
        };
        let v = 0.5 * (kl.v + kr.v);
        let Some(position_mm) = rig.triangulate(kl.u, v, kr.u) else { continue };
        let depth = rig.depth_mm(&position_mm);
        if !(params.min_depth_mm..=params.max_depth_mm).contains(&depth) {
            continue;
        }
        out.push(Landmark {
            left_px: [kl.u, kl.v],
            right_px: [kr.u, kr.v],
            position_mm,
            descriptor: *d,
            size: kl.size,
        });
    }
    out
}
