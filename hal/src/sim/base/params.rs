//! The `[sim.base]` table: slip, drift, speed, and the systematic errors of the wheels.

use serde::{Deserialize, Serialize};

/// Slip, drift and speed of the simulated base (the `[sim.base]` table). All σ are standard
/// deviations of zero-mean Gaussian errors. The systematic keys (`wheel_radius_error_frac` ...
/// `backlash_deg`) are 0 by default: the clean lab.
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
    /// The wheel radius the controller believes (it converts encoder counts with it), mm.
    pub wheel_radius_mm: f64,
    /// The track width the controller believes (wheel contact to wheel contact), mm.
    pub track_width_mm: f64,
    /// True mean wheel radius / nominal − 1: every distance (and turn) scales by it.
    pub wheel_radius_error_frac: f64,
    /// (right − left) true wheel radius / nominal: a translation curves to the left when > 0.
    pub wheel_radius_diff_frac: f64,
    /// True track width / nominal − 1: rotations under-turn when > 0.
    pub track_width_error_frac: f64,
    /// Mean fraction of every rotation lost to tyre scrub (the tyres skid sideways).
    pub turn_scrub_frac: f64,
    /// Free play of each wheel at its shaft, degrees of wheel turn: lost at each reversal.
    pub backlash_deg: f64,
    /// Time the robot stands at each stop (capture and localization), seconds of robot time:
    /// the simulated clock moving objects follow advances by each move's duration plus this.
    pub stop_dwell_s: f64,
    /// Radius of the robot's body, a disc about its origin, mm: a move that would bring it
    /// into an object of the world stops at contact, and the controller reports a fault
    /// (the bumper). 0: the body passes through everything.
    pub body_radius_mm: f64,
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
            wheel_radius_mm: 75.0,
            track_width_mm: 400.0,
            wheel_radius_error_frac: 0.0,
            wheel_radius_diff_frac: 0.0,
            track_width_error_frac: 0.0,
            turn_scrub_frac: 0.0,
            backlash_deg: 0.0,
            stop_dwell_s: 2.0,
            body_radius_mm: 250.0,
        }
    }
}

impl BaseSimParams {
    /// How long `mv` takes on the robot (time scale not applied), seconds.
    pub fn robot_seconds(&self, mv: crate::wheel::Move) -> f64 {
        match mv {
            crate::wheel::Move::Translate { mm } => mm.abs() / self.speed_mm_s,
            crate::wheel::Move::Rotate { rad } => rad.abs().to_degrees() / self.turn_rate_deg_s,
        }
    }

    /// The parameters on a floor of grip factor `floor_slip` (the world file's key): every
    /// random slip and drift σ scaled by it. 1.0 leaves them exactly as they are.
    pub fn on_floor(self, floor_slip: f64) -> Self {
        BaseSimParams {
            translate_slip_frac: self.translate_slip_frac * floor_slip,
            lateral_drift_mm_per_m: self.lateral_drift_mm_per_m * floor_slip,
            heading_drift_deg_per_m: self.heading_drift_deg_per_m * floor_slip,
            rotate_slip_frac: self.rotate_slip_frac * floor_slip,
            heading_drift_deg_per_rotation: self.heading_drift_deg_per_rotation * floor_slip,
            ..self
        }
    }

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
        let positive = [
            ("speed_mm_s", self.speed_mm_s),
            ("turn_rate_deg_s", self.turn_rate_deg_s),
            ("wheel_radius_mm", self.wheel_radius_mm),
            ("track_width_mm", self.track_width_mm),
        ];
        for (key, v) in positive {
            p.check(key, v.is_finite() && v > 0.0, "must be a finite number > 0");
        }
        // A tenth off is far beyond any real wheel; past it the kinematics stop making sense.
        let fractions = [
            ("wheel_radius_error_frac", self.wheel_radius_error_frac),
            ("wheel_radius_diff_frac", self.wheel_radius_diff_frac),
            ("track_width_error_frac", self.track_width_error_frac),
        ];
        for (key, v) in fractions {
            p.check(key, v.is_finite() && v.abs() <= 0.1, "must be a fraction within ±0.1");
        }
        p.check(
            "turn_scrub_frac",
            self.turn_scrub_frac.is_finite() && (0.0..=0.5).contains(&self.turn_scrub_frac),
            "must be a fraction within 0..=0.5",
        );
        p.check(
            "backlash_deg",
            self.backlash_deg.is_finite() && (0.0..=10.0).contains(&self.backlash_deg),
            "must be degrees within 0..=10",
        );
        p.check(
            "stop_dwell_s",
            self.stop_dwell_s.is_finite() && self.stop_dwell_s >= 0.0,
            "must be a finite number of seconds ≥ 0",
        );
        p.check(
            "body_radius_mm",
            self.body_radius_mm.is_finite() && (0.0..=2000.0).contains(&self.body_radius_mm),
            "must be mm within 0..=2000",
        );
        p.into_vec()
    }
}
