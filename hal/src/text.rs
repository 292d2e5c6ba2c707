//! Reading a text file of a UTF-8 format (TOML, YAML, CSV, logs): a file that is not UTF-8 is
//! refused at the line and column of its first bad byte, which the user can find, rather than
//! with the I/O error's "stream did not contain valid UTF-8".

use std::path::Path;

/// Why a text file could not be read; the caller names the file.
#[derive(Debug, thiserror::Error)]
pub enum TextError {
    /// The file cannot be read.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The file is not UTF-8 text.
    #[error("not UTF-8 text: byte 0x{byte:02x} at column {column}")]
    NotUtf8 {
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based byte column of it in its line.
        column: usize,
        byte: u8,
    },
}

/// The contents of `path`, which must be UTF-8.
pub fn read_utf8(path: &Path) -> Result<String, TextError> {
    utf8(std::fs::read(path)?)
}

/// `bytes` (a file's, decompressed, ...) as text, which must be UTF-8.
pub fn utf8(bytes: Vec<u8>) -> Result<String, TextError> {
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let line_start = bytes[..at].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        TextError::NotUtf8 {
            line: bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1,
            column: at - line_start + 1,
            byte: bytes.get(at).copied().unwrap_or(0),
        }
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_first_bad_byte_is_located() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.txt");
        std::fs::write(&path, b"ok\nstill \xc3\xa9 ok\nbad \xff here\n\xfe").unwrap();
        let e = read_utf8(&path).unwrap_err();
        assert!(matches!(e, TextError::NotUtf8 { line: 3, column: 5, byte: 0xff }), "{e:?}");
        assert_eq!(e.to_string(), "not UTF-8 text: byte 0xff at column 5");
        // Cut inside a character.
        std::fs::write(&path, b"a\n\xc3").unwrap();
        let e = read_utf8(&path).unwrap_err();
        assert!(matches!(e, TextError::NotUtf8 { line: 2, column: 1, byte: 0xc3 }), "{e:?}");
        std::fs::write(&path, "fine\r\n").unwrap();
        assert_eq!(read_utf8(&path).unwrap(), "fine\r\n");
        let missing = read_utf8(&dir.path().join("none")).unwrap_err();
        assert!(matches!(missing, TextError::Io(_)), "{missing:?}");
    }
}
