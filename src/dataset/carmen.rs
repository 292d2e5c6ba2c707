//! 2-D laser logs in the CARMEN text format (plain or gzip, told apart by the gzip magic
//! bytes), one message per line:
//!
//! ```text
//! FLASER n r1..rn x y theta odom_x odom_y odom_theta timestamp host logger_timestamp
//! ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode
//!     n r1..rn m e1..em laser_x laser_y laser_theta robot_x robot_y robot_theta
//!     tv rv forward_safety side_safety turn_axis timestamp host logger_timestamp
//! ODOM x y theta tv rv accel timestamp host logger_timestamp
//! ```
//!
//! Metres and radians, x forward, y left. Comments (`#`), `PARAM` (except
//! `robot_frontlaser_offset`, the FLASER laser's mounting), `SYNC`, `NEFF` and every other
//! message are skipped. A scan's `x y theta` (ROBOTLASER1: the laser pose) is the log's pose
//! of the laser (in a "corrected" log, the SLAM result); its odometry fields (ROBOTLASER1: the
//! robot pose) the robot's odometry, except in corrected logs such as Intel's, where they hold
//! the corrected pose too and only the ODOM lines keep the odometry ([`OdometrySource`]). In
//! dsloc's frame (docs/frames.md), Z = x and Y = y, in mm.
//!
//! FLASER beam angles: see [`LaserScan::beam_angle`]. Ranges at or beyond the maximum range
//! (ROBOTLASER1's own, 80 m for FLASER) or ≤ 0 are no hit and are dropped. A log may mix
//! FLASER and ROBOTLASER1 lines: each scan keeps its own beams, range limit and mounting.
//!
//! Lines end in LF or CRLF. The scans stay in log order, whatever their timestamps
//! ([`ScanTimes`]); a gzip stream cut short gives the lines before the cut ([`GzipCut`]).

mod error;
mod odometry;
mod parse;
mod read;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_real_logs;
mod times;

pub use error::{CarmenError, OdometryError};
pub use odometry::{OdometrySource, ScanOdometry};
pub use read::GzipCut;
pub use times::ScanTimes;

use crate::laser::{Profile, ProfilePoint};
use dsloc_hal::Pose2;
use std::path::{Path, PathBuf};

/// Which message a scan came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScanKind {
    /// The old front laser message, 180° in front.
    Flaser,
    /// The robot laser message, with its own angles and range limit.
    RobotLaser1,
}

/// One laser scan of the log.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan {
    /// 1-based line of the message.
    pub line: usize,
    /// FLASER or ROBOTLASER1.
    pub kind: ScanKind,
    /// The message's (IPC) timestamp, s.
    pub timestamp: f64,
    /// Bearing of the first beam, radians (0 ahead, positive to the left).
    pub start_angle_rad: f64,
    /// Angle between consecutive beams, radians.
    pub angular_resolution_rad: f64,
    /// Ranges at or beyond this are no hit, m.
    pub max_range_m: f64,
    /// The ranges, right to left, m, as in the log.
    pub ranges_m: Vec<f64>,
    /// The log's pose of the laser in the world, mm and radians.
    pub laser_pose: Pose2,
    /// The robot's odometry pose from the message's own fields, mm and radians.
    pub odom_pose: Pose2,
    /// The laser in the robot frame (`odom_pose.compose(&mount)` is the laser's odometry).
    pub mount: Pose2,
    /// How many ODOM lines come before this scan in the log.
    pub odom_readings_before: usize,
}

impl LaserScan {
    /// Bearing of beam `i`, radians: `start_angle + i · resolution`. For FLASER the start is
    /// −90° and the resolution 180°/(n − 1) for an odd count n (181, 361: both ends in), else
    /// 180°/n (180 → 1°, from −90° to +89°).
    pub fn beam_angle(&self, i: usize) -> f64 {
        self.start_angle_rad + i as f64 * self.angular_resolution_rad
    }

    /// The hits as a dsloc profile in the laser frame (mm, Z forward, Y left), right to left.
    /// Ranges ≤ 0 or ≥ `max_range_m` are dropped. No segments or corners: scan matching does
    /// not need them. `column` is the beam index, `quality` 1.
    pub fn profile(&self, max_range_m: f64) -> Profile {
        let points = self
            .ranges_m
            .iter()
            .enumerate()
            .filter(|(_, &r)| r > 0.0 && r < max_range_m)
            .map(|(i, &r)| {
                let (s, c) = self.beam_angle(i).sin_cos();
                ProfilePoint {
                    z_mm: r * c * 1000.0,
                    y_mm: r * s * 1000.0,
                    column: u32::try_from(i).unwrap_or(u32::MAX),
                    row: 0.0,
                    quality: 1.0,
                }
            })
            .collect();
        Profile { points, segments: Vec::new(), corners: Vec::new() }
    }
}

