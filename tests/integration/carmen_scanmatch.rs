//! `dsloc scanmatch` and `dsloc eval-rpe` on synthetic CARMEN logs (tests/support/carmen.rs: a
//! room with boxes, a step-wise loop, 180-beam scans with 1 cm range noise, exact poses in the
//! FLASER pose fields and drifting, noisy odometry in the ODOM lines and the FLASER odometry
//! fields). TrICP from the odometry's guesses must beat the odometry itself; bad logs must fail
//! with the file and the line. The inputs of real logs (coarse timestamps, CRLF, a cut gzip,
//! ...) are in tests/carmen_real_logs.rs.
//!
//! `cargo test --test carmen_scanmatch -- --nocapture` prints the per-seed figures.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, repo, text};
use dsloc::stats::median;

use crate::support::carmen::{synthetic_log, write_log};
use std::path::Path;

/// `eval-rpe --json`: (translation median m, rotation median degrees, pairs).
fn rpe(reference: &Path, estimate: &Path) -> (f64, f64, u64) {
    let r = reference.to_str().unwrap();
    let o =
        dsloc(&["eval-rpe", "--reference", r, "--estimate", estimate.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "eval-rpe: {}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = |k: &str| v[k]["median"].as_f64().unwrap();
    (f("translation_m"), f("rotation_deg"), v["pairs"].as_u64().unwrap())
}

/// Medians over five seeds of the RPE medians: (TrICP m, TrICP °, odometry m, odometry °).
fn seeds(config: Option<&Path>) -> (f64, f64, f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let (mut icp_t, mut icp_r, mut odo_t, mut odo_r) = (vec![], vec![], vec![], vec![]);
    for seed in 0..5u64 {
        let (log, scans) = synthetic_log(seed);
        let path = write_log(dir.path(), &format!("s{seed}.log.gz"), &log, seed % 2 == 0);
        let file = |suffix: &str| dir.path().join(format!("s{seed}{suffix}"));
        let (est, odo, reference, pairs) =
            (file(".tum"), file("-odo.tum"), file("-ref.tum"), file(".jsonl"));
        let mut args: Vec<&str> = vec!["scanmatch", "--carmen", path.to_str().unwrap()];
        args.extend(["--out", est.to_str().unwrap(), "--odometry-out", odo.to_str().unwrap()]);
        args.extend(["--reference-out", reference.to_str().unwrap()]);
        args.extend(["--pairs-out", pairs.to_str().unwrap()]);
        if let Some(c) = config {
            args.extend(["--config", c.to_str().unwrap()]);
        }
        let o = dsloc(&args);
        let out = text(&o.stdout);
        assert!(o.status.success(), "scanmatch: {}", text(&o.stderr));
        assert!(out.contains(&format!("{scans} scans")), "{out}");
        assert!(out.contains("initial guesses from ODOM lines"), "{out}");
        let (it, ir, n) = rpe(&path, &est);
        let (ot, or, m) = rpe(&reference, &odo);
        assert_eq!(n, m);
        assert!(n > 30, "{n} pairs");
        println!(
            "seed {seed}: {n} pairs; TrICP {:.1} mm {:.3}°, odometry {:.1} mm {:.3}°",
            it * 1e3,
            ir,
            ot * 1e3,
            or
        );
        icp_t.push(it);
        icp_r.push(ir);
        odo_t.push(ot);
        odo_r.push(or);
        let first = std::fs::read_to_string(&pairs).unwrap();
        let line: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
        assert_eq!(line["model"].as_array().unwrap().len(), 180);
        assert_eq!(line["guess"].as_array().unwrap().len(), 3);
        assert!(line["time_us"].as_u64().is_some(), "{line}");
        let used = line["used"].as_str().unwrap();
        assert!(used == "icp" || (used == "odometry" && line["error"].is_string()), "{used}");
        assert_eq!(first.lines().count(), scans - 1);
    }
    let m = (median(&icp_t), median(&icp_r), median(&odo_t), median(&odo_r));
    println!("medians: TrICP {:.4} m {:.3}°, odometry {:.4} m {:.3}°", m.0, m.1, m.2, m.3);
    m
}

#[test]
fn tricp_beats_the_odometry_it_starts_from() {
    // The defaults, made for the structured-light profile (points mm apart).
    let (it, ir, ot, or) = seeds(None);
    assert!(it < 0.5 * ot, "translation: TrICP {it} m, odometry {ot} m");
    assert!(ir < 0.5 * or, "rotation: TrICP {ir}°, odometry {or}°");
    // Tuned for 1° scanners: point-to-line steps over decimetre neighbourhoods.
    let intel = repo().join("config/intel.toml");
    let (it, ir, ot, or) = seeds(Some(&intel));
    assert!(it < 0.01 && it < 0.4 * ot, "translation: TrICP {it} m, odometry {ot} m");
    assert!(ir < 0.2 && ir < 0.25 * or, "rotation: TrICP {ir}°, odometry {or}°");
}

/// `dsloc scanmatch` on `log`: must fail; its stderr.
fn scanmatch_error(dir: &Path, log: &Path) -> String {
    let out = dir.join("x.tum");
    let o =
        dsloc(&["scanmatch", "--carmen", log.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success(), "accepted {}", log.display());
    assert!(!out.exists(), "wrote a trajectory from a bad log");
    text(&o.stderr)
}

#[test]
fn bad_logs_name_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = synthetic_log(7);
    let lines: Vec<&str> = log.lines().collect();
    let k = lines.iter().rposition(|l| l.starts_with("FLASER")).unwrap();

    let mut cut = lines.clone();
    let truncated = &lines[k][..lines[k].len() / 2];
    cut[k] = truncated;
    let path = write_log(dir.path(), "truncated.log", &cut.join("\n"), false);
    let e = scanmatch_error(dir.path(), &path);
    let at = format!("{}:{}: FLASER", path.display(), k + 1);
    assert!(e.contains(&at), "{e}");
    assert!(e.contains("line truncated") || e.contains("line ends"), "{e}");

    let mut bad = lines.clone();
    let mut fields: Vec<&str> = lines[k].split(' ').collect();
    fields[5] = "1.2x"; // range[3]
    let replaced = fields.join(" ");
    bad[k] = &replaced;
    let path = write_log(dir.path(), "nan.log.gz", &bad.join("\n"), true);
    let e = scanmatch_error(dir.path(), &path);
    let at = format!("{}:{}: FLASER: field 6 (`range[3]`)", path.display(), k + 1);
    assert!(e.contains(&at), "{e}");
    assert!(e.contains("expected a finite number, found \"1.2x\""), "{e}");

    let missing = dir.path().join("missing.log");
    let e = scanmatch_error(dir.path(), &missing);
    assert!(e.contains(&format!("{}: No such file", missing.display())), "{e}");
    let o = dsloc(&["eval-rpe", "--reference", missing.to_str().unwrap(), "--estimate", "x"]);
    assert!(!o.status.success() && text(&o.stderr).contains("missing.log"));
}
