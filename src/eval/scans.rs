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

/// The keys of the header before `log=`, in the order written.
const KEYS: [&str; 5] = ["first", "every", "count", "log_scans", "log_id"];

/// Why a `# dsloc-scans:` header could not be read (the caller names the file and line).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScanIndexError {
    /// The header has no `log=`.
    #[error("`log=` missing")]
    NoLog,
    /// A field is not `key=value`.
    #[error("expected key=value, found {0:?}")]
    NotKeyValue(String),
    /// A key the header does not have.
    #[error("unknown key {0:?} (expected first, every, count, log_scans, log_id and log)")]
    UnknownKey(String),
    /// A value is not a non-negative integer (hexadecimal for `log_id`).
    #[error("`{key}`: expected a non-negative integer, found {value:?}")]
    NotANumber { key: &'static str, value: String },
    /// A key given twice.
    #[error("`{0}` given twice")]
    Twice(&'static str),
    /// A key not given.
    #[error("`{0}` missing")]
    Missing(&'static str),
    /// A value too large for this machine's sizes.
    #[error("`{0}` too large")]
    TooLarge(&'static str),
    /// `every` is 0.
    #[error("`every` must be at least 1")]
    EveryZero,
    /// The declared poses run past the log's last scan.
    #[error("{count} poses from scan {first} every {every} go beyond the log's {log_scans} scans")]
    BeyondTheLog { count: usize, first: usize, every: usize, log_scans: usize },
}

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

    /// Parse what follows [`HEADER`] on the line.
    pub fn parse(rest: &str) -> Result<ScanIndex, ScanIndexError> {
        use ScanIndexError as E;
        let Some((fields, log)) = rest.split_once("log=") else { return Err(E::NoLog) };
        let mut values: [Option<u64>; 5] = [None; 5];
        for field in fields.split_whitespace() {
            let (key, value) =
                field.split_once('=').ok_or_else(|| E::NotKeyValue(field.to_string()))?;
            let k = KEYS
                .iter()
                .position(|&name| name == key)
                .ok_or_else(|| E::UnknownKey(key.into()))?;
            let radix = if key == "log_id" { 16 } else { 10 };
            let v = u64::from_str_radix(value, radix)
                .map_err(|_| E::NotANumber { key: KEYS[k], value: value.to_string() })?;
            if values[k].replace(v).is_some() {
                return Err(E::Twice(KEYS[k]));
            }
        }
        let get = |k: usize| values[k].ok_or(E::Missing(KEYS[k]));
        let size = |k: usize| usize::try_from(get(k)?).map_err(|_| E::TooLarge(KEYS[k]));
        let index = ScanIndex {
            first: size(0)?,
            every: size(1)?,
            count: size(2)?,
            log_scans: size(3)?,
            log_id: get(4)?,
            log: log.trim().to_string(),
        };
        if index.every == 0 {
            return Err(E::EveryZero);
        }
        let last = index.count.checked_sub(1).map_or(Some(index.first), |k| {
            k.checked_mul(index.every).and_then(|d| d.checked_add(index.first))
        });
        match last {
            Some(last) if index.count == 0 || last < index.log_scans => Ok(index),
            _ => Err(E::BeyondTheLog {
                count: index.count,
                first: index.first,
                every: index.every,
                log_scans: index.log_scans,
            }),
        }
    }
}
