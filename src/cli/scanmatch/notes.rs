//! What `scanmatch` and `eval-rpe` tell the user about a CARMEN log beyond its figures: a gzip
//! stream cut short, timestamps that cannot order the scans; and the log as a trajectory that
//! declares its scans.

use crate::dataset::carmen::{ScanKind, ScanOdometry, ScanTimes};
use crate::dataset::{CarmenLog, OdometrySource};
use crate::eval::{ScanIndex, StampedPose, Trajectory};

/// Warn, on stderr, when the log's gzip stream was cut short.
pub(in crate::cli) fn warn_if_cut(log: &CarmenLog) {
    let Some(cut) = log.cut else { return };
    let dropped = if cut.dropped_bytes > 0 {
        format!("; dropped the {} bytes of the partial line after them", cut.dropped_bytes)
    } else {
        String::new()
    };
    eprintln!(
        "dsloc: warning: {}: the gzip stream is cut short ({} compressed bytes): using the {} \
         bytes decompressed before the cut ({} complete lines, {} scans){dropped}",
        log.path.display(),
        cut.compressed_bytes,
        cut.used_bytes,
        cut.lines,
        log.scans.len()
    );
}

/// Warn, once, on stderr, when the scans' timestamps are not strictly increasing, and say what
/// dsloc does instead.
pub(in crate::cli) fn warn_if_unordered(log: &CarmenLog, times: &ScanTimes, odo: &ScanOdometry) {
    if times.strictly_increasing() {
        return;
    }
    let odometry = if odo.source == OdometrySource::Odom && !odo.by_time {
        ", each scan takes the odometry of the last ODOM line before it (not interpolated in time)"
    } else {
        ""
    };
    eprintln!(
        "dsloc: warning: {}: the scans' timestamps are not strictly increasing ({} of {} scans \
         stamped the same as the scan before, {} earlier; the first at line {}; {} distinct \
         timestamps): the scans stay in log order{odometry}, and the TUM files declare each \
         pose's scan (`# dsloc-scans:`), by which dsloc eval-rpe associates them",
        log.path.display(),
        times.repeated,
        log.scans.len(),
        times.backwards,
        times.first_line.unwrap_or(0),
        times.distinct
    );
}

/// "910 FLASER" or "455 FLASER, 455 ROBOTLASER1".
pub(in crate::cli) fn kinds(log: &CarmenLog) -> String {
    let kinds = [(ScanKind::Flaser, "FLASER"), (ScanKind::RobotLaser1, "ROBOTLASER1")];
    let parts: Vec<String> = kinds
        .iter()
        .map(|&(kind, name)| (log.scans_of(kind), name))
        .filter(|&(n, _)| n > 0)
        .map(|(n, name)| format!("{n} {name}"))
        .collect();
    parts.join(", ")
}

/// The declaration of `count` poses of the log's scans, from scan `first`, one every `every`.
pub(in crate::cli) fn scan_index(
    log: &CarmenLog,
    first: usize,
    every: usize,
    count: usize,
) -> ScanIndex {
    let name = log.path.file_name().unwrap_or(log.path.as_os_str());
    ScanIndex {
        first,
        every,
        count,
        log_scans: log.scans.len(),
        log_id: log.fingerprint(),
        log: name.to_string_lossy().into_owned(),
    }
}

/// The log's scan poses as a trajectory that declares its scans: the reference of a corrected
/// log.
pub(in crate::cli) fn reference_trajectory(log: &CarmenLog) -> Trajectory {
    Trajectory {
        path: log.path.clone(),
        poses: log
            .scans
            .iter()
            .map(|s| StampedPose { t: s.timestamp, pose: s.laser_pose })
            .collect(),
        lines: log.scans.iter().map(|s| s.line).collect(),
        scans: Some(scan_index(log, 0, 1, log.scans.len())),
    }
}
