//! Fig. 9: a route through the world, the laser and SIFT feature maps built with the fusion,
//! TrICP only and SIFT only, each trial's drift at the end, and the first trial's maps.

use super::methods::Method;
use super::route_maps::RouteMaps;
use super::runner::run_parallel;
use super::stats::{step_error, MeanSd};
use super::table::{cell, Table};
use super::walk::{walk, Run, Walk, WalkParams};
use super::ExperimentError;
use dsloc_hal::sim::world::World;
use dsloc_hal::Pose2;
use std::path::Path;

/// One method on one trial of the route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapTrial {
    pub trial: usize,
    pub seed: u64,
    pub method: Method,
    pub steps: usize,
    pub estimated: usize,
    /// Mean |error| of the motions the robot moved on: Tz mm, θ °.
    pub mean_abs_tz_mm: f64,
    pub mean_abs_theta_deg: f64,
    /// The end pose against the true one: |ΔZ, ΔY| mm, |Δθ| °.
    pub end_position_mm: f64,
    pub end_heading_deg: f64,
}

/// The CSV header of the maps experiment.
pub const MAP_COLUMNS: [&str; 9] = [
    "trial",
    "seed",
    "method",
    "steps",
    "estimated",
    "mean_abs_tz_mm",
    "mean_abs_theta_deg",
    "end_position_error_mm",
    "end_heading_error_deg",
];

/// The methods of the maps, in the picture's order.
const METHODS: [Method; 3] = [Method::Fusion, Method::Tricp, Method::Sift];

/// Walk the route once per seed; draw the first trial's maps into `picture`. The route is
/// fixed, so the frame-to-frame reference: a refused move goes on by dead reckoning and
/// re-anchors on its own views (as the daemon does on an operator's new goal), where the
/// robot's reference would have to match across every move after it.
pub fn map_trials(
    world: &World,
    template: &WalkParams,
    seeds: &[u64],
    picture: &Path,
) -> Result<Vec<MapTrial>, ExperimentError> {
    let jobs: Vec<(usize, u64)> = seeds.iter().copied().enumerate().collect();
    let runs: Vec<Run> = METHODS.into_iter().map(Run::whole).collect();
    let per_trial = run_parallel(&jobs, |&(trial, seed)| {
        let params = WalkParams { seed, keep_maps: true, runs: runs.clone(), ..template.clone() };
        let walked = walk(world, &params)?;
        let trials: Vec<MapTrial> =
            METHODS.iter().enumerate().map(|(k, &m)| method_trial(m, k, &walked)).collect();
        let maps = route_maps(walked, template.start);
        if trial == 0 {
            maps.picture(picture)?;
        }
        Ok(maps
            .drift()
            .into_iter()
            .zip(trials)
            .map(|(d, mut t)| {
                (t.trial, t.seed) = (trial, seed);
                (t.end_position_mm, t.end_heading_deg) = (d.position_mm, d.heading_deg);
                t
            })
            .collect::<Vec<_>>())
    })?;
    Ok(per_trial.into_iter().flatten().collect())
}

/// The maps of one walk, whose localizers are [`METHODS`]'.
fn route_maps(walked: Walk, start: Pose2) -> RouteMaps {
    let mut truth = vec![start];
    for r in &walked.steps {
        let last = truth.last().copied().unwrap_or(start);
        truth.push(last.compose(&r.truth));
    }
    RouteMaps::new(METHODS.into_iter().zip(walked.localizers).collect(), truth)
}

/// The step errors of run `k` (`method`) on a walk (the end pose is the maps' business).
fn method_trial(method: Method, k: usize, walked: &Walk) -> MapTrial {
    let mut estimated = 0;
    let errors: Vec<[f64; 3]> = walked
        .steps
        .iter()
        .filter_map(|r| r.runs.get(k).map(|s| (r, s)))
        .map(|(r, s)| {
            estimated += usize::from(s.accepted);
            step_error(&s.moved, &r.truth)
        })
        .collect();
    let mean = |k: usize| MeanSd::of(&errors.iter().map(|e| e[k].abs()).collect::<Vec<_>>()).mean;
    MapTrial {
        trial: 0,
        seed: 0,
        method,
        steps: errors.len(),
        estimated,
        mean_abs_tz_mm: mean(0),
        mean_abs_theta_deg: mean(2),
        end_position_mm: f64::NAN,
        end_heading_deg: f64::NAN,
    }
}

/// A row per trial and method.
pub fn map_csv(trials: &[MapTrial]) -> Table {
    let mut t = Table::new(&MAP_COLUMNS);
    for m in trials {
        t.push(vec![
            m.trial.to_string(),
            m.seed.to_string(),
            m.method.key().to_string(),
            m.steps.to_string(),
            m.estimated.to_string(),
            cell(m.mean_abs_tz_mm, 4),
            cell(m.mean_abs_theta_deg, 5),
            cell(m.end_position_mm, 3),
            cell(m.end_heading_deg, 4),
        ]);
    }
    t
}

/// Per method: trials, mean estimated moves, mean |Tz| and |θ|, end errors mean ± σ.
pub fn map_summary(trials: &[MapTrial]) -> Table {
    let mut t = Table::new(&[
        "method",
        "trials",
        "estimated",
        "mean |Tz| mm",
        "mean |θ| °",
        "end position mm",
        "sd",
        "end heading °",
        "sd",
    ]);
    for method in [Method::Fusion, Method::Tricp, Method::Sift] {
        let of: Vec<&MapTrial> = trials.iter().filter(|m| m.method == method).collect();
        let stat =
            |f: fn(&MapTrial) -> f64| MeanSd::of(&of.iter().map(|m| f(m)).collect::<Vec<_>>());
        let (pos, head) = (stat(|m| m.end_position_mm), stat(|m| m.end_heading_deg));
        t.push(vec![
            method.key().to_string(),
            of.len().to_string(),
            cell(stat(|m| m.estimated as f64).mean, 1),
            cell(stat(|m| m.mean_abs_tz_mm).mean, 3),
            cell(stat(|m| m.mean_abs_theta_deg).mean, 4),
            cell(pos.mean, 2),
            cell(pos.sd, 2),
            cell(head.mean, 3),
            cell(head.sd, 3),
        ]);
    }
    t
}
