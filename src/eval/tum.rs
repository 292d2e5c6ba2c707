//! The TUM RGB-D trajectory format: one pose a line, `t x y z qx qy qz qw` (seconds, metres,
//! unit quaternion), `#` comments. dsloc's trajectories are planar: written with z = 0 and a
//! yaw-only quaternion; read as x, y and the yaw of the quaternion (z and tilt are ignored).
//! Lines end in LF or CRLF. A `# dsloc-scans:` comment declares which scans of a laser log the
//! poses are ([`ScanIndex`]).

use super::scans::{ScanIndex, HEADER};
use dsloc_hal::text::TextError;
use dsloc_hal::Pose2;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A pose with its timestamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// Seconds.
    pub t: f64,
    /// mm and radians (TUM x = Z, y = Y).
    pub pose: Pose2,
}

/// A trajectory read from a file, with where each pose came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// The file read.
    pub path: PathBuf,
    /// The poses, in file order.
    pub poses: Vec<StampedPose>,
    /// 1-based line of each pose in the file.
    pub lines: Vec<usize>,
    /// Which scans of a log the poses are, when the file declares it.
    pub scans: Option<ScanIndex>,
}

/// Why a TUM file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum TumError {
    /// The file cannot be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line is not 8 finite numbers with a non-zero quaternion, is not UTF-8, or is a
    /// malformed or repeated `# dsloc-scans:` header.
    #[error("{}:{line}: {message}", path.display())]
    Line {
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Parse the text of a TUM file; `path` names it in errors.
pub fn parse_tum(text: &str, path: &Path) -> Result<Vec<StampedPose>, TumError> {
    Ok(parse_trajectory(text, path)?.poses)
}

/// Parse the text of a TUM file with its lines and its `# dsloc-scans:` header.
pub fn parse_trajectory(text: &str, path: &Path) -> Result<Trajectory, TumError> {
    let mut out = Trajectory { path: path.into(), ..Trajectory::default() };
    for (i, raw) in text.lines().enumerate() {
        let t = raw.trim();
        let bad = |message: String| TumError::Line { path: path.into(), line: i + 1, message };
        if let Some(rest) = t.strip_prefix(HEADER) {
            let index = ScanIndex::parse(rest).map_err(|e| bad(format!("{HEADER} {e}")))?;
            if out.scans.replace(index).is_some() {
                return Err(bad(format!("a second {HEADER} header")));
            }
            continue;
        }
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t.split_whitespace().collect();
        if fields.len() != 8 {
            return Err(bad(format!(
                "expected 8 fields (t x y z qx qy qz qw), found {}",
                fields.len()
            )));
        }
        let mut v = [0.0; 8];
        for (k, (slot, f)) in v.iter_mut().zip(&fields).enumerate() {
            *slot = match f.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => return Err(bad(format!("field {}: expected a number, found {f:?}", k + 1))),
            };
        }
        let [t, x, y, _z, qx, qy, qz, qw] = v;
        let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
        if norm < 1e-6 {
            return Err(bad("zero quaternion".into()));
        }
        let [qx, qy, qz, qw] = [qx / norm, qy / norm, qz / norm, qw / norm];
        let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
        let pose = Pose2::new(x * 1000.0, y * 1000.0, yaw);
        if !(pose.z_mm.is_finite() && pose.y_mm.is_finite()) {
            return Err(bad(format!("x {x:e} m or y {y:e} m is out of range")));
        }
        out.poses.push(StampedPose { t, pose });
        out.lines.push(i + 1);
    }
    Ok(out)
}

/// Read a TUM file.
pub fn read_tum(path: &Path) -> Result<Vec<StampedPose>, TumError> {
    Ok(read_trajectory(path)?.poses)
}

/// Read a TUM file with its lines and its `# dsloc-scans:` header.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, TumError> {
    let text = dsloc_hal::text::read_utf8(path).map_err(|e| match e {
        TextError::Io(source) => TumError::Io { path: path.into(), source },
        TextError::NotUtf8 { line, .. } => {
            TumError::Line { path: path.into(), line, message: e.to_string() }
        }
    })?;
    parse_trajectory(&text, path)
}

/// The poses as TUM text, with a header comment.
pub fn format_tum(poses: &[StampedPose]) -> String {
    format_trajectory(poses, None)
}

/// The poses as TUM text, with a header comment and, given `scans`, the `# dsloc-scans:` line
/// and what it means.
pub fn format_trajectory(poses: &[StampedPose], scans: Option<&ScanIndex>) -> String {
    let mut s = String::new();
    if let Some(index) = scans {
        let _ = writeln!(s, "{}", index.header());
        s.push_str(
            "# pose k is scan first + k * every of the log (0-based, log order): \
             dsloc eval-rpe associates by it\n",
        );
    }
    s.push_str("# timestamp x y z qx qy qz qw\n");
    for p in poses {
        let (qz, qw) = (0.5 * p.pose.theta_rad).sin_cos();
        let (x, y) = (p.pose.z_mm / 1000.0, p.pose.y_mm / 1000.0);
        let _ = writeln!(s, "{:.6} {x:.6} {y:.6} 0 0 0 {qz:.9} {qw:.9}", p.t);
    }
    s
}

/// Write the poses to a TUM file.
pub fn write_tum(path: &Path, poses: &[StampedPose]) -> Result<(), TumError> {
    write_trajectory(path, poses, None)
}

/// Write the poses to a TUM file, declaring the scans they are when given.
pub fn write_trajectory(
    path: &Path,
    poses: &[StampedPose],
    scans: Option<&ScanIndex>,
) -> Result<(), TumError> {
    std::fs::write(path, format_trajectory(poses, scans))
        .map_err(|source| TumError::Io { path: path.into(), source })
}
