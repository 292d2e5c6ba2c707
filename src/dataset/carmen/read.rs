//! A log file into text: plain, or gzip (one member or more), told apart by the magic bytes.
//!
//! A gzip stream cut short (a download or a copy that stopped) is not a failure: the text that
//! decompressed before the cut is used up to its last complete line, and the cut is returned
//! ([`GzipCut`]) for the caller to report. A stream that is corrupt (bad deflate data, a wrong
//! checksum) is an error.

use super::CarmenError;
use dsloc_hal::text::TextError;
use std::io::Read;
use std::path::Path;

/// A gzip stream that ends before its end: what was read of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GzipCut {
    /// Size of the compressed file, bytes.
    pub compressed_bytes: usize,
    /// Decompressed bytes used: up to the end of the last complete line.
    pub used_bytes: usize,
    /// Decompressed bytes after the last complete line, dropped (the start of a line).
    pub dropped_bytes: usize,
    /// Complete lines used.
    pub lines: usize,
}

/// The text of the log at `path`, and the cut of its gzip stream if it has one.
pub(super) fn read_text(path: &Path) -> Result<(String, Option<GzipCut>), CarmenError> {
    let io = |source| CarmenError::Io { path: path.to_path_buf(), source };
    let bytes = std::fs::read(path).map_err(io)?;
    let (text, cut) =
        if bytes.starts_with(&[0x1f, 0x8b]) { gunzip(&bytes).map_err(io)? } else { (bytes, None) };
    let text = dsloc_hal::text::utf8(text).map_err(|e| match e {
        TextError::Io(source) => io(source),
        TextError::NotUtf8 { line, .. } => {
            CarmenError::Line { path: path.to_path_buf(), line, message: e.to_string() }
        }
    })?;
    Ok((text, cut))
}

/// Decompress every member of `compressed`; at a cut, keep the complete lines before it.
fn gunzip(compressed: &[u8]) -> std::io::Result<(Vec<u8>, Option<GzipCut>)> {
    let mut text = Vec::new();
    // `read_to_end` keeps what it read before an error.
    match flate2::read::MultiGzDecoder::new(compressed).read_to_end(&mut text) {
        Ok(_) => Ok((text, None)),
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            let used = text.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1);
            let dropped = text.len() - used;
            text.truncate(used);
            let lines = text.iter().filter(|&&b| b == b'\n').count();
            let cut = GzipCut {
                compressed_bytes: compressed.len(),
                used_bytes: used,
                dropped_bytes: dropped,
                lines,
            };
            Ok((text, Some(cut)))
        }
        Err(e) => Err(e),
    }
}
