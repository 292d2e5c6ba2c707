//! `dsloc sim route`: drive the simulated robot along a route of step-wise moves through the
//! same devices the daemon opens (simulated cameras, the real serial driver on the simulated
//! controller's pty), run the laser and the vision paths after every move, and compare their
//! estimates with the ground truth.

use crate::config::{Backend, Config};
use crate::devices;
use crate::experiment::methods::MethodParams;
use crate::experiment::route::{parse_route, LAB_ROUTE};
use crate::experiment::route_maps::{FusedStep, MoveSeen, RouteMaps};
use crate::experiment::Reading;
use crate::fusion::axis_difference;
use crate::laser::laser_step;
use crate::laser::tricp::ModelTree;
use crate::vision::{vision_step, Rectifier};
use anyhow::{bail, Context};
use dsloc_hal::{LaserLineCamera, Move, Pose2, StereoCamera, WheelController};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(super) struct RouteArgs {
    /// Configuration file; its backend must be "sim".
    #[arg(long, default_value = "config/dsloc.toml")]
    config: PathBuf,
    /// Moves, comma-separated: T<mm> translates, R<deg> rotates (counter-clockwise positive).
    #[arg(long, default_value = LAB_ROUTE)]
    moves: String,
    /// Run the simulated base this many times faster than real time.
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
    /// Write the maps of the fusion, TrICP only and SIFT only here (PNG, SVG, PLY).
    #[arg(long, default_value = "out/maps")]
    maps: PathBuf,
}

