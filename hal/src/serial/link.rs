//! The byte level of the driver: the port, sequence numbers, lines in, replies sorted out.

use super::config::SerialConfig;
use super::line::LineAssembler;
use super::protocol::{encode_command, parse_reply, Command, ProtocolError, Reply, ReplyBody};
use crate::error::WheelError;
use serialport::SerialPort;
use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

/// How many sent seqs count as "recent": replies to them are late, not out of order.
const RECENT: usize = 64;

/// The open port and what the driver knows of the conversation.
pub(super) struct Link {
    port_name: String,
    port: Option<Box<dyn SerialPort>>,
    lines: LineAssembler,
    queue: VecDeque<Result<Vec<u8>, ProtocolError>>,
    pub(super) next_seq: u32,
    recent: VecDeque<u32>,
    /// Seq of the move in progress; its replies are kept when they arrive during another wait.
    pub(super) active_move: Option<u32>,
    pub(super) move_inbox: VecDeque<ReplyBody>,
    /// The last bad line of the current operation, and the total count since open.
    pub(super) last_bad: Option<ProtocolError>,
    pub(super) bad_lines: u64,
}

fn open_port(cfg: &SerialConfig) -> Result<Box<dyn SerialPort>, WheelError> {
    let port = cfg.port.clone();
    serialport::new(&cfg.port, cfg.baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(Duration::from_millis(cfg.reply_timeout_ms.max(1)))
        .open()
        .map_err(|e| {
            let reason = e.description.clone();
            match e.kind {
                serialport::ErrorKind::Io(io::ErrorKind::NotFound) => {
                    WheelError::NotFound { port, reason }
                }
                serialport::ErrorKind::Io(io::ErrorKind::PermissionDenied) => {
                    WheelError::PermissionDenied { port }
                }
                serialport::ErrorKind::NoDevice => WheelError::Io {
                    port,
                    source: io::Error::new(
                        io::ErrorKind::ResourceBusy,
                        format!("in use: {reason}"),
                    ),
                },
                serialport::ErrorKind::InvalidInput => WheelError::Unsupported { port, reason },
                _ => WheelError::Io { port, source: io::Error::other(reason) },
            }
        })
}

impl Link {
    pub(super) fn open(cfg: &SerialConfig) -> Result<Self, WheelError> {
        Ok(Link {
            port_name: cfg.port.clone(),
            port: Some(open_port(cfg)?),
            lines: LineAssembler::new(),
            queue: VecDeque::new(),
            next_seq: 1,
            recent: VecDeque::with_capacity(RECENT),
            active_move: None,
            move_inbox: VecDeque::new(),
            last_bad: None,
            bad_lines: 0,
        })
    }

    pub(super) fn connected(&self) -> bool {
        self.port.is_some()
    }

    pub(super) fn reconnect(&mut self, cfg: &SerialConfig) -> Result<(), WheelError> {
        self.port = None; // release the exclusive lock before opening again
        self.lines.clear();
        self.queue.clear();
        self.active_move = None;
        self.move_inbox.clear();
        self.port = Some(open_port(cfg)?);
        Ok(())
    }

    fn disconnected(&mut self, e: &io::Error) -> WheelError {
        self.port = None;
        WheelError::Disconnected { port: self.port_name.clone(), reason: e.to_string() }
    }

    pub(super) fn send(&mut self, cmd: Command) -> Result<u32, WheelError> {
        let seq = self.next_seq;
        self.next_seq = seq.wrapping_add(1);
        let line = encode_command(seq, &cmd);
        let port = self.port.as_mut().ok_or_else(|| not_connected(&self.port_name))?;
        if let Err(e) = port.write_all(line.as_bytes()).and_then(|_| port.flush()) {
            return Err(self.disconnected(&e));
        }
        tracing::trace!(port = %self.port_name, line = line.trim_end(), "sent");
        if self.recent.len() == RECENT {
            self.recent.pop_front();
        }
        self.recent.push_back(seq);
        Ok(seq)
    }

    /// Read until a line is complete or `deadline` passes.
    fn fill(&mut self, deadline: Instant) -> Result<(), WheelError> {
        let mut buf = [0u8; 256];
        while self.queue.is_empty() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(());
            }
            let port = self.port.as_mut().ok_or_else(|| not_connected(&self.port_name))?;
            // set_timeout only stores the value on POSIX.
            let _ = port.set_timeout(left);
            match port.read(&mut buf) {
                Ok(0) => {
                    let eof = io::Error::new(io::ErrorKind::UnexpectedEof, "end of file");
                    return Err(self.disconnected(&eof));
                }
                Ok(n) => {
                    let mut out = Vec::new();
                    self.lines.push(&buf[..n], &mut out);
                    self.queue.extend(out);
                }
                Err(e)
                    if matches!(e.kind(), io::ErrorKind::TimedOut | io::ErrorKind::Interrupted) => {
                }
                Err(e) => return Err(self.disconnected(&e)),
            }
        }
        Ok(())
    }

    fn bad_line(&mut self, e: ProtocolError, line: &[u8]) {
        self.bad_lines += 1;
        tracing::warn!(port = %self.port_name, error = %e, line = %String::from_utf8_lossy(line), "bad line from wheel controller");
        self.last_bad = Some(e);
    }

    /// The next reply to `want` before `deadline`. Replies to the active move are kept in the
    /// inbox, late replies skipped, anything else counted as a bad line.
    pub(super) fn await_reply(
        &mut self,
        want: u32,
        deadline: Instant,
    ) -> Result<Option<ReplyBody>, WheelError> {
        loop {
            self.fill(deadline)?;
            let Some(item) = self.queue.pop_front() else {
                return Ok(None);
            };
            let line = match item {
                Ok(line) => line,
                Err(e) => {
                    self.bad_line(e, b"");
                    continue;
                }
            };
            match parse_reply(&line) {
                Err(e) => self.bad_line(e, &line),
                Ok(Reply { seq, body }) if seq == want => return Ok(Some(body)),
                Ok(Reply { seq, body }) if Some(seq) == self.active_move => {
                    self.move_inbox.push_back(body)
                }
                Ok(Reply { seq, body: ReplyBody::Ok }) if self.recent.contains(&seq) => {
                    tracing::trace!(seq, "late OK (heartbeat)");
                }
                Ok(Reply { seq, body }) if self.recent.contains(&seq) => {
                    tracing::warn!(port = %self.port_name, seq, ?body, "late reply skipped");
                }
                Ok(Reply { seq, .. }) => {
                    self.bad_line(ProtocolError::OutOfOrder { expected: want, found: seq }, &line)
                }
            }
        }
    }

    /// No answer in time: a protocol error when bad lines were seen meanwhile, else a timeout.
    pub(super) fn no_reply(&mut self, waiting_for: &str, timeout: Duration) -> WheelError {
        let port = self.port_name.clone();
        match self.last_bad.take() {
            Some(e) => WheelError::Protocol {
                port,
                reason: format!("no {waiting_for}; last bad line: {e}"),
            },
            None => WheelError::Timeout {
                port,
                waiting_for: waiting_for.into(),
                timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
            },
        }
    }
}

pub(super) fn not_connected(port: &str) -> WheelError {
    WheelError::Disconnected { port: port.into(), reason: "port closed; reconnect first".into() }
}
