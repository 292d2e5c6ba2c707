//! The one error type of the CARMEN reader: every variant names the file, and a bad line its
//! 1-based number, so the user can open the log at the problem.

use std::path::PathBuf;

/// Why a CARMEN log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CarmenError {
    /// The file is missing, unreadable, or its gzip stream is corrupt.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// What the operating system (or the gzip decoder) said.
        source: std::io::Error,
    },
    /// A message line that does not have the shape of its type.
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
