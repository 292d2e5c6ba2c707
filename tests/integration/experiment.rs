//! `dsloc experiment`: each experiment run by the binary on a few short trials (its CSV, its
//! plot, its summary against the CSV, its errors), and the fusion experiment on many seeded
//! trials against the paper's numbers (section 5, Steps 3–4: TrICP Tz 16 ± 6 mm, θ 0.2 ± 2°;
//! SIFT Tz 7 ± 10 mm, θ 0.1 ± 1.7°) and against each sensor alone.
//!
//! `cargo test --test experiment -- --nocapture` prints the statistical test's summary.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, repo};
use dsloc::config::Config;
use dsloc::experiment::features::texture_sweep;
use dsloc::experiment::methods::Method;
use dsloc::experiment::overlap::overlap_sweep;
use dsloc::experiment::route::{motion_of, parse_route, LAB_ROUTE};
use dsloc::experiment::sweep::{SummaryRow, SWEEP_COLUMNS};
use dsloc::experiment::world::WorldText;
use dsloc::experiment::WalkParams;
use std::collections::HashMap;
use std::path::Path;
use std::process::Output;

/// `dsloc ARGS --config config/sim.toml`, warnings only.
fn dsloc_on_sim(args: &[&str]) -> Output {
    dsloc_command()
        .args(args)
        .arg("--config")
        .arg(repo().join("config/sim.toml"))
        .env("DSLOC_LOG", "warn")
        .output()
        .unwrap()
}

/// Run an experiment into a fresh folder: its stdout and the folder.
fn run(name: &str, extra: &[&str]) -> (String, tempfile::TempDir) {
    let out = tempfile::tempdir().unwrap();
    let mut args = vec!["experiment", name, "--out", out.path().to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = dsloc_on_sim(&args);
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    (stdout, out)
}

/// The CSV's header and rows, each a column → value map.
fn read_csv(path: &Path) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row {l:?}");
            header.iter().cloned().zip(cells.iter().map(|c| c.to_string())).collect()
        })
        .collect();
    (header, rows)
}

/// The rows of the printed summary table whose first cell is a number, by column name.
fn read_summary(stdout: &str, first_column: &str) -> Vec<HashMap<String, String>> {
    let cells = |l: &str| l.split(" | ").map(|c| c.trim().to_string()).collect::<Vec<_>>();
    let mut lines = stdout.lines().skip_while(|l| cells(l)[0] != first_column);
    let header = cells(lines.next().expect("the summary's header"));
    lines
        .map(cells)
        .take_while(|c| c.len() == header.len())
        .map(|c| header.iter().cloned().zip(c).collect())
        .collect()
}

fn check_png(path: &Path, panels: u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(img.width() >= 200 * panels && img.height() >= 200, "{}", path.display());
}

