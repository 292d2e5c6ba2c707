//! The validation gate: an estimate the odometry makes implausible is a false match, not
//! evidence. Wheels slip by a few percent; a sensor in a wrong minimum is off by far more.
//!
//! A wrong minimum closer than that (TrICP on a short profile, 20 mm off on a turn) passes the
//! gate, and Dempster's rule then follows whichever sensor's model is sharper, right or wrong.
//! So two estimates that disagree beyond their error models are arbitrated: they cannot both be
//! right, and the odometry, too weak to fuse, is enough to tell which one is off.

use super::params::{axis_difference, FusionParams, MoveKind, SensorModel};
use super::{Evidence, Source};
use dsloc_hal::Pose2;

/// Why an estimate was left out.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Gated {
    /// It lies outside the gate around the odometry on `axis`.
    #[error("{axis} is {sigmas:.1} σ of the odometry from it (gate {gate:.1} σ)")]
    Odometry { axis: &'static str, sigmas: f64, gate: f64 },
    /// It disagrees with the other sensor's estimate by `sigmas` of their error models on
    /// `axis`, more than `limit`, and at `odds` to 1 (from the two Us and the odometry) it is
    /// the one that is wrong.
    // Short: the step report carries 63 ASCII bytes of it.
    #[error("outvoted, {axis} {sigmas:.1} σ off {other} (limit {limit:.0}), odds {odds:.0}:1")]
    Outvoted { axis: &'static str, sigmas: f64, limit: f64, other: &'static str, odds: f64 },
}

