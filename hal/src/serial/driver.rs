//! The wheel controller driver over a real serial port (docs/wheel-protocol.md, "Host
//! behaviour").

use super::config::SerialConfig;
use super::link::{not_connected, Link};
use super::protocol::{Command, OdoFields, ReplyBody, StateWord, MAX_ROTATE_RAD, MAX_TRANSLATE_MM};
use crate::error::WheelError;
use crate::frame::Stamp;
use crate::wheel::{Move, Odometry, WheelController, WheelState, WheelStatus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The wheel controller on a serial port, speaking the dsloc line protocol.
pub struct SerialWheelController {
    cfg: SerialConfig,
    link: Link,
    /// Set by another thread (on shutdown): a running move is stopped and fails.
    abort: Option<Arc<AtomicBool>>,
}

impl std::fmt::Debug for SerialWheelController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialWheelController")
            .field("port", &self.cfg.port)
            .field("connected", &self.link.connected())
            .field("next_seq", &self.link.next_seq)
            .field("bad_lines", &self.link.bad_lines)
            .finish()
    }
}

impl SerialWheelController {
    /// Open the port named in `cfg` (8N1). Fails at once when the port does not exist; does
    /// not talk to the controller yet.
    pub fn open(cfg: &SerialConfig) -> Result<Self, WheelError> {
        Ok(SerialWheelController { cfg: cfg.clone(), link: Link::open(cfg)?, abort: None })
    }

    /// When `flag` becomes true, a running [`WheelController::execute`] sends a stop and
    /// returns [`WheelError::Interrupted`] within one heartbeat interval; no new move starts.
    pub fn set_abort(&mut self, flag: Arc<AtomicBool>) {
        self.abort = Some(flag);
    }

    fn aborted(&self) -> bool {
        self.abort.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
    }

    /// Close and reopen the port (after [`WheelError::Disconnected`]); the controller
    /// resynchronises on the next command's seq.
    pub fn reconnect(&mut self) -> Result<(), WheelError> {
        self.link.reconnect(&self.cfg)
    }

    /// Lines that failed to parse or came out of order, since open.
    pub fn bad_lines(&self) -> u64 {
        self.link.bad_lines
    }

    /// The controller's cumulative odometry since its power-on.
    pub fn cumulative_odometry(&mut self) -> Result<Odometry, WheelError> {
        match self.request(Command::Odometry)? {
            ReplyBody::Odometry(o) => Ok(odometry(&o)),
            other => Err(self.refused_or_unexpected("OD", other)),
        }
    }

    fn refused_or_unexpected(&self, what: &str, body: ReplyBody) -> WheelError {
        let port = self.cfg.port.clone();
        match body {
            ReplyBody::Error { code, .. } if code == "BUSY" => WheelError::Busy { port },
            ReplyBody::Error { code, text } => WheelError::Rejected { port, code, message: text },
            other => WheelError::Protocol {
                port,
                reason: format!("unexpected answer to {what}: {other:?}"),
            },
        }
    }

    /// Send an idempotent request and wait for its answer, resending (new seq) on silence.
    fn request(&mut self, cmd: Command) -> Result<ReplyBody, WheelError> {
        let timeout = Duration::from_millis(self.cfg.reply_timeout_ms);
        self.link.last_bad = None;
        let mut resynced = false;
        let mut attempt = 0;
        while attempt <= self.cfg.retries {
            let seq = self.link.send(cmd)?;
            match self.link.await_reply(seq, deadline_after(timeout))? {
                Some(ReplyBody::Error { code, .. }) if code == "SEQ" && !resynced => {
                    resynced = true
                }
                // Line noise hit the command: it was not executed, send it again.
                Some(ReplyBody::Error { code, .. }) if code == "CHECKSUM" => attempt += 1,
                Some(body) => return Ok(body),
                None => attempt += 1,
            }
        }
        Err(self.link.no_reply(cmd.mnemonic(), timeout))
    }

