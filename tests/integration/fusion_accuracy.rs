//! The fusion on the simulator (paper, section 5): the lab route walked with the laser path
//! (rendered frames → profiles → TrICP, U_icp) and the vision path (rendered stereo pairs →
//! SIFT → ego-motion, U_sift) from the same odometry guess, each step's two estimates fused by
//! Dempster's rule. Checks that the fused per-step error beats the better single sensor on Tz
//! in every regime and on θ in the lab, equals it on θ (within 0.1 %) where one sensor is weak,
//! and is clearly better than the weak one:
//!
//! 1. the lab as it is (both sensors good);
//! 2. the lab with every `features_per_m2` scaled by 0.03 (few SIFT features: most steps have
//!    ≤ 5 inliers or no estimate), the laser as usual;
//! 3. the lab with the current laser profile cut to its middle 12 % (small laser overlap, as in
//!    the Fig. 5 test of `laser_accuracy.rs`: TrICP is weak and U_icp high), vision as usual.
//!
//! As the paper measured its error models by experiment (Step 3), the sensors' Tz, Ty and θ
//! error models are fitted ([`ErrorModel::fit`]) on calibration walks of the plain lab under
//! sensor seeds of their own; the regimes are evaluated under other seeds. The error model says
//! how good a sensor is when it works; how much to trust it on one step is U's business.
//!
//! The rule for a step without an estimate, the same for every method: the robot moves on the
//! odometry guess, so the step's error is the guess's error (and its drift builds on it). A
//! single sensor has an estimate when it gives evidence (an estimate with U < 1: the laser path
//! gives U = 1 for a non-converged or degenerate match), the fusion when `fuse` gives one. The
//! table counts the steps each method estimated. Drift: each method's per-step motions
//! composed along a walk, against the true end pose (position mm, heading °), per seed.
//!
//! Besides odometry, TrICP only, SIFT only and the fusion (paper mode, fitted models) that the
//! assertions are about, the table shows for comparison the joint mode, the paper mode on a
//! ten times finer candidate grid, and the paper mode with the paper's own error models (whose
//! Tz biases of 16 and 7 mm this simulator's sensors do not have).
//!
//! `cargo test --test fusion_accuracy -- --nocapture` prints the fitted models and the table:
//! regime | method | steps estimated | mean |Tz| | mean |Ty| | mean |θ| | drift per seed. With
//! `FUSION_STEPS=1` also every evaluation step. Six walks of 20 steps, two at a time: about
//! 12 s on two idle cores.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::experiment::methods::Method as Sensor;
use dsloc::experiment::stats::{fit_sensor_model, step_error as error, SigmaFloors};
use dsloc::experiment::world::WorldText;
use dsloc::experiment::{walk as walk_route, Reading, Run, WalkParams};
use dsloc::fusion::{
    fuse, ErrorModel, Evidence, FusionMode, FusionParams, MoveKind, SensorModel, Source,
};
use dsloc_hal::sim::world::World;
use dsloc_hal::Pose2;
use std::time::Instant;

use crate::support;
use support::{lab_path, motion_of, ROUTE};

/// Share of the current laser profile kept in the small-overlap regime (a middle window).
const NARROW_SHARE: f64 = 0.12;
/// Factor on every `features_per_m2` in the few-features regime.
const FEW_FEATURES: f64 = 0.03;
/// Sensor seeds of the calibration walks and of the evaluation walks.
const CALIBRATION_SEEDS: [u64; 2] = [100, 101];
const EVALUATION_SEEDS: [u64; 2] = [0, 1];

/// One route step of one walk: the truth, the odometry guess both sensors started from, and
/// what each sensor made of it (`None`: no estimate).
#[derive(Debug, Clone)]
struct Step {
    truth: Pose2,
    guess: Pose2,
    /// TrICP on the full current profile.
    laser: Option<Reading>,
    /// TrICP on the middle window of the current profile (when asked for).
    narrow: Option<Reading>,
    vision: Option<Reading>,
    /// SIFT inliers (0 without an estimate).
    inliers: usize,
}

