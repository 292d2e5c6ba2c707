//! `dsloc sim route`: drive the simulated robot along a route of step-wise moves through the
//! same devices the daemon opens (simulated cameras, the real serial driver on the simulated
//! controller's pty), run the laser and the vision paths after every move, and compare their
//! estimates with the ground truth.

use crate::config::{Backend, Config};
use crate::devices;
use crate::experiment::methods::Method;
use crate::experiment::route::{parse_route, LAB_ROUTE};
use crate::experiment::route_maps::RouteMaps;
use crate::fusion::axis_difference;
use crate::localize::{
    FrameError, Frames, LocalizeOptions, Localized, Localizer, LocalizerParams, Reference,
};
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

/// The localizers of the route: the robot's (fusion), and each sensor alone. The route is
/// fixed, so each matches frame to frame: a refused move goes on by dead reckoning and
/// re-anchors on its own views, where the daemon would stand and re-localize.
const METHODS: [Method; 3] = [Method::Fusion, Method::Tricp, Method::Sift];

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
    let mut localizers = METHODS
        .iter()
        .map(|m| {
            let options = LocalizeOptions {
                sensors: m.sensors(),
                reference: Reference::PreviousFrame,
                ..LocalizeOptions::default()
            };
            Localizer::with_params(LocalizerParams {
                options,
                ..LocalizerParams::from_config(&config)
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .context("calibration.stereo")?;
    let mut d = devices::open(&config)?;
    let truth = d.sim.as_ref().map(|s| s.truth.clone()).context("the simulator is not running")?;
    let first = capture(&mut d);
    for l in &mut localizers {
        l.localize(&first);
    }
    let mut true_poses = vec![truth.get()];
    println!(
        "step | move  | odometry Tz mm θ° | TrICP Tz mm θ°    error mm °     U    | SIFT Tz mm θ°     error mm °     inl   U   | fusion Tz mm θ°   error mm °"
    );
    let mut errors = [Errors::default(), Errors::default(), Errors::default()];
    for (k, mv) in moves.iter().enumerate() {
        let before = truth.get();
        let odo = d.wheel.execute(*mv, Duration::from_secs(30))?;
        let moved = before.between(&truth.get());
        true_poses.push(truth.get());
        let frames = capture(&mut d);
        let mut cells = Vec::new();
        for (l, e) in localizers.iter_mut().zip(&mut errors) {
            let believed = l.dead_reckoning();
            l.moved(&odo);
            let localized = l.localize(&frames);
            let step = believed.between(&l.dead_reckoning());
            cells.push((localized, step, e));
        }
        let [(fused, fused_step, fused_errors), (laser, _, laser_errors), (vision, _, vision_errors)] =
            &mut cells[..]
        else {
            continue;
        };
        let label = match mv {
            Move::Translate { mm } => format!("T{mm:.0}"),
            Move::Rotate { rad } => format!("R{:.0}", rad.to_degrees()),
        };
        let laser_cell = sensor_cell(laser, laser_errors, &moved, 38, |l| {
            let est = l.laser.estimate.as_ref().map_err(ToString::to_string)?;
            let flag = if est.degeneracy.is_degenerate() { "!" } else { " " };
            Ok((est.motion, format!("{flag} {:.2}", l.laser.uncertainty)))
        });
        let vision_cell = sensor_cell(vision, vision_errors, &moved, 42, |l| {
            let est = l.vision.estimate.as_ref().map_err(ToString::to_string)?;
            Ok((est.motion, format!(" {:>4} {:.2}", est.inliers, l.vision.uncertainty)))
        });
        let fused_cell = match &fused.accepted {
            Ok(()) => fused_errors.cell(fused_step, &moved),
            Err(why) => refused(&why.to_string()),
        };
        println!(
            "{k:>4} | {label:<5} | {:>7.1} {:>7.2}  | {laser_cell} | {vision_cell} | {fused_cell}",
            odo.dz_mm,
            odo.dtheta_rad.to_degrees(),
        );
    }
    let [fused_errors, laser_errors, vision_errors] = &errors;
    laser_errors.summary("TrICP", moves.len());
    vision_errors.summary("SIFT", moves.len());
    fused_errors.summary("fusion", moves.len());
    let maps = RouteMaps::new(METHODS.into_iter().zip(localizers).collect(), true_poses);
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

/// Both cameras' frames, or why a camera gave none.
fn capture(d: &mut devices::Devices) -> Frames {
    Frames {
        laser: d.laser.capture().map_err(FrameError::from),
        stereo: d.stereo.capture().map_err(FrameError::from),
    }
}

/// A sensor-only localizer's estimate of the move against the truth (with its flags and U),
/// or why the sensor has none, or why the localizer refused it; `width` wide.
fn sensor_cell(
    localized: &Localized,
    errors: &mut Errors,
    truth: &Pose2,
    width: usize,
    estimate: impl Fn(&Localized) -> Result<(Pose2, String), String>,
) -> String {
    match (estimate(localized), &localized.accepted) {
        (Ok((motion, tail)), Ok(())) => format!("{}{tail}", errors.cell(&motion, truth)),
        (Ok(_), Err(why)) => format!("{:<width$}", refused(&why.to_string())),
        (Err(why), _) => format!("{:<width$}", short(&why)),
    }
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
    format!("no estimate: {}", cut(s))
}

/// A refusal cut to fit a table cell: the sensor had an estimate, the localizer did not move
/// on it.
fn refused(s: &str) -> String {
    format!("refused: {}", cut(s))
}

fn cut(s: &str) -> String {
    let mut out: String = s.chars().take(37).collect();
    if s.chars().count() > 37 {
        out.push('…');
    }
    out
}
