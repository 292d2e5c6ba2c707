//! `dsloc eval-rpe --reference REF --estimate EST`: the relative pose error of a trajectory
//! over pairs one step-wise move apart (selection in [`crate::eval`]). REF is a TUM file or a
//! CARMEN log (its scans' poses). Poses are associated by scan index when both files declare
//! the scans of one log (a CARMEN log does, and `dsloc scanmatch` writes it into its TUM
//! files), else by nearest timestamp; when neither can tell the poses apart, it fails and says
//! why, rather than pair the wrong poses.

use super::scanmatch::notes;
use crate::dataset::CarmenLog;
use crate::eval::{associate, read_trajectory, relative_pose_error, ErrorStats, PairSelection};
use crate::eval::{
    AssociateBy, AssociatedBy, Association, AssociationError, RpeReport, Trajectory,
};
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
    /// Largest timestamp difference of poses associated by time, s.
    #[arg(long, default_value_t = 0.01)]
    max_time_diff_s: f64,
    /// How poses are associated: by scan index when both files declare it, else by time
    /// (auto); by scan index only (scan); by timestamp only (time).
    #[arg(long, value_enum, default_value = "auto")]
    associate: AssociateArg,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum AssociateArg {
    /// By scan index when both files declare it, else by timestamp.
    Auto,
    /// By scan index (both files must declare their scans).
    Scan,
    /// By nearest timestamp, within --max-time-diff-s.
    Time,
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
    let estimate = read_trajectory(&args.estimate)?;
    let by = match args.associate {
        AssociateArg::Auto => AssociateBy::Auto,
        AssociateArg::Scan => AssociateBy::ScanIndex,
        AssociateArg::Time => AssociateBy::Timestamp,
    };
    let a = associate(&reference, &estimate, by, args.max_time_diff_s)
        .map_err(|e| explain(e, &reference, &estimate, by))?;
    let r = relative_pose_error(&a.reference, &a.estimate, &sel);
    anyhow::ensure!(
        r.pairs > 0,
        "{}: no pair of poses within the travel limits: {} of {} poses matched to {} {}",
        args.estimate.display(),
        a.reference.len(),
        estimate.poses.len(),
        args.reference.display(),
        how(&a, &reference, args.max_time_diff_s)
    );
    let (matched, of_estimate, of_reference) =
        (a.reference.len(), estimate.poses.len(), reference.poses.len());
    if args.json {
        println!("{}", report_json(&r, &a, of_estimate, of_reference));
        return Ok(());
    }
    println!(
        "{}: {matched} of {of_estimate} estimate poses matched to the {of_reference} reference \
         poses {}",
        args.estimate.display(),
        how(&a, &reference, args.max_time_diff_s)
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

/// How the poses were associated, for the report.
fn how(a: &Association, reference: &Trajectory, tolerance_s: f64) -> String {
    match (a.by, &reference.scans) {
        (AssociatedBy::ScanIndex, Some(scans)) => format!(
            "by scan index (both declare the scans of {}, {} scans)",
            scans.log, scans.log_scans
        ),
        (AssociatedBy::ScanIndex, None) => "by scan index".into(),
        (AssociatedBy::Timestamp, _) => match &a.not_by_scan {
            Some(why) => format!("by timestamp, within {tolerance_s} s (not by scan index: {why})"),
            None => format!("by timestamp, within {tolerance_s} s"),
        },
    }
}

/// The association's error, with what the user can do about it.
fn explain(
    e: AssociationError,
    reference: &Trajectory,
    estimate: &Trajectory,
    by: AssociateBy,
) -> anyhow::Error {
    let ambiguous = matches!(
        e,
        AssociationError::AmbiguousReference { .. } | AssociationError::AmbiguousEstimate { .. }
    );
    let undeclared: Vec<String> = [reference, estimate]
        .iter()
        .filter(|t| t.scans.is_none())
        .map(|t| t.path.display().to_string())
        .collect();
    let hint = match (ambiguous, by) {
        (true, AssociateBy::Auto) => format!(
            "; nor can they be associated by scan index: {} {} no scans (no `# dsloc-scans:` \
             header; dsloc scanmatch writes one, a CARMEN log declares its own)",
            undeclared.join(" and "),
            if undeclared.len() == 1 { "declares" } else { "declare" }
        ),
        (true, _) => "; try --associate scan (both files must declare their scans)".into(),
        (false, AssociateBy::ScanIndex)
            if matches!(
                e,
                AssociationError::DifferentLogs { .. } | AssociationError::CountMismatch { .. }
            ) =>
        {
            "; if their timestamps tell the poses apart, --associate time".into()
        }
        _ => String::new(),
    };
    anyhow::anyhow!("{e}{hint}")
}

fn report_json(r: &RpeReport, a: &Association, estimate: usize, reference: usize) -> String {
    let stats = |s: &ErrorStats| json!({"count": s.count, "mean": s.mean, "median": s.median, "rmse": s.rmse, "p90": s.p90});
    let by = match a.by {
        AssociatedBy::ScanIndex => "scan_index",
        AssociatedBy::Timestamp => "timestamp",
    };
    json!({
        "matched": a.reference.len(),
        "associated_by": by,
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
fn read_reference(path: &Path) -> anyhow::Result<Trajectory> {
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
        notes::warn_if_cut(&log);
        Ok(notes::reference_trajectory(&log))
    } else {
        Ok(read_trajectory(path)?)
    }
}
