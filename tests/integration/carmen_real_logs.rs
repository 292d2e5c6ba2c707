//! `dsloc scanmatch` and `dsloc eval-rpe` on the inputs of real CARMEN logs, each made from a
//! synthetic log (tests/support/carmen.rs) and compared with the run on that log: timestamps
//! at epoch seconds printed with `%g` (hundreds of scans share one), scans out of time order,
//! no ODOM lines, CRLF line ends, a gzip stream cut short, and FLASER mixed with ROBOTLASER1.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, repo, text};

use crate::support::carmen::{flaser_stamps, pose_lines, restamp, write_log, LogOptions};
use crate::support::carmen::{printf_g, shift_timestamps_g, synthetic_log, synthetic_log_with};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Epoch seconds such that the log's stamps (0.5 s to ~45 s) cross a step of `%g` (10⁴ s at
/// 1.13e9) after 20 s: two printed timestamps for all the scans.
const EPOCH_SHIFT_S: f64 = 1_134_864_980.0;

fn intel_toml() -> PathBuf {
    repo().join("config/intel.toml")
}

/// The three TUM files of a scanmatch run.
struct Run {
    estimate: PathBuf,
    reference: PathBuf,
    odometry: PathBuf,
    stdout: String,
    stderr: String,
}

/// `dsloc scanmatch` on `log` (config/intel.toml) with `extra` arguments; must succeed.
fn scanmatch(log: &Path, extra: &[&str]) -> Run {
    let file = |suffix: &str| PathBuf::from(format!("{}{suffix}", log.display()));
    let (estimate, reference, odometry) = (file(".tum"), file("-ref.tum"), file("-odo.tum"));
    let config = intel_toml();
    let mut args = vec!["scanmatch", "--carmen", log.to_str().unwrap()];
    args.extend(["--config", config.to_str().unwrap(), "--out", estimate.to_str().unwrap()]);
    args.extend(["--reference-out", reference.to_str().unwrap()]);
    args.extend(["--odometry-out", odometry.to_str().unwrap()]);
    args.extend(extra);
    let o = dsloc(&args);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "scanmatch {}: {stderr}", log.display());
    Run { estimate, reference, odometry, stdout, stderr }
}

/// `dsloc eval-rpe --json` with `extra` arguments: the report, or the error on stderr.
fn eval_rpe(reference: &Path, estimate: &Path, extra: &[&str]) -> Result<Value, String> {
    let (r, e) = (reference.to_str().unwrap(), estimate.to_str().unwrap());
    let mut args = vec!["eval-rpe", "--reference", r, "--estimate", e, "--json"];
    args.extend(extra);
    let o = dsloc(&args);
    match o.status.success() {
        true => Ok(serde_json::from_slice(&o.stdout).unwrap()),
        false => Err(text(&o.stderr)),
    }
}

fn rpe(reference: &Path, estimate: &Path) -> Value {
    eval_rpe(reference, estimate, &[]).unwrap()
}

/// The same pairs, and every statistic within 1e-6 m and 1e-6°.
fn assert_same_rpe(a: &Value, b: &Value) {
    assert_eq!(a["pairs"], b["pairs"], "{a}\n{b}");
    assert!(a["pairs"].as_u64().unwrap() > 30, "{a}");
    for error in ["translation_m", "rotation_deg"] {
        for stat in ["mean", "median", "rmse", "p90"] {
            let (x, y) = (a[error][stat].as_f64().unwrap(), b[error][stat].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-6, "{error} {stat}: {x} against {y}");
        }
    }
}

#[test]
fn printf_g_prints_as_c_does() {
    assert_eq!(printf_g(1_134_864_980.5), "1.13486e+09");
    assert_eq!(printf_g(1_134_865_020.5), "1.13487e+09");
    assert_eq!(
        (printf_g(32.9068), printf_g(2683.771), printf_g(0.5)),
        ("32.9068".into(), "2683.77".into(), "0.5".into())
    );
    assert_eq!(
        (printf_g(1.08499e-42), printf_g(0.000246), printf_g(0.0)),
        ("1.08499e-42".into(), "0.000246".into(), "0".into())
    );
}

