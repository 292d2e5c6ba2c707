//! `dsloc experiment NAME`: the paper's experiments (section 6) on the simulator; the logic
//! is in `crate::experiment`.

use crate::config::Config;
use crate::experiment::route::{motion_of, parse_route, LAB_ROUTE};
use crate::experiment::world::WorldText;
use crate::experiment::{run_experiment, Experiment, ExperimentParams, WalkParams};
use anyhow::Context;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub(super) struct ExperimentArgs {
    /// overlap (Fig. 5), features (Fig. 6), fusion (Fig. 7) or maps (Fig. 9).
    name: Experiment,
    /// Folder for NAME.csv and NAME.png.
    #[arg(long)]
    out: PathBuf,
    /// Configuration: the sensors' parameters, the fusion's error models, the simulator.
    #[arg(long, default_value = "config/sim.toml")]
    config: PathBuf,
    /// World file instead of the configuration's (`sim.world`).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Trials (routes walked under different sensor seeds) per setting.
    #[arg(long, default_value_t = 5)]
    trials: usize,
    /// Sensor seed of the first trial; trial k uses seed + k.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The route: T<mm> translates, R<deg> rotates; the default goes around the lab and back.
    #[arg(long, default_value = LAB_ROUTE)]
    moves: String,
    /// Walk only the route's first N moves.
    #[arg(long)]
    steps: Option<usize>,
    /// The varied setting's levels, comma-separated: profile shares (overlap) or texture
    /// factors (features, fusion); default: the experiment's own. For maps, one texture
    /// factor for the world (default 1).
    #[arg(long, value_delimiter = ',')]
    levels: Option<Vec<f64>>,
}

pub(super) fn run(args: &ExperimentArgs) -> anyhow::Result<()> {
    let config = Config::load(&args.config)?;
    crate::output::prepare_folder(&args.out)?;
    let world_path = args.world.clone().unwrap_or_else(|| config.world_path());
    let world = WorldText::read(&world_path)?;
    let mut moves = parse_route(&args.moves)?;
    if let Some(n) = args.steps {
        moves.truncate(n);
    }
    let walk = WalkParams::from_config(&config, moves.into_iter().map(motion_of).collect());
    let params = ExperimentParams {
        experiment: args.name,
        world,
        walk,
        trials: args.trials,
        first_seed: args.seed,
        levels: args.levels.clone(),
    };
    let start = Instant::now();
    let report = run_experiment(&params, &args.out)
        .with_context(|| format!("experiment {}", args.name.name()))?;
    print!("{}", report.summary);
    println!("{} trials, {:.1} s", args.trials, start.elapsed().as_secs_f64());
    super::wrote::file(&report.csv, "");
    super::wrote::file(&report.png, "");
    Ok(())
}
