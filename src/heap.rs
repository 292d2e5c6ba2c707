//! Process-wide allocator setting for steady step times.
//!
//! SIFT builds its image pyramids (tens of MB) afresh for every image. With glibc's defaults
//! the freed pyramid goes back to the kernel, and the next image pays for it again in page
//! faults and page zeroing: a quarter of the vision path's time on a 2-core machine. Keeping
//! freed memory in the process removes that cost, at the price of holding the peak heap (about
//! the pyramids of two images) for the daemon's life, which is what a real-time loop wants.

/// Keep freed memory mapped: no `mmap` for large blocks, no trimming of the heap, one arena.
/// Returns whether glibc took the settings (false on other C libraries).
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let settings = [
            (libc::M_MMAP_THRESHOLD, 1 << 30), // blocks up to 1 GiB come from the heap
            (libc::M_TRIM_THRESHOLD, i32::MAX), // never give the top of the heap back
            (libc::M_TOP_PAD, 64 << 20),       // grow the heap in 64 MiB steps
            // One arena. The loop's threads are scoped to a step, so a SIFT thread lands on a
            // different arena from step to step, and each untrimmed arena grows to hold the
            // peak of both images: with two arenas the soak held 245 MiB after 50 steps, with
            // one 167 MiB (the two pyramids once), at the same step time. SIFT makes few,
            // large allocations, so the shared lock costs nothing measurable.
            (libc::M_ARENA_MAX, 1),
        ];
        settings.iter().all(|&(param, value)| {
            // SAFETY: mallopt only changes glibc's allocator parameters; it is thread-safe
            // and takes plain integers.
            #[allow(unsafe_code)]
            let ok = unsafe { libc::mallopt(param, value) };
            ok == 1
        })
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