/// The three axes of `estimate − reference − bias` over σ, named as in the messages.
/// Tz and Ty in mm, θ in degrees, as the error models.
fn residuals(
    estimate: &Pose2,
    reference: &Pose2,
    bias: [f64; 3],
    sigma: [f64; 3],
) -> [(&'static str, f64); 3] {
    let d = axis_difference(estimate, reference);
    let z = |i: usize| (d[i] - bias[i]) / sigma[i];
    [("Tz", z(0)), ("Ty", z(1)), ("θ", z(2))]
}

fn means(m: &SensorModel) -> [f64; 3] {
    [m.tz_mm.mean, m.ty_mm.mean, m.theta_deg.mean]
}

fn sigmas(m: &SensorModel) -> [f64; 3] {
    [m.tz_mm.sigma, m.ty_mm.sigma, m.theta_deg.sigma]
}

/// `Ok` when `estimate` lies within the gate around `odometry` on every axis.
pub fn gate(estimate: &Pose2, odometry: &Pose2, params: &FusionParams) -> Result<(), Gated> {
    let g = params.gate_sigmas;
    if g == 0.0 {
        return Ok(());
    }
    let m = &params.odometry.model;
    match residuals(estimate, odometry, means(m), sigmas(m))
        .into_iter()
        .find(|(_, z)| z.is_nan() || z.abs() > g)
    {
        Some((axis, z)) => Err(Gated::Odometry { axis, sigmas: z.abs(), gate: g }),
        None => Ok(()),
    }
}

/// Odds at which the odometry's arbitration is taken: 3 to 1 that the sensor left out is the
/// one in a wrong minimum. Below that the odometry cannot tell, and Dempster's rule decides.
pub const ARBITRATION_ODDS: f64 = 3.0;

/// Which of the laser's and the vision's estimates of a move of odometry `odometry` to leave
/// out, if they disagree: when, on some axis, their bias-corrected difference exceeds
/// `[fusion] disagreement_sigmas` × the σ of the two models combined, they cannot both be
/// right. Each is the wrong one with prior odds U / (1 − U) (U is the share of a sensor's
/// estimates that are outliers), times the odometry's likelihood ratio (the residuals over the
/// odometry model's σ); the sensor left out is the one whose odds reach [`ARBITRATION_ODDS`].
/// `None` when they agree, when the odds are too even, or when the check is off (0).
pub fn arbitrate(
    laser: &Evidence,
    vision: &Evidence,
    odometry: &Pose2,
    params: &FusionParams,
) -> Option<(Source, Gated)> {
    let limit = params.disagreement_sigmas;
    if limit == 0.0 {
        return None;
    }
    let kind = MoveKind::of(odometry);
    let (l, v) = (params.model(Source::Laser, kind), params.model(Source::Vision, kind));
    let (bl, bv, bo) = (means(&l), means(&v), means(&params.odometry.model));
    let (sl, sv) = (sigmas(&l), sigmas(&v));
    // laser − vision − (bias_l − bias_v): the difference of the two unbiased estimates.
    let combined = std::array::from_fn(|i| sl[i].hypot(sv[i]));
    let apart =
        residuals(&laser.motion, &vision.motion, std::array::from_fn(|i| bl[i] - bv[i]), combined);
    let (axis, z) = apart.into_iter().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    if z.abs() <= limit {
        return None;
    }
    let so = sigmas(&params.odometry.model);
    // Each unbiased estimate against the odometry less its own bias.
    let squared = |e: &Evidence, own: [f64; 3]| {
        let r = residuals(&e.motion, odometry, std::array::from_fn(|i| own[i] + bo[i]), so);
        r.iter().map(|(_, z)| z * z).sum::<f64>()
    };
    let prior = |u: f64| u / (1.0 - u);
    // Odds that the laser is the wrong one, against the vision.
    let odds = prior(laser.uncertainty) / prior(vision.uncertainty)
        * (0.5 * (squared(laser, bl) - squared(vision, bv))).exp();
    let why = |other, odds| Gated::Outvoted { axis, sigmas: z.abs(), limit, other, odds };
    if odds >= ARBITRATION_ODDS {
        Some((Source::Laser, why("vision", odds)))
    } else if odds <= 1.0 / ARBITRATION_ODDS {
        Some((Source::Vision, why("laser", 1.0 / odds)))
    } else {
        None // too even to tell, or NaN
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
        let Err(Gated::Odometry { axis, sigmas, .. }) =
            gate(&Pose2::new(885.0, 0.0, 16f64.to_radians()), &odo, &p)
        else {
            panic!("a wrong minimum passed the gate")
        };
        assert_eq!(axis, "θ");
        assert!((sigmas - 8.0).abs() < 1e-9);
        assert!(gate(&Pose2::new(f64::NAN, 0.0, 0.0), &odo, &p).is_err());
        let off = FusionParams { gate_sigmas: 0.0, ..p };
        assert_eq!(gate(&Pose2::new(5000.0, 0.0, 3.0), &odo, &off), Ok(()));
    }

    /// The paper's models, unbiased, so that the figures read directly.
    fn unbiased() -> FusionParams {
        let mut p = FusionParams::default();
        for m in [&mut p.laser, &mut p.vision] {
            m.tz_mm.mean = 0.0;
            m.theta_deg.mean = 0.0;
        }
        p
    }

    fn laser(motion: Pose2, uncertainty: f64) -> Evidence {
        Evidence { source: Source::Laser, motion, uncertainty }
    }

    fn vision(motion: Pose2, uncertainty: f64) -> Evidence {
        Evidence { source: Source::Vision, motion, uncertainty }
    }

    #[test]
    fn agreeing_sensors_are_both_kept() {
        let p = FusionParams { disagreement_sigmas: 3.0, ..unbiased() }; // Tz σ 11.7 mm combined
        let odo = Pose2::new(500.0, 0.0, 0.0);
        let (l, v) = (Pose2::new(520.0, 0.0, 0.0), Pose2::new(490.0, 0.0, 0.0)); // 2.6 σ apart
        assert_eq!(arbitrate(&laser(l, 0.2), &vision(v, 0.2), &odo, &p), None);
    }

    #[test]
    fn the_odometry_outvotes_the_sensor_in_a_wrong_minimum() {
        let p = FusionParams { disagreement_sigmas: 2.0, ..unbiased() };
        let truth = Pose2::new(0.0, 0.0, 40f64.to_radians());
        let odo = Pose2::new(2.0, -1.0, 41f64.to_radians());
        // TrICP 30 mm and 5° off, SIFT right: Tz is 30 / 11.7 = 2.6 σ apart. The odometry's
        // likelihood ratio is e^2.8: residuals (1.4, 2) σ against (0.1, 0.5) σ.
        let wrong = Pose2::new(30.0, 0.0, 45f64.to_radians());
        let Some((Source::Laser, Gated::Outvoted { axis, other, odds, .. })) =
            arbitrate(&laser(wrong, 0.2), &vision(truth, 0.2), &odo, &p)
        else {
            panic!("the laser was not outvoted")
        };
        assert_eq!((axis, other), ("Tz", "vision"));
        assert!(odds > 10.0, "{odds}");
        let worst = Gated::Outvoted { axis: "θ", sigmas: 12345.6, limit: 5.0, other, odds: 1e4 };
        let report = format!("gated: {worst}");
        assert!(report.chars().count() <= 63, "cut in the step report: {report}");
        // The other way round, the vision is the one left out.
        let swapped = arbitrate(&laser(truth, 0.2), &vision(wrong, 0.2), &odo, &p);
        assert!(matches!(swapped, Some((Source::Vision, _))), "{swapped:?}");
        // A laser with U 0.9 against a vision with U 0.1 is the likelier wrong one, even where
        // the odometry cannot tell: halfway between them.
        let halfway = Pose2::new(15.0, 0.0, 42.5f64.to_radians());
        let by_u = arbitrate(&laser(wrong, 0.9), &vision(truth, 0.1), &halfway, &p);
        assert!(matches!(by_u, Some((Source::Laser, _))), "{by_u:?}");
        // With even Us there, the odds are even and Dempster's rule decides.
        assert_eq!(arbitrate(&laser(wrong, 0.2), &vision(truth, 0.2), &halfway, &p), None);
        let off = FusionParams { disagreement_sigmas: 0.0, ..p };
        assert_eq!(arbitrate(&laser(wrong, 0.2), &vision(truth, 0.2), &odo, &off), None);
    }

    #[test]
    fn the_bias_difference_is_not_a_disagreement() {
        let mut p = FusionParams { disagreement_sigmas: 3.0, ..unbiased() };
        p.laser.tz_mm.mean = 50.0; // the laser reads 50 mm long
        let odo = Pose2::new(500.0, 0.0, 0.0);
        let (l, v) = (Pose2::new(550.0, 0.0, 0.0), Pose2::new(500.0, 0.0, 0.0));
        assert_eq!(arbitrate(&laser(l, 0.2), &vision(v, 0.2), &odo, &p), None);
        let nan = Pose2::new(f64::NAN, 0.0, 0.0);
        let e = arbitrate(&laser(nan, 0.2), &vision(v, 0.2), &odo, &p);
        assert_eq!(e, None, "NaN is the gate's to catch");
    }
}
