//! The whole laser path on the simulator: rendered frames → profiles → TrICP, over the lab
//! route's steps (translations 400–700 mm, rotations 20–40°) with seeded sensor noise and
//! odometry noise on the initial guess. Assertions on medians and tails of many trials.
//!
//! `cargo test --release --test laser_accuracy -- --nocapture` prints the table by overlap.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::laser::profile::profile_from_frame;
use dsloc::laser::profile_window;
use dsloc::laser::tricp::{trimmed_icp, ModelTree};
use dsloc::laser::uncertainty::icp_uncertainty;
use dsloc::laser::{LaserParams, Profile};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::{FrameMeta, LaserFrame, Pose2};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::support;
use dsloc::stats::quantile;
use support::{lab_path, motion_of, odometry, ROUTE};

fn world() -> World {
    World::load(&lab_path()).unwrap()
}

fn profile(world: &World, pose: &Pose2, seed: u64, seq: u64, params: &LaserParams) -> Profile {
    let rig = dsloc_hal::sim::default_rig();
    let sim = LaserSimParams { seed, ..LaserSimParams::default() };
    let (on, off) = render_laser(world, &rig.laser, &sim, pose, seq);
    let frame = LaserFrame { meta: FrameMeta::default(), laser_on: on, laser_off: off };
    profile_from_frame(&frame, &rig.laser, &params.stripe, &params.triangulation, &params.profile)
        .unwrap()
}

struct Trial {
    dz_err: f64,
    dtheta_err_deg: f64,
    overlap: f64,
    uncertainty: f64,
    confident: bool,
}

/// One step of the route under sensor seed `seed`: its TrICP error against the ground truth.
fn trial(world: &World, start: Pose2, step: (char, f64), seed: u64, params: &LaserParams) -> Trial {
    let motion = motion_of(step);
    let end = start.compose(&motion);
    let prev = profile(world, &start, seed, 0, params);
    let cur = profile(world, &end, seed, 1, params);
    // Odometry noise on the guess: 3 % of the distance per axis and 1.5° (a slipping base).
    let mut rng = Pcg64::seed_from_u64(seed);
    let guess = odometry(&motion, &mut rng);
    let model = ModelTree::from_profile(&prev, &params.tricp).unwrap();
    let est = trimmed_icp(&model, &cur, guess, &params.tricp).unwrap();
    Trial {
        dz_err: (est.motion.z_mm - motion.z_mm).abs(),
        dtheta_err_deg: wrap_angle(est.motion.theta_rad - motion.theta_rad).abs().to_degrees(),
        overlap: est.overlap_ratio,
        uncertainty: icp_uncertainty(&params.uncertainty, &est),
        confident: est.converged && !est.degeneracy.is_degenerate(),
    }
}

fn trials(params: &LaserParams, seeds: u64) -> Vec<Trial> {
    let world = world();
    let mut out = Vec::new();
    for seed in 0..seeds {
        let mut pose = Pose2::default();
        for step in ROUTE {
            let t = trial(&world, pose, step, 100 + seed, params);
            out.push(t);
            pose = pose.compose(&motion_of(step));
        }
    }
    out
}