/// The lab route in `world` under sensor seed `seed` (the library's walk), each step seen
/// by the laser (and, with `narrow`, again with the current profile cut to its middle) and
/// by the stereo camera.
fn walk(world: &World, seed: u64, narrow: bool) -> Vec<Step> {
    // Each sensor's own readings: a localizer per sensor, the cut profile's beside it.
    let mut runs = vec![Run::whole(Sensor::Tricp), Run::whole(Sensor::Sift)];
    if narrow {
        runs.push(Run { method: Sensor::Tricp, profile_share: NARROW_SHARE });
    }
    let params = WalkParams {
        moves: ROUTE.into_iter().map(motion_of).collect(),
        seed,
        runs: runs.clone(),
        ..WalkParams::default()
    };
    let walked = walk_route(world, &params).unwrap();
    let step = |r: dsloc::experiment::StepRecord| Step {
        truth: r.truth,
        guess: r.guess,
        laser: r.laser_at(&runs, 1.0).and_then(|l| l.reading),
        narrow: r.laser_at(&runs, NARROW_SHARE).and_then(|l| l.reading),
        vision: r.vision().and_then(|v| v.reading),
        inliers: r.vision().map_or(0, |v| v.inliers),
    };
    walked.steps.into_iter().map(step).collect()
}

/// A sensor's model fitted on its evidence (U < 1) of the calibration walks, and how many
/// steps it was fitted on.
fn fit(readings: &[(Option<Reading>, Pose2)]) -> (SensorModel, usize) {
    let errors: Vec<[f64; 3]> = readings
        .iter()
        .filter_map(|(r, truth)| Reading::evidence(*r).map(|m| error(&m, truth)))
        .collect();
    (fit_sensor_model(&errors, SigmaFloors::default()).unwrap(), errors.len())
}

/// The ways of estimating a step compared here.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Method {
    Odometry,
    Tricp,
    Sift,
    /// Dempster's rule with the fitted error models, in this mode.
    Fused(FusionMode),
    /// Paper mode with the paper's error models (the defaults), biases and all.
    FusedDefaults,
    /// Paper mode, fitted models, on a candidate grid ten times finer than the default.
    FusedFine,
}

const METHODS: [Method; 7] = [
    Method::Odometry,
    Method::Tricp,
    Method::Sift,
    Method::Fused(FusionMode::Paper),
    Method::Fused(FusionMode::Joint),
    Method::FusedFine,
    Method::FusedDefaults,
];

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Odometry => "odometry",
            Method::Tricp => "TrICP only",
            Method::Sift => "SIFT only",
            Method::Fused(FusionMode::Paper) => "fusion",
            Method::Fused(FusionMode::Joint) => "fusion (joint)",
            Method::FusedDefaults => "fusion (paper's models)",
            Method::FusedFine => "fusion (0.05 mm, 0.002°)",
        }
    }
}

/// A regime: its evaluation walks, and whether the laser evidence is the windowed one.
struct Regime {
    name: &'static str,
    walks: Vec<Vec<Step>>,
    narrow: bool,
}

impl Regime {
    fn laser(&self, s: &Step) -> Option<Reading> {
        if self.narrow {
            s.narrow
        } else {
            s.laser
        }
    }
}

/// The fusion parameters of each fusing method.
struct Fusers {
    fitted: FusionParams,
    joint: FusionParams,
    fine: FusionParams,
    defaults: FusionParams,
}

/// `method`'s estimate of step `s` in `regime`, `None` when it has none.
fn estimate(method: Method, regime: &Regime, s: &Step, fusers: &Fusers) -> Option<Pose2> {
    let fused = |params: &FusionParams| {
        let mut evidence = Vec::new();
        let sensors = [(Source::Laser, regime.laser(s)), (Source::Vision, s.vision)];
        for (source, r) in sensors {
            if let Some(r) = r {
                evidence.push(Evidence { source, motion: r.motion, uncertainty: r.uncertainty });
            }
        }
        fuse(&evidence, MoveKind::of(&s.guess), params).ok().map(|f| f.motion)
    };
    match method {
        Method::Odometry => None,
        Method::Tricp => Reading::evidence(regime.laser(s)),
        Method::Sift => Reading::evidence(s.vision),
        Method::Fused(FusionMode::Paper) => fused(&fusers.fitted),
        Method::Fused(FusionMode::Joint) => fused(&fusers.joint),
        Method::FusedDefaults => fused(&fusers.defaults),
        Method::FusedFine => fused(&fusers.fine),
    }
}

