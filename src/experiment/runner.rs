//! Running a named experiment: its trials (one per core at a time), its CSV, its plot
//! and its summary table.

use super::features::{texture_sweep, DEFAULT_TEXTURE};
use super::maps::{map_csv, map_summary, map_trials};
use super::methods::Method;
use super::overlap::{overlap_sweep, DEFAULT_SHARES, METHODS as OVERLAP_METHODS};
use super::plot::write_plot;
use super::sweep::Sweep;
use super::walk::WalkParams;
use super::world::WorldText;
use super::ExperimentError;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The experiments, by the paper's figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// Fig. 5: TrICP against the laser overlap.
    Overlap,
    /// Fig. 6: SIFT against the SIFT features.
    Features,
    /// Fig. 7: the fusion, TrICP only and SIFT only against the SIFT features.
    Fusion,
    /// Fig. 9: the maps of a route.
    Maps,
}

impl Experiment {
    pub const ALL: [Experiment; 4] =
        [Experiment::Overlap, Experiment::Features, Experiment::Fusion, Experiment::Maps];

    pub fn name(self) -> &'static str {
        match self {
            Experiment::Overlap => "overlap",
            Experiment::Features => "features",
            Experiment::Fusion => "fusion",
            Experiment::Maps => "maps",
        }
    }
}

impl FromStr for Experiment {
    type Err = ExperimentError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let found = Experiment::ALL.into_iter().find(|e| e.name() == s);
        found.ok_or_else(|| ExperimentError::UnknownExperiment(s.to_string()))
    }
}

/// Everything an experiment depends on.
#[derive(Debug, Clone)]
pub struct ExperimentParams {
    pub experiment: Experiment,
    pub world: WorldText,
    /// The simulator, the localizers' parameters, the route and the odometry; the experiment
    /// sets the seeds and the localizers.
    pub walk: WalkParams,
    pub trials: usize,
    /// Trial k runs under sensor seed `first_seed + k`, the same at every level.
    pub first_seed: u64,
    /// The levels of the varied setting; `None`: the experiment's own.
    pub levels: Option<Vec<f64>>,
}

/// What an experiment wrote and found.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub csv: PathBuf,
    pub png: PathBuf,
    /// The summary table, as text.
    pub summary: String,
}

/// Run the experiment and write `NAME.csv` and `NAME.png` into `out_dir`.
pub fn run_experiment(
    params: &ExperimentParams,
    out_dir: &Path,
) -> Result<Report, ExperimentError> {
    let bad = |s: String| Err(ExperimentError::BadParameter(s));
    if params.trials == 0 {
        return bad("the number of trials must be at least 1".into());
    }
    if params.walk.moves.is_empty() {
        return bad("the route has no moves".into());
    }
    if params.levels.as_ref().is_some_and(Vec::is_empty) {
        return bad("no levels given".into());
    }
    std::fs::create_dir_all(out_dir)
        .map_err(|source| ExperimentError::Io { path: out_dir.to_path_buf(), source })?;
    let name = params.experiment.name();
    let (csv, png) = (out_dir.join(format!("{name}.csv")), out_dir.join(format!("{name}.png")));
    let seeds: Vec<u64> =
        (0..params.trials as u64).map(|k| params.first_seed.wrapping_add(k)).collect();
    let levels = |default: &[f64]| params.levels.clone().unwrap_or_else(|| default.to_vec());
    let w = &params.walk;
    let sweep_out = |sweep: Sweep, methods: &[Method]| -> Result<String, ExperimentError> {
        sweep.csv().write_csv(&csv)?;
        write_plot(&png, &sweep.figure(methods))?;
        Ok(sweep.summary_table().text())
    };
    let summary = match params.experiment {
        Experiment::Overlap => {
            let world = params.world.world.clone();
            let sweep = overlap_sweep(&world, w, &levels(&DEFAULT_SHARES), &seeds)?;
            sweep_out(sweep, &[Method::Tricp, Method::Fusion])?
        }
        Experiment::Features => {
            let methods = [Method::Sift];
            let sweep =
                texture_sweep(&params.world, w, &levels(&DEFAULT_TEXTURE), &seeds, &methods)?;
            sweep_out(sweep, &methods)?
        }
        Experiment::Fusion => {
            let sweep = texture_sweep(
                &params.world,
                w,
                &levels(&DEFAULT_TEXTURE),
                &seeds,
                &OVERLAP_METHODS,
            )?;
            sweep_out(sweep, &OVERLAP_METHODS)?
        }
        Experiment::Maps => {
            // A level, if given, is the texture factor of the world the route goes through.
            let factor = match params.levels.as_deref() {
                None => 1.0,
                Some([factor]) => *factor,
                Some(_) => return bad("maps takes one level: the texture factor".into()),
            };
            let world = params.world.with_texture_scaled(factor)?;
            let trials = map_trials(&world, w, &seeds, &png)?;
            map_csv(&trials).write_csv(&csv)?;
            map_summary(&trials).text()
        }
    };
    Ok(Report { csv, png, summary })
}

/// `f` on every job, on as many threads as there are cores (at most one per job); the
/// results in the jobs' order, or the first error.
pub fn run_parallel<J: Sync, T: Send>(
    jobs: &[J],
    f: impl Fn(&J) -> Result<T, ExperimentError> + Sync,
) -> Result<Vec<T>, ExperimentError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(jobs.len());
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    // After the first error the other workers take no new job: its error is the result.
    let failed = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<T, ExperimentError>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| loop {
                if failed.load(Ordering::Relaxed) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let result = f(job);
                failed.fetch_or(result.is_err(), Ordering::Relaxed);
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                tracing::info!("trial {finished} of {} done", jobs.len());
                if let Some(slot) = results.lock().ok().as_mut().and_then(|r| r.get_mut(k)) {
                    *slot = Some(result);
                }
            });
        }
    });
    let results = results.into_inner().map_err(|_| ExperimentError::TrialPanicked)?;
    // Jobs are taken in order, so a job left untaken comes after the failed one: `collect`
    // stops at that error first.
    results.into_iter().map(|r| r.unwrap_or(Err(ExperimentError::TrialPanicked))).collect()
}
