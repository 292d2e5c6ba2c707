//! `dsloc sim pairs --out pairs.jsonl`: drive the simulated robot along the lab route as
//! `dsloc sim route` does (simulated cameras, the real serial driver on the simulated
//! controller's pty), build the laser profile after every move, and write each pair of
//! consecutive profiles with the odometry's guess, TrICP's estimate and the true motion, in
//! the pairs format of `dsloc scanmatch --pairs-out` (src/cli/pairs.rs), for the peers of
//! benches/compare_icp.py.

use super::pairs::{match_pair, PairRecord, PairSource, PairsWriter};
use super::scanmatch::IcpKind;
use crate::config::{Backend, Config};
use crate::devices;
use crate::experiment::route::{parse_route, LAB_ROUTE};
use crate::laser::profile::profile_from_frame;
use anyhow::{bail, Context};
use dsloc_hal::{LaserLineCamera, Pose2, WheelController};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(super) struct SimPairsArgs {
    /// Configuration file; its backend must be "sim".
    #[arg(long, default_value = "config/sim.toml")]
    config: PathBuf,
    /// Where to write the pairs (JSON lines).
    #[arg(long)]
    out: PathBuf,
    /// Moves to make: the route's moves in turn, from its start again after its end.
    #[arg(long, default_value_t = 20)]
    steps: usize,
    /// Moves, comma-separated: T<mm> translates, R<deg> rotates (counter-clockwise positive).
    #[arg(long, default_value = LAB_ROUTE)]
    moves: String,
    /// Seed of the base's motion noise and the laser camera's noise (default: the config's).
    #[arg(long)]
    seed: Option<u64>,
    /// Trimmed ICP or plain ICP (overrides `laser.tricp.trimmed`).
    #[arg(long, value_enum, default_value = "trimmed")]
    icp: IcpKind,
}

pub(super) fn run(args: &SimPairsArgs) -> anyhow::Result<()> {
    let moves = parse_route(&args.moves)?;
    anyhow::ensure!(args.steps >= 1, "--steps must be at least 1");
    let mut config = Config::load(&args.config)?;
    if config.devices.backend != Backend::Sim {
        bail!("{}: devices.backend must be \"sim\" for simulated pairs", args.config.display());
    }
    if let Some(seed) = args.seed {
        config.sim.base.seed = seed;
        config.sim.laser.seed = seed;
    }
    config.laser.tricp.trimmed = args.icp == IcpKind::Trimmed;
    // Before the simulator starts: a file that cannot be written costs nothing.
    crate::output::prepare_file(&args.out)?;
    let mut d = devices::open(&config)?;
    let truth = d.sim.as_ref().map(|s| s.truth.clone()).context("the simulator is not running")?;
    let (calib, laser) = (&config.calibration.laser, &config.laser);
    let profile = |frame: &dsloc_hal::LaserFrame| {
        profile_from_frame(frame, calib, &laser.stripe, &laser.triangulation, &laser.profile)
    };
    let mut out = PairsWriter::create(&args.out)?;
    let frame = d.laser.capture()?;
    let mut model = profile(&frame).ok().map(|p| (p, frame.meta.stamp.as_secs_f64()));
    let (mut pairs, mut failed, mut no_profile) = (0usize, 0usize, usize::from(model.is_none()));
    let mut times = Vec::new();
    for (k, mv) in moves.iter().cycle().take(args.steps).enumerate() {
        let before = truth.get();
        let odo = d.wheel.execute(*mv, Duration::from_secs(30))?;
        let moved = before.between(&truth.get());
        let guess = Pose2::new(odo.dz_mm, odo.dy_mm, odo.dtheta_rad);
        let frame = d.laser.capture()?;
        let t = frame.meta.stamp.as_secs_f64();
        let data = match profile(&frame) {
            Ok(p) => p,
            Err(e) => {
                // No model for the next move either: its guess would not span two moves.
                tracing::warn!("step {k}: no laser profile: {e}");
                no_profile += 1;
                model = None;
                continue;
            }
        };
        if let Some((m, t_model)) = &model {
            let matched = match_pair(m, &data, guess, &laser.tricp);
            failed += usize::from(matched.failure.is_some());
            times.push(matched.time_us);
            let source = PairSource {
                pair: pairs,
                model_scan: k,
                data_scan: k + 1,
                lines: None,
                times_s: (*t_model, t),
            };
            let record = PairRecord {
                source,
                model: m,
                data: &data,
                guess,
                reference: moved,
                truth: Some(moved),
            };
            out.write(&record, &matched)?;
            pairs += 1;
        }
        model = Some((data, t));
    }
    out.finish()?;
    let median = crate::stats::median(&times);
    println!(
        "{} moves, {pairs} pairs ({failed} failed, {no_profile} frames without a profile); \
         median {median:.0} µs a pair",
        args.steps,
    );
    let end = truth.get();
    let (z, y, th) = (end.z_mm, end.y_mm, end.theta_rad.to_degrees());
    println!("true end pose Z {z:.0} mm, Y {y:.0} mm, θ {th:.1}°");
    super::wrote::file(&args.out, &super::wrote::count(pairs, "pair"));
    Ok(())
}
