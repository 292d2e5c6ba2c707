//! Shared by the integration tests: the lab world and its route, TOML edits, quantiles.
#![allow(dead_code)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod calibration;
pub mod carmen;
pub mod daemon;
pub mod fuzz;
pub mod pyvenv;

use dsloc_hal::Pose2;
use rand::Rng;
use std::path::{Path, PathBuf};

/// The lab route (config/worlds/lab.toml): `'T'` translate mm, `'R'` rotate degrees.
pub const ROUTE: [(char, f64); 20] = [
    ('T', 700.0),
    ('T', 500.0),
    ('R', 20.0),
    ('R', 40.0),
    ('R', 30.0),
    ('T', 600.0),
    ('T', 400.0),
    ('R', 30.0),
    ('R', 30.0),
    ('R', 30.0),
    ('T', 500.0),
    ('T', 700.0),
    ('R', 20.0),
    ('R', 40.0),
    ('R', 30.0),
    ('T', 400.0),
    ('T', 600.0),
    ('R', 30.0),
    ('R', 30.0),
    ('R', 30.0),
];

/// The motion of one route step.
pub fn motion_of(step: (char, f64)) -> Pose2 {
    match step {
        ('T', mm) => Pose2::new(mm, 0.0, 0.0),
        (_, deg) => Pose2::new(0.0, 0.0, deg.to_radians()),
    }
}

/// Odometry of `motion` as a slipping base reports it: 3 % of the distance per axis, 1.5°.
pub fn odometry(motion: &Pose2, rng: &mut impl Rng) -> Pose2 {
    dsloc::experiment::route::OdometryNoise::default().guess(motion, rng)
}

pub fn lab_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("config/worlds/lab.toml")
}

/// The lab world file's text, for variants.
pub fn lab_text() -> String {
    std::fs::read_to_string(lab_path()).unwrap()
}

/// `text` with every number after `key` (e.g. `"features_per_m2 = "`) mapped by `f`.
pub fn substitute(text: &str, key: &str, f: impl Fn(f64) -> f64) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(key) {
        let (head, tail) = rest.split_at(at + key.len());
        out.push_str(head);
        let end = tail.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(tail.len());
        let n: f64 = tail[..end].parse().unwrap();
        out.push_str(&format!("{:.3}", f(n)));
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

/// The `q` quantile (nearest rank) of `v`; NaN when empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    dsloc::stats::quantile(v, q)
}
