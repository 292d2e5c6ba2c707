//! `dsloc scanmatch --carmen LOG --out traj.tum`: scan-to-scan odometry on a CARMEN laser log
//! with TrICP (or plain ICP), each pair started from the odometry's motion between the scans.
//! The estimates are composed from the first scan's pose in the log and written as TUM; a pair
//! that fails (an ICP error or no convergence) takes the odometry's motion instead and is
//! counted.
//!
//! `--pairs-out FILE` writes one JSON object a line per matched pair, so that other ICP
//! libraries can be run on the same pairs from the same guesses (format: src/cli/pairs.rs).
//!
//! The TUM files declare the scan of each pose (`# dsloc-scans:`, [`crate::eval::ScanIndex`]):
//! `eval-rpe` associates by it, which works where the log's timestamps cannot tell the scans
//! apart. Such timestamps (repeated, or going back) are warned about once; the scans stay in log
//! order.

pub(super) mod notes;

use super::pairs::{match_pair, PairRecord, PairSource, PairsWriter};
use crate::config::Config;
use crate::dataset::{CarmenLog, OdometrySource};
use crate::eval::{write_trajectory, StampedPose};
use crate::laser::tricp::TricpParams;
use anyhow::Context;
use dsloc_hal::Pose2;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum IcpKind {
    /// Trimmed ICP (the overlap ξ chosen per pair).
    Trimmed,
    /// Plain ICP: every pair within the gate.
    Plain,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum OdometryArg {
    /// The ODOM lines when the log has them, else the scans' own fields.
    Auto,
    /// The scans' odometry fields (FLASER odom_x.., ROBOTLASER1 robot pose).
    Scan,
    /// The ODOM lines, chained (re-anchoring lines of corrected logs stepped over).
    Odom,
}

#[derive(Debug, clap::Args)]
pub(super) struct ScanmatchArgs {
    /// The CARMEN log (plain or gzip).
    #[arg(long)]
    carmen: PathBuf,
    /// Where to write the estimated trajectory (TUM).
    #[arg(long)]
    out: PathBuf,
    /// Take `[laser.tricp]` from this configuration file (default: the built-in defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Trimmed ICP or plain ICP (overrides `laser.tricp.trimmed`).
    #[arg(long, value_enum, default_value = "trimmed")]
    icp: IcpKind,
    /// Use every N-th scan only.
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Where the initial guesses come from.
    #[arg(long, value_enum, default_value = "auto")]
    odometry: OdometryArg,
    /// Drop ranges at or beyond this, m (default: the log's, 80 m for FLASER).
    #[arg(long)]
    max_range_m: Option<f64>,
    /// Also write the log's poses of the scans used (TUM): the reference of a corrected log.
    #[arg(long)]
    reference_out: Option<PathBuf>,
    /// Also write the odometry at the scans used (TUM), started at the first scan's pose.
    #[arg(long)]
    odometry_out: Option<PathBuf>,
    /// Also write every matched pair as a JSON line: both scans' points (m), the guess, the
    /// estimate, the time in µs (format: the docs of src/cli/pairs.rs).
    #[arg(long)]
    pairs_out: Option<PathBuf>,
}

/// How the pairs went.
#[derive(Debug, Default)]
struct Tally {
    ok: usize,
    errors: std::collections::BTreeMap<String, usize>,
    not_converged: usize,
    degenerate: usize,
    times_us: Vec<f64>,
}

impl Tally {
    fn failed(&self) -> usize {
        self.errors.values().sum::<usize>() + self.not_converged
    }
}

pub(super) fn run(args: &ScanmatchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.every >= 1, "--every must be at least 1");
    let mut params = match &args.config {
        Some(path) => Config::load(path)?.laser.tricp,
        None => TricpParams::default(),
    };
    params.trimmed = args.icp == IcpKind::Trimmed;
    // Before the log is read and matched: an output that cannot be written costs nothing.
    crate::output::prepare_files(output_paths(args).map(|(path, _)| path))?;
    let log = CarmenLog::open(&args.carmen)?;
    notes::warn_if_cut(&log);
    let source = match args.odometry {
        OdometryArg::Auto => OdometrySource::Auto,
        OdometryArg::Scan => OdometrySource::Scan,
        OdometryArg::Odom => OdometrySource::Odom,
    };
    let odo = log.scan_odometry(source)?;
    notes::warn_if_unordered(&log, &log.scan_times(), &odo);
    let used: Vec<usize> = (0..log.scans.len()).step_by(args.every).collect();
    let profile = |k: usize| {
        let s = &log.scans[k];
        s.profile(args.max_range_m.unwrap_or(s.max_range_m))
    };
    let mut pairs_out = args.pairs_out.as_deref().map(PairsWriter::create).transpose()?;
    let first = used.first().copied().unwrap_or(0);
    let start = log.scans.get(first).map(|s| s.laser_pose).unwrap_or_default();
    let stamp = |k: usize, pose: Pose2| StampedPose { t: log.scans[k].timestamp, pose };
    let mut trajectory = vec![stamp(first, start)];
    let bar = ProgressBar::new(used.len().saturating_sub(1) as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} pairs {elapsed} (ETA {eta})")
            .context("progress bar template")?,
    );
    let mut tally = Tally::default();
    let mut pose = start;
    let mut model_profile = profile(first);
    for (n, w) in used.windows(2).enumerate() {
        let (i, j) = (w[0], w[1]);
        let data = profile(j);
        let guess = odo.poses[i].between(&odo.poses[j]);
        let matched = match_pair(&model_profile, &data, guess, &params);
        tally.times_us.push(matched.time_us);
        let step = match (&matched.result, &matched.failure) {
            (Ok(e), None) => {
                tally.ok += 1;
                tally.degenerate += usize::from(e.degeneracy.is_degenerate());
                e.motion
            }
            (Ok(_), Some(_)) => {
                tally.not_converged += 1;
                guess
            }
            (Err(_), why) => {
                *tally.errors.entry(why.clone().unwrap_or_default()).or_default() += 1;
                guess
            }
        };
        pose = pose.compose(&step);
        trajectory.push(stamp(j, pose));
        if let Some(out) = pairs_out.as_mut() {
            let (a, b) = (&log.scans[i], &log.scans[j]);
            let source = PairSource {
                pair: n,
                model_scan: i,
                data_scan: j,
                lines: Some((a.line, b.line)),
                times_s: (a.timestamp, b.timestamp),
            };
            let reference = a.laser_pose.between(&b.laser_pose);
            let record = PairRecord {
                source,
                model: &model_profile,
                data: &data,
                guess,
                reference,
                truth: None,
            };
            out.write(&record, &matched)?;
        }
        model_profile = data;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(out) = pairs_out {
        out.finish()?;
    }
    let index = notes::scan_index(&log, first, args.every, used.len());
    write_trajectory(&args.out, &trajectory, Some(&index))?;
    if let Some(path) = &args.reference_out {
        let poses: Vec<_> = used.iter().map(|&k| stamp(k, log.scans[k].laser_pose)).collect();
        write_trajectory(path, &poses, Some(&index))?;
    }
    if let Some(path) = &args.odometry_out {
        let base = odo.poses.get(first).copied().unwrap_or_default();
        let poses: Vec<_> =
            used.iter().map(|&k| stamp(k, start.compose(&base.between(&odo.poses[k])))).collect();
        write_trajectory(path, &poses, Some(&index))?;
    }
    print_summary(args, &log, &odo, used.len(), &tally);
    let pairs = used.len().saturating_sub(1);
    for (path, what) in output_paths(args) {
        let count = if what == "pair" { pairs } else { used.len() };
        super::wrote::file(path, &super::wrote::count(count, what));
    }
    Ok(())
}