#[test]
fn tricp_meets_the_accuracy_targets_along_the_lab_route() {
    let params = LaserParams::default();
    let all = trials(&params, 3);
    let good: Vec<&Trial> = all.iter().filter(|t| t.overlap >= 0.5).collect();
    let dz: Vec<f64> = good.iter().map(|t| t.dz_err).collect();
    let th: Vec<f64> = good.iter().map(|t| t.dtheta_err_deg).collect();
    let (dz50, dz90) = (quantile(&dz, 0.5), quantile(&dz, 0.9));
    let (th50, th90) = (quantile(&th, 0.5), quantile(&th, 0.9));
    println!(
        "{} of {} trials with overlap >= 0.5: |Tz err| median {dz50:.2} mm p90 {dz90:.2} mm; \
         |θ err| median {th50:.3}° p90 {th90:.3}°",
        good.len(),
        all.len()
    );
    assert!(good.len() * 2 >= all.len(), "most route steps overlap by half or more");
    // The targets, then regression bounds at about three times what is measured
    // (2026-12-23, 39 of 60 trials: median 0.08 mm / 0.011°, p90 0.30 mm / 0.038°, the
    // README's figures).
    assert!(dz50 <= 5.0, "median |Tz error| {dz50:.2} mm");
    assert!(th50 <= 0.3, "median |θ error| {th50:.3}°");
    assert!(dz50 <= 0.25 && th50 <= 0.035, "median {dz50:.3} mm, {th50:.4}°");
    assert!(dz90 <= 0.9 && th90 <= 0.12, "p90 {dz90:.3} mm, {th90:.4}°");
    // A confident estimate is never far off: the tail the fusion would trust.
    for t in all.iter().filter(|t| t.confident && t.uncertainty < 1.0) {
        assert!(
            t.dz_err < 50.0 && t.dtheta_err_deg < 2.0,
            "confident but wrong: {:.1} mm {:.2}°",
            t.dz_err,
            t.dtheta_err_deg
        );
    }
}

/// Bands of the overlap ratio TrICP found: (label, from, below).
const BANDS: [(&str, f64, f64); 3] =
    [("< 0.5", 0.0, 0.5), ("0.5–0.7", 0.5, 0.7), ("≥ 0.7", 0.7, 1.01)];

#[test]
fn at_partial_overlap_trimming_beats_plain_icp_and_error_rises_as_overlap_falls() {
    let tricp = LaserParams::default();
    let mut plain = LaserParams::default();
    plain.tricp.trimmed = false;
    let (t_all, p_all) = (trials(&tricp, 3), trials(&plain, 3));
    // Partial overlap as TrICP measured it, the same trials for plain ICP.
    let partial: Vec<usize> = (0..t_all.len()).filter(|&i| t_all[i].overlap <= 0.6).collect();
    let err = |v: &[Trial], i: usize| v[i].dz_err + v[i].dtheta_err_deg * 10.0; // mm + 10 mm/°
    let t_med = quantile(&partial.iter().map(|&i| err(&t_all, i)).collect::<Vec<_>>(), 0.5);
    let p_med = quantile(&partial.iter().map(|&i| err(&p_all, i)).collect::<Vec<_>>(), 0.5);
    println!(
        "{} partial-overlap trials: TrICP median {t_med:.2}, plain ICP {p_med:.2} (mm + 10·deg)",
        partial.len()
    );
    println!("overlap band | trials | TrICP |Tz| p50/p90 mm | θ p50/p90 ° | U_icp p50 | plain ICP |Tz| p50/p90 mm | θ p50/p90 °");
    let mut rows = Vec::new();
    for (name, lo, hi) in BANDS {
        let idx: Vec<usize> =
            (0..t_all.len()).filter(|&i| t_all[i].overlap >= lo && t_all[i].overlap < hi).collect();
        if idx.is_empty() {
            continue;
        }
        let stats = |v: &[Trial]| {
            let dz: Vec<f64> = idx.iter().map(|&i| v[i].dz_err).collect();
            let th: Vec<f64> = idx.iter().map(|&i| v[i].dtheta_err_deg).collect();
            let u: Vec<f64> = idx.iter().map(|&i| v[i].uncertainty).collect();
            let q = |x: &Vec<f64>, p| quantile(x, p);
            (q(&dz, 0.5), q(&dz, 0.9), q(&th, 0.5), q(&th, 0.9), q(&u, 0.5))
        };
        let (t, p) = (stats(&t_all), stats(&p_all));
        println!(
            "{name:>12} | {:>6} | {:.2} / {:.2} | {:.3} / {:.3} | {:.2} | {:.2} / {:.2} | {:.3} / {:.3}",
            idx.len(), t.0, t.1, t.2, t.3, t.4, p.0, p.1, p.2, p.3
        );
        rows.push(t);
    }
    assert!(partial.len() >= 10, "enough partial-overlap trials: {}", partial.len());
    assert!(t_med * 3.0 <= p_med, "TrICP {t_med:.2} vs plain ICP {p_med:.2}");
    // Regression bounds near what is measured (2026-12-23, 35 trials at overlap ≤ 0.6: TrICP
    // 0.41, plain ICP 29.84, the README's figures; a ratio of 73): TrICP's own median at about
    // 3×, and trimming still worth more than a factor 25.
    assert!(t_med <= 1.2, "TrICP's partial-overlap median {t_med:.2} (mm + 10 mm/°)");
    assert!(t_med * 25.0 <= p_med, "TrICP {t_med:.2} vs plain ICP {p_med:.2}");
    // Fig. 5's trend: the lowest-overlap band has the largest error tail and uncertainty.
    let (low, high) = (rows[0], rows[rows.len() - 1]);
    assert!(low.1 > high.1, "p90 |Tz| error falls with overlap: {low:?} vs {high:?}");
    // U_icp by Table 1 (L = 200 mm) saturates at 0.2 here: every overlap is longer than L/2
    // along a 1.7 m profile, so it cannot show the trend yet (issue 3 note).
}

