//! The pairs file of `dsloc scanmatch --pairs-out` and `dsloc sim pairs`: one JSON object a
//! line per matched pair, so that other ICP libraries can be run on the same pairs from the
//! same guesses (benches/compare_icp.py):
//!
//! ```text
//! pair         index of the pair, from 0
//! model_scan   index of the model (previous, "target") scan, from 0: in the log, or along
//!              the simulated route (0 = the start, k + 1 = after move k)
//! data_scan    index of the data (current, "source") scan
//! model_line, data_line   their log lines (1-based); absent for simulator pairs
//! model_t, data_t         their timestamps, s (simulator: the laser frames' stamps)
//! model, data  the hits [[x, y], ...], metres, each in its own laser frame (simulator: robot frame), x forward, y left
//! guess        [x, y, theta] (m, rad): the odometry's motion from the model to the data scan
//! estimate     [x, y, theta] or null: the ICP's (null on an error)
//! reference    [x, y, theta]: the motion between the log's poses of the two scans
//!              (simulator: the ground truth, as `truth`)
//! truth        [x, y, theta]: the true motion, simulator pairs only (absent for logs)
//! used         "icp", or "odometry" when the pair failed and the trajectory took the guess
//! error        null, or why the pair failed
//! converged, iterations, overlap_ratio, trimmed_mse_m2   the ICP's statistics (null on error)
//! time_us      microseconds: the model's k-d tree and the alignment
//! ```
//!
//! A motion `[x, y, theta]` maps a data-frame point p into the model frame as
//! `R(theta) p + (x, y)`: it is `T_target_source` of small_gicp and Open3D, as the 4×4
//! `[[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1]]`.

use crate::laser::tricp::{trimmed_icp, IcpEstimate, ModelTree, TricpError, TricpParams};
use crate::laser::Profile;
use anyhow::Context;
use dsloc_hal::Pose2;
use serde_json::{json, Value};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a pair's two scans come from.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairSource {
    pub pair: usize,
    pub model_scan: usize,
    pub data_scan: usize,
    /// The scans' log lines (1-based), when they come from a log.
    pub lines: Option<(usize, usize)>,
    /// The scans' timestamps, s.
    pub times_s: (f64, f64),
}

/// What a pairs line says besides the alignment.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairRecord<'a> {
    pub source: PairSource,
    pub model: &'a Profile,
    pub data: &'a Profile,
    pub guess: Pose2,
    pub reference: Pose2,
    pub truth: Option<Pose2>,
}

/// One alignment of a pair: the ICP's result, why it failed (an error or no convergence),
/// and its time (the model's k-d tree and the alignment), µs.
#[derive(Debug)]
pub(super) struct Matched {
    pub result: Result<IcpEstimate, TricpError>,
    pub failure: Option<String>,
    pub time_us: f64,
}

/// Align `data` to `model` from `guess`, timed from the model's k-d tree on.
pub(super) fn match_pair(
    model: &Profile,
    data: &Profile,
    guess: Pose2,
    params: &TricpParams,
) -> Matched {
    let t0 = Instant::now();
    let result = ModelTree::from_profile(model, params)
        .and_then(|tree| trimmed_icp(&tree, data, guess, params));
    let time_us = t0.elapsed().as_secs_f64() * 1e6;
    let failure = match &result {
        Ok(e) if e.converged => None,
        Ok(_) => Some("did not converge".to_string()),
        Err(e) => Some(e.to_string()),
    };
    Matched { result, failure, time_us }
}

/// A pairs file being written.
pub(super) struct PairsWriter {
    out: BufWriter<File>,
    path: PathBuf,
}

impl PairsWriter {
    pub fn create(path: &Path) -> anyhow::Result<PairsWriter> {
        let file = File::create(path).with_context(|| format!("{}", path.display()))?;
        Ok(PairsWriter { out: BufWriter::new(file), path: path.to_path_buf() })
    }

    /// Write one pair's line.
    pub fn write(&mut self, record: &PairRecord<'_>, matched: &Matched) -> anyhow::Result<()> {
        let line = pair_json(record, matched);
        serde_json::to_writer(&mut self.out, &line)
            .with_context(|| format!("{}", self.path.display()))?;
        writeln!(self.out).with_context(|| format!("{}", self.path.display()))
    }

    pub fn finish(mut self) -> anyhow::Result<()> {
        self.out.flush().with_context(|| format!("{}", self.path.display()))
    }
}

fn pair_json(r: &PairRecord<'_>, m: &Matched) -> Value {
    let s = &r.source;
    let est = m.result.as_ref().ok();
    let mut line = json!({
        "pair": s.pair,
        "model_scan": s.model_scan,
        "data_scan": s.data_scan,
        "model_t": s.times_s.0,
        "data_t": s.times_s.1,
        "model": points_m(r.model),
        "data": points_m(r.data),
        "guess": motion_m(r.guess),
        "reference": motion_m(r.reference),
        "estimate": est.map(|e| motion_m(e.motion)),
        "used": if m.failure.is_none() { "icp" } else { "odometry" },
        "error": m.failure,
        "converged": est.map(|e| e.converged),
        "iterations": est.map(|e| e.iterations),
        "overlap_ratio": est.map(|e| e.overlap_ratio),
        "trimmed_mse_m2": est.map(|e| e.trimmed_mse_mm2 * 1e-6),
        "time_us": m.time_us.round() as u64,
    });
    if let Value::Object(o) = &mut line {
        if let Some((a, b)) = s.lines {
            o.insert("model_line".into(), json!(a));
            o.insert("data_line".into(), json!(b));
        }
        if let Some(t) = r.truth {
            o.insert("truth".into(), json!(motion_m(t)));
        }
    }
    line
}

fn points_m(p: &Profile) -> Vec<[f64; 2]> {
    p.points.iter().map(|q| [q.z_mm / 1000.0, q.y_mm / 1000.0]).collect()
}

fn motion_m(m: Pose2) -> [f64; 3] {
    [m.z_mm / 1000.0, m.y_mm / 1000.0, m.theta_rad]
}
