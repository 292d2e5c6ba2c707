//! The monotonic clock drivers stamp frames with: CLOCK_MONOTONIC, the clock V4L2 buffer
//! timestamps use, so stamps from the kernel and from this fallback compare.

use crate::frame::Stamp;

/// Nanoseconds on CLOCK_MONOTONIC (since boot, not counting suspend).
pub fn now() -> Stamp {
    match nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC) {
        Ok(t) => {
            let ns = i128::from(t.tv_sec()) * 1_000_000_000 + i128::from(t.tv_nsec());
            Stamp(u64::try_from(ns).unwrap_or(0))
        }
        // CLOCK_MONOTONIC exists on every Linux; a failure here means no usable time at all.
        Err(_) => Stamp(0),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn now_is_monotonic_and_agrees_with_std() {
        let a = super::now();
        let start = std::time::Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(5));
        let b = super::now();
        let elapsed = start.elapsed().as_nanos() as u64;
        assert!(b > a && b.0 - a.0 >= 5_000_000, "{a:?} {b:?}");
        assert!(b.0 - a.0 < elapsed + 2_000_000);
    }
}
