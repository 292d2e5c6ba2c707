//! The errors of the CARMEN reader, one type per operation (reading a log, taking its
//! odometry): every variant names the file, and a bad line its 1-based number, so the user can
//! open the log at the problem.

use std::path::PathBuf;

/// Why a CARMEN log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CarmenError {
    /// The file is missing or unreadable, or its gzip stream is corrupt (a stream cut short is
    /// not an error: see [`super::GzipCut`]).
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// What the operating system (or the gzip decoder) said.
        source: std::io::Error,
    },
    /// A message line that does not have the shape of its type, or is not UTF-8.
    #[error("{}:{line}: {message}", path.display())]
    Line {
        /// The log file.
        path: PathBuf,
        /// 1-based line number (of the decompressed text).
        line: usize,
        /// What is wrong, e.g. `FLASER: field 183 (x): expected a number, found "abc"`.
        message: String,
    },
    /// The log parses but holds no laser scan (FLASER or ROBOTLASER1).
    #[error("{}: no FLASER or ROBOTLASER1 line in the log", path.display())]
    NoScans {
        /// The log file.
        path: PathBuf,
    },
}

/// Why the odometry at the scans could not be taken as asked.
#[derive(Debug, thiserror::Error)]
pub enum OdometryError {
    /// The ODOM lines were asked for, but the log has fewer than two readings (re-anchoring
    /// lines not counted), so they give no motion.
    #[error(
        "{}: {readings} ODOM reading(s), at least 2 needed for odometry from the ODOM lines \
         (the scans' own odometry fields: --odometry scan)",
        path.display()
    )]
    TooFewOdomReadings {
        /// The log file.
        path: PathBuf,
        /// ODOM lines that are readings (not re-anchorings).
        readings: usize,
    },
}
