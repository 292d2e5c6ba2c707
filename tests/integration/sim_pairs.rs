//! `dsloc sim pairs`, the simulator's pairs for benches/compare_icp.py: every field of the format
//! (src/cli/pairs.rs), TrICP's estimate near the truth, the guess off the truth by the base's
//! slip and drift, the same pairs for the same seed; and the script's dsloc-only table
//! (`--no-peers`, without the peers' venv) reads them and scores them as this test does.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, repo};
use dsloc::stats::median;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `dsloc sim pairs` on config/sim.toml; its lines.
fn sim_pairs(out: &Path, steps: usize, seed: u64, icp: &str) -> Vec<Value> {
    let o = dsloc_command()
        .current_dir(repo())
        .args(["sim", "pairs", "--config", "config/sim.toml", "--out", out.to_str().unwrap()])
        .args(["--steps", &steps.to_string(), "--seed", &seed.to_string(), "--icp", icp])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "sim pairs: {}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(&format!("{steps} moves, {steps} pairs (")), "{stdout}");
    let wrote = format!("dsloc: wrote {} ({steps} pair", out.display());
    assert!(stdout.contains(&wrote), "{stdout}");
    let text = std::fs::read_to_string(out).unwrap();
    text.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn motion(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap_or_else(|| panic!("not a motion: {v}"));
    assert_eq!(a.len(), 3, "{v}");
    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap()]
}

/// `|E.t|` (mm) and `|E.θ|` (degrees) of `E = truth⁻¹ · m`.
fn error(truth: [f64; 3], m: [f64; 3]) -> (f64, f64) {
    let (s, c) = truth[2].sin_cos();
    let (dx, dy) = (m[0] - truth[0], m[1] - truth[1]);
    let (ex, ey) = (c * dx + s * dy, -s * dx + c * dy);
    let dth = (m[2] - truth[2]).sin().atan2((m[2] - truth[2]).cos());
    (ex.hypot(ey) * 1000.0, dth.abs().to_degrees())
}

/// The motion a pair's trajectory takes: the estimate, or the guess when the pair failed.
fn used(l: &Value) -> &Value {
    if l["used"] == "icp" {
        &l["estimate"]
    } else {
        &l["guess"]
    }
}

#[test]
fn pairs_carry_the_guess_the_estimate_and_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let lines = sim_pairs(&dir.path().join("p.jsonl"), 8, 3, "trimmed");
    assert_eq!(lines.len(), 8);
    let (mut est_t, mut est_r, mut odo_t, mut odo_r) = (vec![], vec![], vec![], vec![]);
    for (k, l) in lines.iter().enumerate() {
        assert_eq!(l["pair"], k, "{l}");
        assert_eq!(
            (l["model_scan"].as_u64(), l["data_scan"].as_u64()),
            (Some(k as u64), Some(k as u64 + 1))
        );
        assert!(l.get("model_line").is_none(), "a simulator pair has no log line");
        assert!(l["data_t"].as_f64().unwrap() > l["model_t"].as_f64().unwrap(), "{l}");
        for key in ["model", "data"] {
            let pts = l[key].as_array().unwrap();
            assert!(pts.len() >= 20, "{key}: {} points", pts.len());
            for p in pts {
                let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                // Metres, x forward: the lab's walls are 0.2-2.5 m from the range finder.
                assert!(x > 0.05 && x < 3.0 && y.abs() < 3.0, "{key}: [{x}, {y}]");
            }
        }
        assert!(l["time_us"].as_u64().unwrap() > 0, "{l}");
        assert_eq!(l["used"], "icp", "pair {k}: {}", l["error"]);
        assert!(l["error"].is_null() && l["converged"] == true, "{l}");
        let (guess, est, truth) =
            (motion(&l["guess"]), motion(&l["estimate"]), motion(&l["truth"]));
        assert_eq!(motion(&l["reference"]), truth, "the reference is the truth");
        let (et, er) = error(truth, est);
        let (ot, or) = error(truth, guess);
        // The lab route: T700, T500, R20, R40, R30, T600, T400, R30. The base slips 2 % of a
        // move and drifts 10 mm and 1° a metre (σ); the encoders see none of it.
        let dist_mm = truth[0].hypot(truth[1]) * 1000.0;
        let (sigma_t, sigma_r) = if dist_mm > 100.0 {
            (0.02 * dist_mm + 0.01 * dist_mm, 0.001 * dist_mm)
        } else {
            (1.0, 0.02 * truth[2].abs().to_degrees() + 0.3)
        };
        assert!(ot < 6.0 * sigma_t && or < 6.0 * sigma_r, "pair {k}: guess off by {ot} mm {or}°");
        assert!(et < 20.0 && er < 1.5, "pair {k}: TrICP off by {et} mm, {er}°");
        est_t.push(et);
        est_r.push(er);
        // The slip along a translation, the angle of a rotation.
        if dist_mm > 100.0 {
            odo_t.push(ot);
        } else {
            odo_r.push(or);
        }
    }
    let (et, er, ot, or) = (median(&est_t), median(&est_r), median(&odo_t), median(&odo_r));
    println!(
        "medians: TrICP {et:.2} mm {er:.3}°; odometry {ot:.2} mm on translations, {or:.3}° on \
         rotations"
    );
    // TrICP on the simulator is sub-millimetre; the guess is off by the slip.
    assert!(et < 1.0 && er < 0.1, "TrICP {et} mm {er}°");
    assert!(ot > 3.0 && or > 0.1, "the guess is too close to the truth: {ot} mm {or}°");
}

