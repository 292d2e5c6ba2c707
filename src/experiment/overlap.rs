//! Fig. 5: TrICP's error and U_icp against the number of overlapping laser points. The
//! overlap is varied by cutting each current profile to its middle share (as the laser
//! accuracy test does), the same rendered frames for every share; the scene's SIFT features
//! stay as they are, so the SIFT estimate is constant and the fusion shows what the overlap
//! does to it.

use super::methods::{Method, MethodParams};
use super::runner::run_parallel;
use super::sweep::{Abscissa, Sweep, TrialRecords};
use super::walk::{walk, WalkParams};
use super::ExperimentError;
use dsloc_hal::sim::world::World;

/// Shares of the current profile kept, the full profile first.
pub const DEFAULT_SHARES: [f64; 9] = [1.0, 0.7, 0.5, 0.35, 0.25, 0.18, 0.12, 0.08, 0.05];

pub const METHODS: [Method; 3] = [Method::Tricp, Method::Sift, Method::Fusion];

/// The sweep over `shares`, one trial per seed.
pub fn overlap_sweep(
    world: &World,
    template: &WalkParams,
    estimation: &MethodParams,
    shares: &[f64],
    seeds: &[u64],
) -> Result<Sweep, ExperimentError> {
    let walks = run_parallel(seeds, |&seed| {
        let params = WalkParams {
            seed,
            laser_shares: shares.to_vec(),
            use_laser: true,
            use_vision: true,
            ..template.clone()
        };
        walk(world, &params)
    })?;
    let mut sweep =
        Sweep { level_name: "profile_share", abscissa: Abscissa::OverlapPoints, rows: Vec::new() };
    for (k, &share) in shares.iter().enumerate() {
        for (trial, (w, &seed)) in walks.iter().zip(seeds).enumerate() {
            let at = TrialRecords { level: share, trial, seed, records: &w.steps };
            sweep.add_trial(at, &METHODS, |r| r.windows.get(k).copied(), estimation);
        }
    }
    Ok(sweep)
}
