//! The wheel controller line protocol (docs/wheel-protocol.md): a pure encoder and parser.
//! Nothing here does I/O, and no byte input makes it panic. The framing and [`ProtocolError`]
//! are in `wire.rs`, re-exported here.

pub use super::wire::{check_line, checksum, frame_line, salvage_seq, ProtocolError, MAX_LINE};
use super::wire::{clean_text, parse_decimal, parse_seq, parse_u64, text_room};
use std::fmt::Write as _;

/// The largest translation the controller accepts, in mm.
pub const MAX_TRANSLATE_MM: f64 = 2000.0;
/// The largest rotation the controller accepts, in rad: π rounded up to the wire's 4 decimals,
/// so that a command of ±π passes.
#[allow(clippy::approx_constant)]
pub const MAX_ROTATE_RAD: f64 = 3.1416;

/// A host → controller command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// `TR,<mm>`: translate along z.
    Translate { mm: f64 },
    /// `RO,<rad>`: rotate counter-clockwise.
    Rotate { rad: f64 },
    /// `ST`: stop now.
    Stop,
    /// `OD`: cumulative odometry query.
    Odometry,
    /// `HB`: heartbeat.
    Heartbeat,
    /// `LA,<0|1>`: laser off or on.
    Laser { on: bool },
    /// `SS`: status query.
    Status,
}

/// The controller's state word in `SS`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateWord {
    /// `IDLE`
    Idle,
    /// `MOVING`
    Moving,
    /// `WATCHDOG`
    Watchdog,
    /// `FAULT`
    Fault,
}

impl StateWord {
    /// The word on the wire.
    pub fn as_str(self) -> &'static str {
        match self {
            StateWord::Idle => "IDLE",
            StateWord::Moving => "MOVING",
            StateWord::Watchdog => "WATCHDOG",
            StateWord::Fault => "FAULT",
        }
    }
}

/// A planar displacement and the controller clock, as in `DN` and `OD`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OdoFields {
    /// Forward, mm.
    pub z_mm: f64,
    /// Left, mm.
    pub y_mm: f64,
    /// Counter-clockwise, rad.
    pub theta_rad: f64,
    /// Controller clock, µs since power-on.
    pub t_us: u64,
}

/// The body of a controller → host reply.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplyBody {
    /// `AC`: move accepted.
    Accepted,
    /// `DN`: move done, with its odometry.
    Done(OdoFields),
    /// `OK`: ST, HB or LA done.
    Ok,
    /// `OD`: cumulative odometry.
    Odometry(OdoFields),
    /// `SS`: state, clock and free-text detail (empty when absent).
    Status { state: StateWord, t_us: u64, detail: String },
    /// `ER`: refused, not executed. `code` is e.g. `BUSY`, `RANGE`, `SEQ`.
    Error { code: String, text: String },
}

/// A reply and the seq of the command it answers.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// Seq of the command answered.
    pub seq: u32,
    /// What the controller says.
    pub body: ReplyBody,
}

/// The line for `cmd` with `seq`.
pub fn encode_command(seq: u32, cmd: &Command) -> String {
    let body = match cmd {
        Command::Translate { mm } => format!("TR,{mm:.1}"),
        Command::Rotate { rad } => format!("RO,{rad:.4}"),
        Command::Stop => "ST".into(),
        Command::Odometry => "OD".into(),
        Command::Heartbeat => "HB".into(),
        Command::Laser { on } => format!("LA,{}", u8::from(*on)),
        Command::Status => "SS".into(),
    };
    frame_line(&format!("{seq},{body}"))
}

fn push_odo(p: &mut String, o: &OdoFields) {
    let _ = write!(p, ",{:.1},{:.1},{:.4},{}", o.z_mm, o.y_mm, o.theta_rad, o.t_us);
}

/// The line for a reply (free text is cleaned and cut to fit the line).
pub fn encode_reply(reply: &Reply) -> String {
    let mut p = format!("{},", reply.seq);
    match &reply.body {
        ReplyBody::Accepted => p.push_str("AC"),
        ReplyBody::Ok => p.push_str("OK"),
        ReplyBody::Done(o) => {
            p.push_str("DN");
            push_odo(&mut p, o);
        }
        ReplyBody::Odometry(o) => {
            p.push_str("OD");
            push_odo(&mut p, o);
        }
        ReplyBody::Status { state, t_us, detail } => {
            let _ = write!(p, "SS,{},{t_us}", state.as_str());
            if !detail.is_empty() {
                p.push(',');
                let room = text_room(p.len());
                p.push_str(&clean_text(detail, room));
            }
        }
        ReplyBody::Error { code, text } => {
            let _ = write!(p, "ER,{},", clean_text(code, 12).replace(',', "?"));
            let room = text_room(p.len());
            p.push_str(&clean_text(text, room));
        }
    }
    frame_line(&p)
}

