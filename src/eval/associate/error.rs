//! Why two trajectories could not be associated: each variant names the files, and the lines
//! of the poses at fault.

use crate::eval::ScanIndex;
use std::path::PathBuf;

/// Why two trajectories could not be associated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssociationError {
    /// The scan index was asked for, but a file does not declare its scans.
    #[error("{}: declares no scan index (no `# dsloc-scans:` header), so it cannot be associated by scan", path.display())]
    NotDeclared { path: PathBuf },
    /// The two files declare scans of different logs.
    #[error(
        "{} declares the scans of {} ({} scans, id {:016x}), {} those of {} ({} scans, id \
         {:016x}): not the same log, so their scan indices are not the same scans",
        reference.display(), reference_scans.log, reference_scans.log_scans,
        reference_scans.log_id, estimate.display(), estimate_scans.log, estimate_scans.log_scans,
        estimate_scans.log_id
    )]
    DifferentLogs {
        /// The reference file.
        reference: PathBuf,
        /// What it declares.
        reference_scans: Box<ScanIndex>,
        /// The estimate file.
        estimate: PathBuf,
        /// What it declares.
        estimate_scans: Box<ScanIndex>,
    },
    /// A file holds more or fewer poses than its header declares: it was edited.
    #[error(
        "{}: declares {declared} poses of its log but holds {found} (edited?), so its poses \
         cannot be told by scan index",
        path.display()
    )]
    CountMismatch {
        path: PathBuf,
        /// Poses declared.
        declared: usize,
        /// Poses found.
        found: usize,
    },
    /// The poses of one scan in the two files carry different timestamps.
    #[error(
        "scan {scan}: {}:{estimate_line} is stamped {estimate_t:.6} s, {}:{reference_line} \
         {reference_t:.6} s: not the same scan",
        estimate.display(), reference.display()
    )]
    TimestampsDisagree {
        /// The scan (0-based, log order).
        scan: usize,
        /// The estimate file.
        estimate: PathBuf,
        /// Line of its pose.
        estimate_line: usize,
        /// Its timestamp, s.
        estimate_t: f64,
        /// The reference file.
        reference: PathBuf,
        /// Line of its pose.
        reference_line: usize,
        /// Its timestamp, s.
        reference_t: f64,
    },
    /// An estimate pose is as near in time to two reference poses: they share a timestamp.
    #[error(
        "{}:{estimate_line} (t = {t:.6} s) is as near to {}:{} as to line {}, which share a \
         timestamp: association by time is ambiguous (timestamps printed too coarsely?)",
        estimate.display(), reference.display(), reference_lines[0], reference_lines[1]
    )]
    AmbiguousReference {
        /// The estimate file.
        estimate: PathBuf,
        /// Line of the estimate pose.
        estimate_line: usize,
        /// Its timestamp, s.
        t: f64,
        /// The reference file.
        reference: PathBuf,
        /// Lines of two reference poses of the same timestamp.
        reference_lines: [usize; 2],
    },
    /// Two estimate poses share a timestamp and the same nearest reference pose.
    #[error(
        "{}:{} and line {} share the timestamp {t:.6} s and the nearest reference pose \
         ({}:{reference_line}): association by time is ambiguous (timestamps printed too \
         coarsely?)",
        estimate.display(), estimate_lines[0], estimate_lines[1], reference.display()
    )]
    AmbiguousEstimate {
        /// The estimate file.
        estimate: PathBuf,
        /// Lines of the two estimate poses.
        estimate_lines: [usize; 2],
        /// Their timestamp, s.
        t: f64,
        /// The reference file.
        reference: PathBuf,
        /// Line of the reference pose.
        reference_line: usize,
    },
    /// `Auto`: the scan indices are not those of one log, and the timestamps are ambiguous.
    #[error("not by scan index ({by_scan}), nor by timestamp ({by_time})")]
    Neither {
        /// Why not by scan index.
        by_scan: Box<AssociationError>,
        /// Why not by timestamp.
        by_time: Box<AssociationError>,
    },
}
