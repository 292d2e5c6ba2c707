//! Errors against the ground truth and their statistics; error models fitted from them, as
//! the paper fitted its Gaussian curves (Steps 3–4).

use crate::fusion::{ErrorModel, SensorModel};

/// estimate − truth: [Tz mm, Ty mm, θ °].
pub use crate::fusion::axis_difference as step_error;

/// Mean and sample standard deviation; NaN where undefined (no value; one value's σ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
    pub n: usize,
}

impl MeanSd {
    pub fn of(v: &[f64]) -> MeanSd {
        let n = v.len();
        let mean = if n == 0 { f64::NAN } else { v.iter().sum::<f64>() / n as f64 };
        let sd = if n < 2 {
            f64::NAN
        } else {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        MeanSd { mean, sd, n }
    }
}

/// Floors on a fitted σ: Tz and Ty mm, θ degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaFloors {
    pub mm: f64,
    pub deg: f64,
}

impl Default for SigmaFloors {
    fn default() -> Self {
        SigmaFloors { mm: 0.2, deg: 0.01 }
    }
}

/// A sensor's error model fitted to its errors ([`step_error`] of each estimate); `None`
/// with fewer than two.
pub fn fit_sensor_model(errors: &[[f64; 3]], floors: SigmaFloors) -> Option<SensorModel> {
    let axis = |k: usize, floor| {
        let e: Vec<f64> = errors.iter().map(|e| e[k]).collect();
        ErrorModel::fit(&e, floor)
    };
    Some(SensorModel {
        tz_mm: axis(0, floors.mm)?,
        ty_mm: axis(1, floors.mm)?,
        theta_deg: axis(2, floors.deg)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsloc_hal::Pose2;

    #[test]
    fn statistics_of_small_samples() {
        let m = MeanSd::of(&[1.0, 3.0]);
        assert_eq!((m.mean, m.n), (2.0, 2));
        assert!((m.sd - 2f64.sqrt()).abs() < 1e-12);
        assert!(MeanSd::of(&[1.0]).sd.is_nan());
        let e = step_error(&Pose2::new(1.0, 0.0, 0.01), &Pose2::new(0.5, 0.0, 0.0));
        assert!((e[0] - 0.5).abs() < 1e-12 && (e[2] - 0.01f64.to_degrees()).abs() < 1e-12);
        assert!(fit_sensor_model(&[[0.0; 3]], SigmaFloors::default()).is_none());
    }
}
