//! The 2-D profile (paper, section 3): triangulated points ordered by bearing, cleaned of
//! isolated outliers, broken at gaps, segmented into lines by split-and-merge, and the corners
//! where consecutive lines meet at an angle. The corner count feeds the paper's Table 1.

mod lines;
#[cfg(test)]
mod tests;

use super::stripe::{extract_stripe, StripeError, StripeParams};
use super::triangulate::{check_frame_size, triangulate, TriangulationError, TriangulationParams};
use super::{Profile, ProfilePoint};
use dsloc_hal::problems::Problems;
use dsloc_hal::{LaserCameraCalibration, LaserFrame};
use serde::{Deserialize, Serialize};

/// Parameters of profile building (`[laser.profile]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProfileParams {
    /// A point farther than this (mm) from both its neighbours in bearing order is an isolated
    /// outlier and is removed. Default 50 mm.
    pub outlier_mm: f64,
    /// Consecutive points farther apart than this (mm) break the profile into pieces; no
    /// segment or corner spans a break. Default 100 mm.
    pub max_gap_mm: f64,
    /// A piece is split at its point farthest from the chord between its ends while that point
    /// is farther than this, mm. Default 20 mm.
    pub split_mm: f64,
    /// Neighbouring pieces are merged back while one line fits their union with an rms
    /// residual within this, mm. Default 4 mm.
    pub merge_rms_mm: f64,
    /// Fewest points a segment needs; shorter pieces are left out of the segments (their points
    /// stay in the profile). Default 8.
    pub min_segment_points: usize,
    /// Consecutive segments make a corner when they turn by at least this angle, degrees.
    /// Default 30°.
    pub min_corner_angle_deg: f64,
    /// ... and their fitted lines meet within this distance (mm) of both segments' facing
    /// ends; farther off it is a step (an occlusion edge), not a corner. Default 40 mm.
    pub corner_max_offset_mm: f64,
    /// A frame whose profile has fewer points than this is unusable. Default 20.
    pub min_profile_points: usize,
}

impl Default for ProfileParams {
    fn default() -> Self {
        ProfileParams {
            outlier_mm: 50.0,
            max_gap_mm: 100.0,
            split_mm: 20.0,
            merge_rms_mm: 4.0,
            min_segment_points: 8,
            min_corner_angle_deg: 30.0,
            corner_max_offset_mm: 40.0,
            min_profile_points: 20,
        }
    }
}

impl ProfileParams {
    /// Every problem as `(key path, reason)`, keys prefixed with `key_prefix` (e.g.
    /// `"laser.profile"`); empty when the parameters are usable.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let positive = [
            ("outlier_mm", self.outlier_mm),
            ("max_gap_mm", self.max_gap_mm),
            ("split_mm", self.split_mm),
            ("merge_rms_mm", self.merge_rms_mm),
            ("corner_max_offset_mm", self.corner_max_offset_mm),
        ];
        for (key, v) in positive {
            p.check(key, v.is_finite() && v > 0.0, "must be a positive number");
        }
        let n = self.min_segment_points;
        p.check("min_segment_points", n >= 2, "must be at least 2");
        let a = self.min_corner_angle_deg;
        p.check("min_corner_angle_deg", a > 0.0 && a < 180.0, "must be within (0, 180)");
        p.into_vec()
    }
}

/// Build the profile of `points`: order by bearing (right to left), drop isolated outliers,
/// break at gaps, split-and-merge each piece into line segments and find its corners.
pub fn build_profile(points: Vec<ProfilePoint>, params: &ProfileParams) -> Profile {
    let mut points: Vec<ProfilePoint> =
        points.into_iter().filter(|p| p.z_mm.is_finite() && p.y_mm.is_finite()).collect();
    points.sort_by(|a, b| a.y_mm.atan2(a.z_mm).total_cmp(&b.y_mm.atan2(b.z_mm)));
    let points = drop_isolated(points, params.outlier_mm);
    let mut segments = Vec::new();
    let mut corners = Vec::new();
    let mut start = 0;
    for i in 1..=points.len() {
        let gap = match (points.get(i - 1), points.get(i)) {
            (Some(a), Some(b)) => dist(a, b) > params.max_gap_mm,
            _ => true,
        };
        if gap {
            lines::segments_and_corners(&points, start, i - 1, params, &mut segments, &mut corners);
            start = i;
        }
    }
    Profile { points, segments, corners }
}

fn dist(a: &ProfilePoint, b: &ProfilePoint) -> f64 {
    (a.z_mm - b.z_mm).hypot(a.y_mm - b.y_mm)
}

/// The points that lie within `max_mm` of at least one neighbour.
fn drop_isolated(points: Vec<ProfilePoint>, max_mm: f64) -> Vec<ProfilePoint> {
    let near = |i: usize, j: Option<usize>| match (points.get(i), j.and_then(|j| points.get(j))) {
        (Some(a), Some(b)) => dist(a, b) <= max_mm,
        _ => false,
    };
    let keep: Vec<bool> =
        (0..points.len()).map(|i| near(i, i.checked_sub(1)) || near(i, Some(i + 1))).collect();
    points.into_iter().zip(keep).filter_map(|(p, k)| k.then_some(p)).collect()
}

/// Why a laser frame gave no usable profile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LaserError {
    /// Stripe extraction failed.
    #[error("stripe extraction: {0}")]
    Stripe(#[from] StripeError),
    /// The calibration cannot triangulate this frame.
    #[error("triangulation: {0}")]
    Triangulation(#[from] TriangulationError),
    /// Too few points survived the gates to make a profile.
    #[error("laser profile has {found} points, {needed} needed")]
    TooFewPoints {
        /// Points in the profile.
        found: usize,
        /// The configured minimum.
        needed: usize,
    },
}

/// The whole laser path up to the profile: stripe, triangulation, profile.
pub fn profile_from_frame(
    frame: &LaserFrame,
    calib: &LaserCameraCalibration,
    stripe: &StripeParams,
    triangulation: &TriangulationParams,
    profile: &ProfileParams,
) -> Result<Profile, LaserError> {
    check_frame_size(calib, frame.laser_on.width(), frame.laser_on.height())?;
    let peaks = extract_stripe(&frame.laser_on, frame.laser_off.as_ref(), stripe)?;
    let points = triangulate(&peaks, calib, triangulation)?;
    let built = build_profile(points, profile);
    if built.points.len() < profile.min_profile_points {
        return Err(LaserError::TooFewPoints {
            found: built.points.len(),
            needed: profile.min_profile_points,
        });
    }
    tracing::debug!(
        seq = frame.meta.seq,
        points = built.points.len(),
        segments = built.segments.len(),
        corners = built.corners.len(),
        "laser profile"
    );
    Ok(built)
}