/// The Python interpreter of `make pyvenv`, or the system's (`--no-peers` needs no package).
fn python() -> PathBuf {
    let venv = repo().join("target/pyvenv/bin/python");
    if venv.exists() {
        return venv;
    }
    match Command::new("python3").arg("--version").output() {
        Ok(o) if o.status.success() => PathBuf::from("python3"),
        _ => panic!("no Python: run `make pyvenv` (creates target/pyvenv) or install python3"),
    }
}

#[test]
fn same_seed_same_pairs_and_the_script_scores_them() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("trimmed.jsonl"), dir.path().join("plain.jsonl"));
    let trimmed = sim_pairs(&a, 4, 5, "trimmed");
    let plain = sim_pairs(&b, 4, 5, "plain");
    for (t, p) in trimmed.iter().zip(&plain) {
        for key in ["guess", "truth", "model", "data"] {
            assert_eq!(t[key], p[key], "{key} differs between runs of the same seed");
        }
    }
    let out = dir.path().join("out");
    let o = Command::new(python())
        .current_dir(repo())
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .arg("benches/compare_icp.py")
        .args(["--pairs", &format!("dsloc TrICP={}", a.display())])
        .args(["--pairs", &format!("dsloc plain ICP={}", b.display())])
        .args(["--no-peers", "--out-dir", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "compare_icp.py: {}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("per-pair error against the truth"), "{stdout}");
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let rows = results["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{results}");
    for (row, lines) in rows.iter().zip([&trimmed, &plain]) {
        assert!(stdout.contains(row["method"].as_str().unwrap()), "{stdout}");
        assert_eq!(row["pairs"], 4);
        let t: Vec<f64> =
            lines.iter().map(|l| error(motion(&l["truth"]), motion(used(l))).0).collect();
        let want = median(&t);
        let got = row["t_mm"][0].as_f64().unwrap();
        assert!((got - want).abs() < 1e-6, "{}: median {got} mm, this test: {want}", row["method"]);
        let times: Vec<f64> = lines.iter().map(|l| l["time_us"].as_f64().unwrap()).collect();
        assert!((row["median_us"].as_f64().unwrap() - median(&times)).abs() < 1e-6, "{row}");
        // Each method's trajectory, composed from the pairs, for `dsloc eval-rpe`.
        let name = row["method"].as_str().unwrap().replace(' ', "_");
        let tum = std::fs::read_to_string(out.join(format!("{name}.tum"))).unwrap();
        assert_eq!(tum.lines().filter(|l| !l.starts_with('#')).count(), 5, "{tum}");
    }
}