pub(super) fn run(args: &RouteArgs) -> anyhow::Result<()> {
    let moves = parse_route(&args.moves)?;
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        bail!("--speedup must be a positive number");
    }
    let mut config = Config::load(&args.config)?;
    if config.devices.backend != Backend::Sim {
        bail!("{}: devices.backend must be \"sim\" for a simulated route", args.config.display());
    }
    config.sim.base.time_scale /= args.speedup;
    // Before the simulator starts: a folder that cannot take the maps costs nothing.
    crate::output::prepare_folder(&args.maps)?;
    let mut d = devices::open(&config)?;
    let truth = d.sim.as_ref().map(|s| s.truth.clone()).context("the simulator is not running")?;
    let (calib, params) = (&config.calibration.laser, &config.laser);
    let rectifier = Rectifier::new(&config.calibration.stereo, &config.vision.rectify)
        .context("calibration.stereo")?;

    let frame = d.laser.capture()?;
    let (mut model_profile, _) = laser_step(None, &frame, calib, Pose2::default(), params);
    let pair = d.stereo.capture()?;
    let (mut model_view, _) =
        vision_step(None, &pair, &rectifier, Pose2::default(), &config.vision);
    let estimation = MethodParams { fusion: config.fusion.clone(), safety: config.safety.clone() };
    let mut maps = RouteMaps::new(Pose2::default(), truth.get(), &config.map);
    maps.start(model_profile.as_ref(), model_view.as_ref());
    println!(
        "step | move  | odometry Tz mm θ° | TrICP Tz mm θ°    error mm °     U    | SIFT Tz mm θ°     error mm °     inl   U   | fusion Tz mm θ°   error mm °"
    );
    let mut laser_errors = Errors::default();
    let mut vision_errors = Errors::default();
    let mut fused_errors = Errors::default();
    for (k, mv) in moves.iter().enumerate() {
        let before = truth.get();
        let odo = d.wheel.execute(*mv, Duration::from_secs(30))?;
        let moved = before.between(&truth.get());
        let guess = Pose2::new(odo.dz_mm, odo.dy_mm, odo.dtheta_rad);
        let frame = d.laser.capture()?;
        let pair = d.stereo.capture()?;
        let model = match &model_profile {
            Some(p) => ModelTree::from_profile(p, &params.tricp).ok(),
            None => None,
        };
        let (profile, laser) = laser_step(model.as_ref(), &frame, calib, guess, params);
        let (view, vision) =
            vision_step(model_view.as_ref(), &pair, &rectifier, guess, &config.vision);
        let label = match mv {
            Move::Translate { mm } => format!("T{mm:.0}"),
            Move::Rotate { rad } => format!("R{:.0}", rad.to_degrees()),
        };
        let laser_cell = match &laser.estimate {
            Ok(est) => {
                let flag = if est.degeneracy.is_degenerate() { "!" } else { " " };
                let cell = laser_errors.cell(&est.motion, &moved);
                format!("{cell}{flag} {:.2}", laser.uncertainty)
            }
            Err(e) => format!("{:<38}", short(&e.to_string())),
        };
        let vision_cell = match &vision.estimate {
            Ok(est) => {
                let cell = vision_errors.cell(&est.motion, &moved);
                format!("{cell} {:>4} {:.2}", est.inliers, vision.uncertainty)
            }
            Err(e) => format!("{:<42}", short(&e.to_string())),
        };
        let seen = MoveSeen {
            odometry: guess,
            truth: truth.get(),
            laser: laser
                .estimate
                .as_ref()
                .ok()
                .map(|e| Reading { motion: e.motion, uncertainty: laser.uncertainty }),
            vision: vision
                .estimate
                .as_ref()
                .ok()
                .map(|e| Reading { motion: e.motion, uncertainty: vision.uncertainty }),
            profile: profile.as_ref(),
            view: view.as_ref(),
        };
        let fused = maps.step(&seen, &estimation);
        let fused_cell = match fused {
            FusedStep::Fused(m) => fused_errors.cell(&m, &moved),
            FusedStep::Failed(why) => short(&why),
        };
        println!(
            "{k:>4} | {label:<5} | {:>7.1} {:>7.2}  | {laser_cell} | {vision_cell} | {fused_cell}",
            odo.dz_mm,
            odo.dtheta_rad.to_degrees(),
        );
        // A failed frame leaves no model: the next move's odometry would not span two moves.
        model_profile = profile;
        model_view = view;
    }
    laser_errors.summary("TrICP", moves.len());
    vision_errors.summary("SIFT", moves.len());
    fused_errors.summary("fusion", moves.len());
    for d in maps.drift() {
        let (name, mm, deg) = (d.method.title(), d.position_mm, d.heading_deg);
        println!("drift at the end, {name}: {mm:.1} mm, {deg:.2}°");
    }
    let files = maps.write(&args.maps)?;
    let end = truth.get();
    println!(
        "true end pose Z {:.0} mm, Y {:.0} mm, θ {:.1}°",
        end.z_mm,
        end.y_mm,
        end.theta_rad.to_degrees()
    );
    super::wrote::folder(&args.maps, &files, &super::wrote::count(files.len(), "file"));
    Ok(())
}

/// Estimates against the ground truth, summed for the summary line.
#[derive(Default)]
struct Errors {
    sum_dz: f64,
    sum_dth: f64,
    n: usize,
}

impl Errors {
    /// `Tz θ  error-Tz error-θ` of an estimate of the move `truth`.
    fn cell(&mut self, est: &Pose2, truth: &Pose2) -> String {
        let [dz, _, dth] = axis_difference(est, truth);
        self.sum_dz += dz.abs();
        self.sum_dth += dth.abs();
        self.n += 1;
        format!("{:>7.1} {:>7.2}  {dz:>6.2} {dth:>6.3}", est.z_mm, est.theta_rad.to_degrees())
    }

    fn summary(&self, name: &str, steps: usize) {
        let n = self.n.max(1) as f64;
        println!(
            "{name}: {} of {steps} steps estimated; mean |error| {:.2} mm, {:.3}°",
            self.n,
            self.sum_dz / n,
            self.sum_dth / n
        );
    }
}

/// A failure message cut to fit a table cell.
fn short(s: &str) -> String {
    let mut out: String = s.chars().take(37).collect();
    if s.chars().count() > 37 {
        out.push('…');
    }
    format!("no estimate: {out}")
}
