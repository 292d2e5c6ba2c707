//! `dsloc run`: the daemon. One line per step on stdout (with the error against the ground
//! truth when the devices are simulated), logs on stderr, maps and a recording at the end.

use crate::config::{Config, Purpose};
use crate::daemon::{self, Observer, RunOptions, StepEvent};
use crate::fusion::axis_difference;
use crate::map::{write_picture, Panel, PictureStyle};
use crate::notify::Notifier;
use anyhow::Context;
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::{Move, Pose2};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Debug, clap::Args)]
pub(super) struct RunArgs {
    /// Configuration file.
    #[arg(long, default_value = "/etc/dsloc/dsloc.toml")]
    config: PathBuf,
    /// Record every frame, odometry, estimate and pose into this MCAP file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Write the map pictures (PNG, SVG) and point clouds (PLY) here at the end.
    #[arg(long)]
    maps: Option<PathBuf>,
    /// Stop after this many localization steps.
    #[arg(long)]
    max_steps: Option<u64>,
    /// iceoryx2 prefix, instead of the configuration's `daemon.ipc_prefix`.
    #[arg(long)]
    ipc_prefix: Option<String>,
    /// Run the simulated base this many times faster than real time (simulator only).
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
}

pub(super) fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut config = Config::load_for(&args.config, Purpose::Run)?;
    if let Some(p) = &args.ipc_prefix {
        config.daemon.ipc_prefix = p.clone();
        let problems = config.daemon.validate("--ipc-prefix");
        if let Some((_, why)) = problems.first() {
            anyhow::bail!("--ipc-prefix {p:?}: {why}");
        }
    }
    anyhow::ensure!(
        args.speedup.is_finite() && args.speedup > 0.0,
        "--speedup must be a positive number"
    );
    config.sim.base.time_scale /= args.speedup;
    // Before the shared memory is cleaned and the devices open: a bad path costs nothing.
    if let Some(path) = &args.record {
        crate::output::prepare_file(path)?;
    }
    if let Some(dir) = &args.maps {
        crate::output::prepare_folder(dir)?;
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, shutdown.clone())
            .context("installing the signal handlers")?;
    }
    let notifier = Arc::new(Notifier::from_env().context("systemd notification socket")?);
    let options =
        RunOptions { record: args.record.clone(), max_steps: args.max_steps, shutdown, notifier };

    let devices = daemon::prepare(&config)?;
    let truth = devices.sim.as_ref().map(|s| s.truth.clone());
    let mut printer = Printer::new(truth);
    println!("{}", Printer::HEADER);
    let outcome = daemon::run_on(&config, devices, &options, &mut printer)?;
    printer.summary(&outcome);
    if let Some(path) = &args.record {
        super::wrote::file(path, &super::wrote::count(outcome.steps as usize, "step"));
    }
    if let Some(dir) = &args.maps {
        let files = write_maps(dir, &outcome.localizer, &printer.truth_track)?;
        super::wrote::folder(dir, &files, &super::wrote::count(files.len(), "file"));
    }
    Ok(())
}

/// Prints each step; with the simulator, each estimate's error against the truth.
struct Printer {
    truth: Option<GroundTruth>,
    /// The true pose at the start and at the last accepted step.
    start: Option<Pose2>,
    last_accepted: Option<Pose2>,
    /// The true poses of the accepted steps, in the start's frame.
    truth_track: Vec<Pose2>,
    errors: [Vec<(f64, f64)>; 3],
}

impl Printer {
    const HEADER: &'static str = "step | move  | pose Z mm  Y mm    θ°   | TrICP Tz mm θ°  err mm °      U   | SIFT Tz mm θ°   err mm °   inl  U   | fused err mm °  | pose err mm °";

    fn new(truth: Option<GroundTruth>) -> Printer {
        let start = truth.as_ref().map(GroundTruth::get);
        Printer {
            truth,
            start,
            last_accepted: start,
            truth_track: Vec::new(),
            errors: Default::default(),
        }
    }

    fn summary(&self, outcome: &daemon::Outcome) {
        println!(
            "{} steps, {} poses published, {} faults{}",
            outcome.steps,
            outcome.poses,
            outcome.faults,
            if outcome.interrupted { "; stopped by a signal" } else { "" }
        );
        for (name, errors) in ["TrICP", "SIFT", "fusion"].iter().zip(&self.errors) {
            if errors.is_empty() {
                continue;
            }
            let n = errors.len() as f64;
            let (dz, dth) =
                errors.iter().fold((0.0, 0.0), |(a, b), (z, t)| (a + z.abs(), b + t.abs()));
            println!(
                "{name}: {} estimates; mean |error| {:.2} mm, {:.3}°",
                errors.len(),
                dz / n,
                dth / n
            );
        }
        if let (Some(truth), Some(start)) = (&self.truth, self.start) {
            let (pose, _) = outcome.localizer.pose();
            let e = start.compose(&pose).between(&truth.get());
            println!(
                "drift at the end: {:.1} mm, {:.2}°",
                e.z_mm.hypot(e.y_mm),
                e.theta_rad.abs().to_degrees()
            );
        }
    }
}

