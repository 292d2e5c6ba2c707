//! Fig. 5: TrICP's error and U_icp against the number of overlapping laser points. The
//! overlap is varied by cutting each current profile to its middle share (as the laser
//! accuracy test does), the same rendered frames for every share; the scene's SIFT features
//! stay as they are, so the SIFT estimate is constant and the fusion shows what the overlap
//! does to it.

use super::methods::Method;
use super::runner::run_parallel;
use super::sweep::{Abscissa, Sweep, TrialRecords};
use super::walk::{walk, Run, WalkParams};
use super::ExperimentError;
use dsloc_hal::sim::world::World;

/// Shares of the current profile kept, the full profile first.
pub const DEFAULT_SHARES: [f64; 9] = [1.0, 0.7, 0.5, 0.35, 0.25, 0.18, 0.12, 0.08, 0.05];

pub const METHODS: [Method; 3] = [Method::Tricp, Method::Sift, Method::Fusion];

/// The sweep over `shares`, one trial per seed: TrICP only and the fusion on each share, SIFT
/// only once (it does not see the cut), all on the same rendered frames.
pub fn overlap_sweep(
    world: &World,
    template: &WalkParams,
    shares: &[f64],
    seeds: &[u64],
) -> Result<Sweep, ExperimentError> {
    let mut runs = vec![Run::whole(Method::Sift)];
    for &profile_share in shares {
        for method in [Method::Tricp, Method::Fusion] {
            runs.push(Run { method, profile_share });
        }
    }
    let walks = run_parallel(seeds, |&seed| {
        walk(world, &WalkParams { seed, runs: runs.clone(), ..template.clone() })
    })?;
    let mut sweep =
        Sweep { level_name: "profile_share", abscissa: Abscissa::OverlapPoints, rows: Vec::new() };
    for (k, &share) in shares.iter().enumerate() {
        // Each share's TrICP-only and fusion runs, and SIFT only, in METHODS' order.
        let picked = [1 + 2 * k, 0, 2 + 2 * k];
        for (trial, (w, &seed)) in walks.iter().zip(seeds).enumerate() {
            let records = &w.steps;
            let at = TrialRecords { level: share, trial, seed, records, runs: &runs };
            sweep.add_trial(at, &picked);
        }
    }
    Ok(sweep)
}
