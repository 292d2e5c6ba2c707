//! Samples from simulator trials: the experiments' walks ([`crate::experiment::walk()`]) under
//! several seeds, in the nominal condition and in varied ones, so that every bin of the U
//! tables sees data: the current profile cut to its middle share (fewer corners, a shorter
//! overlap: Table 1's bins) and the world's texture thinned out (fewer matched features:
//! Table 2's bands).

use super::{CalibrateError, LaserSample, Samples, VisionSample};
use crate::experiment::methods::Method;
use crate::experiment::runner::run_parallel;
use crate::experiment::stats::step_error;
use crate::experiment::walk::{walk, Run, StepRecord, WalkParams};
use crate::experiment::world::WorldText;
use crate::experiment::LaserOutcome;
use crate::fusion::{gate, FusionParams, MoveKind};
use dsloc_hal::Pose2;
use std::path::PathBuf;

/// Shares of the current profile TrICP also runs on, besides the full profile.
pub const PROFILE_SHARES: [f64; 6] = [0.7, 0.5, 0.35, 0.25, 0.18, 0.12];
/// Texture factors SIFT also runs with, besides the world as it is (1).
pub const TEXTURE_FACTORS: [f64; 5] = [0.5, 0.3, 0.2, 0.1, 0.05];

/// The trials to run.
#[derive(Debug, Clone)]
pub struct TrialPlan {
    pub world: WorldText,
    /// Its file, for the fragment.
    pub world_path: PathBuf,
    /// The sensors, the simulator, the route and the odometry; the plan sets the seeds.
    pub walk: WalkParams,
    pub trials: usize,
    /// Trial k runs under sensor seed `first_seed + k`.
    pub first_seed: u64,
    pub profile_shares: Vec<f64>,
    pub texture_factors: Vec<f64>,
    /// The fusion's parameters: its gate leaves false matches out.
    pub fusion: FusionParams,
    /// The configuration file, for the fragment.
    pub config: String,
}

/// One walk of a trial: the world as it is with both sensors (and the profile cuts), or a
/// thinned texture with SIFT only.
#[derive(Debug, Clone, Copy)]
struct Job {
    seed: u64,
    /// Index into the thinned worlds; `None`: the world as it is.
    texture: Option<usize>,
}

/// Walk every trial of `plan` (one per core at a time) and collect the samples.
pub fn trial_samples(plan: &TrialPlan) -> Result<Samples, CalibrateError> {
    let bad = |s: &str| Err(CalibrateError::BadParameter(s.to_string()));
    if plan.trials == 0 {
        return bad("the number of trials must be at least 1");
    }
    if plan.walk.moves.is_empty() {
        return bad("the route has no moves");
    }
    let thinned = plan
        .texture_factors
        .iter()
        .map(|&f| plan.world.with_texture_scaled(f))
        .collect::<Result<Vec<_>, _>>()?;
    let seeds: Vec<u64> =
        (0..plan.trials as u64).map(|k| plan.first_seed.wrapping_add(k)).collect();
    let jobs: Vec<Job> = seeds
        .iter()
        .flat_map(|&seed| {
            let textures = (0..thinned.len()).map(Some);
            std::iter::once(None).chain(textures).map(move |texture| Job { seed, texture })
        })
        .collect();
    // The nominal walk: TrICP on the whole profile, then on each cut, and SIFT; a thinned
    // texture: SIFT only.
    let shares = std::iter::once(1.0).chain(plan.profile_shares.iter().copied());
    let mut nominal_runs: Vec<Run> =
        shares.map(|profile_share| Run { method: Method::Tricp, profile_share }).collect();
    nominal_runs.push(Run::whole(Method::Sift));
    let thinned_runs = vec![Run::whole(Method::Sift)];
    let walks = run_parallel(&jobs, |job| {
        let (world, runs) = match job.texture {
            None => (&plan.world.world, nominal_runs.clone()),
            Some(t) => (&thinned[t], thinned_runs.clone()),
        };
        walk(world, &WalkParams { seed: job.seed, runs, keep_maps: false, ..plan.walk.clone() })
    })?;
    let mut samples = Samples::default();
    for (job, w) in jobs.iter().zip(&walks) {
        let nominal = job.texture.is_none();
        for step in &w.steps {
            add_step(&mut samples, step, nominal, &plan.fusion);
        }
    }
    let last = seeds.last().copied().unwrap_or(plan.first_seed);
    samples.source = format!(
        "{} simulator trial{} of {} moves (sensor seeds {}-{last}) in {}, configuration {}; \
         profile shares {:?} and texture factors {:?} besides the nominal condition",
        plan.trials,
        if plan.trials == 1 { "" } else { "s" },
        plan.walk.moves.len(),
        plan.first_seed,
        plan.world.origin,
        plan.config,
        plan.profile_shares,
        plan.texture_factors,
    );
    samples.world = plan.world_path.clone();
    Ok(samples)
}

/// The samples of one move; `nominal`: the world's own texture.
fn add_step(samples: &mut Samples, step: &StepRecord, nominal: bool, fusion: &FusionParams) {
    let gated = |motion: &Pose2| gate(motion, &step.guess, fusion).is_err();
    let kind = MoveKind::of(&step.guess);
    let laser_sample = |o: &LaserOutcome, nominal| {
        let reading = o.reading.filter(|_| o.usable)?;
        Some(LaserSample {
            error: step_error(&reading.motion, &step.truth),
            corners: o.corners,
            overlap_mm: o.overlap_length_mm,
            nominal,
            gated: gated(&reading.motion),
            kind,
        })
    };
    let mut lasers = step.runs.iter().filter_map(|r| r.laser.as_ref());
    if let Some(laser) = lasers.next() {
        samples.laser_moves += usize::from(nominal);
        samples.laser.extend(laser_sample(laser, nominal));
        // The cuts are a varied condition: Table 1's data, not the model's.
        samples.laser.extend(lasers.filter_map(|w| laser_sample(w, false)));
    }
    if let Some(vision) = &step.vision() {
        samples.vision_moves += usize::from(nominal);
        samples.vision.extend(vision.reading.map(|r| VisionSample {
            error: step_error(&r.motion, &step.truth),
            inliers: vision.inliers,
            nominal,
            gated: gated(&r.motion),
            kind,
        }));
    }
}