/// One row of the table.
#[derive(Debug, Clone)]
struct Row {
    estimated: usize,
    steps: usize,
    /// Mean |error|: [Tz mm, Ty mm, θ °], over every step (the guess where no estimate).
    mean_abs: [f64; 3],
    /// Per walk: end-pose position error mm, heading error °.
    drift: Vec<(f64, f64)>,
}

fn row(method: Method, regime: &Regime, fusers: &Fusers) -> Row {
    let (mut estimated, mut steps, mut sum) = (0, 0, [0.0; 3]);
    let mut drift = Vec::new();
    for walk in &regime.walks {
        let (mut end, mut truth_end) = (Pose2::default(), Pose2::default());
        for s in walk {
            let est = estimate(method, regime, s, fusers);
            estimated += usize::from(est.is_some());
            steps += 1;
            let used = est.unwrap_or(s.guess);
            let e = error(&used, &s.truth);
            (0..3).for_each(|k| sum[k] += e[k].abs());
            end = end.compose(&used);
            truth_end = truth_end.compose(&s.truth);
        }
        let off = truth_end.between(&end);
        drift.push((off.z_mm.hypot(off.y_mm), off.theta_rad.to_degrees().abs()));
    }
    let mean_abs = sum.map(|x| x / steps as f64);
    Row { estimated, steps, mean_abs, drift }
}

fn describe(name: &str, m: &SensorModel, n: usize) -> String {
    let f = |e: &ErrorModel| format!("μ {:+.3} σ {:.3}", e.mean, e.sigma);
    format!(
        "{name:>5} ({n} steps): Tz {} mm | Ty {} mm | θ {} °",
        f(&m.tz_mm),
        f(&m.ty_mm),
        f(&m.theta_deg)
    )
}

