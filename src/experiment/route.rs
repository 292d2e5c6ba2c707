//! The moves of an experiment's route, and the odometry a slipping base reports for them.

use super::ExperimentError;
use crate::moves::parse_move;
use dsloc_hal::{Move, Pose2};
use rand::Rng;

/// Around the lab (config/worlds/lab.toml) and back: a 1200 × 1000 mm rectangle, 20 moves.
pub const LAB_ROUTE: &str =
    "T700,T500,R20,R40,R30,T600,T400,R30,R30,R30,T500,T700,R20,R40,R30,T400,T600,R30,R30,R30";

/// Comma-separated moves, `T<mm>` or `R<degrees>`.
pub fn parse_route(text: &str) -> Result<Vec<Move>, ExperimentError> {
    let moves: Vec<Move> = text
        .split(',')
        .map(parse_move)
        .collect::<Result<_, _>>()
        .map_err(ExperimentError::BadParameter)?;
    Ok(moves)
}

/// The motion of a move in the robot frame at its start.
pub fn motion_of(mv: Move) -> Pose2 {
    match mv {
        Move::Translate { mm } => Pose2::new(mm, 0.0, 0.0),
        Move::Rotate { rad } => Pose2::new(0.0, 0.0, rad),
    }
}

/// Odometry noise of a slipping base: uniform on each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryNoise {
    /// Largest error on Tz and on Ty, as a share of the distance.
    pub fraction: f64,
    /// Distance below which the error does not shrink further (rotations in place), mm.
    pub floor_mm: f64,
    /// Largest heading error, degrees.
    pub theta_deg: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        OdometryNoise { fraction: 0.03, floor_mm: 100.0, theta_deg: 1.5 }
    }
}

impl OdometryNoise {
    /// What the odometry reports for `motion`.
    pub fn guess(&self, motion: &Pose2, rng: &mut impl Rng) -> Pose2 {
        // An empty range would panic in `random_range`.
        let mut draw = |half: f64| if half > 0.0 { rng.random_range(-half..half) } else { 0.0 };
        let dist = motion.z_mm.abs().max(self.floor_mm);
        let dz = draw(self.fraction) * dist;
        let dy = draw(self.fraction) * dist;
        let dtheta = draw(self.theta_deg).to_radians();
        Pose2::new(motion.z_mm + dz, motion.y_mm + dy, motion.theta_rad + dtheta)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_lab_route_closes_and_noise_stays_in_its_bounds() {
        let moves: Vec<Pose2> =
            parse_route(LAB_ROUTE).unwrap().into_iter().map(motion_of).collect();
        assert_eq!(moves.len(), 20);
        let end = moves.iter().fold(Pose2::default(), |p, m| p.compose(m));
        assert!(end.z_mm.hypot(end.y_mm) < 1e-6, "{end:?}");
        assert!(parse_route("T500,X3").unwrap_err().to_string().contains("\"X3\""));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let still = OdometryNoise { fraction: 0.0, floor_mm: 0.0, theta_deg: 0.0 };
        assert_eq!(still.guess(&moves[0], &mut rng), moves[0]);
        for m in &moves {
            let g = OdometryNoise::default().guess(m, &mut rng);
            let d = m.z_mm.abs().max(100.0) * 0.03;
            assert!((g.z_mm - m.z_mm).abs() <= d && (g.y_mm - m.y_mm).abs() <= d);
            assert!((g.theta_rad - m.theta_rad).abs() <= 1.5f64.to_radians());
        }
    }
}
