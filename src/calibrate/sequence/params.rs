//! The parameters of `dsloc calibrate extrinsics-sequence`: the board, the camera, its given
//! height and the acceptance rules.

use super::error::SequenceError;
use dsloc_hal::Intrinsics;

/// The board, the camera's intrinsics and height, and the acceptance rules.
#[derive(Debug, Clone)]
pub struct SequenceParams {
    /// Inner corners along the board's x axis.
    pub cols: u32,
    /// Inner corners along the board's y axis.
    pub rows: u32,
    /// Side of a square, mm.
    pub square_mm: f64,
    /// The camera's intrinsics (from its calibration).
    pub intrinsics: Intrinsics,
    /// The camera's height above the floor, mm: planar motion cannot tell it.
    pub height_mm: f64,
    /// Fewest usable images (default 4; at least 3: a turn and a straight move).
    pub min_views: usize,
    /// Images whose corners reproject worse than this after PnP are rejected, px (default 1).
    pub max_rms_px: f64,
    /// Turns smaller than this give no rotation axis, degrees (default 5).
    pub min_turn_deg: f64,
    /// The least yaw sensitivity of the moves: the smallest singular value of the closed
    /// form's system, mm per radian (default 300). Turns alone give a few (the PnP noise); the
    /// default sequence (7 images, one 300 mm straight move) about 1000, a 100 mm move 350.
    pub min_sensitivity_mm: f64,
    /// Refine the closed form on the corners' pixels (default true).
    pub refine: bool,
    /// The odometry's error per step between consecutive images, σ in mm (Z and Y) and
    /// degrees (θ), for the refinement (default 1 mm, 0.2°); both 0: held exact.
    pub odometry_sigma: (f64, f64),
}

impl SequenceParams {
    /// Parameters with the default acceptance rules.
    pub fn new(
        cols: u32,
        rows: u32,
        square_mm: f64,
        intrinsics: Intrinsics,
        height_mm: f64,
    ) -> Self {
        SequenceParams {
            cols,
            rows,
            square_mm,
            intrinsics,
            height_mm,
            min_views: 4,
            max_rms_px: 1.0,
            min_turn_deg: 5.0,
            min_sensitivity_mm: 300.0,
            refine: true,
            odometry_sigma: (1.0, 0.2),
        }
    }

    pub(crate) fn check(&self) -> Result<(), SequenceError> {
        let bad = |key: &str, reason: String| {
            Err(SequenceError::InvalidParams { key: key.into(), reason })
        };
        let board = format!("{}x{}", self.cols, self.rows);
        if !((2..=100).contains(&self.cols) && (2..=100).contains(&self.rows)) {
            return bad("--board", format!("{board}: 2..=100 inner corners each way"));
        }
        if (self.cols + self.rows).is_multiple_of(2) {
            return bad("--board", format!("{board}: a half turn maps this pattern onto itself, so its orientation is ambiguous; use one odd and one even count (e.g. 9x6)"));
        }
        if !(self.square_mm.is_finite() && self.square_mm > 0.0) {
            return bad("--square", format!("{} mm must be positive", self.square_mm));
        }
        if !(self.height_mm.is_finite() && self.height_mm > 0.0 && self.height_mm <= 1e4) {
            return bad("--height-mm", format!("{} mm must be within (0, 10000]", self.height_mm));
        }
        if self.min_views < 3 {
            return bad(
                "--min-views",
                format!("{}: at least 3 (a turn and a straight move)", self.min_views),
            );
        }
        let (mm, deg) = self.odometry_sigma;
        let exact = mm == 0.0 && deg == 0.0;
        if !(exact || (mm.is_finite() && mm > 0.0 && deg.is_finite() && deg > 0.0)) {
            return bad("--odometry-sigma", format!("{mm},{deg}: both > 0, or both 0 (exact)"));
        }
        if !(self.min_turn_deg > 0.0 && self.min_turn_deg < 90.0) {
            return bad("min_turn_deg", format!("{} must be within (0, 90)", self.min_turn_deg));
        }
        Ok(())
    }
}