#[test]
fn fusion_is_as_good_as_the_better_sensor_and_better_where_one_is_weak() {
    let start = Instant::now();
    let text = WorldText::read(&lab_path()).unwrap();
    let lab = text.world.clone();
    let few = text.with_texture_scaled(FEW_FEATURES).unwrap();
    // Every walk, two at a time on the two cores: (world, seed, narrow).
    let jobs: Vec<(&World, u64, bool)> = CALIBRATION_SEEDS
        .iter()
        .map(|&s| (&lab, s, false))
        .chain(EVALUATION_SEEDS.iter().map(|&s| (&lab, s, true)))
        .chain(EVALUATION_SEEDS.iter().map(|&s| (&few, s, false)))
        .collect();
    let mut walks: Vec<Vec<Step>> = Vec::new();
    for pair in jobs.chunks(2) {
        std::thread::scope(|scope| {
            let handles: Vec<_> = pair
                .iter()
                .map(|&(world, seed, narrow)| scope.spawn(move || walk(world, seed, narrow)))
                .collect();
            walks.extend(handles.into_iter().map(|h| h.join().unwrap()));
        });
    }
    let rendered = start.elapsed();
    let n_cal = CALIBRATION_SEEDS.len();
    let n_eval = EVALUATION_SEEDS.len();
    let calibration = &walks[..n_cal];
    let lab_walks = walks[n_cal..n_cal + n_eval].to_vec();
    let few_walks = walks[n_cal + n_eval..].to_vec();

    // Step 3 of the paper: each sensor's error models from experiments.
    let cal_steps: Vec<&Step> = calibration.iter().flatten().collect();
    let (laser, n_laser) = fit(&cal_steps.iter().map(|s| (s.laser, s.truth)).collect::<Vec<_>>());
    let (vision, n_vision) =
        fit(&cal_steps.iter().map(|s| (s.vision, s.truth)).collect::<Vec<_>>());
    println!(
        "error models fitted on the plain lab, seeds {CALIBRATION_SEEDS:?} (estimate − truth):"
    );
    println!("{}", describe("TrICP", &laser, n_laser));
    println!("{}", describe("SIFT", &vision, n_vision));
    let fitted = FusionParams { laser, vision, ..FusionParams::default() };
    let fusers = Fusers {
        joint: FusionParams { mode: FusionMode::Joint, ..fitted.clone() },
        fine: FusionParams { resolution_mm: 0.05, resolution_deg: 0.002, ..fitted.clone() },
        fitted,
        defaults: FusionParams::default(),
    };

    let regimes = [
        Regime { name: "normal lab", walks: lab_walks.clone(), narrow: false },
        Regime { name: "few SIFT features", walks: few_walks, narrow: false },
        Regime { name: "small laser overlap", walks: lab_walks, narrow: true },
    ];
    if std::env::var_os("FUSION_STEPS").is_some() {
        for regime in &regimes {
            println!(
                "{}: step | truth Tz mm θ ° | error Tz mm Ty mm θ °: TrICP (U) | SIFT (U, \
                 inliers) | fusion",
                regime.name
            );
            for (k, s) in regime.walks.iter().flatten().enumerate() {
                let show = |m: Option<Pose2>| {
                    m.map_or("-".to_string(), |m| {
                        let e = error(&m, &s.truth);
                        format!("{:+6.2} {:+6.2} {:+.3}", e[0], e[1], e[2])
                    })
                };
                let u = |r: Option<Reading>| r.map_or(1.0, |r| r.uncertainty);
                let fused = estimate(Method::Fused(FusionMode::Paper), regime, s, &fusers);
                println!(
                    "  {k:>2} | {:4.0} {:3.0} | {} ({:.2}) | {} ({:.2}, {}) | {}",
                    s.truth.z_mm,
                    s.truth.theta_rad.to_degrees(),
                    show(regime.laser(s).map(|r| r.motion)),
                    u(regime.laser(s)),
                    show(s.vision.map(|r| r.motion)),
                    u(s.vision),
                    s.inliers,
                    show(fused)
                );
            }
        }
    }

    println!(
        "regime | method | steps estimated | mean |Tz| mm | mean |Ty| mm | mean |θ| ° | \
         drift mm / ° (seeds {EVALUATION_SEEDS:?})"
    );
    let mut problems = Vec::new();
    for regime in &regimes {
        let rows: Vec<(Method, Row)> =
            METHODS.iter().map(|&m| (m, row(m, regime, &fusers))).collect();
        for (m, r) in &rows {
            let drift: Vec<String> =
                r.drift.iter().map(|(mm, deg)| format!("{mm:.1} / {deg:.2}")).collect();
            println!(
                "{:>19} | {:>24} | {:>2} of {} | {:>6.2} | {:>6.2} | {:>6.3} | {}",
                regime.name,
                m.name(),
                r.estimated,
                r.steps,
                r.mean_abs[0],
                r.mean_abs[1],
                r.mean_abs[2],
                drift.join(", ")
            );
        }
        let get = |m: Method| &rows.iter().find(|(x, _)| *x == m).unwrap().1;
        let (tricp, sift) = (get(Method::Tricp), get(Method::Sift));
        let fused = get(Method::Fused(FusionMode::Paper));
        let name = regime.name;
        let mut check = |ok: bool, what: String| {
            if !ok {
                problems.push(format!("{name}: {what}"));
            }
        };
        check(regime.walks.iter().all(|w| w.len() >= 20), "walks of 20 steps or more".into());
        // Evidence from either sensor is always fused into an estimate.
        let most = tricp.estimated.max(sift.estimated);
        check(fused.estimated >= most, format!("fused {} steps < {most}", fused.estimated));
        // Against the better single sensor, on Tz and on θ, with no slack: the fused mean
        // |error| over the better sensor's, bounded near what is measured. Measured 2026-12-23
        // (2 seeds, 40 steps a regime), fusion against the better sensor: normal lab 0.2413 vs
        // 0.3315 mm (ratio 0.728) and 0.0302 vs 0.0668° (0.451); few SIFT features 0.2868 vs
        // 0.3100 mm (0.925) and 0.06568 vs 0.06568° (1.0001: the fusion is a hair worse than
        // TrICP on θ there; SIFT's few matches add nothing to TrICP's θ, and the fusion is its
        // equal, not better); small laser overlap 0.4409 vs 0.4925 mm (0.895) and 0.0661 vs
        // 0.0668° (0.989). With the paper's biased models the fusion's Tz is 13.5 / 14.8 /
        // 7.3 mm.
        let max_ratio: [f64; 2] = match regime.name {
            "normal lab" => [0.85, 0.6],
            "few SIFT features" => [0.97, 1.001],
            _ => [0.95, 1.0],
        };
        for (i, (k, unit)) in [(0, "mm"), (2, "°")].into_iter().enumerate() {
            let best = tricp.mean_abs[k].min(sift.mean_abs[k]);
            let ratio = fused.mean_abs[k] / best;
            println!(
                "{name}: fused mean |{}| {:.5} {unit} against the better sensor's {best:.5}: \
                 ratio {ratio:.4}",
                ["Tz", "Ty", "θ"][k],
                fused.mean_abs[k]
            );
            let limit = max_ratio[i];
            check(
                ratio <= limit,
                format!(
                    "fused mean |{}| {:.5} {unit} is {ratio:.4} × the better sensor's (TrICP \
                     {:.5}, SIFT {:.5}), above {limit}",
                    ["Tz", "Ty", "θ"][k],
                    fused.mean_abs[k],
                    tricp.mean_abs[k],
                    sift.mean_abs[k]
                ),
            );
        }
        // Regression bounds at about three times the README's table (measured 2026-12-23,
        // mean |Tz| mm, mean |θ| °): the fusion in every regime, and each sensor where it is
        // not the weak one (lab: TrICP 0.33 / 0.071, SIFT 0.49 / 0.067, fusion 0.24 / 0.030;
        // few features: TrICP 0.31 / 0.066, fusion 0.29 / 0.066; small overlap: SIFT
        // 0.49 / 0.067, fusion 0.44 / 0.066).
        let bounds: &[(&str, &Row, [f64; 2])] = match regime.name {
            "normal lab" => &[
                ("TrICP", tricp, [1.0, 0.2]),
                ("SIFT", sift, [1.5, 0.2]),
                ("fusion", fused, [0.75, 0.09]),
            ],
            "few SIFT features" => &[("TrICP", tricp, [1.0, 0.2]), ("fusion", fused, [0.9, 0.2])],
            _ => &[("SIFT", sift, [1.5, 0.2]), ("fusion", fused, [1.3, 0.2])],
        };
        for (label, r, [tz, th]) in bounds {
            check(
                r.mean_abs[0] <= *tz && r.mean_abs[2] <= *th,
                format!(
                    "{label}: mean |Tz| {:.3} mm, |θ| {:.4}° above {tz} mm / {th}°",
                    r.mean_abs[0], r.mean_abs[2]
                ),
            );
        }
        // Clearly better than the weak sensor: measured 0.20× SIFT only (Tz and θ) with few
        // features, 0.13× (Tz) and 0.09× (θ) TrICP only at small overlap.
        let weak = match regime.name {
            "few SIFT features" => Some(("SIFT", sift)),
            "small laser overlap" => Some(("TrICP", tricp)),
            _ => None,
        };
        if let Some((label, weak)) = weak {
            for k in [0, 2] {
                check(
                    fused.mean_abs[k] <= 0.5 * weak.mean_abs[k],
                    format!(
                        "fused mean |{}| {:.3} not ≤ half of {label} only's {:.3}",
                        ["Tz", "Ty", "θ"][k],
                        fused.mean_abs[k],
                        weak.mean_abs[k]
                    ),
                );
            }
        }
    }
    // The regimes are what they claim to be.
    let few_steps: Vec<&Step> = regimes[1].walks.iter().flatten().collect();
    let thin = few_steps.iter().filter(|s| s.inliers <= 5).count();
    let narrow_u: Vec<f64> = regimes[2]
        .walks
        .iter()
        .flatten()
        .map(|s| s.narrow.map_or(1.0, |r| r.uncertainty))
        .collect();
    let full_u: Vec<f64> =
        regimes[0].walks.iter().flatten().map(|s| s.laser.map_or(1.0, |r| r.uncertainty)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (u_narrow, u_full) = (mean(&narrow_u), mean(&full_u));
    println!(
        "few SIFT features: {thin} of {} steps with ≤ 5 inliers (or no estimate); mean U_icp \
         {u_full:.2} on the full profile, {u_narrow:.2} on the {:.0} % window",
        few_steps.len(),
        NARROW_SHARE * 100.0
    );
    println!("walks {:.1} s, all {:.1} s", rendered.as_secs_f64(), start.elapsed().as_secs_f64());
    if thin * 4 < few_steps.len() * 3 {
        problems.push(format!("few SIFT features: only {thin} steps with ≤ 5 inliers"));
    }
    if u_narrow < u_full + 0.3 {
        problems.push(format!("small overlap: mean U_icp {u_narrow:.2} vs {u_full:.2}"));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