fn number(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// The summary's estimated count, Tz mean and σ and mean U agree with the CSV's rows.
fn check_sweep(stdout: &str, csv: &Path, level: &str, levels: &[f64], methods: &[&str]) {
    let (header, rows) = read_csv(csv);
    let expected: Vec<&str> = std::iter::once(level).chain(SWEEP_COLUMNS).collect();
    assert_eq!(header, expected);
    let steps = 3 * 2; // --steps 3, --trials 2
    assert_eq!(rows.len(), levels.len() * methods.len() * steps);
    let summary = read_summary(stdout, level);
    assert_eq!(summary.len(), levels.len() * methods.len(), "{stdout}");
    for s in &summary {
        let of: Vec<&HashMap<String, String>> = rows
            .iter()
            .filter(|r| number(&r[level]) == number(&s[level]) && r["method"] == s["method"])
            .collect();
        assert_eq!(of.len(), steps, "{s:?}");
        assert!(methods.contains(&s["method"].as_str()), "{s:?}");
        let est: Vec<f64> =
            of.iter().filter(|r| r["estimated"] == "1").map(|r| number(&r["err_tz_mm"])).collect();
        assert_eq!(s["estimated"], est.len().to_string(), "{s:?}");
        let stat = dsloc::experiment::stats::MeanSd::of(&est);
        let close = |printed: &str, v: f64| {
            (printed.is_empty() && !v.is_finite()) || (number(printed) - v).abs() < 2e-3
        };
        assert!(close(&s["Tz err mm"], stat.mean), "{s:?} vs {stat:?}");
        assert!(close(&s["Tz sd"], stat.sd), "{s:?} vs {stat:?}");
        let u: Vec<f64> = of.iter().map(|r| number(&r["uncertainty"])).collect();
        let u = u.iter().sum::<f64>() / u.len() as f64;
        assert!(close(&s["mean U"], u), "{s:?} vs U {u}");
    }
}

const SHORT: [&str; 4] = ["--trials", "2", "--steps", "3"];

#[test]
fn overlap_writes_its_csv_plot_and_a_summary_that_matches() {
    let (stdout, out) = run("overlap", &[&SHORT[..], &["--levels", "1,0.1"]].concat());
    let csv = out.path().join("overlap.csv");
    check_sweep(&stdout, &csv, "profile_share", &[1.0, 0.1], &["tricp", "sift", "fusion"]);
    check_png(&out.path().join("overlap.png"), 4);
    // A tenth of the profile overlaps by fewer points than the whole.
    let s = read_summary(&stdout, "profile_share");
    let points = |share: &str| {
        number(&s.iter().find(|r| r["profile_share"] == share).unwrap()["overlap points"])
    };
    assert!(points("0.1") < points("1") / 3.0, "{stdout}");
}

#[test]
fn features_and_fusion_write_their_csv_plot_and_a_summary_that_matches() {
    let levels = ["--levels", "1,0.03"];
    let (stdout, out) = run("features", &[&SHORT[..], &levels].concat());
    let csv = out.path().join("features.csv");
    check_sweep(&stdout, &csv, "texture_factor", &[1.0, 0.03], &["sift"]);
    check_png(&out.path().join("features.png"), 4);
    let (stdout, out) = run("fusion", &[&SHORT[..], &levels].concat());
    let csv = out.path().join("fusion.csv");
    check_sweep(&stdout, &csv, "texture_factor", &[1.0, 0.03], &["tricp", "sift", "fusion"]);
    check_png(&out.path().join("fusion.png"), 4);
}

#[test]
fn maps_writes_a_row_per_trial_and_method_and_the_maps() {
    let (stdout, out) = run("maps", &["--trials", "2", "--steps", "4"]);
    let (header, rows) = read_csv(&out.path().join("maps.csv"));
    assert_eq!(header[..3], ["trial", "seed", "method"]);
    assert!(header.contains(&"end_position_error_mm".to_string()));
    assert_eq!(rows.len(), 2 * 3);
    check_png(&out.path().join("maps.png"), 3);
    // The summary's mean end error per method is the CSV's.
    for s in read_summary(&stdout, "method") {
        let ends: Vec<f64> = rows
            .iter()
            .filter(|r| r["method"] == s["method"])
            .map(|r| number(&r["end_position_error_mm"]))
            .collect();
        let mean = ends.iter().sum::<f64>() / ends.len() as f64;
        assert_eq!(s["trials"], "2", "{s:?}");
        assert!((number(&s["end position mm"]) - mean).abs() < 0.01, "{s:?} vs {mean}");
    }
}

#[test]
fn bad_arguments_are_refused_with_a_clear_error() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["experiment", "bogus", "--out", dir], "unknown experiment \"bogus\""),
        (&["experiment", "overlap", "--out", dir, "--trials", "0"], "at least 1"),
        (
            &["experiment", "maps", "--out", dir, "--world", "/nonexistent/w.toml"],
            "/nonexistent/w.toml",
        ),
        (&["experiment", "overlap", "--out", dir, "--levels", "1,2"], "share 2"),
        (&["experiment", "fusion", "--out", dir, "--moves", "T500,X3"], "\"X3\""),
    ];
    for (args, says) in cases {
        let o = dsloc_on_sim(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    assert!(std::fs::read_dir(dir).unwrap().next().is_none(), "nothing written");
}

/// The paper's error models (mean, σ of estimate − truth): TrICP and SIFT, Tz mm and θ °.
const PAPER_TRICP_TZ: (f64, f64) = (16.0, 6.0);
const PAPER_TRICP_THETA: (f64, f64) = (0.2, 2.0);
const PAPER_SIFT_TZ: (f64, f64) = (7.0, 10.0);
const PAPER_SIFT_THETA: (f64, f64) = (0.1, 1.7);

/// Texture factors of the statistical test: the lab, a tenth, a fiftieth of its features.
const TEXTURES: [f64; 3] = [1.0, 0.1, 0.02];

#[test]
fn on_many_trials_both_sensors_beat_the_paper_and_the_fusion_beats_sift_and_follows_tricp() {
    let config = Config::load(&repo().join("config/sim.toml")).unwrap();
    let world = WorldText::read(&config.world_path()).unwrap();
    let moves = parse_route(LAB_ROUTE).unwrap().into_iter().map(motion_of).collect();
    let template = WalkParams::from_config(&config, moves);
    // Six trials a level, seeds of their own (not those the models were fitted on).
    let seeds: Vec<u64> = (40..46).collect();
    let methods = [Method::Tricp, Method::Sift, Method::Fusion];
    let sweep = texture_sweep(&world, &template, &TEXTURES, &seeds, &methods).unwrap();
    print!("{}", sweep.summary_table().text());
    let summary = sweep.summary();
    let get = |level: f64, m: Method| -> &SummaryRow {
        summary.iter().find(|s| s.level == level && s.method == m).unwrap()
    };
    let beats = |what: &str, s: &SummaryRow, tz: (f64, f64), theta: (f64, f64)| {
        assert!(s.estimated * 2 >= s.steps, "{what}: estimated {} of {}", s.estimated, s.steps);
        assert!(s.tz.mean.abs() < tz.0 && s.tz.sd < tz.1, "{what}: Tz {:?} vs {tz:?}", s.tz);
        let th = s.theta;
        assert!(th.mean.abs() < theta.0 && th.sd < theta.1, "{what}: θ {th:?} vs {theta:?}");
        // The tail too: nine moves in ten within the paper's mean error.
        assert!(s.abs_tz_p90 < tz.0, "{what}: |Tz| p90 {:.2} mm", s.abs_tz_p90);
    };
    // TrICP sees the same geometry at every texture: every level beats the paper.
    for level in TEXTURES {
        let s = get(level, Method::Tricp);
        beats(&format!("TrICP, texture × {level}"), s, PAPER_TRICP_TZ, PAPER_TRICP_THETA);
        // Regression limits at about three times what is measured (0.11 mm, 0.37 mm).
        assert!(s.abs_tz_p50 < 0.4 && s.abs_tz_p90 < 1.2, "TrICP × {level}: {s:?}");
    }
    // SIFT in the lab as it is (the paper's models are from its textured lab).
    let sift = get(1.0, Method::Sift);
    beats("SIFT, the lab", sift, PAPER_SIFT_TZ, PAPER_SIFT_THETA);
    assert!(sift.abs_tz_p50 < 1.2 && sift.abs_tz_p90 < 3.0, "SIFT: {sift:?}");
    // Fusion against each sensor alone, every move counted (the odometry where a localizer's
    // step is refused: no estimate, the gate, or the safety check). Each method is a localizer
    // as the robot runs it, so TrICP only has its fitted Tz bias (0.085 mm) corrected as the
    // fusion does: it is the best on Tz in this simulator's lab (seeds 40–45: 0.240 mm against
    // the fusion's 0.261, ratio 1.086), and the fusion beats it on θ (0.059 against 0.083°,
    // ratio 0.71). With few features SIFT alone is refused on most moves and the fusion is
    // TrICP's equal (ratios 1.002 and 0.996 at × 0.1, 1.000 and 1.000 at × 0.02). The fusion
    // beats SIFT everywhere.
    let mut failed = Vec::new();
    for level in TEXTURES {
        let (t, s, f) =
            (get(level, Method::Tricp), get(level, Method::Sift), get(level, Method::Fusion));
        let all = format!("× {level}: fusion {f:?}\nTrICP {t:?}\nSIFT {s:?}");
        let tz_ratio = f.robot_abs_tz / t.robot_abs_tz;
        let theta_ratio = f.robot_abs_theta / t.robot_abs_theta;
        println!("× {level}: fusion / TrICP only: Tz {tz_ratio:.3}, θ {theta_ratio:.3}");
        let theta_bound = if level == 1.0 { 0.8 } else { 1.05 };
        let checks = [
            ("estimated", f.estimated >= t.estimated.max(s.estimated)),
            (
                "beats SIFT",
                f.robot_abs_tz < s.robot_abs_tz && f.robot_abs_theta < s.robot_abs_theta,
            ),
            ("Tz near TrICP", tz_ratio < 1.15 && (level == 1.0 || tz_ratio < 1.05)),
            ("θ against TrICP", theta_ratio < theta_bound),
            ("U", f.mean_uncertainty < t.mean_uncertainty.min(s.mean_uncertainty)),
        ];
        failed.extend(checks.iter().filter(|c| !c.1).map(|c| format!("{}: {all}", c.0)));
    }
    // On the moves both sensor-only localizers accepted: the fusion's Tz tail better than
    // SIFT's and near TrICP's (p90 0.349 against 0.323 mm in the lab), its median no worse
    // than TrICP's (+0.05 mm). At × 0.02 SIFT alone is accepted on 2 moves of 120: nothing to
    // pair.
    for level in [1.0, 0.1] {
        let paired = paired_errors(&sweep.rows, level);
        let q = |m: usize, k: usize, p: f64| {
            dsloc::stats::quantile(&paired.iter().map(|e| e[m][k].abs()).collect::<Vec<_>>(), p)
        };
        let (f, t, s) = (2, 0, 1);
        let show = format!(
            "× {level}, {} moves: |Tz| p50 fusion {:.3} TrICP {:.3} SIFT {:.3}; p90 {:.3} {:.3} \
             {:.3}; |θ| p90 {:.4} {:.4} {:.4}",
            paired.len(),
            q(f, 0, 0.5),
            q(t, 0, 0.5),
            q(s, 0, 0.5),
            q(f, 0, 0.9),
            q(t, 0, 0.9),
            q(s, 0, 0.9),
            q(f, 2, 0.9),
            q(t, 2, 0.9),
            q(s, 2, 0.9)
        );
        println!("{show}");
        let checks = [
            ("paired moves", paired.len() >= 10),
            ("Tz p90", q(f, 0, 0.9) < 1.2 * q(t, 0, 0.9) && q(f, 0, 0.9) < q(s, 0, 0.9)),
            ("Tz p50", q(f, 0, 0.5) <= q(t, 0, 0.5) + 0.05 && q(f, 0, 0.5) < q(s, 0, 0.5)),
        ];
        failed.extend(checks.iter().filter(|c| !c.1).map(|c| format!("{}: {show}", c.0)));
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// Medium laser overlap: on the route's 40° turn TrICP on a profile cut to 50–70 % converges
/// to a wrong match 20–28 mm and 4–5° off with U 0.2, and its model (σ 0.2 mm) outweighs
/// SIFT's. Without the odometry's arbitration the fusion follows it (seeds 40–45: 1.73 and
/// 1.39 mm against SIFT's 0.55); with it the fusion beats both sensors on Tz (0.37, 0.45).
#[test]
fn at_medium_overlap_the_odometry_outvotes_a_confident_wrong_match() {
    let config = Config::load(&repo().join("config/sim.toml")).unwrap();
    let world = WorldText::read(&config.world_path()).unwrap().world;
    let moves = parse_route(LAB_ROUTE).unwrap().into_iter().map(motion_of).collect();
    let template = WalkParams::from_config(&config, moves);
    let seeds: Vec<u64> = (40..46).collect();
    let shares = [0.7, 0.5];
    assert!(
        template.localizer.fusion.disagreement_sigmas > 0.0,
        "the arbitration is on by default"
    );
    let mut off = template.clone();
    off.localizer.fusion.disagreement_sigmas = 0.0;
    for (params, arbitrated) in [(&template, true), (&off, false)] {
        let sweep = overlap_sweep(&world, params, &shares, &seeds).unwrap();
        let summary = sweep.summary();
        for share in shares {
            let get =
                |m: Method| *summary.iter().find(|s| s.level == share && s.method == m).unwrap();
            let (t, s, f) = (get(Method::Tricp), get(Method::Sift), get(Method::Fusion));
            let all = format!(
                "share {share}, arbitrated {arbitrated}: fusion {f:?}\nTrICP {t:?}\nSIFT {s:?}"
            );
            println!("{all}");
            if arbitrated {
                assert!(
                    f.robot_abs_tz < s.robot_abs_tz && f.robot_abs_tz < t.robot_abs_tz,
                    "{all}"
                );
                assert!(f.robot_abs_theta < t.robot_abs_theta, "{all}");
                // On θ SIFT is as good as the fusion here, and the daemon's safety check
                // refuses a move SIFT alone takes with U 0.8 (0.081 against 0.079° at 0.5).
                assert!(f.robot_abs_theta < 1.05 * s.robot_abs_theta, "{all}");
            } else {
                assert!(f.robot_abs_tz > s.robot_abs_tz, "the case is no longer hard: {all}");
            }
        }
    }
}

/// Per move that TrICP and SIFT both estimated at `level`: the errors of [TrICP, SIFT,
/// fusion].
fn paired_errors(rows: &[dsloc::experiment::sweep::SweepRow], level: f64) -> Vec<[[f64; 3]; 3]> {
    let at: Vec<_> = rows.iter().filter(|r| r.level == level).collect();
    let find = |r: &dsloc::experiment::sweep::SweepRow, m: Method| {
        at.iter().find(|x| x.trial == r.trial && x.step == r.step && x.method == m).copied()
    };
    at.iter()
        .filter(|r| r.method == Method::Tricp && r.estimated)
        .filter_map(|t| {
            let s = find(t, Method::Sift).filter(|s| s.estimated)?;
            let f = find(t, Method::Fusion)?;
            Some([t.error, s.error, f.error])
        })
        .collect()
}
