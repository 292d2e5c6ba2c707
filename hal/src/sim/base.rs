//! The simulated base: executes moves with slip and noise, keeps the ground truth.
//!
//! The encoders see the wheels turn by the commanded amount (plus encoder noise); the floor
//! lets the base slip and drift, which the encoders cannot see. So odometry and truth differ
//! by the slip and drift modelled here, as on the real robot.

use super::truth::GroundTruth;
use crate::clock;
use crate::geometry::Pose2;
use crate::wheel::{Move, Odometry};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Slip, drift and speed of the simulated base (the `[sim.base]` table). All σ are standard
/// deviations of zero-mean Gaussian errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseSimParams {
    /// σ of the true distance travelled, as a fraction of the commanded distance.
    pub translate_slip_frac: f64,
    /// σ of the sideways drift of a translation, in mm per metre travelled.
    pub lateral_drift_mm_per_m: f64,
    /// σ of the heading change of a translation, in degrees per metre travelled.
    pub heading_drift_deg_per_m: f64,
    /// σ of the true rotation, as a fraction of the commanded angle.
    pub rotate_slip_frac: f64,
    /// σ of an extra heading error of every rotation, in degrees, whatever its size.
    pub heading_drift_deg_per_rotation: f64,
    /// σ of the encoders' own error on the distance of a translation, in mm.
    pub encoder_noise_mm: f64,
    /// σ of the encoders' own error on the angle of a rotation, in degrees.
    pub encoder_noise_deg: f64,
    /// Translation speed, mm/s.
    pub speed_mm_s: f64,
    /// Rotation rate, degrees/s.
    pub turn_rate_deg_s: f64,
    /// Multiplies every move's duration: 1.0 is real time, tests use 0.01.
    pub time_scale: f64,
    /// Seed of the noise; the same seed gives the same moves.
    pub seed: u64,
}

impl Default for BaseSimParams {
    fn default() -> Self {
        BaseSimParams {
            translate_slip_frac: 0.02,
            lateral_drift_mm_per_m: 10.0,
            heading_drift_deg_per_m: 1.0,
            rotate_slip_frac: 0.02,
            heading_drift_deg_per_rotation: 0.3,
            encoder_noise_mm: 0.5,
            encoder_noise_deg: 0.05,
            speed_mm_s: 400.0,
            turn_rate_deg_s: 60.0,
            time_scale: 1.0,
            seed: 1,
        }
    }
}

impl BaseSimParams {
    /// Problems with the values, as (key path under `key_prefix`, reason); empty when fine.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = crate::problems::Problems::new(key_prefix);
        let sigmas = [
            ("translate_slip_frac", self.translate_slip_frac),
            ("lateral_drift_mm_per_m", self.lateral_drift_mm_per_m),
            ("heading_drift_deg_per_m", self.heading_drift_deg_per_m),
            ("rotate_slip_frac", self.rotate_slip_frac),
            ("heading_drift_deg_per_rotation", self.heading_drift_deg_per_rotation),
            ("encoder_noise_mm", self.encoder_noise_mm),
            ("encoder_noise_deg", self.encoder_noise_deg),
            ("time_scale", self.time_scale),
        ];
        for (key, v) in sigmas {
            p.check(key, v.is_finite() && v >= 0.0, "must be a finite number ≥ 0");
        }
        for (key, v) in [("speed_mm_s", self.speed_mm_s), ("turn_rate_deg_s", self.turn_rate_deg_s)]
        {
            p.check(key, v.is_finite() && v > 0.0, "must be a finite number > 0");
        }
        p.into_vec()
    }
}

/// One move as the simulator will carry it out, sampled in advance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedMove {
    /// The true motion, in the frame of the start pose.
    pub truth: Pose2,
    /// What the encoders will report for the whole move.
    pub odometry: Pose2,
    /// How long the move takes, time scale applied.
    pub duration: Duration,
}

/// A fraction `f` of a motion, along the same arc.
pub fn partial(m: &Pose2, f: f64) -> Pose2 {
    let f = f.clamp(0.0, 1.0);
    Pose2::new(m.z_mm * f, m.y_mm * f, m.theta_rad * f)
}

/// The simulated base. Deterministic from `params.seed`.
#[derive(Debug)]
pub struct SimBase {
    params: BaseSimParams,
    truth: GroundTruth,
    rng: Pcg64,
}

impl SimBase {
    /// A base that moves `truth`.
    pub fn new(params: BaseSimParams, truth: GroundTruth) -> Self {
        let rng = Pcg64::seed_from_u64(params.seed);
        SimBase { params, truth, rng }
    }

    /// The parameters.
    pub fn params(&self) -> &BaseSimParams {
        &self.params
    }

