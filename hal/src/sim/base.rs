//! The simulated base: executes moves with slip and noise, keeps the ground truth.
//!
//! The encoders see the wheels turn by the commanded amount (plus encoder noise); the floor
//! lets the base slip and drift, which the encoders cannot see. So odometry and truth differ
//! by the slip and drift modelled here, as on the real robot. Systematic errors of the wheels
//! (radius, track, scrub, backlash: `base/wheels.rs`) bend the truth before the slip.

use super::collision::contact_fraction;
use super::truth::GroundTruth;
use super::world::World;
use crate::clock;
use crate::geometry::Pose2;
use crate::wheel::{Move, Odometry};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::sync::Arc;
use std::time::Duration;
use wheels::WheelDirections;

mod params;
#[cfg(test)]
mod tests;
mod wheels;

pub use params::BaseSimParams;

/// One move as the simulator will carry it out, sampled in advance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedMove {
    /// The true motion, in the frame of the start pose.
    pub truth: Pose2,
    /// What the encoders will report for the whole move.
    pub odometry: Pose2,
    /// How long the move takes, time scale applied.
    pub duration: Duration,
    /// How long the move takes on the robot (time scale not applied), seconds.
    pub robot_s: f64,
    /// The fraction of the move after which the body touches the world and the base stops
    /// (the bumper); `None` when the way is free or the base has no world.
    pub contact: Option<f64>,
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
    wheels: WheelDirections,
    /// What the body can run into (`None`: nothing).
    world: Option<Arc<World>>,
}

impl SimBase {
    /// A base that moves `truth`.
    pub fn new(params: BaseSimParams, truth: GroundTruth) -> Self {
        let rng = Pcg64::seed_from_u64(params.seed);
        SimBase { params, truth, rng, wheels: WheelDirections::default(), world: None }
    }

    /// The same base in `world`: its body (`body_radius_mm`) stops at what it runs into.
    pub fn in_world(self, world: Arc<World>) -> Self {
        SimBase { world: Some(world), ..self }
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
        let wheels = self.wheels.motion(&p, mv);
        let (truth, odometry) = match mv {
            Move::Translate { mm } => {
                let d = mm.abs() / 1000.0;
                let along = mm * wheels.along * (1.0 + a * p.translate_slip_frac);
                let heading = mm * wheels.turn + (b * p.heading_drift_deg_per_m * d).to_radians();
                let lateral = c * p.lateral_drift_mm_per_m * d;
                // The heading turns gradually: on average the path points half-way.
                let (s, co) = (heading / 2.0).sin_cos();
                let truth = Pose2::new(along * co, along * s + lateral, heading);
                let odo = Pose2::new(mm + enc * p.encoder_noise_mm, 0.0, 0.0);
                (truth, odo)
            }
            Move::Rotate { rad } => {
                let turn = rad * wheels.turn * (1.0 + a * p.rotate_slip_frac)
                    + (b * p.heading_drift_deg_per_rotation).to_radians();
                let odo = Pose2::new(0.0, 0.0, rad + (enc * p.encoder_noise_deg).to_radians());
                let shift = rad * wheels.along;
                // Unequal wheels or a reversal move the centre along the mean heading.
                let truth = if shift == 0.0 {
                    Pose2::new(0.0, 0.0, turn)
                } else {
                    let (s, co) = (turn / 2.0).sin_cos();
                    Pose2::new(shift * co, shift * s, turn)
                };
                (truth, odo)
            }
        };
        let secs = p.robot_seconds(mv);
        let robot_s = if secs.is_finite() && secs > 0.0 { secs } else { 0.0 };
        let secs = secs * p.time_scale;
        let duration = if secs.is_finite() && secs > 0.0 {
            Duration::try_from_secs_f64(secs).unwrap_or(Duration::MAX)
        } else {
            Duration::ZERO
        };
        let contact = self.world.as_ref().and_then(|w| {
            let start = self.truth.get();
            contact_fraction(&w.at_truth(&self.truth), p.body_radius_mm, &start, &truth)
        });
        PlannedMove { truth, odometry, duration, robot_s, contact }
    }

    /// Apply `fraction` of a planned move that started at `start`: set the truth, return the
    /// odometry of that fraction.
    pub fn apply(&self, start: &Pose2, planned: &PlannedMove, fraction: f64) -> Pose2 {
        self.truth.set(start.compose(&partial(&planned.truth, fraction)));
        partial(&planned.odometry, fraction)
    }

    /// A move ended after `fraction` of it: the simulated clock counts one more move and
    /// advances by the time it took plus the stop's dwell.
    pub fn complete(&self, planned: &PlannedMove, fraction: f64) {
        self.truth.advance(planned.robot_s * fraction.clamp(0.0, 1.0) + self.params.stop_dwell_s);
    }

    /// Execute a whole move at once (no waiting): the truth moves (up to a contact), the
    /// odometry is returned.
    pub fn execute(&mut self, mv: Move) -> Odometry {
        let planned = self.plan(mv);
        let start = self.truth.get();
        let f = planned.contact.unwrap_or(1.0);
        let o = self.apply(&start, &planned, f);
        self.complete(&planned, f);
        Odometry { dz_mm: o.z_mm, dy_mm: o.y_mm, dtheta_rad: o.theta_rad, stamp: clock::now() }
    }
}
