//! The laser's odometry at each scan, from the scans' own fields or from the ODOM lines.
//!
//! The ODOM lines are chained: each reading adds the motion since the line before it, so a
//! re-anchoring line (see [`OdomReading::reanchor`]) moves nothing and the raw odometry of a
//! corrected log is recovered. A scan takes the chain at the last reading logged before it,
//! interpolated towards the next reading when the scan's timestamp lies between the two. When
//! scans share timestamps (printed too coarsely: see [`super::ScanTimes`]) the timestamps
//! cannot place a scan between readings, and every scan takes the last reading before it.

use super::{CarmenLog, OdomReading, OdometryError};
use dsloc_hal::geometry::wrap_angle;
use dsloc_hal::Pose2;

/// Where a scan's odometry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OdometrySource {
    /// The ODOM lines when the log has at least two readings, else the scans' fields.
    #[default]
    Auto,
    /// The scans' own odometry fields (FLASER odom_x.., ROBOTLASER1 robot pose).
    Scan,
    /// The chained ODOM lines.
    Odom,
}

/// The laser's odometry pose at every scan (the robot's odometry composed with the mount).
#[derive(Debug, Clone, PartialEq)]
pub struct ScanOdometry {
    /// One pose per scan, mm and radians, in the odometry's own frame.
    pub poses: Vec<Pose2>,
    /// The source used: `Scan` or `Odom`, never `Auto`.
    pub source: OdometrySource,
    /// Re-anchoring ODOM lines that the chain stepped over.
    pub reanchors: usize,
    /// ODOM lines that are readings (not re-anchorings), used or not.
    pub readings: usize,
    /// Whether a scan between two readings was placed by its timestamp (`false` when scans
    /// share timestamps, or the odometry is the scans' own).
    pub by_time: bool,
}

impl CarmenLog {
    /// The laser's odometry at each scan, from `source`. `Odom` with fewer than two readings is
    /// an error; `Auto` then takes the scans' fields.
    pub fn scan_odometry(&self, source: OdometrySource) -> Result<ScanOdometry, OdometryError> {
        let readings = self.odometry.iter().filter(|r| !r.reanchor).count();
        let use_odom = match source {
            OdometrySource::Auto => readings >= 2,
            OdometrySource::Odom if readings < 2 => {
                let path = self.path.clone();
                return Err(OdometryError::TooFewOdomReadings { path, readings });
            }
            OdometrySource::Odom => true,
            OdometrySource::Scan => false,
        };
        let reanchors = self.odometry.len() - readings;
        if !use_odom {
            let poses = self.scans.iter().map(|s| s.odom_pose.compose(&s.mount)).collect();
            let source = OdometrySource::Scan;
            return Ok(ScanOdometry { poses, source, reanchors: 0, readings, by_time: false });
        }
        let by_time = self.scan_times().all_distinct(self.scans.len());
        let chain = chain(&self.odometry);
        let poses = self
            .scans
            .iter()
            .map(|s| {
                let t = by_time.then_some(s.timestamp);
                at_scan(&self.odometry, &chain, s.odom_readings_before, t)
            })
            .zip(&self.scans)
            .map(|(p, s)| p.unwrap_or(s.odom_pose).compose(&s.mount))
            .collect();
        Ok(ScanOdometry { poses, source: OdometrySource::Odom, reanchors, readings, by_time })
    }
}

/// The chained pose at every ODOM line: the first line's pose, then each line's motion since
/// the line before it (none into a re-anchoring line).
fn chain(readings: &[OdomReading]) -> Vec<Pose2> {
    let mut out: Vec<Pose2> = Vec::with_capacity(readings.len());
    for (k, r) in readings.iter().enumerate() {
        let pose = match (k.checked_sub(1).and_then(|j| readings.get(j)), out.last()) {
            (Some(prev), Some(last)) if !r.reanchor => last.compose(&prev.pose.between(&r.pose)),
            (_, Some(last)) => *last,
            _ => r.pose,
        };
        out.push(pose);
    }
    out
}

/// The chain at a scan preceded by `before` ODOM lines and stamped `t` (`None`: not placed by
/// time); `None` without readings.
fn at_scan(
    readings: &[OdomReading],
    chain: &[Pose2],
    before: usize,
    t: Option<f64>,
) -> Option<Pose2> {
    let real = |k: &usize| readings.get(*k).is_some_and(|r| !r.reanchor);
    let prev = (0..before.min(readings.len())).rev().find(real);
    let next = (before..readings.len()).find(real);
    let pose = |k: usize| chain.get(k).copied();
    match (prev, next) {
        (Some(a), Some(b)) => {
            let (ta, tb) = (readings[a].timestamp, readings[b].timestamp);
            match t {
                Some(t) if tb > ta && (ta..=tb).contains(&t) => {
                    Some(interpolate(pose(a)?, pose(b)?, (t - ta) / (tb - ta)))
                }
                _ => pose(a),
            }
        }
        (Some(k), None) | (None, Some(k)) => pose(k),
        (None, None) => None,
    }
}

/// The pose a fraction `f` of the way from `a` to `b` (linear in the motion's parameters).
pub(super) fn interpolate(a: Pose2, b: Pose2, f: f64) -> Pose2 {
    let d = a.between(&b);
    a.compose(&Pose2::new(f * d.z_mm, f * d.y_mm, f * wrap_angle(d.theta_rad)))
}