/// Whether two poses are the same to 1 µm and 1 µrad.
fn same(a: Pose2, b: Pose2) -> bool {
    let d = a.between(&b);
    d.z_mm.hypot(d.y_mm) < 1e-3 && d.theta_rad.abs() < 1e-6
}

/// One ODOM line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomReading {
    /// 1-based line of the message.
    pub line: usize,
    /// The message's timestamp, s.
    pub timestamp: f64,
    /// The odometry pose, mm and radians.
    pub pose: Pose2,
    /// Not a reading but a re-anchoring: tools that write "corrected" logs (the Intel log) put
    /// one after every scan, at the scan's corrected pose, and continue the odometry from
    /// there. No motion leads into it. Told by its pose, equal to that of the scan just before
    /// it (the first ODOM line after a scan), or by a timestamp of 0 (not on the first line);
    /// the Intel log stamps most of them 0 but some with garbage (1e-42).
    pub reanchor: bool,
}

/// A CARMEN log: its scans and its odometry, in log order.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenLog {
    /// The file read.
    pub path: PathBuf,
    /// FLASER and ROBOTLASER1 messages.
    pub scans: Vec<LaserScan>,
    /// ODOM messages.
    pub odometry: Vec<OdomReading>,
    /// Message lines of other types that were skipped (comments and blank lines not counted).
    pub skipped: usize,
    /// The gzip stream ended before its end: the lines before the cut are the log.
    pub cut: Option<GzipCut>,
}

impl CarmenLog {
    /// Read a plain or gzip-compressed log; a gzip stream cut short gives the complete lines
    /// before the cut, and [`CarmenLog::cut`] says how much that was.
    pub fn open(path: &Path) -> Result<CarmenLog, CarmenError> {
        let (text, cut) = read::read_text(path)?;
        let mut log = CarmenLog::parse(&text, path)?;
        log.cut = cut;
        Ok(log)
    }

    /// Parse the text of a log; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<CarmenLog, CarmenError> {
        let mut log = CarmenLog {
            path: path.to_path_buf(),
            scans: Vec::new(),
            odometry: Vec::new(),
            skipped: 0,
            cut: None,
        };
        let mut mount = Pose2::default();
        // The pose of the last scan, until the first ODOM line after it.
        let mut scan_pose: Option<Pose2> = None;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let bad =
                |message: String| CarmenError::Line { path: path.to_path_buf(), line, message };
            let trimmed = raw.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let (name, rest) = trimmed.split_once(char::is_whitespace).unwrap_or((trimmed, ""));
            match name {
                "FLASER" => {
                    let mut scan = parse::flaser(rest, line, mount).map_err(bad)?;
                    scan.odom_readings_before = log.odometry.len();
                    // A re-anchoring ODOM line holds the robot's pose, not the laser's.
                    scan_pose = Some(scan.odom_pose);
                    log.scans.push(scan);
                }
                "ROBOTLASER1" => {
                    let mut scan = parse::robotlaser1(rest, line).map_err(bad)?;
                    scan.odom_readings_before = log.odometry.len();
                    scan_pose = Some(scan.odom_pose);
                    log.scans.push(scan);
                }
                "ODOM" => {
                    let first = log.odometry.is_empty();
                    let mut reading = parse::odom(rest, line, first).map_err(bad)?;
                    reading.reanchor |= scan_pose.take().is_some_and(|p| same(p, reading.pose));
                    log.odometry.push(reading);
                }
                "PARAM" => match parse::frontlaser_offset(rest).map_err(bad)? {
                    Some(x) => mount = Pose2::new(x * 1000.0, 0.0, 0.0),
                    None => log.skipped += 1,
                },
                _ => log.skipped += 1,
            }
        }
        if log.scans.is_empty() {
            return Err(CarmenError::NoScans { path: path.to_path_buf() });
        }
        Ok(log)
    }

    /// How many scans carry odometry fields equal to their pose (to 1 µm and 1 µrad): in a
    /// corrected log both hold the corrected pose and only the ODOM lines keep the odometry.
    pub fn scans_with_pose_as_odometry(&self) -> usize {
        self.scans.iter().filter(|s| same(s.odom_pose.compose(&s.mount), s.laser_pose)).count()
    }
}
