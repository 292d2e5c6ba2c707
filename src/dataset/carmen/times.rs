//! How the scans' timestamps run, and a fingerprint of the log's scans.
//!
//! Some public logs print their timestamps with `%g` (six significant digits): at epoch seconds
//! (≈ 1.13e9) that is a step of 10⁴ s, and hundreds of consecutive scans share one timestamp.
//! Others have scans stamped earlier than the scan before them (a clock set back, logs joined).
//! dsloc keeps the scans in log order either way (the order the logger wrote them, which is
//! also how the ODOM lines are tied to them) and says so. When scans share timestamps the
//! odometry is not interpolated in time; trajectories are associated by scan index
//! ([`crate::eval::ScanIndex`], with [`CarmenLog::fingerprint`] telling the log).

use super::{CarmenLog, ScanKind};

/// How the scans' timestamps run in log order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanTimes {
    /// Scans stamped the same as the scan before them.
    pub repeated: usize,
    /// Scans stamped earlier than the scan before them.
    pub backwards: usize,
    /// Line of the first scan that repeats or goes back.
    pub first_line: Option<usize>,
    /// Different timestamps among the scans.
    pub distinct: usize,
}

impl ScanTimes {
    /// Every scan stamped later than the one before it.
    pub fn strictly_increasing(&self) -> bool {
        self.repeated == 0 && self.backwards == 0
    }

    /// No two of the `scans` scans share a timestamp: the timestamps resolve the scans (in
    /// whatever order), so they can place a scan between two odometry readings.
    pub fn all_distinct(&self, scans: usize) -> bool {
        self.distinct == scans
    }
}

impl CarmenLog {
    /// How the scans' timestamps run in log order.
    pub fn scan_times(&self) -> ScanTimes {
        let mut times = ScanTimes::default();
        for w in self.scans.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if b.timestamp > a.timestamp {
                continue;
            }
            if b.timestamp == a.timestamp {
                times.repeated += 1;
            } else {
                times.backwards += 1;
            }
            times.first_line.get_or_insert(b.line);
        }
        let mut stamps: Vec<f64> = self.scans.iter().map(|s| s.timestamp).collect();
        stamps.sort_by(f64::total_cmp);
        stamps.dedup();
        times.distinct = stamps.len();
        times
    }

    /// How many scans are of `kind`.
    pub fn scans_of(&self, kind: ScanKind) -> usize {
        self.scans.iter().filter(|s| s.kind == kind).count()
    }

    /// A 64-bit FNV-1a hash of every scan's kind, timestamp, pose and beam count (the parsed
    /// values, so a plain and a gzip copy, or LF and CRLF, hash the same): what tells, with the
    /// scan count, that two trajectories declaring scan indices come from the same log.
    pub fn fingerprint(&self) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: [u8; 8]| {
            for b in bytes {
                hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for s in &self.scans {
            eat(u64::from(s.kind == ScanKind::RobotLaser1).to_le_bytes());
            eat(s.timestamp.to_bits().to_le_bytes());
            for v in [s.laser_pose.z_mm, s.laser_pose.y_mm, s.laser_pose.theta_rad] {
                eat(v.to_bits().to_le_bytes());
            }
            eat((s.ranges_m.len() as u64).to_le_bytes());
        }
        hash
    }
}
