//! Which scans of a laser log a trajectory's poses are, declared in a TUM file's header so that
//! two trajectories of one log can be associated scan by scan when their timestamps cannot
//! (printed too coarsely, or out of order). One comment line, which other TUM tools skip:
//!
//! ```text
//! # dsloc-scans: first=0 every=1 count=910 log_scans=910 log_id=5f0c2d1e9a7b3c44 log=intel.log.gz
//! ```
//!
//! The k-th pose of the file is scan `first + k · every` (0-based, in log order) of a log of
//! `log_scans` scans whose content hashes to `log_id` ([`crate::dataset::CarmenLog::fingerprint`]);
//! `log` is the log's file name, for the reader. `log` comes last and takes the rest of the line.

/// The comment that starts the header line.
pub(super) const HEADER: &str = "# dsloc-scans:";

/// Which scans of which log the poses are (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanIndex {
    /// The scan of the first pose.
    pub first: usize,
    /// Scans from one pose to the next (≥ 1).
    pub every: usize,
    /// Poses declared.
    pub count: usize,
    /// Scans in the log.
    pub log_scans: usize,
    /// The log's fingerprint.
    pub log_id: u64,
    /// The log's file name.
    pub log: String,
}

impl ScanIndex {
    /// The scan of pose `k`, if `k` is one of the declared poses.
    pub fn scan(&self, k: usize) -> Option<usize> {
        if k >= self.count {
            return None;
        }
        k.checked_mul(self.every)?.checked_add(self.first)
    }

    /// The pose that is scan `scan`, if one is.
    pub fn pose_of(&self, scan: usize) -> Option<usize> {
        let from_first = scan.checked_sub(self.first)?;
        let k = from_first / self.every.max(1);
        (from_first % self.every.max(1) == 0 && k < self.count).then_some(k)
    }

    /// Whether both declare scans of the same log.
    pub fn same_log(&self, other: &ScanIndex) -> bool {
        self.log_scans == other.log_scans && self.log_id == other.log_id
    }

    /// The header line, without its line end.
    pub fn header(&self) -> String {
        // A name with a line end in it would end the comment early.
        let log: String = self.log.chars().map(|c| if c.is_control() { '?' } else { c }).collect();
        format!(
            "{HEADER} first={} every={} count={} log_scans={} log_id={:016x} log={log}",
            self.first, self.every, self.count, self.log_scans, self.log_id
        )
    }

    /// Parse what follows [`HEADER`] on the line; a message on what is wrong.
    pub fn parse(rest: &str) -> Result<ScanIndex, String> {
        let (fields, log) = match rest.split_once("log=") {
            Some((fields, log)) => (fields, log.trim().to_string()),
            None => return Err("`log=` missing".into()),
        };
        let mut values: [Option<u64>; 5] = [None; 5];
        const KEYS: [&str; 5] = ["first", "every", "count", "log_scans", "log_id"];
        for field in fields.split_whitespace() {
            let (key, value) = field
                .split_once('=')
                .ok_or_else(|| format!("expected key=value, found {field:?}"))?;
            let k = KEYS.iter().position(|&name| name == key).ok_or_else(|| {
                format!("unknown key {key:?} (expected {} and log)", KEYS.join(", "))
            })?;
            let radix = if key == "log_id" { 16 } else { 10 };
            let v = u64::from_str_radix(value, radix).map_err(|_| {
                format!("`{key}`: expected a non-negative integer, found {value:?}")
            })?;
            if values[k].replace(v).is_some() {
                return Err(format!("`{key}` given twice"));
            }
        }
        let get = |k: usize| values[k].ok_or_else(|| format!("`{}` missing", KEYS[k]));
        let size =
            |k: usize| usize::try_from(get(k)?).map_err(|_| format!("`{}` too large", KEYS[k]));
        let index = ScanIndex {
            first: size(0)?,
            every: size(1)?,
            count: size(2)?,
            log_scans: size(3)?,
            log_id: get(4)?,
            log,
        };
        if index.every == 0 {
            return Err("`every` must be at least 1".into());
        }
        let last = index.count.checked_sub(1).map_or(Some(index.first), |k| {
            k.checked_mul(index.every).and_then(|d| d.checked_add(index.first))
        });
        match last {
            Some(last) if index.count == 0 || last < index.log_scans => Ok(index),
            _ => Err(format!(
                "{} poses from scan {} every {} go beyond the log's {} scans",
                index.count, index.first, index.every, index.log_scans
            )),
        }
    }
}
