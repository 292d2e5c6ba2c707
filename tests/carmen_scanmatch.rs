//! `dsloc scanmatch` and `dsloc eval-rpe` on synthetic CARMEN logs: a room with boxes, a
//! step-wise loop (0.4–0.6 m moves, 25–35° turns), 180-beam scans with 1 cm range noise, exact
//! poses in the FLASER pose fields and drifting, noisy odometry in the ODOM lines and the
//! FLASER odometry fields. TrICP from the odometry's guesses must beat the odometry itself;
//! bad logs must fail with the file and the line.
//!
//! `cargo test --test carmen_scanmatch -- --nocapture` prints the per-seed figures.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A wall from one `[x, y]` (m) to another.
type Wall = [[f64; 2]; 2];

fn dsloc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dsloc")).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// An 8 × 6 m room and four boxes, two inside the loop and two by the walls.
fn world() -> Vec<Wall> {
    let mut walls = Vec::new();
    let mut polygon = |v: &[[f64; 2]]| {
        for k in 0..v.len() {
            walls.push([v[k], v[(k + 1) % v.len()]]);
        }
    };
    polygon(&[[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]);
    let rect = |x: f64, y: f64, w: f64, h: f64| [[x, y], [x + w, y], [x + w, y + h], [x, y + h]];
    polygon(&rect(3.4, 2.6, 0.6, 0.6));
    polygon(&rect(5.0, 3.7, 0.4, 0.3));
    polygon(&rect(0.4, 4.9, 0.6, 0.6));
    polygon(&rect(7.0, 0.5, 0.5, 0.7));
    walls
}

/// Distance along the ray from `o` in direction `a` to the nearest wall.
fn cast(walls: &[Wall], o: [f64; 2], a: f64) -> f64 {
    let d = [a.cos(), a.sin()];
    walls
        .iter()
        .filter_map(|w| {
            let e = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let ao = [w[0][0] - o[0], w[0][1] - o[1]];
            let den = d[0] * e[1] - d[1] * e[0];
            if den.abs() < 1e-12 {
                return None;
            }
            let t = (ao[0] * e[1] - ao[1] * e[0]) / den;
            let u = (ao[0] * d[1] - ao[1] * d[0]) / den;
            (t > 1e-9 && (0.0..=1.0).contains(&u)).then_some(t)
        })
        .fold(f64::INFINITY, f64::min)
}

/// `a ⊕ b` for planar poses `[x, y, θ]`.
fn compose(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    [a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]]
}

/// The moves of a loop around the inner boxes: legs of 4 m and 3 m, each a series of
/// translations, and 90° corners of three turns each; steps jittered by the seed.
fn moves(rng: &mut Pcg64) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for leg in [4.0, 3.0, 4.0, 3.0] {
        let mut left: f64 = leg;
        while left > 0.05 {
            let step = rng.random_range(0.4..0.6f64).min(left);
            out.push([step, 0.0, 0.0]);
            left -= step;
        }
        let mut turn = PI / 2.0;
        while turn > 1e-6 {
            let step = rng.random_range(25f64.to_radians()..35f64.to_radians()).min(turn);
            out.push([0.0, 0.0, step]);
            turn -= step;
        }
    }
    out
}

/// A CARMEN log of the loop: the text, and how many scans it has.
fn synthetic_log(seed: u64) -> (String, usize) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let walls = world();
    let range_noise = Normal::new(0.0, 0.01).unwrap();
    let unit = Normal::new(0.0, 1.0).unwrap();
    let mut truth = [2.0, 1.5, 0.0];
    // Odometry drifts (3 % long, 2 % of each turn, a slight curve) and is noisy.
    let mut odom = truth;
    let mut log = String::from("# synthetic CARMEN log\nPARAM robot_frontlaser_offset 0.0 h 0\n");
    let moves = moves(&mut rng);
    for (k, m) in std::iter::once([0.0; 3]).chain(moves.iter().copied()).enumerate() {
        truth = compose(truth, m);
        let dist = m[0].hypot(m[1]);
        let noisy = [
            m[0] * 1.03 + 0.01 * unit.sample(&mut rng),
            m[1] + 0.02 * dist + 0.01 * unit.sample(&mut rng),
            m[2] * 1.02 + (0.5 + 1.5 * dist) * PI / 180.0 * unit.sample(&mut rng),
        ];
        odom = compose(odom, if k == 0 { [0.0; 3] } else { noisy });
        let t = k as f64 + 0.5;
        let mut ranges = String::new();
        for i in 0..180 {
            let a = truth[2] + (i as f64 - 90.0).to_radians();
            let r = cast(&walls, [truth[0], truth[1]], a) + range_noise.sample(&mut rng);
            write!(ranges, " {r:.3}").unwrap();
        }
        let [ox, oy, oth] = odom;
        let [x, y, th] = truth;
        writeln!(log, "ODOM {ox:.6} {oy:.6} {oth:.6} 0 0 0 {t} h {t}").unwrap();
        writeln!(log, "NEFF 15").unwrap();
        writeln!(
            log,
            "FLASER 180{ranges} {x:.6} {y:.6} {th:.6} {ox:.6} {oy:.6} {oth:.6} {t} h {t}"
        )
        .unwrap();
    }
    (log, moves.len() + 1)
}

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

fn write_log(dir: &Path, name: &str, log: &str, gzip: bool) -> PathBuf {
    let path = dir.join(name);
    if gzip {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(log.as_bytes()).unwrap();
        std::fs::write(&path, enc.finish().unwrap()).unwrap();
    } else {
        std::fs::write(&path, log).unwrap();
    }
    path
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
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
    let m = (median(icp_t), median(icp_r), median(odo_t), median(odo_r));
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
    let intel = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/intel.toml");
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
