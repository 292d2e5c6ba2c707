//! `dsloc calibrate-errors`: the error models and U tables fitted from simulator trials or a
//! recording with ground truth; the logic is in `crate::calibrate_errors`.

use crate::calibrate_errors::recording::recording_samples;
use crate::calibrate_errors::trials::{trial_samples, TrialPlan, PROFILE_SHARES, TEXTURE_FACTORS};
use crate::calibrate_errors::{calibrate, date_of_unix_seconds, fragment, summary, Rule};
use crate::config::Config;
use crate::experiment::route::{motion_of, parse_route, LAB_ROUTE};
use crate::experiment::world::WorldText;
use crate::experiment::WalkParams;
use crate::record::Recording;
use anyhow::Context;
use std::path::PathBuf;
use std::time::{Instant, SystemTime};

#[derive(Debug, clap::Args)]
pub(super) struct CalibrateErrorsArgs {
    /// The configuration fragment to write (TOML).
    #[arg(long)]
    out: PathBuf,
    /// Configuration: the sensors, the simulator, the current U tables.
    #[arg(long, default_value = "config/sim.toml")]
    config: PathBuf,
    /// World file instead of the configuration's (`sim.world`).
    #[arg(long, conflicts_with = "recording")]
    world: Option<PathBuf>,
    /// Trials (the route walked under different sensor seeds); 3 × 20 moves, as the paper's 60.
    #[arg(long, default_value_t = 3, conflicts_with = "recording")]
    trials: usize,
    /// Sensor seed of the first trial; trial k uses seed + k.
    #[arg(long, default_value_t = 1, conflicts_with = "recording")]
    seed: u64,
    /// The route: T<mm> translates, R<deg> rotates; the default goes around the lab and back.
    #[arg(long, default_value = LAB_ROUTE, conflicts_with = "recording")]
    moves: String,
    /// Fit on this recording (`dsloc run --record`, simulated devices) instead of trials.
    #[arg(long)]
    recording: Option<PathBuf>,
}

pub(super) fn run(args: &CalibrateErrorsArgs) -> anyhow::Result<()> {
    let config = Config::load(&args.config)?;
    // Before the trials: a fragment that cannot be written costs nothing.
    crate::output::prepare_file(&args.out)?;
    let start = Instant::now();
    let samples = match &args.recording {
        Some(path) => {
            let recording = Recording::open(path)?;
            recording_samples(&config, &recording)?
        }
        None => {
            let world_path = args.world.clone().unwrap_or_else(|| config.world_path());
            let world = WorldText::read(&world_path)?;
            let moves = parse_route(&args.moves)?.into_iter().map(motion_of).collect();
            let plan = TrialPlan {
                world,
                world_path,
                walk: WalkParams::from_config(&config, moves),
                trials: args.trials,
                first_seed: args.seed,
                profile_shares: PROFILE_SHARES.to_vec(),
                texture_factors: TEXTURE_FACTORS.to_vec(),
                fusion: config.fusion.clone(),
                config: args.config.display().to_string(),
            };
            trial_samples(&plan)?
        }
    };
    let mut samples = samples;
    // Absolute: the fragment loads from any folder.
    if let Ok(world) = std::fs::canonicalize(&samples.world) {
        samples.world = world;
    }
    let cal = calibrate(
        &samples,
        &config.laser.uncertainty,
        &config.vision.uncertainty,
        &Rule::default(),
    )?;
    let secs = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let text = fragment(&cal, &samples, &date_of_unix_seconds(secs));
    std::fs::write(&args.out, text).with_context(|| format!("writing {}", args.out.display()))?;
    println!("from {}", samples.source);
    print!("{}", summary(&cal));
    println!("fitted in {:.1} s", start.elapsed().as_secs_f64());
    super::wrote::file(&args.out, "");
    Ok(())
}