    fn expect_ok(&mut self, cmd: Command) -> Result<(), WheelError> {
        match self.request(cmd)? {
            ReplyBody::Ok => Ok(()),
            other => Err(self.refused_or_unexpected(cmd.mnemonic(), other)),
        }
    }

    /// Send the move (again only after `ER,SEQ`) and wait for its `AC`; `Some` when the move
    /// already ended.
    fn start_move(
        &mut self,
        cmd: Command,
        deadline: Instant,
    ) -> Result<Option<Odometry>, WheelError> {
        let ack_timeout = Duration::from_millis(self.cfg.reply_timeout_ms);
        let mut resent = false;
        loop {
            let seq = self.link.send(cmd)?;
            self.link.active_move = Some(seq);
            match self.link.await_reply(seq, (Instant::now() + ack_timeout).min(deadline))? {
                Some(ReplyBody::Accepted) => return Ok(None),
                Some(ReplyBody::Done(o)) => return Ok(Some(odometry(&o))),
                // SEQ and CHECKSUM both mean the move was not run: send it once more.
                Some(ReplyBody::Error { code, .. })
                    if (code == "SEQ" || code == "CHECKSUM") && !resent =>
                {
                    resent = true
                }
                Some(other) => return Err(self.refused_or_unexpected(cmd.mnemonic(), other)),
                None => break,
            }
        }
        // No AC: never resend a move; ask what the controller is doing instead.
        let state = self.request(Command::Status)?;
        if let Some(body) = self.link.move_inbox.pop_front() {
            return self.finish(body, cmd).map(|o| o.map(Some)).unwrap_or(Ok(None));
        }
        match state {
            ReplyBody::Status { state: StateWord::Moving, .. } => {
                tracing::warn!(port = %self.cfg.port, "AC lost; controller is moving, waiting for DN");
                Ok(None)
            }
            _ => Err(self.link.no_reply("AC", ack_timeout)),
        }
    }

    /// `Some(result)` when `body` ends the move, `None` for a duplicate AC.
    fn finish(&self, body: ReplyBody, cmd: Command) -> Option<Result<Odometry, WheelError>> {
        match body {
            ReplyBody::Accepted => None,
            ReplyBody::Done(o) => Some(Ok(odometry(&o))),
            other => Some(Err(self.refused_or_unexpected(cmd.mnemonic(), other))),
        }
    }

    fn run_move(&mut self, cmd: Command, timeout: Duration) -> Result<Odometry, WheelError> {
        let deadline = deadline_after(timeout);
        self.link.last_bad = None;
        self.link.move_inbox.clear();
        if let Some(odo) = self.start_move(cmd, deadline)? {
            return Ok(odo);
        }
        let seq = self.link.active_move.ok_or_else(|| not_connected(&self.cfg.port))?;
        let interval = Duration::from_millis(self.cfg.heartbeat_interval_ms.max(1));
        let mut next_hb = Instant::now() + interval;
        let mut beats = 0u64;
        loop {
            while let Some(body) = self.link.move_inbox.pop_front() {
                if let Some(result) = self.finish(body, cmd) {
                    return result;
                }
            }
            if self.aborted() {
                self.expect_ok(Command::Stop)?;
                return Err(WheelError::Interrupted { port: self.cfg.port.clone() });
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(self.link.no_reply("DN", timeout));
            }
            if now >= next_hb {
                beats += 1;
                if beats.is_multiple_of(STATUS_EVERY_BEATS) {
                    // Every second ask instead whether the controller still moves: a DN lost on
                    // the line must not cost the whole move timeout.
                    if let Some(e) = self.check_dn_lost(seq)? {
                        return Err(e);
                    }
                } else {
                    // Heartbeats are sent blind; their OKs are late replies, skipped quietly.
                    self.link.send(Command::Heartbeat)?;
                }
                next_hb = now + interval;
            }
            if let Some(body) = self.link.await_reply(seq, next_hb.min(deadline))? {
                self.link.move_inbox.push_back(body);
            }
        }
    }
}

/// A running move's status is asked every this many heartbeat intervals (about a second).
const STATUS_EVERY_BEATS: u64 = 5;

