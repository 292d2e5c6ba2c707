//! `dsloc eval-rpe --reference REF --estimate EST`: the relative pose error of a trajectory
//! over pairs one step-wise move apart (selection in [`crate::eval`]). REF is a TUM file or a
//! CARMEN log (its scans' poses); poses are matched by nearest timestamp.

use crate::dataset::CarmenLog;
use crate::eval::{associate, read_tum, relative_pose_error, ErrorStats, PairSelection};
use crate::eval::{RpeReport, StampedPose};
use anyhow::Context;
use serde_json::json;
use std::io::Read;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub(super) struct EvalRpeArgs {
    /// The reference: a TUM file, or a CARMEN log (plain or gzip) whose scan poses are used.
    #[arg(long)]
    reference: PathBuf,
    /// The estimate: a TUM file.
    #[arg(long)]
    estimate: PathBuf,
    /// Shortest travel of a translation pair, m.
    #[arg(long, default_value_t = 0.3)]
    min_travel_m: f64,
    /// Longest travel of any pair, m.
    #[arg(long, default_value_t = 0.8)]
    max_travel_m: f64,
    /// Smallest turn of a rotation pair, degrees.
    #[arg(long, default_value_t = 10.0)]
    min_rotation_deg: f64,
    /// Largest turn of any pair, degrees.
    #[arg(long, default_value_t = 40.0)]
    max_rotation_deg: f64,
    /// Largest timestamp difference of matched poses, s.
    #[arg(long, default_value_t = 0.01)]
    max_time_diff_s: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(args: &EvalRpeArgs) -> anyhow::Result<()> {
    let sel = PairSelection {
        min_travel_m: args.min_travel_m,
        max_travel_m: args.max_travel_m,
        min_rotation_deg: args.min_rotation_deg,
        max_rotation_deg: args.max_rotation_deg,
    };
    anyhow::ensure!(
        sel.min_travel_m <= sel.max_travel_m && sel.min_rotation_deg <= sel.max_rotation_deg,
        "each minimum must be at most its maximum"
    );
    let reference = read_reference(&args.reference)?;
    let estimate = read_tum(&args.estimate)?;
    let a = associate(&reference, &estimate, args.max_time_diff_s);
    let r = relative_pose_error(&a.reference, &a.estimate, &sel);
    anyhow::ensure!(
        r.pairs > 0,
        "{}: no pair of the {} poses matched to {} is within the travel limits",
        args.estimate.display(),
        a.reference.len(),
        args.reference.display()
    );
    if args.json {
        println!("{}", report_json(&r, a.reference.len(), estimate.len(), reference.len()));
        return Ok(());
    }
    println!(
        "{}: {} of {} estimate poses matched to the {} reference poses within {} s",
        args.estimate.display(),
        a.reference.len(),
        estimate.len(),
        reference.len(),
        args.max_time_diff_s
    );
    println!(
        "{} pairs ({} of {}–{} m travel, {} of {}–{}° turn; neither beyond its maximum)",
        r.pairs,
        r.translation_pairs,
        sel.min_travel_m,
        sel.max_travel_m,
        r.rotation_pairs,
        sel.min_rotation_deg,
        sel.max_rotation_deg
    );
    println!("error              count      mean    median      rmse       p90");
    row("translation (m)", &r.translation_m);
    row("rotation (deg)", &r.rotation_deg);
    Ok(())
}

fn row(name: &str, s: &ErrorStats) {
    println!(
        "{name:<16} {:>7} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
        s.count, s.mean, s.median, s.rmse, s.p90
    );
}

fn report_json(r: &RpeReport, matched: usize, estimate: usize, reference: usize) -> String {
    let stats = |s: &ErrorStats| json!({"count": s.count, "mean": s.mean, "median": s.median, "rmse": s.rmse, "p90": s.p90});
    json!({
        "matched": matched,
        "estimate_poses": estimate,
        "reference_poses": reference,
        "pairs": r.pairs,
        "translation_pairs": r.translation_pairs,
        "rotation_pairs": r.rotation_pairs,
        "translation_m": stats(&r.translation_m),
        "rotation_deg": stats(&r.rotation_deg),
    })
    .to_string()
}

/// A TUM file, or a CARMEN log: gzip, or a first message line that starts with a name.
fn read_reference(path: &Path) -> anyhow::Result<Vec<StampedPose>> {
    let mut head = [0u8; 4096];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .with_context(|| format!("{}", path.display()))?;
    let head = &head[..n];
    let first_field = String::from_utf8_lossy(head)
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .and_then(|l| l.split_whitespace().next().map(str::to_string));
    let carmen =
        head.starts_with(&[0x1f, 0x8b]) || first_field.is_some_and(|f| f.parse::<f64>().is_err());
    if carmen {
        let log = CarmenLog::open(path)?;
        Ok(log.reference().into_iter().map(|(t, pose)| StampedPose { t, pose }).collect())
    } else {
        Ok(read_tum(path)?)
    }
}
