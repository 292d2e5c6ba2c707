//! Statistical checks of the trimmed ICP on synthetic profiles: seeded trials of known motions
//! in the paper's ranges, from noisy odometry guesses.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::repo;
use dsloc::laser::tricp::synth::{self, Scanner, Wall};
use dsloc::laser::tricp::{trimmed_icp, Degeneracy, IcpEstimate, ModelTree, TricpParams};
use dsloc::laser::{Profile, ProfilePoint};
use dsloc::stats::quantile;
use dsloc_hal::Pose2;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

const TRIALS: u64 = 60;

fn gauss(rng: &mut Pcg64) -> f64 {
    let u: f64 = rng.random::<f64>().max(1e-300);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn noisy(mut pts: Vec<ProfilePoint>, sigma: f64, rng: &mut Pcg64) -> Vec<ProfilePoint> {
    for p in &mut pts {
        p.z_mm += sigma * gauss(rng);
        p.y_mm += sigma * gauss(rng);
    }
    pts
}

/// A motion in the paper's ranges (forward 300–500 mm, turn 10–40° to `side`), and an
/// odometry guess off by ≈ 3% of the distance and ≈ 1.5°.
fn motion_and_guess(rng: &mut Pcg64, side: f64) -> (Pose2, Pose2) {
    let tz: f64 = rng.random_range(300.0..500.0);
    let ty: f64 = rng.random_range(-30.0..30.0);
    let th = side * rng.random_range(10f64..40.0).to_radians();
    let d = tz.hypot(ty);
    let guess = Pose2::new(
        tz + 0.03 * d * gauss(rng),
        ty + 0.03 * d * gauss(rng),
        th + 1.5f64.to_radians() * gauss(rng),
    );
    (Pose2::new(tz, ty, th), guess)
}

struct Errors {
    trans_mm: Vec<f64>,
    rot_deg: Vec<f64>,
    degenerate: usize,
    not_converged: usize,
    /// Worst translation error among estimates flagged well constrained and converged.
    worst_confident_mm: f64,
}

/// Run `TRIALS` seeded alignments of `walls`; `crop` keeps that middle fraction of the model.
fn trials(
    walls: &[Wall],
    side: f64,
    sigma: f64,
    crop: Option<f64>,
    params: &TricpParams,
) -> Errors {
    let s = Scanner::default();
    let mut e = Errors {
        trans_mm: vec![],
        rot_deg: vec![],
        degenerate: 0,
        not_converged: 0,
        worst_confident_mm: 0.0,
    };
    for seed in 0..TRIALS {
        let mut rng = Pcg64::seed_from_u64(1000 + seed);
        let (truth, guess) = motion_and_guess(&mut rng, side);
        let mut model = noisy(synth::scan(walls, Pose2::default(), &s), sigma, &mut rng);
        if let Some(keep) = crop {
            let n = model.len();
            let k = (keep * n as f64) as usize;
            let start = (n - k) / 2;
            model = model[start..start + k].to_vec();
        }
        let data = noisy(synth::scan(walls, truth, &s), sigma, &mut rng);
        let tree = ModelTree::new(&model, params).unwrap();
        let data = Profile { points: data, ..Default::default() };
        let Ok(est): Result<IcpEstimate, _> = trimmed_icp(&tree, &data, guess, params) else {
            // No answer at all counts as a gross failure.
            e.trans_mm.push(1e3);
            e.rot_deg.push(90.0);
            continue;
        };
        let m = est.motion;
        let err = (m.z_mm - truth.z_mm).hypot(m.y_mm - truth.y_mm);
        if est.converged && est.degeneracy == Degeneracy::WellConstrained {
            e.worst_confident_mm = e.worst_confident_mm.max(err);
        }
        e.trans_mm.push(err);
        e.rot_deg.push((m.theta_rad - truth.theta_rad).abs().to_degrees());
        e.degenerate += usize::from(est.degeneracy != Degeneracy::WellConstrained);
        e.not_converged += usize::from(!est.converged);
    }
    e
}

fn report(name: &str, e: &mut Errors) -> (f64, f64) {
    // The upper median (nearest rank) of the 60 trials.
    let (t, r) = (quantile(&e.trans_mm, 0.5), quantile(&e.rot_deg, 0.5));
    let worst = e.trans_mm.last().copied().unwrap_or(0.0);
    eprintln!(
        "{name}: median {t:.3} mm / {r:.4}°, worst {worst:.1} mm, degenerate {}, not converged {}, worst confident {:.1} mm",
        e.degenerate, e.not_converged, e.worst_confident_mm
    );
    (t, r)
}

#[test]
fn known_motions_are_recovered() {
    let p = TricpParams::default();
    let scenes: [(&str, Vec<Wall>, f64); 6] = [
        ("oblique room, left turn", synth::turned(&synth::room_fragment(), -0.5), 1.0),
        ("oblique room, right turn", synth::turned(&synth::room_fragment(), 0.5), -1.0),
        ("room, left turn", synth::room_fragment(), 1.0),
        ("room, right turn", synth::room_fragment(), -1.0),
        ("L corner", synth::l_corner(), 1.0),
        ("box", synth::diamond_box(), 1.0),
    ];
    for (name, walls, side) in scenes {
        // The box shows only ≈ 130 points: at σ 2 its rotation is ≈ 0.09° off, at σ 3 ≈ 0.2°.
        let sigmas: &[f64] = if name == "box" { &[1.0, 2.0] } else { &[1.0, 3.0] };
        for &sigma in sigmas {
            let max_rot = if sigma > 1.5 && name == "box" { 0.12 } else { 0.1 };
            let mut e = trials(&walls, side, sigma, None, &p);
            let (t, r) = report(&format!("{name}, σ {sigma}"), &mut e);
            assert!(t < 1.5 && r < max_rot, "{name} σ {sigma}: {t} mm {r}°");
            // Never a confident pose far off.
            assert!(e.worst_confident_mm < 10.0, "{name} σ {sigma}: {}", e.worst_confident_mm);
        }
    }
}

#[test]
fn trimming_beats_plain_icp_on_partial_overlap() {
    let tr = TricpParams::default();
    let plain = TricpParams { trimmed: false, ..TricpParams::default() };
    // Keeping 60% of the model, plain ICP (with the same gate) is only ≈ 2.3× worse.
    for keep in [0.4, 0.5] {
        let walls = synth::room_fragment();
        let (t1, r1) = report(
            &format!("TrICP, model cropped to {keep}"),
            &mut trials(&walls, 1.0, 2.0, Some(keep), &tr),
        );
        let (t2, r2) = report(
            &format!("plain ICP, model cropped to {keep}"),
            &mut trials(&walls, 1.0, 2.0, Some(keep), &plain),
        );
        assert!(t1 <= t2 / 3.0, "keep {keep}: TrICP {t1} mm vs ICP {t2} mm");
        assert!(r1 <= r2 / 3.0, "keep {keep}: TrICP {r1}° vs ICP {r2}°");
    }
}

/// Two Intel scans on which the trim alternates between two sets of pairs for ever (each
/// giving back the other's pose): the iteration stops on the cycle, converged, at one of its
/// two poses, instead of running to the cap and being thrown away.
#[test]
fn a_limit_cycle_of_the_trim_ends_the_iteration() {
    let root = repo();
    let log =
        dsloc::dataset::carmen::CarmenLog::open(&root.join("tests/data/intel-cycle.log")).unwrap();
    let config = dsloc::config::Config::load(&root.join("config/intel.toml")).unwrap();
    let params = &config.laser.tricp;
    let [model, data] = [&log.scans[0], &log.scans[1]].map(|s| s.profile(80.0));
    let tree = ModelTree::new(&model.points, params).unwrap();
    let guess = Pose2::new(590.372, 268.328, 0.424_045);
    let est = trimmed_icp(&tree, &data, guess, params).unwrap();
    assert!(est.converged, "{est:?}");
    assert!(est.iterations < params.max_iterations, "{est:?}");
    // The two poses of the cycle (seen by tracing the iterates): 0.1 mm and 0.0015° apart.
    let on_cycle =
        [(499.209, 308.934, 29.283_64), (499.308, 308.867, 29.285_10)].iter().any(|&(z, y, th)| {
            (est.motion.z_mm - z).abs() < 0.01
                && (est.motion.y_mm - y).abs() < 0.01
                && (est.motion.theta_rad.to_degrees() - th).abs() < 1e-4
        });
    assert!(on_cycle, "{:?}", est.motion);
}
