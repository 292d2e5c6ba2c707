//! The validation gate: an estimate the odometry makes implausible is a false match, not
//! evidence. Wheels slip by a few percent; a sensor in a wrong minimum is off by far more.

use super::params::FusionParams;
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::Pose2;

/// Why an estimate was left out.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{axis} is {sigmas:.1} σ of the odometry from it (gate {gate:.1} σ)")]
pub struct Gated {
    pub axis: &'static str,
    pub sigmas: f64,
    pub gate: f64,
}

/// `Ok` when `estimate` lies within the gate around `odometry` on every axis.
pub fn gate(estimate: &Pose2, odometry: &Pose2, params: &FusionParams) -> Result<(), Gated> {
    let g = params.gate_sigmas;
    if g == 0.0 {
        return Ok(());
    }
    let m = &params.odometry.model;
    let axes = [
        ("Tz", (estimate.z_mm - odometry.z_mm - m.tz_mm.mean) / m.tz_mm.sigma),
        ("Ty", (estimate.y_mm - odometry.y_mm - m.ty_mm.mean) / m.ty_mm.sigma),
        (
            "θ",
            (wrap_angle(estimate.theta_rad - odometry.theta_rad).to_degrees() - m.theta_deg.mean)
                / m.theta_deg.sigma,
        ),
    ];
    match axes.into_iter().find(|(_, z)| z.is_nan() || z.abs() > g) {
        Some((axis, z)) => Err(Gated { axis, sigmas: z.abs(), gate: g }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slip_passes_a_wrong_minimum_does_not() {
        let p = FusionParams::default(); // odometry σ 20 mm, 2°; gate 5 σ
        let odo = Pose2::new(800.0, 0.0, 0.0);
        assert_eq!(gate(&Pose2::new(824.0, 5.0, 0.02), &odo, &p), Ok(()));
        let wrong = gate(&Pose2::new(885.0, 0.0, 16f64.to_radians()), &odo, &p).unwrap_err();
        assert_eq!(wrong.axis, "θ");
        assert!((wrong.sigmas - 8.0).abs() < 1e-9);
        assert!(gate(&Pose2::new(f64::NAN, 0.0, 0.0), &odo, &p).is_err());
        let off = FusionParams { gate_sigmas: 0.0, ..p };
        assert_eq!(gate(&Pose2::new(5000.0, 0.0, 3.0), &odo, &off), Ok(()));
    }
}