impl SerialWheelController {
    /// `Some(error)` when the controller stands and the DN of move `seq` never came (lost on
    /// the line): the move is over, its odometry must come from the controller's total.
    fn check_dn_lost(&mut self, seq: u32) -> Result<Option<WheelError>, WheelError> {
        // `request` forgets the bad lines before it; a corrupt DN may be among them.
        let bad_before = self.link.last_bad.take();
        let state = self.request(Command::Status)?;
        self.link.last_bad = self.link.last_bad.take().or(bad_before);
        let standing = !matches!(state, ReplyBody::Status { state: StateWord::Moving, .. });
        if !standing || !self.link.move_inbox.is_empty() {
            return Ok(None);
        }
        // The controller sends DN before it answers a later command; give a late one a chance.
        let grace = Instant::now() + Duration::from_millis(self.cfg.reply_timeout_ms);
        if let Some(body) = self.link.await_reply(seq, grace)? {
            self.link.move_inbox.push_back(body);
            return Ok(None);
        }
        let last_bad = self.link.last_bad.take().map(|e| format!("; last bad line: {e}"));
        Ok(Some(WheelError::Protocol {
            port: self.cfg.port.clone(),
            reason: format!(
                "the move's DN was lost: the controller stands without having sent it{}",
                last_bad.unwrap_or_default()
            ),
        }))
    }
}

fn odometry(o: &OdoFields) -> Odometry {
    Odometry {
        dz_mm: o.z_mm,
        dy_mm: o.y_mm,
        dtheta_rad: o.theta_rad,
        stamp: Stamp(o.t_us.saturating_mul(1000)),
    }
}

impl WheelController for SerialWheelController {
    fn name(&self) -> &str {
        &self.cfg.port
    }

    fn execute(&mut self, mv: Move, timeout: Duration) -> Result<Odometry, WheelError> {
        let cmd = match mv {
            Move::Translate { mm } => Command::Translate { mm },
            Move::Rotate { rad } => Command::Rotate { rad },
        };
        let (value, limit) = match mv {
            Move::Translate { mm } => (mm, MAX_TRANSLATE_MM),
            Move::Rotate { rad } => (rad, MAX_ROTATE_RAD),
        };
        // Refuse here what the controller would refuse: nothing out of range goes on the line.
        if !(value.is_finite() && value.abs() <= limit) {
            return Err(WheelError::Rejected {
                port: self.cfg.port.clone(),
                code: "RANGE".into(),
                message: format!("{mv:?} is outside ±{limit} or not finite"),
            });
        }
        if self.aborted() {
            return Err(WheelError::Interrupted { port: self.cfg.port.clone() });
        }
        let result = self.run_move(cmd, timeout);
        self.link.active_move = None;
        result
    }

    fn stop(&mut self) -> Result<(), WheelError> {
        self.expect_ok(Command::Stop)
    }

    fn heartbeat(&mut self) -> Result<(), WheelError> {
        self.expect_ok(Command::Heartbeat)
    }

    fn status(&mut self) -> Result<WheelStatus, WheelError> {
        match self.request(Command::Status)? {
            ReplyBody::Status { state, t_us, detail } => Ok(WheelStatus {
                state: match state {
                    StateWord::Idle => WheelState::Idle,
                    StateWord::Moving => WheelState::Moving,
                    StateWord::Watchdog => WheelState::WatchdogStopped,
                    StateWord::Fault => WheelState::Fault,
                },
                stamp: Stamp(t_us.saturating_mul(1000)),
                detail,
            }),
            other => Err(self.refused_or_unexpected("SS", other)),
        }
    }

    fn set_laser(&mut self, on: bool) -> Result<(), WheelError> {
        self.expect_ok(Command::Laser { on })
    }
}

/// `timeout` from now, saturating instead of overflowing for huge timeouts.
fn deadline_after(timeout: Duration) -> Instant {
    let now = Instant::now();
    now.checked_add(timeout).unwrap_or_else(|| now + Duration::from_secs(86_400 * 365))
}