#[test]
fn g_printed_epoch_timestamps_give_the_same_rpe() {
    let dir = tempfile::tempdir().unwrap();
    let (log, scans) = synthetic_log(3);
    let epoch = shift_timestamps_g(&log, EPOCH_SHIFT_S);
    assert_eq!((flaser_stamps(&log), flaser_stamps(&epoch)), (scans, 2));
    let original = write_log(dir.path(), "original.log", &log, false);
    let coarse = write_log(dir.path(), "epoch.log.gz", &epoch, true);
    let (a, b) = (scanmatch(&original, &[]), scanmatch(&coarse, &[]));
    assert!(!a.stderr.contains("not strictly increasing"), "{}", a.stderr);
    assert_eq!(b.stderr.matches("not strictly increasing").count(), 1, "{}", b.stderr);
    assert!(
        b.stderr.contains(&format!("{} of {scans} scans stamped the same", scans - 2)),
        "{}",
        b.stderr
    );
    assert!(b.stderr.contains("not interpolated in time"), "{}", b.stderr);

    // Against the log itself, and TUM against TUM.
    let (ra, rb) = (rpe(&original, &a.estimate), rpe(&coarse, &b.estimate));
    assert_same_rpe(&ra, &rb);
    assert_eq!(
        (&ra["associated_by"], &rb["associated_by"]),
        (&"scan_index".into(), &"scan_index".into())
    );
    assert_same_rpe(&rpe(&a.reference, &a.odometry), &rpe(&b.reference, &b.odometry));
    // Where the timestamps do tell the scans apart, time and scan index agree.
    assert_same_rpe(&ra, &eval_rpe(&original, &a.estimate, &["--associate", "time"]).unwrap());

    // By time, the coarse files are refused, not mis-associated; so is a file without its scans.
    let e = eval_rpe(&coarse, &b.estimate, &["--associate", "time"]).unwrap_err();
    assert!(e.contains("association by time is ambiguous"), "{e}");
    let stripped = dir.path().join("stripped.tum");
    let kept: Vec<String> = std::fs::read_to_string(&b.estimate)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("# dsloc-scans:"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&stripped, kept.concat()).unwrap();
    let e = eval_rpe(&coarse, &stripped, &[]).unwrap_err();
    assert!(e.contains("ambiguous") && e.contains("stripped.tum declares no scans"), "{e}");
    // The estimate of the original log is not that of the copy: by time nothing matches.
    assert!(eval_rpe(&coarse, &a.estimate, &[]).unwrap_err().contains("not by scan index"));
}

#[test]
fn scans_out_of_time_order_stay_in_log_order() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = synthetic_log(4);
    // Scan 10 (stamped 10.5) and 20 (20.5) stamped before the scans ahead of them.
    let shuffled = restamp(&restamp(&log, 10, 8.25), 20, 3.75);
    let original = write_log(dir.path(), "original.log", &log, false);
    let unordered = write_log(dir.path(), "unordered.log", &shuffled, false);
    let (a, b) = (scanmatch(&original, &[]), scanmatch(&unordered, &[]));
    assert_eq!(b.stderr.matches("not strictly increasing").count(), 1, "{}", b.stderr);
    assert!(
        b.stderr.contains("2 earlier") && b.stderr.contains("stay in log order"),
        "{}",
        b.stderr
    );
    assert_eq!(pose_lines(&a.estimate).len(), pose_lines(&b.estimate).len());
    let rb = rpe(&unordered, &b.estimate);
    assert_same_rpe(&rpe(&original, &a.estimate), &rb);
    // The stamps are distinct: by time the same pairs.
    assert_same_rpe(&rb, &eval_rpe(&unordered, &b.estimate, &["--associate", "time"]).unwrap());
}

#[test]
fn a_log_without_odom_lines_takes_the_scans_odometry() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = synthetic_log(5);
    let without: String =
        log.lines().filter(|l| !l.starts_with("ODOM")).map(|l| format!("{l}\n")).collect();
    let original = write_log(dir.path(), "original.log", &log, false);
    let no_odom = write_log(dir.path(), "no-odom.log", &without, false);
    let (a, b) = (scanmatch(&original, &[]), scanmatch(&no_odom, &[]));
    assert!(a.stdout.contains("initial guesses from ODOM lines"), "{}", a.stdout);
    assert!(
        b.stdout.contains("the scans' odometry fields (the log has no ODOM lines)"),
        "{}",
        b.stdout
    );
    // The FLASER odometry fields hold the same odometry as the ODOM lines.
    assert_same_rpe(&rpe(&original, &a.estimate), &rpe(&no_odom, &b.estimate));
    assert_same_rpe(&rpe(&a.reference, &a.odometry), &rpe(&b.reference, &b.odometry));
    let out = dir.path().join("x.tum");
    let o = dsloc(&[
        "scanmatch",
        "--carmen",
        no_odom.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--odometry",
        "odom",
    ]);
    let e = text(&o.stderr);
    assert!(
        !o.status.success() && e.contains(&format!("{}: 0 ODOM reading(s)", no_odom.display())),
        "{e}"
    );
}

