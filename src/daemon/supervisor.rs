//! The loop's keepers: a heartbeat thread keeps the wheel controller's watchdog fed while the
//! base stands (a move feeds it itself), and a watchdog thread feeds systemd's watchdog while
//! the loop makes progress. A state that lasts too long is a stall: the base is stopped, the
//! systemd watchdog starves (systemd restarts the service) and, without systemd, the process
//! exits.

use crate::devices::Wheel;
use crate::ipc::DaemonState;
use crate::notify::Notifier;
use dsloc_hal::WheelController;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Exit status of a process whose loop stalled (EX_SOFTWARE).
pub const STALL_EXIT_CODE: i32 = 70;

/// What the loop tells its keepers.
#[derive(Debug)]
pub(super) struct Health {
    origin: Instant,
    state: AtomicU32,
    /// When the state was entered, ns since `origin`.
    entered_ns: AtomicU64,
    /// Set to end the keepers.
    done: AtomicBool,
}

impl Health {
    pub(super) fn new() -> Arc<Health> {
        Arc::new(Health {
            origin: Instant::now(),
            state: AtomicU32::new(DaemonState::Starting as u32),
            entered_ns: AtomicU64::new(0),
            done: AtomicBool::new(false),
        })
    }

    pub(super) fn enter(&self, state: DaemonState) {
        let now = self.origin.elapsed().as_nanos() as u64;
        self.entered_ns.store(now, Ordering::SeqCst);
        self.state.store(state as u32, Ordering::SeqCst);
    }

    fn state(&self) -> Option<DaemonState> {
        DaemonState::from_wire(self.state.load(Ordering::SeqCst))
    }

    fn in_state_for(&self) -> Duration {
        let now = self.origin.elapsed().as_nanos() as u64;
        Duration::from_nanos(now.saturating_sub(self.entered_ns.load(Ordering::SeqCst)))
    }
}

/// How long each state may last.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    pub stall: Duration,
    pub moving: Duration,
    pub heartbeat: Duration,
}

/// The two keeper threads; dropping them ends them.
pub(super) struct Keepers {
    health: Arc<Health>,
    threads: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Keepers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Keepers")
    }
}

impl Keepers {
    pub(super) fn start(
        health: &Arc<Health>,
        wheel: &Wheel,
        notifier: &Arc<Notifier>,
        limits: Limits,
    ) -> std::io::Result<Keepers> {
        let mut threads = Vec::new();
        let (h, mut w) = (health.clone(), wheel.clone());
        threads.push(std::thread::Builder::new().name("heartbeat".into()).spawn(move || {
            while !h.done.load(Ordering::SeqCst) {
                let standing = !matches!(h.state(), Some(DaemonState::Move | DaemonState::Stopped));
                if standing && h.in_state_for() < limits.stall {
                    if let Err(e) = w.heartbeat() {
                        tracing::debug!("heartbeat: {e}");
                    }
                }
                sleep_while(&h, limits.heartbeat);
            }
        })?);
        let (h, mut w, n) = (health.clone(), wheel.clone(), notifier.clone());
        threads.push(std::thread::Builder::new().name("watchdog".into()).spawn(move || {
            let tick = n.watchdog_interval().unwrap_or(Duration::from_millis(500)).min(Duration::from_secs(1));
            while !h.done.load(Ordering::SeqCst) {
                let state = h.state();
                let limit = if state == Some(DaemonState::Move) { limits.moving } else { limits.stall };
                let idle = matches!(state, Some(DaemonState::Idle | DaemonState::Fault | DaemonState::Stopped));
                if !idle && h.in_state_for() > limit {
                    let name = state.map_or("unknown", DaemonState::name);
                    tracing::error!(
                        "the loop stalled: state {name} for {:.1} s (limit {:.1} s); stopping the base",
                        h.in_state_for().as_secs_f64(),
                        limit.as_secs_f64()
                    );
                    if let Err(e) = w.stop() {
                        tracing::error!("stopping the base: {e}");
                    }
                    if n.watchdog_interval().is_none() {
                        std::process::exit(STALL_EXIT_CODE);
                    }
                    // Under systemd: starve its watchdog; it restarts the service.
                    return;
                }
                if n.watchdog_interval().is_some() {
                    if let Err(e) = n.watchdog() {
                        tracing::warn!("systemd watchdog: {e}");
                    }
                }
                sleep_while(&h, tick);
            }
        })?);
        Ok(Keepers { health: health.clone(), threads })
    }
}

/// Sleep `d` in short slices, returning early when the keepers end.
fn sleep_while(h: &Health, d: Duration) {
    let end = Instant::now() + d;
    while !h.done.load(Ordering::SeqCst) {
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return;
        }
        std::thread::sleep(left.min(Duration::from_millis(20)));
    }
}

impl Drop for Keepers {
    fn drop(&mut self) {
        self.health.done.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
