//! Stripe extraction (paper, section 3): the laser line's sub-pixel row in every image column
//! of a laser frame, with the laser-off frame subtracted when there is one.
//!
//! The noise level is estimated once per frame, robustly, from the median absolute deviation of
//! vertical neighbour differences (insensitive to the stripe and to smooth ambient shading), and
//! every threshold is relative to it, so the same parameters work at any exposure.

mod column;
#[cfg(test)]
mod tests;

use dsloc_hal::problems::Problems;
use dsloc_hal::GrayImage;
use serde::{Deserialize, Serialize};

/// Parameters of stripe extraction (`[laser.stripe]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StripeParams {
    /// A column's brightest pixel is the stripe only if it stands at least this many times the
    /// frame's noise level (standard deviation, gray levels) above the local background.
    /// Default 6.
    pub threshold_sigma: f64,
    /// ... and at least this many gray levels above it, whatever the noise. Default 12.
    pub min_peak_height: f64,
    /// Half-width, pixels, of the window around the brightest pixel that the sub-pixel
    /// Gaussian fit uses. Default 2.
    pub fit_half_window_px: u32,
    /// Widest plausible stripe, pixels at half maximum; wider blobs (saturation, specular
    /// reflections) give no point. Default 10.
    pub max_stripe_width_px: u32,
    /// A column whose second, separate peak reaches this fraction of its brightest one is
    /// ambiguous and gives no point. Default 0.6.
    pub ambiguity_ratio: f64,
    /// Share of the columns that may be ambiguous before the whole frame is rejected as noise.
    /// Default 0.25.
    pub max_ambiguous_share: f64,
    /// Subtract the laser-off frame (saturating) when the capture has one. Default true.
    pub ambient_subtraction: bool,
}

impl Default for StripeParams {
    fn default() -> Self {
        StripeParams {
            threshold_sigma: 6.0,
            min_peak_height: 12.0,
            fit_half_window_px: 2,
            max_stripe_width_px: 10,
            ambiguity_ratio: 0.6,
            max_ambiguous_share: 0.25,
            ambient_subtraction: true,
        }
    }
}

impl StripeParams {
    /// Every problem as `(key path, reason)`, keys prefixed with `key_prefix` (e.g.
    /// `"laser.stripe"`); empty when the parameters are usable.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let t = self.threshold_sigma;
        p.check("threshold_sigma", t.is_finite() && t > 0.0, "must be a positive number");
        let m = self.min_peak_height;
        p.check("min_peak_height", (0.0..=255.0).contains(&m), "must be within 0..=255");
        let w = self.fit_half_window_px;
        p.check("fit_half_window_px", (1..=10).contains(&w), "must be within 1..=10");
        let s = self.max_stripe_width_px;
        p.check("max_stripe_width_px", (1..=100).contains(&s), "must be within 1..=100");
        let r = self.ambiguity_ratio;
        p.check("ambiguity_ratio", r > 0.0 && r <= 1.0, "must be within (0, 1]");
        let a = self.max_ambiguous_share;
        p.check("max_ambiguous_share", (0.0..=1.0).contains(&a), "must be within 0..=1");
        p.into_vec()
    }
}

/// The stripe in one image column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripePeak {
    /// Image column (pixel centres at integer coordinates, as OpenCV).
    pub column: u32,
    /// Sub-pixel row of the stripe centre.
    pub row: f64,
    /// Peak height above the local background, gray levels.
    pub height: f64,
    /// Peak height over the frame's noise level (≥ the threshold).
    pub quality: f64,
}

/// Why a laser frame gave no stripe.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StripeError {
    /// The laser-off frame's size differs from the laser-on frame's.
    #[error("laser-off frame is {off_width}x{off_height}, laser-on frame {on_width}x{on_height}")]
    SizeMismatch {
        /// Laser-on frame width, pixels.
        on_width: u32,
        /// Laser-on frame height, pixels.
        on_height: u32,
        /// Laser-off frame width, pixels.
        off_width: u32,
        /// Laser-off frame height, pixels.
        off_height: u32,
    },
    /// The frame carries no signal: empty, or (nearly) uniform (lens cap, dead sensor).
    #[error("blank laser frame ({width}x{height}, gray levels {min}..={max})")]
    Blank {
        /// Frame width, pixels.
        width: u32,
        /// Frame height, pixels.
        height: u32,
        /// Darkest pixel.
        min: u8,
        /// Brightest pixel.
        max: u8,
    },
    /// Most of the frame is at 255 (overexposed, or the camera sees the laser directly).
    #[error("laser frame saturated: {:.0}% of the pixels at 255", share * 100.0)]
    Saturated {
        /// Share of the pixels at 255.
        share: f64,
    },
    /// No column shows a stripe above the threshold.
    #[error("no laser stripe found (noise level {noise_level:.1} gray levels)")]
    NoStripe {
        /// The frame's estimated noise level, gray levels.
        noise_level: f64,
    },
    /// The frame is too noisy to tell a stripe: too many columns with several comparable
    /// peaks (striped noise, interference), or a noise level no stripe can stand out from.
    #[error(
        "laser frame too noisy: {ambiguous_columns} of {columns} columns ambiguous, \
         noise level {noise_level:.1} gray levels"
    )]
    Noise {
        /// The frame's estimated noise level, gray levels.
        noise_level: f64,
        /// Columns rejected for having two comparable peaks.
        ambiguous_columns: usize,
        /// Columns in the frame.
        columns: usize,
    },
}

