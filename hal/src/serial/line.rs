//! Splits a byte stream into protocol lines with bounded memory.

use super::wire::{ProtocolError, MAX_LINE};

/// Collects bytes into lines. Lines longer than [`MAX_LINE`] are reported once and discarded
/// up to the next `$` or LF; the buffer never holds more than `MAX_LINE` bytes.
#[derive(Debug, Default)]
pub struct LineAssembler {
    buf: Vec<u8>,
    discarding: bool,
}

impl LineAssembler {
    /// An empty assembler.
    pub fn new() -> Self {
        LineAssembler { buf: Vec::with_capacity(MAX_LINE), discarding: false }
    }

    /// Feed bytes; each complete line (without its CR LF) or framing error goes to `out`.
    pub fn push(&mut self, bytes: &[u8], out: &mut Vec<Result<Vec<u8>, ProtocolError>>) {
        for &b in bytes {
            if let Some(item) = self.push_byte(b) {
                out.push(item);
            }
        }
    }

    /// Feed one byte; a complete line or a framing error when one ends here.
    pub fn push_byte(&mut self, b: u8) -> Option<Result<Vec<u8>, ProtocolError>> {
        match b {
            b'\n' => {
                let was_discarding = std::mem::take(&mut self.discarding);
                let mut line = std::mem::take(&mut self.buf);
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                (!was_discarding && !line.is_empty()).then_some(Ok(line))
            }
            b'$' if self.discarding || !self.buf.is_empty() => {
                // A new line starts; whatever was pending never got its end.
                let was_discarding = std::mem::take(&mut self.discarding);
                let pending = !self.buf.is_empty();
                self.buf.clear();
                self.buf.push(b);
                (!was_discarding && pending).then_some(Err(ProtocolError::Truncated))
            }
            _ if self.discarding => None,
            _ => {
                self.buf.push(b);
                // Room for the line plus its CR; the LF is never stored.
                if self.buf.len() >= MAX_LINE {
                    let len = self.buf.len() + 1;
                    self.buf.clear();
                    self.discarding = true;
                    return Some(Err(ProtocolError::Oversized { len }));
                }
                None
            }
        }
    }

    /// Drop any partial line (after a reconnect).
    pub fn clear(&mut self) {
        self.buf.clear();
        self.discarding = false;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn feed(bytes: &[u8]) -> Vec<Result<Vec<u8>, ProtocolError>> {
        let mut a = LineAssembler::new();
        let mut out = Vec::new();
        a.push(bytes, &mut out);
        out
    }

    #[test]
    fn splits_lines_and_drops_cr() {
        let out = feed(b"$1,HB*00\r\n\r\n$2,OK*00\n");
        assert_eq!(out, vec![Ok(b"$1,HB*00".to_vec()), Ok(b"$2,OK*00".to_vec())]);
    }

    #[test]
    fn oversized_is_reported_once_and_resyncs_at_dollar() {
        let mut input = vec![b'$'];
        input.extend(std::iter::repeat_n(b'A', 300));
        input.extend_from_slice(b"$3,AC*00\r\n");
        let out = feed(&input);
        assert!(matches!(out[0], Err(ProtocolError::Oversized { .. })), "{out:?}");
        assert_eq!(out[1..], [Ok(b"$3,AC*00".to_vec())]);
    }

    #[test]
    fn a_line_of_exactly_82_bytes_passes() {
        let mut line = vec![b'$'];
        line.extend(std::iter::repeat_n(b'1', 79));
        line.extend_from_slice(b"\r\n");
        assert_eq!(line.len(), MAX_LINE);
        assert_eq!(feed(&line), vec![Ok(line[..80].to_vec())]);
        let mut longer = line[..80].to_vec();
        longer.extend_from_slice(b"1\r\n");
        assert!(matches!(feed(&longer)[..], [Err(ProtocolError::Oversized { .. })]));
    }

    #[test]
    fn dollar_mid_line_truncates() {
        let out = feed(b"$1,TR,4$2,HB*00\r\n");
        assert_eq!(out, vec![Err(ProtocolError::Truncated), Ok(b"$2,HB*00".to_vec())]);
    }
}
