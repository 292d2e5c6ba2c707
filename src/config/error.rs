//! Configuration errors: each names the file, the key path and the reason.

use serde::de::DeserializeOwned;
use std::fmt;
use std::path::{Path, PathBuf};

/// One thing wrong with a value in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Dotted key path, e.g. `calibration.laser.intrinsics.fx`.
    pub key: String,
    pub reason: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.reason)
    }
}

/// Why a configuration file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    /// The file is not valid TOML, a value has the wrong type, or a key is unknown.
    #[error("{}{}: {key}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse { path: PathBuf, key: String, line: Option<usize>, message: String },
    /// The file parses, but values do not make sense; every problem found is listed.
    #[error("{}: {} problem(s):\n{}", path.display(), problems.len(), list(problems))]
    Invalid { path: PathBuf, problems: Vec<Problem> },
}

fn list(problems: &[Problem]) -> String {
    problems.iter().map(|p| format!("  {p}")).collect::<Vec<_>>().join("\n")
}

/// The text of a configuration file: a file that is not UTF-8 is not TOML, and is refused at
/// the line of its first bad byte.
pub(crate) fn read_text(path: &Path) -> Result<String, ConfigError> {
    use dsloc_hal::text::{read_utf8, TextError};
    read_utf8(path).map_err(|e| match e {
        TextError::Io(source) => ConfigError::Read { path: path.to_path_buf(), source },
        TextError::NotUtf8 { line, .. } => ConfigError::Parse {
            path: path.to_path_buf(),
            key: "(file)".into(),
            line: Some(line),
            message: e.to_string(),
        },
    })
}

/// 1-based line of a byte offset.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes().iter().take(offset).filter(|&&b| b == b'\n').count() + 1
}

/// Deserialize TOML, reporting the key path and line of the first error.
pub(crate) fn parse_toml<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, ConfigError> {
    let parse_error = |key: String, e: &toml::de::Error| ConfigError::Parse {
        path: path.to_path_buf(),
        key,
        line: e.span().map(|s| line_of(text, s.start)),
        message: e.message().trim().to_string(),
    };
    let de = toml::de::Deserializer::parse(text).map_err(|e| parse_error("(file)".into(), &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { "(top level)".into() } else { key };
        parse_error(key, e.inner())
    })
}
