//! Synthetic CARMEN logs for the scanmatch tests (tests/carmen_*.rs): a room with boxes, a
//! step-wise loop (0.4–0.6 m moves, 25–35° turns), 180-beam FLASER scans with 1 cm range noise
//! (or, with [`LogOptions::robotlaser1_every`], some 361-beam ROBOTLASER1 scans from a laser
//! mounted ahead of the robot), exact poses in the scans' pose fields and drifting, noisy
//! odometry in the ODOM lines and the FLASER odometry fields; edits of such logs (timestamps
//! printed `%g`, restamped scans).
#![allow(dead_code)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A wall from one `[x, y]` (m) to another.
pub type Wall = [[f64; 2]; 2];

/// An 8 × 6 m room and four boxes, two inside the loop and two by the walls.
pub fn world() -> Vec<Wall> {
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
pub fn cast(walls: &[Wall], o: [f64; 2], a: f64) -> f64 {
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
pub fn compose(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    [a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]]
}

/// The moves of a loop around the inner boxes: legs of 4 m and 3 m, each a series of
/// translations, and 90° corners of three turns each; steps jittered by the seed.
pub fn moves(rng: &mut Pcg64) -> Vec<[f64; 3]> {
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

/// What else a synthetic log holds.
#[derive(Debug, Clone, Copy, Default)]
pub struct LogOptions {
    /// Every n-th scan (from the second) a ROBOTLASER1 line instead of FLASER; 0: none.
    pub robotlaser1_every: usize,
}

/// The ROBOTLASER1 laser: this far ahead of the robot centre, m.
pub const ROBOTLASER1_MOUNT_M: f64 = 0.15;

/// A CARMEN log of the loop, FLASER scans only: the text, and how many scans it has.
pub fn synthetic_log(seed: u64) -> (String, usize) {
    synthetic_log_with(seed, LogOptions::default())
}

/// A CARMEN log of the loop: the text, and how many scans it has. A ROBOTLASER1 scan has 361
/// beams 0.5° apart from −90°, a 20 m range limit, the laser 0.15 m ahead; as in a corrected
/// log its laser and robot poses are both the true ones (the ODOM lines keep the odometry).
pub fn synthetic_log_with(seed: u64, options: LogOptions) -> (String, usize) {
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
        let [ox, oy, oth] = odom;
        writeln!(log, "ODOM {ox:.6} {oy:.6} {oth:.6} 0 0 0 {t} h {t}").unwrap();
        writeln!(log, "NEFF 15").unwrap();
        let every = options.robotlaser1_every;
        if every > 0 && k % every == 1 % every {
            let laser = compose(truth, [ROBOTLASER1_MOUNT_M, 0.0, 0.0]);
            let mut ranges = String::new();
            for i in 0..361 {
                let a = laser[2] + (i as f64 * 0.5 - 90.0).to_radians();
                let r = cast(&walls, [laser[0], laser[1]], a) + range_noise.sample(&mut rng);
                write!(ranges, " {r:.3}").unwrap();
            }
            let [lx, ly, lth] = laser;
            let [x, y, th] = truth;
            let (start, fov, res) = (-PI / 2.0, PI, PI / 360.0);
            writeln!(
                log,
                "ROBOTLASER1 0 {start} {fov} {res} 20 0.01 0 361{ranges} 0 {lx:.6} {ly:.6} \
                 {lth:.6} {x:.6} {y:.6} {th:.6} 0 0 0.5 0.3 0 {t} h {t}"
            )
            .unwrap();
            continue;
        }
        let mut ranges = String::new();
        for i in 0..180 {
            let a = truth[2] + (i as f64 - 90.0).to_radians();
            let r = cast(&walls, [truth[0], truth[1]], a) + range_noise.sample(&mut rng);
            write!(ranges, " {r:.3}").unwrap();
        }
        let [x, y, th] = truth;
        writeln!(
            log,
            "FLASER 180{ranges} {x:.6} {y:.6} {th:.6} {ox:.6} {oy:.6} {oth:.6} {t} h {t}"
        )
        .unwrap();
    }
    (log, moves.len() + 1)
}

/// Write `log` to `dir/name`, gzip-compressed if asked.
pub fn write_log(dir: &Path, name: &str, log: &str, gzip: bool) -> PathBuf {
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

/// `x` as C's `printf("%g")`: six significant digits, trailing zeros dropped, exponent form
/// below 1e-4 and from 1e6.
pub fn printf_g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    // The exponent after rounding to six digits.
    let sci = format!("{x:.5e}");
    let (mantissa, exp) = sci.split_once('e').unwrap();
    let exp: i32 = exp.parse().unwrap();
    let trim = |s: &str| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if (-4..6).contains(&exp) {
        trim(&format!("{x:.*}", (5 - exp) as usize))
    } else {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa), exp.abs())
    }
}

/// The log with every ODOM, FLASER and ROBOTLASER1 timestamp (the message's and the logger's)
/// moved by `shift_s` and printed with `%g`, as some public logs have them.
pub fn shift_timestamps_g(log: &str, shift_s: f64) -> String {
    let mut out = String::new();
    for line in log.lines() {
        let mut fields: Vec<String> = line.split(' ').map(str::to_string).collect();
        if ["ODOM", "FLASER", "ROBOTLASER1"].contains(&fields[0].as_str()) {
            let n = fields.len();
            for k in [n - 3, n - 1] {
                fields[k] = printf_g(fields[k].parse::<f64>().unwrap() + shift_s);
            }
        }
        out.push_str(&fields.join(" "));
        out.push('\n');
    }
    out
}

/// The pose lines of a TUM file (its comments left out).
pub fn pose_lines(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().filter(|l| !l.starts_with('#')).map(str::to_string).collect()
}

/// Distinct timestamps of the log's FLASER lines.
pub fn flaser_stamps(log: &str) -> usize {
    let mut stamps: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("FLASER"))
        .map(|l| l.split(' ').nth_back(2).unwrap())
        .collect();
    stamps.sort_unstable();
    stamps.dedup();
    stamps.len()
}

/// The log with the timestamps of the `k`-th FLASER line set to `t`.
pub fn restamp(log: &str, k: usize, t: f64) -> String {
    let mut scan = 0;
    let mut out = String::new();
    for line in log.lines() {
        let mut fields: Vec<String> = line.split(' ').map(str::to_string).collect();
        if fields[0] == "FLASER" {
            if scan == k {
                let n = fields.len();
                fields[n - 3] = t.to_string();
                fields[n - 1] = t.to_string();
            }
            scan += 1;
        }
        out.push_str(&(fields.join(" ") + "\n"));
    }
    out
}