#[test]
fn flaser_and_robotlaser1_in_one_log() {
    let dir = tempfile::tempdir().unwrap();
    let (log, scans) = synthetic_log_with(6, LogOptions { robotlaser1_every: 2 });
    let path = write_log(dir.path(), "mixed.log", &log, false);
    let pairs = dir.path().join("pairs.jsonl");
    let run = scanmatch(&path, &["--pairs-out", pairs.to_str().unwrap()]);
    let robot = scans / 2;
    assert!(
        run.stdout
            .contains(&format!("{scans} scans ({} FLASER, {robot} ROBOTLASER1)", scans - robot)),
        "{}",
        run.stdout
    );
    // Each scan with its own beams: pair 0 is FLASER (180 hits) to ROBOTLASER1 (361).
    let first: Value =
        serde_json::from_str(std::fs::read_to_string(&pairs).unwrap().lines().next().unwrap())
            .unwrap();
    assert_eq!(
        (first["model"].as_array().unwrap().len(), first["data"].as_array().unwrap().len()),
        (180, 361)
    );
    // And each with its own mounting: TrICP as good as on FLASER alone, far better than the odometry.
    let median = |v: &Value, k: &str| v[k]["median"].as_f64().unwrap();
    let (icp, odo) = (rpe(&path, &run.estimate), rpe(&run.reference, &run.odometry));
    println!("mixed: TrICP {icp}\nodometry {odo}");
    assert!(
        median(&icp, "translation_m") < 0.01
            && median(&icp, "translation_m") < 0.4 * median(&odo, "translation_m"),
        "{icp}\n{odo}"
    );
    assert!(
        median(&icp, "rotation_deg") < 0.2
            && median(&icp, "rotation_deg") < 0.25 * median(&odo, "rotation_deg"),
        "{icp}\n{odo}"
    );
}

#[test]
fn crlf_line_ends_give_the_same_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let (log, _) = synthetic_log(7);
    let lf = write_log(dir.path(), "lf.log", &log, false);
    let crlf = write_log(dir.path(), "crlf.log.gz", &log.replace('\n', "\r\n"), true);
    let (a, b) = (scanmatch(&lf, &[]), scanmatch(&crlf, &[]));
    assert_eq!(pose_lines(&a.estimate), pose_lines(&b.estimate));
    // Same scans, same fingerprint: the CRLF run's poses are the LF log's scans.
    let r = rpe(&lf, &b.estimate);
    assert_eq!(r["associated_by"], "scan_index");
    assert_same_rpe(&rpe(&lf, &a.estimate), &r);
}

#[test]
fn a_cut_gzip_log_is_used_up_to_the_cut() {
    let dir = tempfile::tempdir().unwrap();
    let (log, scans) = synthetic_log(8);
    let whole = write_log(dir.path(), "whole.log.gz", &log, true);
    let bytes = std::fs::read(&whole).unwrap();
    let cut = dir.path().join("cut.log.gz");
    std::fs::write(&cut, &bytes[..bytes.len() * 11 / 20]).unwrap();
    let (a, b) = (scanmatch(&whole, &[]), scanmatch(&cut, &[]));
    assert!(!a.stderr.contains("cut short"), "{}", a.stderr);
    let warning = format!(
        "{}: the gzip stream is cut short ({} compressed bytes)",
        cut.display(),
        bytes.len() * 11 / 20
    );
    assert_eq!(b.stderr.matches(&warning).count(), 1, "{}", b.stderr);
    assert!(b.stderr.contains("bytes decompressed before the cut"), "{}", b.stderr);
    // What was read before the cut gives the same poses as the whole log did.
    let (full, part) = (pose_lines(&a.estimate), pose_lines(&b.estimate));
    assert!(part.len() > 10 && part.len() < scans, "{} of {scans}", part.len());
    assert_eq!(part[..], full[..part.len()]);
    // As a reference too; against the whole log, by time (another log, by its scan count).
    let e = dsloc(&[
        "eval-rpe",
        "--reference",
        cut.to_str().unwrap(),
        "--estimate",
        b.estimate.to_str().unwrap(),
    ]);
    assert!(e.status.success() && text(&e.stderr).contains(&warning), "{}", text(&e.stderr));
    let r = dsloc(&[
        "eval-rpe",
        "--reference",
        whole.to_str().unwrap(),
        "--estimate",
        b.estimate.to_str().unwrap(),
    ]);
    let out = text(&r.stdout);
    assert!(
        r.status.success() && out.contains("by timestamp") && out.contains("not by scan index"),
        "{out}"
    );
}
