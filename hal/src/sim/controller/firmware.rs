//! The firmware proper: the protocol state machine on the pty master.

use super::{lock, Plug, ReplyFilter, Shared, SimControllerOptions};
use crate::geometry::Pose2;
use crate::serial::line::LineAssembler;
use crate::serial::protocol::{
    encode_reply, parse_command, salvage_seq, Command, OdoFields, ProtocolError, Reply, ReplyBody,
    StateWord, MAX_ROTATE_RAD, MAX_TRANSLATE_MM,
};
use crate::sim::base::{PlannedMove, SimBase};
use crate::wheel::Move;
use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The move in progress.
struct Active {
    seq: u32,
    planned: PlannedMove,
    start: Pose2,
    started: Instant,
}

pub(super) struct Firmware {
    base: SimBase,
    options: SimControllerOptions,
    shared: Arc<Mutex<Shared>>,
    /// The connection to the host; `None` while unplugged (the firmware runs on).
    plug: Option<Plug>,
    clock: Instant,
    /// `None` at power-on and after `ER,SEQ`: the next command sets the seq.
    last_seq: Option<u32>,
    last_command: Instant,
    watchdog_tripped: bool,
    laser: bool,
    cumulative: Pose2,
    active: Option<Active>,
}

impl Firmware {
    pub(super) fn new(
        base: SimBase,
        options: SimControllerOptions,
        shared: Arc<Mutex<Shared>>,
        plug: Plug,
    ) -> Self {
        Firmware {
            base,
            options,
            shared,
            plug: Some(plug),
            clock: Instant::now(),
            last_seq: None,
            last_command: Instant::now(),
            watchdog_tripped: false,
            laser: false,
            cumulative: Pose2::default(),
            active: None,
        }
    }

