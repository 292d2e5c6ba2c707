//! Figs. 6 and 7: SIFT's error and U_sift, and the fusion's beside each sensor alone, against
//! the number of matched SIFT features. The features are varied by scaling every texture's
//! `features_per_m2` (fewer blobs on the walls, fewer SIFT features); the laser sees the same
//! geometry at every level.

use super::methods::Method;
use super::runner::run_parallel;
use super::sweep::{Abscissa, Sweep, TrialRecords};
use super::walk::{walk, Run, WalkParams};
use super::world::WorldText;
use super::ExperimentError;

/// Texture factors, the world as it is first.
pub const DEFAULT_TEXTURE: [f64; 9] = [1.0, 0.5, 0.3, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01];

/// The sweep over texture `factors`, one trial per seed and factor, a localizer per method.
pub fn texture_sweep(
    world: &WorldText,
    template: &WalkParams,
    factors: &[f64],
    seeds: &[u64],
    methods: &[Method],
) -> Result<Sweep, ExperimentError> {
    let worlds =
        factors.iter().map(|&f| world.with_texture_scaled(f)).collect::<Result<Vec<_>, _>>()?;
    let runs: Vec<Run> = methods.iter().copied().map(Run::whole).collect();
    let jobs: Vec<(usize, usize)> =
        (0..factors.len()).flat_map(|l| (0..seeds.len()).map(move |t| (l, t))).collect();
    let walks = run_parallel(&jobs, |&(level, trial)| {
        let params = WalkParams { seed: seeds[trial], runs: runs.clone(), ..template.clone() };
        walk(&worlds[level], &params)
    })?;
    let mut sweep =
        Sweep { level_name: "texture_factor", abscissa: Abscissa::Inliers, rows: Vec::new() };
    let picked: Vec<usize> = (0..runs.len()).collect();
    for (&(level, trial), w) in jobs.iter().zip(&walks) {
        let records = &w.steps;
        let at =
            TrialRecords { level: factors[level], trial, seed: seeds[trial], records, runs: &runs };
        sweep.add_trial(at, &picked);
    }
    Ok(sweep)
}
