//! The monotonic clock drivers stamp frames with (CLOCK_MONOTONIC, as V4L2 buffers use).

use crate::frame::Stamp;
use std::sync::OnceLock;
use std::time::Instant;

/// Nanoseconds on the process-wide monotonic clock. V4L2 drivers use the kernel's buffer time
/// instead when it is CLOCK_MONOTONIC; this is the fallback and the simulator's clock.
pub fn now() -> Stamp {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    let epoch = *EPOCH.get_or_init(Instant::now);
    Stamp(u64::try_from(epoch.elapsed().as_nanos()).unwrap_or(u64::MAX))
}
