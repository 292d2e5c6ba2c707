//! Framing of protocol lines and their fields: checksum, length, numbers, free text, and
//! what is wrong with a line. The commands and replies framed so are in `protocol.rs`.

/// Longest line, CR LF included.
pub const MAX_LINE: usize = 82;

/// Why a line is not a valid protocol line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// The line does not have the expected shape; says what was expected.
    #[error("syntax: expected {expected}")]
    Syntax { expected: &'static str },
    /// The line ended (or a new `$` began) before the checksum was complete.
    #[error("truncated line")]
    Truncated,
    /// The checksum does not match the payload: `expected` is computed, `found` was sent.
    #[error("bad checksum: computed {expected:02X}, line says {found:02X}")]
    BadChecksum { expected: u8, found: u8 },
    /// The line is longer than [`MAX_LINE`]; `len` is the length seen when it was cut.
    #[error("oversized line: {len} bytes, max {MAX_LINE}")]
    Oversized { len: usize },
    /// The mnemonic is not a known command or reply.
    #[error("unknown command {mnemonic:?}")]
    UnknownCommand { mnemonic: String },
    /// A reply carried a seq the host was not waiting for.
    #[error("reply out of order: expected seq {expected}, got {found}")]
    OutOfOrder { expected: u32, found: u32 },
    /// A byte outside printable ASCII, at `position`.
    #[error("non-ASCII or control byte at {position}")]
    NonAscii { position: usize },
    /// A numeric field is not a valid finite number of its kind.
    #[error("bad number in field {field}")]
    BadNumber { field: &'static str },
}

/// XOR of the payload bytes.
pub fn checksum(payload: &[u8]) -> u8 {
    payload.iter().fold(0, |a, b| a ^ b)
}

/// Frame a payload (the text between `$` and `*`) as a full line with CR LF.
pub fn frame_line(payload: &str) -> String {
    format!("${payload}*{:02X}\r\n", checksum(payload.as_bytes()))
}

/// Free text made safe for a field: printable ASCII without `$` and `*`.
pub(crate) fn clean_text(s: &str, max: usize) -> String {
    s.chars()
        .map(|c| if (' '..='~').contains(&c) && c != '$' && c != '*' { c } else { '?' })
        .take(max)
        .collect()
}

/// Room left for free text in a line whose payload is `used` bytes long already.
pub(crate) fn text_room(used: usize) -> usize {
    (MAX_LINE - 6).saturating_sub(used) // `$`, `*hh`, CR LF
}

/// Check framing and checksum; the payload between `$` and `*`.
pub fn check_line(line: &[u8]) -> Result<&str, ProtocolError> {
    let mut body = line;
    if let Some(b) = body.strip_suffix(b"\n") {
        body = b.strip_suffix(b"\r").unwrap_or(b);
    }
    if body.len() + 2 > MAX_LINE {
        return Err(ProtocolError::Oversized { len: body.len() + 2 });
    }
    if let Some(position) = body.iter().position(|b| !(0x20..=0x7e).contains(b)) {
        return Err(ProtocolError::NonAscii { position });
    }
    let rest = body.strip_prefix(b"$").ok_or(ProtocolError::Syntax { expected: "'$' at start" })?;
    let star = rest.iter().position(|&b| b == b'*').ok_or(ProtocolError::Truncated)?;
    let (payload, sum) = (&rest[..star], &rest[star + 1..]);
    if sum.len() < 2 {
        return Err(ProtocolError::Truncated);
    }
    let found = match sum {
        [h, l] => hex(*h).zip(hex(*l)).map(|(h, l)| h << 4 | l),
        _ => None,
    }
    .ok_or(ProtocolError::Syntax { expected: "two uppercase hex digits after '*'" })?;
    let expected = checksum(payload);
    if expected != found {
        return Err(ProtocolError::BadChecksum { expected, found });
    }
    // All bytes are printable ASCII, so this cannot fail.
    std::str::from_utf8(payload).map_err(|_| ProtocolError::NonAscii { position: 0 })
}

fn hex(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

/// The seq of a line if it is readable, whatever else is wrong with it (for error replies).
pub fn salvage_seq(line: &[u8]) -> Option<u32> {
    let rest = line.strip_prefix(b"$")?;
    let end = rest.iter().position(|&b| b == b',')?;
    parse_seq(std::str::from_utf8(&rest[..end]).ok()?).ok()
}

pub(crate) fn parse_seq(s: &str) -> Result<u32, ProtocolError> {
    let bad = ProtocolError::BadNumber { field: "seq" };
    if s.is_empty() || s.len() > 10 || !s.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad);
    }
    s.parse().map_err(|_| bad)
}

/// A decimal `-?[0-9]+(\.[0-9]+)?`, finite.
pub(crate) fn parse_decimal(s: &str, field: &'static str) -> Result<f64, ProtocolError> {
    let digits = s.strip_prefix('-').unwrap_or(s);
    let (int, frac) = digits.split_once('.').unwrap_or((digits, "0"));
    let ok = |p: &str| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit());
    if !ok(int) || !ok(frac) {
        return Err(ProtocolError::BadNumber { field });
    }
    s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or(ProtocolError::BadNumber { field })
}

pub(crate) fn parse_u64(s: &str, field: &'static str) -> Result<u64, ProtocolError> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return Err(ProtocolError::BadNumber { field });
    }
    s.parse().map_err(|_| ProtocolError::BadNumber { field })
}