/// The files the command writes, each with what a line of it is.
fn output_paths(args: &ScanmatchArgs) -> impl Iterator<Item = (&std::path::Path, &'static str)> {
    [
        (Some(&args.out), "pose"),
        (args.reference_out.as_ref(), "pose"),
        (args.odometry_out.as_ref(), "pose"),
        (args.pairs_out.as_ref(), "pair"),
    ]
    .into_iter()
    .filter_map(|(path, what)| Some((path?.as_path(), what)))
}

fn print_summary(
    args: &ScanmatchArgs,
    log: &CarmenLog,
    odo: &crate::dataset::carmen::ScanOdometry,
    used: usize,
    tally: &Tally,
) {
    let same = log.scans_with_pose_as_odometry();
    let source = match odo.source {
        OdometrySource::Odom => format!(
            "ODOM lines ({} readings, {} re-anchoring lines stepped over)",
            log.odometry.len() - odo.reanchors,
            odo.reanchors
        ),
        _ if odo.readings == 0 => "the scans' odometry fields (the log has no ODOM lines)".into(),
        _ if args.odometry == OdometryArg::Auto => format!(
            "the scans' odometry fields (the log has {} ODOM reading, too few)",
            odo.readings
        ),
        _ => "the scans' odometry fields".to_string(),
    };
    println!(
        "{}: {} scans ({}), {used} used (every {}); initial guesses from {source}{}",
        log.path.display(),
        log.scans.len(),
        notes::kinds(log),
        args.every,
        if same > 0 {
            format!("; {same} scans carry their pose as odometry (a corrected log)")
        } else {
            String::new()
        }
    );
    let median = crate::stats::median(&tally.times_us);
    let errors: Vec<String> = tally.errors.iter().map(|(e, n)| format!("{n} × {e}")).collect();
    println!(
        "{} ICP: {} pairs, {} matched, {} failed and took the odometry's motion \
         ({} not converged{}{}); {} degenerate; median {median:.0} µs a pair",
        match args.icp {
            IcpKind::Trimmed => "trimmed",
            IcpKind::Plain => "plain",
        },
        used.saturating_sub(1),
        tally.ok,
        tally.failed(),
        tally.not_converged,
        if errors.is_empty() { "" } else { ", " },
        errors.join(", "),
        tally.degenerate,
    );
}