    /// The ground truth this base moves.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        n * sigma
    }

    /// Sample how `mv` will go, without moving. Draws the same random numbers for every move
    /// kind, so a sequence of moves is reproducible from the seed.
    pub fn plan(&mut self, mv: Move) -> PlannedMove {
        let p = self.params;
        let [a, b, c] = [self.gauss(1.0), self.gauss(1.0), self.gauss(1.0)];
        let enc = self.gauss(1.0);
        let (truth, odometry, secs) = match mv {
            Move::Translate { mm } => {
                let d = mm.abs() / 1000.0;
                let along = mm * (1.0 + a * p.translate_slip_frac);
                let heading = (b * p.heading_drift_deg_per_m * d).to_radians();
                let lateral = c * p.lateral_drift_mm_per_m * d;
                // The heading turns gradually: on average the path points half-way.
                let (s, co) = (heading / 2.0).sin_cos();
                let truth = Pose2::new(along * co, along * s + lateral, heading);
                let odo = Pose2::new(mm + enc * p.encoder_noise_mm, 0.0, 0.0);
                (truth, odo, mm.abs() / p.speed_mm_s)
            }
            Move::Rotate { rad } => {
                let turn = rad * (1.0 + a * p.rotate_slip_frac)
                    + (b * p.heading_drift_deg_per_rotation).to_radians();
                let odo = Pose2::new(0.0, 0.0, rad + (enc * p.encoder_noise_deg).to_radians());
                (Pose2::new(0.0, 0.0, turn), odo, rad.abs().to_degrees() / p.turn_rate_deg_s)
            }
        };
        let secs = secs * p.time_scale;
        let duration = if secs.is_finite() && secs > 0.0 {
            Duration::try_from_secs_f64(secs).unwrap_or(Duration::MAX)
        } else {
            Duration::ZERO
        };
        PlannedMove { truth, odometry, duration }
    }

    /// Apply `fraction` of a planned move that started at `start`: set the truth, return the
    /// odometry of that fraction.
    pub fn apply(&self, start: &Pose2, planned: &PlannedMove, fraction: f64) -> Pose2 {
        self.truth.set(start.compose(&partial(&planned.truth, fraction)));
        partial(&planned.odometry, fraction)
    }

    /// Execute a whole move at once (no waiting): the truth moves, the odometry is returned.
    pub fn execute(&mut self, mv: Move) -> Odometry {
        let planned = self.plan(mv);
        let start = self.truth.get();
        let o = self.apply(&start, &planned, 1.0);
        Odometry { dz_mm: o.z_mm, dy_mm: o.y_mm, dtheta_rad: o.theta_rad, stamp: clock::now() }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn stats(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    #[test]
    fn translation_slip_and_drift_match_the_params() {
        let p = BaseSimParams { seed: 7, ..Default::default() };
        let mut base = SimBase::new(p, GroundTruth::default());
        let (mut slip, mut lat, mut head, mut enc) = (vec![], vec![], vec![], vec![]);
        for _ in 0..2000 {
            let m = base.plan(Move::Translate { mm: 500.0 });
            slip.push(m.truth.z_mm / 500.0 - 1.0);
            lat.push(m.truth.y_mm);
            head.push(m.truth.theta_rad.to_degrees());
            enc.push(m.odometry.z_mm - 500.0);
            assert_eq!(m.odometry.y_mm, 0.0);
            assert!((m.duration.as_secs_f64() - 1.25).abs() < 1e-9);
        }
        let (m, s) = stats(&slip);
        assert!(m.abs() < 0.002 && (s - 0.02).abs() < 0.002, "slip {m} {s}");
        let (m, s) = stats(&lat);
        assert!(m.abs() < 0.5 && (s - 5.0).abs() < 0.5, "lateral {m} {s}"); // 10 mm/m over 0.5 m
        let (m, s) = stats(&head);
        assert!(m.abs() < 0.05 && (s - 0.5).abs() < 0.05, "heading {m} {s}");
        let (m, s) = stats(&enc);
        assert!(m.abs() < 0.05 && (s - 0.5).abs() < 0.05, "encoder {m} {s}");
    }

    #[test]
    fn rotation_slip_matches_the_params() {
        let p =
            BaseSimParams { heading_drift_deg_per_rotation: 0.0, seed: 3, ..Default::default() };
        let mut base = SimBase::new(p, GroundTruth::default());
        let rad = 30f64.to_radians();
        let slip: Vec<f64> = (0..2000)
            .map(|_| base.plan(Move::Rotate { rad }).truth.theta_rad / rad - 1.0)
            .collect();
        let (m, s) = stats(&slip);
        assert!(m.abs() < 0.002 && (s - 0.02).abs() < 0.002, "rotation slip {m} {s}");
    }

    #[test]
    fn same_seed_same_moves_and_truth_follows() {
        let run = || {
            let truth = GroundTruth::default();
            let mut base = SimBase::new(BaseSimParams::default(), truth.clone());
            let a = base.execute(Move::Translate { mm: 600.0 });
            let b = base.execute(Move::Rotate { rad: 0.5 });
            ((a.dz_mm, b.dtheta_rad), truth.get())
        };
        let (r1, r2) = (run(), run());
        assert_eq!(r1, r2);
        let (_, end) = r1;
        assert!((end.z_mm - 600.0).abs() < 100.0 && (end.theta_rad - 0.5).abs() < 0.1, "{end:?}");
    }

    #[test]
    fn zero_noise_is_exact_and_validate_names_keys() {
        let p = BaseSimParams {
            translate_slip_frac: 0.0,
            lateral_drift_mm_per_m: 0.0,
            heading_drift_deg_per_m: 0.0,
            encoder_noise_mm: 0.0,
            ..Default::default()
        };
        let truth = GroundTruth::new(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        let mut base = SimBase::new(p, truth.clone());
        let o = base.execute(Move::Translate { mm: 300.0 });
        assert_eq!(o.dz_mm, 300.0);
        let t = truth.get();
        assert!(t.z_mm.abs() < 1e-9 && (t.y_mm - 300.0).abs() < 1e-9);
        assert!(BaseSimParams::default().validate("sim.base").is_empty());
        let bad = BaseSimParams { speed_mm_s: 0.0, encoder_noise_mm: -1.0, ..Default::default() };
        let keys: Vec<String> = bad.validate("sim.base").into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["sim.base.encoder_noise_mm", "sim.base.speed_mm_s"]);
    }
}
