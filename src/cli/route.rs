//! `dsloc sim route`: drive the simulated robot along a route of step-wise moves through the
//! same devices the daemon opens (simulated cameras, the real serial driver on the simulated
//! controller's pty), run the laser path after every move, and compare with the ground truth.

use crate::config::{Backend, Config};
use crate::devices;
use crate::laser::laser_step;
use crate::laser::tricp::ModelTree;
use anyhow::{bail, Context};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::{LaserLineCamera, Move, Pose2, WheelController};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(super) struct RouteArgs {
    /// Configuration file; its backend must be "sim".
    #[arg(long, default_value = "config/dsloc.toml")]
    config: PathBuf,
    /// Moves, comma-separated: T<mm> translates, R<deg> rotates (counter-clockwise positive).
    #[arg(
        long,
        default_value = "T700,T500,R20,R40,R30,T600,T400,R30,R30,R30,T500,T700,R20,R40,R30,T400,T600,R30,R30,R30"
    )]
    moves: String,
    /// Run the simulated base this many times faster than real time.
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
}

fn parse_moves(s: &str) -> anyhow::Result<Vec<Move>> {
    s.split(',')
        .map(|m| {
            let m = m.trim();
            let value = |rest: &str| {
                rest.parse::<f64>().ok().filter(|v| v.is_finite()).with_context(|| {
                    format!("move {m:?}: expected T<mm> or R<degrees>, e.g. T500 or R-30")
                })
            };
            match m.split_at_checked(1) {
                Some(("T", rest)) => Ok(Move::Translate { mm: value(rest)? }),
                Some(("R", rest)) => Ok(Move::Rotate { rad: value(rest)?.to_radians() }),
                _ => bail!("move {m:?}: expected T<mm> or R<degrees>, e.g. T500 or R-30"),
            }
        })
        .collect()
}

pub(super) fn run(args: &RouteArgs) -> anyhow::Result<()> {
    let moves = parse_moves(&args.moves)?;
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        bail!("--speedup must be a positive number");
    }
    let mut config = Config::load(&args.config)?;
    if config.devices.backend != Backend::Sim {
        bail!("{}: devices.backend must be \"sim\" for a simulated route", args.config.display());
    }
    config.sim.base.time_scale /= args.speedup;
    let mut d = devices::open(&config)?;
    let truth = d.sim.as_ref().map(|s| s.truth.clone()).context("the simulator is not running")?;
    let (calib, params) = (&config.calibration.laser, &config.laser);

    let frame = d.laser.capture()?;
    let (mut model_profile, _) = laser_step(None, &frame, calib, Pose2::default(), params);
    println!("step | move      | odometry Tz mm θ°  | TrICP Tz mm θ°     | error Tz mm θ° | U_icp");
    let (mut sum_dz, mut sum_dth, mut n) = (0.0, 0.0, 0);
    for (k, mv) in moves.iter().enumerate() {
        let before = truth.get();
        let odo = d.wheel.execute(*mv, Duration::from_secs(30))?;
        let moved = before.between(&truth.get());
        let guess = Pose2::new(odo.dz_mm, odo.dy_mm, odo.dtheta_rad);
        let frame = d.laser.capture()?;
        let model = match &model_profile {
            Some(p) => ModelTree::from_profile(p, &params.tricp).ok(),
            None => None,
        };
        let (profile, evidence) = laser_step(model.as_ref(), &frame, calib, guess, params);
        let label = match mv {
            Move::Translate { mm } => format!("T{mm:.0}"),
            Move::Rotate { rad } => format!("R{:.0}", rad.to_degrees()),
        };
        let deg = |r: f64| r.to_degrees();
        match &evidence.estimate {
            Ok(est) => {
                let (dz, dth) = (
                    est.motion.z_mm - moved.z_mm,
                    deg(wrap_angle(est.motion.theta_rad - moved.theta_rad)),
                );
                println!(
                    "{k:>4} | {label:<9} | {:>8.1} {:>7.2} | {:>8.1} {:>7.2}{} | {dz:>6.2} {dth:>6.3} | {:.2}",
                    odo.dz_mm,
                    deg(odo.dtheta_rad),
                    est.motion.z_mm,
                    deg(est.motion.theta_rad),
                    if est.degeneracy.is_degenerate() { "!" } else { " " },
                    evidence.uncertainty
                );
                sum_dz += dz.abs();
                sum_dth += dth.abs();
                n += 1;
            }
            Err(e) => println!(
                "{k:>4} | {label:<9} | {:>8.1} {:>7.2} | no estimate: {e}",
                odo.dz_mm,
                deg(odo.dtheta_rad)
            ),
        }
        // A failed frame leaves no model: the next move's odometry would not span two moves.
        model_profile = profile;
    }
    let end = truth.get();
    println!(
        "{n} of {} steps estimated; mean |error| {:.2} mm, {:.3}°; true end pose Z {:.0} mm, Y {:.0} mm, θ {:.1}°",
        moves.len(),
        sum_dz / n.max(1) as f64,
        sum_dth / n.max(1) as f64,
        end.z_mm,
        end.y_mm,
        end.theta_rad.to_degrees()
    );
    Ok(())
}