/// Split a checked payload into seq, mnemonic and the rest (`None` when there is no rest).
fn split_head(payload: &str) -> Result<(u32, &str, Option<&str>), ProtocolError> {
    let (seq, rest) =
        payload.split_once(',').ok_or(ProtocolError::Syntax { expected: "<seq>,<CMD>" })?;
    let seq = parse_seq(seq)?;
    Ok(match rest.split_once(',') {
        Some((m, args)) => (seq, m, Some(args)),
        None => (seq, rest, None),
    })
}

/// Parse a host → controller line: its seq and command.
pub fn parse_command(line: &[u8]) -> Result<(u32, Command), ProtocolError> {
    let (seq, m, args) = split_head(check_line(line)?)?;
    let one =
        |expected| args.filter(|a| !a.contains(',')).ok_or(ProtocolError::Syntax { expected });
    let none = |expected| {
        if args.is_none() {
            Ok(())
        } else {
            Err(ProtocolError::Syntax { expected })
        }
    };
    let cmd = match m {
        "TR" => Command::Translate { mm: parse_decimal(one("TR,<mm>")?, "mm")? },
        "RO" => Command::Rotate { rad: parse_decimal(one("RO,<rad>")?, "rad")? },
        "LA" => match one("LA,<0|1>")? {
            "0" => Command::Laser { on: false },
            "1" => Command::Laser { on: true },
            _ => return Err(ProtocolError::BadNumber { field: "laser" }),
        },
        "ST" => none("ST without arguments").map(|_| Command::Stop)?,
        "OD" => none("OD without arguments").map(|_| Command::Odometry)?,
        "HB" => none("HB without arguments").map(|_| Command::Heartbeat)?,
        "SS" => none("SS without arguments").map(|_| Command::Status)?,
        other => return Err(ProtocolError::UnknownCommand { mnemonic: other.into() }),
    };
    Ok((seq, cmd))
}

fn parse_odo(args: Option<&str>, expected: &'static str) -> Result<OdoFields, ProtocolError> {
    let f: Vec<&str> = args.map(|a| a.split(',').collect()).unwrap_or_default();
    let [z, y, th, t] = f[..] else {
        return Err(ProtocolError::Syntax { expected });
    };
    Ok(OdoFields {
        z_mm: parse_decimal(z, "z_mm")?,
        y_mm: parse_decimal(y, "y_mm")?,
        theta_rad: parse_decimal(th, "theta")?,
        t_us: parse_u64(t, "t_us")?,
    })
}

/// Parse a controller → host line.
pub fn parse_reply(line: &[u8]) -> Result<Reply, ProtocolError> {
    let (seq, m, args) = split_head(check_line(line)?)?;
    let body = match m {
        "AC" | "OK" if args.is_some() => {
            return Err(ProtocolError::Syntax { expected: "AC or OK without arguments" })
        }
        "AC" => ReplyBody::Accepted,
        "OK" => ReplyBody::Ok,
        "DN" => ReplyBody::Done(parse_odo(args, "DN,<dz_mm>,<dy_mm>,<dtheta>,<t_us>")?),
        "OD" => ReplyBody::Odometry(parse_odo(args, "OD,<z_mm>,<y_mm>,<theta>,<t_us>")?),
        "SS" => {
            let expected = "SS,<state>,<t_us>[,<detail>]";
            let mut f = args.ok_or(ProtocolError::Syntax { expected })?.splitn(3, ',');
            let state = match f.next() {
                Some("IDLE") => StateWord::Idle,
                Some("MOVING") => StateWord::Moving,
                Some("WATCHDOG") => StateWord::Watchdog,
                Some("FAULT") => StateWord::Fault,
                _ => return Err(ProtocolError::Syntax { expected: "IDLE|MOVING|WATCHDOG|FAULT" }),
            };
            let t_us = parse_u64(f.next().ok_or(ProtocolError::Syntax { expected })?, "t_us")?;
            ReplyBody::Status { state, t_us, detail: f.next().unwrap_or("").to_string() }
        }
        "ER" => {
            let expected = "ER,<code>,<text>";
            let (code, text) =
                args.and_then(|a| a.split_once(',')).ok_or(ProtocolError::Syntax { expected })?;
            if code.is_empty() || !code.bytes().all(|b| b.is_ascii_uppercase()) {
                return Err(ProtocolError::Syntax { expected: "an uppercase error code" });
            }
            ReplyBody::Error { code: code.into(), text: text.into() }
        }
        other => return Err(ProtocolError::UnknownCommand { mnemonic: other.into() }),
    };
    Ok(Reply { seq, body })
}

impl Command {
    /// The two-letter mnemonic, for messages.
    pub fn mnemonic(&self) -> &'static str {
        match self {
            Command::Translate { .. } => "TR",
            Command::Rotate { .. } => "RO",
            Command::Stop => "ST",
            Command::Odometry => "OD",
            Command::Heartbeat => "HB",
            Command::Laser { .. } => "LA",
            Command::Status => "SS",
        }
    }
}