fn error_cell(errors: &mut Vec<(f64, f64)>, est: Option<Pose2>, truth: Option<Pose2>) -> String {
    match (est, truth) {
        (Some(e), Some(t)) => {
            let [dz, _, dth] = axis_difference(&e, &t);
            errors.push((dz, dth));
            format!("{dz:>6.2} {dth:>6.3}")
        }
        (Some(_), None) => format!("{:>13}", "-"),
        (None, _) => format!("{:>13}", "none"),
    }
}

impl Observer for Printer {
    fn step(&mut self, ev: &StepEvent<'_>) {
        let now = self.truth.as_ref().map(GroundTruth::get);
        let true_move = self.last_accepted.zip(now).map(|(a, b)| a.between(&b));
        let first = ev.report.step == 0;
        let label = match ev.moved {
            _ if first => "start".to_string(),
            Some((Move::Translate { mm }, _)) => format!("T{mm:.0}"),
            Some((Move::Rotate { rad }, _)) => format!("R{:.0}", rad.to_degrees()),
            None => "again".to_string(),
        };
        let r = ev.report;
        let [laser_errors, vision_errors, fused_errors] = &mut self.errors;
        let sensor = |s: &crate::ipc::SensorReport, errors: &mut Vec<(f64, f64)>| match s.motion() {
            Some(m) if !first => format!(
                "{:>7.1} {:>6.2} {} {:>4} {:.2}",
                m.z_mm,
                m.theta_rad.to_degrees(),
                error_cell(errors, Some(m), true_move),
                s.support,
                s.uncertainty
            ),
            _ if first => format!("{:<38}", ""),
            _ => format!("{:<38}", cut(s.failure(), 38)),
        };
        let laser = sensor(&r.laser, laser_errors);
        let vision = sensor(&r.vision, vision_errors);
        let fused = if first {
            format!("{:>13}", "")
        } else {
            error_cell(fused_errors, r.fused_motion(), true_move)
        };
        let pose_err = match (self.start, now) {
            (Some(s), Some(n)) => {
                let e = s.compose(&ev.pose).between(&n);
                format!("{:>6.1} {:>6.2}", e.z_mm.hypot(e.y_mm), e.theta_rad.abs().to_degrees())
            }
            _ => String::new(),
        };
        println!(
            "{:>4} | {label:<5} | {:>7.0} {:>6.0} {:>6.1} | {laser} | {vision} | {fused} | {pose_err}",
            r.step,
            ev.pose.z_mm,
            ev.pose.y_mm,
            ev.pose.theta_rad.to_degrees(),
        );
        if ev.localized.accepted.is_ok() {
            self.last_accepted = now;
            if let (Some(s), Some(n)) = (self.start, now) {
                self.truth_track.push(s.between(&n));
            }
        }
    }
}

fn cut(s: &str, n: usize) -> String {
    let mut out: String = s.chars().take(n - 1).collect();
    if s.chars().count() > n - 1 {
        out.push('…');
    }
    out
}

/// The fused map with the trajectory (and the truth, when known) as PNG and SVG; PLY clouds.
/// Returns the files written into `dir` (made by [`crate::output::prepare_folder`]).
fn write_maps(
    dir: &std::path::Path,
    localizer: &crate::localize::Localizer,
    truth: &[Pose2],
) -> anyhow::Result<Vec<PathBuf>> {
    let panel = Panel {
        title: "fusion (dsloc run)".into(),
        laser: localizer.laser_map(),
        features: Some(localizer.feature_map()),
        trajectory: localizer.trajectory().to_vec(),
    };
    let truth = (!truth.is_empty()).then_some(truth);
    let mut written = Vec::new();
    for name in ["map.png", "map.svg"] {
        let path = dir.join(name);
        write_picture(&path, std::slice::from_ref(&panel), truth, &PictureStyle::default())?;
        written.push(path);
    }
    let height = dsloc_hal::sim::rig::DEFAULT_LASER_HEIGHT_MM;
    let laser = dir.join("laser.ply");
    localizer.laser_map().write_ply(&laser, height)?;
    written.push(laser);
    let features = dir.join("features.ply");
    localizer.feature_map().write_ply(&features)?;
    written.push(features);
    Ok(written)
}
