//! SIFT keypoints and descriptors (paper, 4.1), through OpenCV.

use dsloc_hal::problems::Problems;
use opencv::core::{KeyPoint, Mat, Vector};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// Length of a SIFT descriptor.
pub const SIFT_DESCRIPTOR_LEN: usize = 128;

/// SIFT parameters (`[vision.sift]`); OpenCV's `SIFT::create` arguments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiftParams {
    /// Keep at most this many keypoints per image, the strongest (0: all). The main lever on
    /// step time.
    pub max_features: u32,
    /// Scale levels per octave.
    pub octave_layers: u32,
    /// Drop extrema of lower contrast than this (per `octave_layers`), in OpenCV's units.
    pub contrast_threshold: f64,
    /// Drop edge-like extrema whose principal curvature ratio exceeds this.
    pub edge_threshold: f64,
    /// Blur of the first octave's base image.
    pub sigma: f64,
}

impl Default for SiftParams {
    fn default() -> Self {
        SiftParams {
            max_features: 1500,
            octave_layers: 3,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
            sigma: 1.6,
        }
    }
}

impl SiftParams {
    /// Every problem as (full key path, reason).
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        p.check("max_features", self.max_features <= 100_000, "must be at most 100000");
        p.check("octave_layers", (1..=10).contains(&self.octave_layers), "must be 1..=10");
        let c = self.contrast_threshold;
        p.check("contrast_threshold", c.is_finite() && c > 0.0 && c < 1.0, "must be in (0, 1)");
        let e = self.edge_threshold;
        p.check("edge_threshold", e.is_finite() && e >= 1.0, "must be >= 1");
        let s = self.sigma;
        p.check("sigma", s.is_finite() && s > 0.0 && s <= 10.0, "must be in (0, 10]");
        p.into_vec()
    }
}

/// A keypoint: sub-pixel position, scale, orientation and strength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    pub u: f64,
    pub v: f64,
    /// Diameter of the keypoint's neighbourhood, px.
    pub size: f32,
    /// Orientation, degrees.
    pub angle: f32,
    pub response: f32,
}

/// The keypoints of one image and their descriptors, index for index.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Features {
    pub keypoints: Vec<Keypoint>,
    pub descriptors: Vec<super::Descriptor>,
}

impl Features {
    pub fn len(&self) -> usize {
        self.keypoints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keypoints.is_empty()
    }
}

/// SIFT on one 8-bit gray image.
pub fn detect(image: &Mat, params: &SiftParams) -> opencv::Result<Features> {
    let mut sift = opencv::features2d::SIFT::create(
        i32::try_from(params.max_features).unwrap_or(i32::MAX),
        i32::try_from(params.octave_layers).unwrap_or(3),
        params.contrast_threshold,
        params.edge_threshold,
        params.sigma,
    )?;
    let mut keypoints = Vector::<KeyPoint>::new();
    let mut descriptors = Mat::default();
    sift.detect_and_compute(image, &Mat::default(), &mut keypoints, &mut descriptors, false)?;
    let mut out = Features::default();
    if keypoints.is_empty() {
        return Ok(out);
    }
    let flat = descriptors.data_typed::<f32>()?;
    for (kp, d) in keypoints.iter().zip(flat.chunks_exact(SIFT_DESCRIPTOR_LEN)) {
        let mut desc = [0.0f32; SIFT_DESCRIPTOR_LEN];
        desc.copy_from_slice(d);
        let pt = kp.pt();
        out.keypoints.push(Keypoint {
            u: f64::from(pt.x),
            v: f64::from(pt.y),
            size: kp.size(),
            angle: kp.angle(),
            response: kp.response(),
        });
        out.descriptors.push(desc);
    }
    Ok(out)
}