/// Fig. 5 of the paper: shrink the current profile to a window around its middle, so that
/// fewer of its points overlap the previous one, and watch error and U_icp.
#[test]
fn error_and_uncertainty_rise_as_the_overlap_shrinks() {
    let world = world();
    let params = LaserParams::default();
    let shares = [1.0, 0.5, 0.25, 0.12, 0.06];
    let mut rows = vec![Vec::new(); shares.len()];
    for seed in 0..3u64 {
        let mut pose = Pose2::default();
        for step in ROUTE {
            let motion = motion_of(step);
            let end = pose.compose(&motion);
            let prev = profile(&world, &pose, 200 + seed, 0, &params);
            let cur = profile(&world, &end, 200 + seed, 1, &params);
            let model = ModelTree::from_profile(&prev, &params.tricp).unwrap();
            let guess = Pose2::new(motion.z_mm * 1.02, 8.0, motion.theta_rad + 0.015);
            for (k, share) in shares.iter().enumerate() {
                // The middle of the profile, with the corners seen in it only.
                let window = profile_window(&cur, *share);
                let (err, u) = match trimmed_icp(&model, &window, guess, &params.tricp) {
                    Ok(est) => (
                        (est.motion.z_mm - motion.z_mm).abs()
                            + wrap_angle(est.motion.theta_rad - motion.theta_rad)
                                .abs()
                                .to_degrees()
                                * 10.0,
                        icp_uncertainty(&params.uncertainty, &est),
                    ),
                    Err(_) => (f64::NAN, params.uncertainty.no_evidence),
                };
                rows[k].push((err, u));
            }
            pose = end;
        }
    }
    println!("share of profile | error p50 (mm + 10·deg) | mean U_icp | failures");
    let mut summary = Vec::new();
    for (share, row) in shares.iter().zip(&rows) {
        let ok: Vec<f64> = row.iter().map(|r| r.0).filter(|e| e.is_finite()).collect();
        let failures = row.len() - ok.len();
        let err = if ok.is_empty() { f64::INFINITY } else { quantile(&ok, 0.5) };
        let u = row.iter().map(|r| r.1).sum::<f64>() / row.len() as f64;
        println!("{share:>16} | {err:>8.2} | {u:.2} | {failures}");
        summary.push((err, u));
    }
    let (full, least) = (summary[0], summary[summary.len() - 1]);
    assert!(least.0 > full.0, "error rises as the overlap shrinks: {summary:?}");
    assert!(least.1 > full.1 + 0.2, "U_icp rises as the overlap shrinks: {summary:?}");
    for w in summary.windows(2) {
        assert!(w[1].1 >= w[0].1 - 0.02, "U_icp never falls as the overlap shrinks: {summary:?}");
    }
}