/// Frames with more than this share of pixels at 255 are saturated.
const SATURATED_SHARE: f64 = 0.5;
/// Noise floor, gray levels: 8-bit quantization alone leaves about this much.
const MIN_NOISE: f64 = 0.5;

/// The laser stripe in each column of `on` at sub-pixel precision, in column
/// order; columns without a (clear) stripe give no peak. `off`, the laser-off view, is
/// subtracted when given and `params.ambient_subtraction` is set.
pub fn extract_stripe(
    on: &GrayImage,
    off: Option<&GrayImage>,
    params: &StripeParams,
) -> Result<Vec<StripePeak>, StripeError> {
    let (w, h) = (on.width(), on.height());
    let off = off.filter(|_| params.ambient_subtraction);
    if let Some(off) = off {
        if (off.width(), off.height()) != (w, h) {
            return Err(StripeError::SizeMismatch {
                on_width: w,
                on_height: h,
                off_width: off.width(),
                off_height: off.height(),
            });
        }
    }
    let px = on.as_slice();
    let (min, max) = px.iter().fold((255u8, 0u8), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if px.is_empty() {
        return Err(StripeError::Blank { width: w, height: h, min: 0, max: 0 });
    }
    let share = px.iter().filter(|&&v| v == 255).count() as f64 / px.len() as f64;
    if share > SATURATED_SHARE {
        return Err(StripeError::Saturated { share });
    }
    if f64::from(max - min) < params.min_peak_height.max(1.0) {
        return Err(StripeError::Blank { width: w, height: h, min, max });
    }
    let (work, noise) = column::Work::new(on, off);
    let noise_level = noise.max(MIN_NOISE);
    let columns = w as usize;
    if params.threshold_sigma * noise_level >= 255.0 {
        return Err(StripeError::Noise { noise_level, ambiguous_columns: 0, columns });
    }
    let finder = column::Finder::new(params, noise_level, off.is_some());
    let mut peaks = Vec::with_capacity(columns);
    let mut ambiguous = 0usize;
    for c in 0..work.width() {
        match finder.find(&work, c) {
            column::Outcome::Peak { row, height } => peaks.push(StripePeak {
                column: c as u32,
                row,
                height,
                quality: height / noise_level,
            }),
            column::Outcome::Ambiguous => ambiguous += 1,
            column::Outcome::None => {}
        }
    }
    let too_many = ambiguous as f64 > params.max_ambiguous_share * columns as f64;
    if too_many && ambiguous >= peaks.len() {
        return Err(StripeError::Noise { noise_level, ambiguous_columns: ambiguous, columns });
    }
    if peaks.is_empty() {
        return Err(StripeError::NoStripe { noise_level });
    }
    tracing::trace!(peaks = peaks.len(), ambiguous, noise_level, "stripe extracted");
    Ok(peaks)
}

/// Median absolute deviation of the values in `hist` (bin `i` holds value `i - offset`),
/// interpolated within bins; 0 for an empty histogram.
fn mad(hist: &[u32], offset: usize) -> f64 {
    let total: u64 = hist.iter().map(|&n| u64::from(n)).sum();
    if total == 0 {
        return 0.0;
    }
    let median = quantile_bin(hist, total) - offset as f64;
    let m = median.round() as i64;
    let mut dev = vec![0u32; hist.len() + 1];
    for (i, &n) in hist.iter().enumerate() {
        let d = (i as i64 - offset as i64 - m).unsigned_abs() as usize;
        if let Some(b) = dev.get_mut(d) {
            *b += n;
        }
    }
    quantile_bin(&dev, total).max(0.0)
}

/// The median of a histogram of integer values `0..len`, linearly interpolated within its bin.
fn quantile_bin(hist: &[u32], total: u64) -> f64 {
    let half = total as f64 / 2.0;
    let mut below = 0.0;
    for (i, &n) in hist.iter().enumerate() {
        let n = f64::from(n);
        if below + n >= half && n > 0.0 {
            return i as f64 - 0.5 + (half - below) / n;
        }
        below += n;
    }
    hist.len() as f64
}