    pub(super) fn run(&mut self) {
        let mut lines = LineAssembler::new();
        let mut buf = [0u8; 256];
        loop {
            let garbage = {
                let mut s = lock(&self.shared);
                if s.quit {
                    s.state = None;
                    return;
                }
                if std::mem::take(&mut s.unplug) {
                    self.plug = None; // dropping the master is the unplug
                }
                if let Some(plug) = s.replug.take() {
                    self.plug = Some(plug);
                    lines = LineAssembler::new(); // a half line died with the old pty
                }
                let plugged = self.plug.is_some();
                s.state = plugged.then(|| self.state_word(s.fault.is_some()));
                s.laser = self.laser;
                std::mem::take(&mut s.garbage)
            };
            for g in garbage {
                self.write(&g);
            }
            let read = match self.plug.as_mut() {
                Some(plug) => plug.master.read(&mut buf),
                None => {
                    // Unplugged: nothing to read; moves still progress (and the watchdog).
                    std::thread::sleep(Duration::from_millis(2));
                    Ok(0)
                }
            };
            match read {
                Ok(n) => {
                    let mut out = Vec::new();
                    lines.push(&buf[..n], &mut out);
                    for item in out {
                        self.handle(item);
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => std::thread::sleep(Duration::from_millis(2)),
            }
            self.progress();
        }
    }

    fn now_us(&self) -> u64 {
        u64::try_from(self.clock.elapsed().as_micros()).unwrap_or(u64::MAX)
    }

    fn fault(&self) -> Option<String> {
        lock(&self.shared).fault.clone()
    }

    fn state_word(&self, fault: bool) -> StateWord {
        if fault {
            StateWord::Fault
        } else if self.active.is_some() {
            StateWord::Moving
        } else if self.watchdog_tripped {
            StateWord::Watchdog
        } else {
            StateWord::Idle
        }
    }

    /// Send to the host; lost while unplugged.
    fn write(&mut self, bytes: &[u8]) {
        if let Some(plug) = self.plug.as_mut() {
            let _ = plug.master.write_all(bytes).and_then(|_| plug.master.flush());
        }
    }

    fn reply(&mut self, seq: u32, body: ReplyBody) {
        let (drop, corrupt) = {
            let mut s = lock(&self.shared);
            (take_match(&mut s.drop, &body), take_match(&mut s.corrupt, &body))
        };
        if drop {
            return;
        }
        let mut line = encode_reply(&Reply { seq, body });
        if corrupt {
            // Replace the checksum by a wrong one; the line stays well-formed otherwise.
            let star = line.rfind('*').unwrap_or(0);
            let good = u8::from_str_radix(&line[star + 1..star + 3], 16).unwrap_or(0);
            line = format!("{}*{:02X}\r\n", &line[..star], good ^ 0x5A);
        }
        self.write(line.as_bytes());
    }

    fn error(&mut self, seq: u32, code: &str, text: &str) {
        self.reply(seq, ReplyBody::Error { code: code.into(), text: text.into() });
    }

    fn handle(&mut self, item: Result<Vec<u8>, ProtocolError>) {
        let line = match item {
            Ok(line) => line,
            Err(e) => return self.error(0, "SYNTAX", &e.to_string()),
        };
        let (seq, cmd) = match parse_command(&line) {
            Ok(c) => c,
            Err(e) => {
                let code = if matches!(e, ProtocolError::BadChecksum { .. }) {
                    "CHECKSUM"
                } else {
                    "SYNTAX"
                };
                return self.error(salvage_seq(&line).unwrap_or(0), code, &e.to_string());
            }
        };
        self.last_command = Instant::now();
        if let Some(last) = self.last_seq {
            if seq != last.wrapping_add(1) {
                self.last_seq = None;
                return self.error(seq, "SEQ", &format!("expected {}", last.wrapping_add(1)));
            }
        }
        self.last_seq = Some(seq);
        if cmd != Command::Status {
            self.watchdog_tripped = false;
        }
        match cmd {
            Command::Translate { mm } => {
                self.start(seq, Move::Translate { mm }, mm.abs() <= MAX_TRANSLATE_MM)
            }
            Command::Rotate { rad } => {
                self.start(seq, Move::Rotate { rad }, rad.abs() <= MAX_ROTATE_RAD)
            }
            Command::Stop => {
                self.end_move(None);
                self.reply(seq, ReplyBody::Ok);
            }
            Command::Heartbeat => self.reply(seq, ReplyBody::Ok),
            Command::Laser { on } => {
                self.laser = on;
                self.reply(seq, ReplyBody::Ok);
            }
            Command::Odometry => {
                let c = self.cumulative;
                let t_us = self.now_us();
                self.reply(
                    seq,
                    ReplyBody::Odometry(OdoFields {
                        z_mm: c.z_mm,
                        y_mm: c.y_mm,
                        theta_rad: c.theta_rad,
                        t_us,
                    }),
                );
            }
            Command::Status => {
                let fault = self.fault();
                let state = self.state_word(fault.is_some());
                let detail = fault.unwrap_or_default();
                let t_us = self.now_us();
                self.reply(seq, ReplyBody::Status { state, t_us, detail });
            }
        }
    }

    fn start(&mut self, seq: u32, mv: Move, in_range: bool) {
        if let Some(detail) = self.fault() {
            return self.error(seq, "FAULT", &detail);
        }
        if self.active.is_some() {
            return self.error(seq, "BUSY", "a move is in progress");
        }
        if !in_range {
            return self.error(seq, "RANGE", "limits are 2000.0 mm and 3.1416 rad");
        }
        let planned = self.base.plan(mv);
        let start = self.base.truth().get();
        self.active = Some(Active { seq, planned, start, started: Instant::now() });
        self.reply(seq, ReplyBody::Accepted);
    }

    /// Move the truth along; end the move when it is done, or the watchdog or a fault ends it.
    fn progress(&mut self) {
        let Some(a) = &self.active else { return };
        let done = a.planned.duration.is_zero() || a.started.elapsed() >= a.planned.duration;
        if let Some(c) = a.planned.contact.filter(|&c| done || fraction(a) >= c) {
            let mm = c * a.planned.truth.z_mm.hypot(a.planned.truth.y_mm);
            let detail = format!("bumper: the body touched an obstacle after {mm:.0} mm");
            return self.end_move(Some(("FAULT", detail)));
        }
        if done {
            return self.end_move(None);
        }
        if self.last_command.elapsed() >= Duration::from_millis(self.options.watchdog_ms) {
            self.watchdog_tripped = true;
            return self.end_move(Some(("WATCHDOG", "no command within the watchdog time".into())));
        }
        if let Some(detail) = self.fault() {
            return self.end_move(Some(("FAULT", detail)));
        }
        let f = fraction(a);
        self.base.apply(&a.start, &a.planned, f);
    }

    /// End the active move where it is now: `DN` with the odometry so far, or the error.
    fn end_move(&mut self, error: Option<(&str, String)>) {
        let Some(a) = self.active.take() else { return };
        // A move that touched stops where it touched.
        let f = fraction(&a).min(1.0).min(a.planned.contact.unwrap_or(1.0));
        let odo = self.base.apply(&a.start, &a.planned, f);
        self.base.complete(&a.planned, f);
        self.cumulative = self.cumulative.compose(&odo);
        let t_us = self.now_us();
        match error {
            Some((code, text)) => self.error(a.seq, code, &text),
            None => self.reply(
                a.seq,
                ReplyBody::Done(OdoFields {
                    z_mm: odo.z_mm,
                    y_mm: odo.y_mm,
                    theta_rad: odo.theta_rad,
                    t_us,
                }),
            ),
        }
    }
}

/// How far the move has come, as a fraction of it by time (1 for a move of no duration).
fn fraction(a: &Active) -> f64 {
    let d = a.planned.duration.as_secs_f64();
    if d > 0.0 {
        a.started.elapsed().as_secs_f64() / d
    } else {
        1.0
    }
}

/// Remove and report the first filter matching `body`.
fn take_match(filters: &mut Vec<ReplyFilter>, body: &ReplyBody) -> bool {
    match filters.iter().position(|f| f.matches(body)) {
        Some(i) => {
            filters.remove(i);
            true
        }
        None => false,
    }
}
