//! The loop's move step and its faults: a move through the wheel controller, and standing
//! (stopped, reconnecting, waiting out a controller fault) when it fails.

use super::{Daemon, DaemonError, Observer};
use crate::ipc::DaemonState;
use dsloc_hal::{clock, ErrorKind, Move, Odometry, Pose2, WheelController, WheelError, WheelState};
use std::time::Duration;

impl Daemon<'_> {
    /// Execute `mv`; its odometry, or `None` when it failed before the base moved. After a
    /// failure the base is stopped, the controller reconnected if it went away, and the
    /// odometry read from the controller's running total.
    pub(super) fn execute(
        &mut self,
        mv: Move,
        observer: &mut dyn Observer,
    ) -> Result<Option<(Move, Odometry)>, DaemonError> {
        // A faulty controller gets no command: stand until it is well, then re-localize.
        if matches!(self.wheel.status(), Ok(s) if s.state == WheelState::Fault) {
            self.await_no_fault(observer);
            return Ok(None);
        }
        let before = self.wheel.with(|w| w.cumulative_odometry()).and_then(|r| r);
        self.enter(DaemonState::Move, &format!("{mv:?}"), observer);
        let timeout = Duration::from_secs_f64(self.config.daemon.move_timeout_s);
        let result = self.wheel.execute(mv, timeout);
        let odo = match result {
            Ok(odo) => odo,
            Err(e) => {
                self.faults += 1;
                if e.kind() == ErrorKind::Interrupted {
                    return Ok(None);
                }
                tracing::error!("move {mv:?} failed: {e}; stopping the base");
                self.enter(DaemonState::Fault, &e.to_string(), observer);
                self.recover_wheel(&e, observer);
                let after = self.wheel.with(|w| w.cumulative_odometry()).and_then(|r| r);
                match (before, after) {
                    (Ok(b), Ok(a)) => between(&b, &a),
                    _ => {
                        tracing::warn!(
                            "the move's odometry is unknown; assuming the base did not move"
                        );
                        Odometry { stamp: clock::now(), ..Odometry::default() }
                    }
                }
            }
        };
        if let Some(rec) = &mut self.recorder {
            rec.odometry(self.step, &mv, &odo)?;
        }
        Ok(Some((mv, odo)))
    }

    /// Stop the base; reconnect with backoff while the controller is away (no motion
    /// meanwhile), until it answers or the daemon is asked to stop.
    pub(super) fn recover_wheel(&mut self, error: &WheelError, observer: &mut dyn Observer) {
        let mut backoff = Duration::from_millis(self.config.daemon.reconnect_initial_ms);
        let max = Duration::from_millis(self.config.daemon.reconnect_max_ms);
        let mut gone = error.kind() == ErrorKind::Disconnected;
        loop {
            if !gone {
                match self.wheel.stop() {
                    Ok(()) => return self.await_no_fault(observer),
                    Err(e) if e.kind() == ErrorKind::Disconnected => {}
                    Err(e) => {
                        tracing::warn!("stopping the base: {e}");
                        return;
                    }
                }
            }
            if self.stopping() {
                return;
            }
            let reconnected = self.wheel.with(|w| w.reconnect()).and_then(|r| r);
            match reconnected.and_then(|()| self.wheel.status()) {
                Ok(status) => {
                    tracing::info!("wheel controller back ({:?}); stopping the base", status.state);
                    gone = false;
                }
                Err(e) => {
                    self.faults += 1;
                    let detail =
                        format!("wheel controller away, retry in {} ms: {e}", backoff.as_millis());
                    tracing::warn!("{detail}");
                    self.enter(DaemonState::Fault, &detail, observer);
                    self.pause(backoff);
                    backoff = (backoff * 2).min(max);
                }
            }
        }
    }

    /// While the controller reports a fault (motor, bumper, power), stand in the fault state
    /// and ask again with backoff: no move is commanded to a faulty device.
    pub(super) fn await_no_fault(&mut self, observer: &mut dyn Observer) {
        let mut backoff = Duration::from_millis(self.config.daemon.reconnect_initial_ms);
        let max = Duration::from_millis(self.config.daemon.reconnect_max_ms);
        while !self.stopping() {
            match self.wheel.status() {
                Ok(s) if s.state == WheelState::Fault => {
                    self.faults += 1;
                    let detail = format!("wheel controller fault: {}", s.detail);
                    tracing::warn!("{detail}; asking again in {} ms", backoff.as_millis());
                    self.enter(DaemonState::Fault, &detail, observer);
                    self.pause(backoff);
                    backoff = (backoff * 2).min(max);
                }
                _ => return,
            }
        }
    }
}

/// The move from cumulative odometry `a` to `b`, in the frame of `a`.
fn between(a: &Odometry, b: &Odometry) -> Odometry {
    let pa = Pose2::new(a.dz_mm, a.dy_mm, a.dtheta_rad);
    let d = pa.between(&Pose2::new(b.dz_mm, b.dy_mm, b.dtheta_rad));
    Odometry { dz_mm: d.z_mm, dy_mm: d.y_mm, dtheta_rad: d.theta_rad, stamp: b.stamp }
}
