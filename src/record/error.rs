//! Why a recording could not be written or read.

use super::{FORMAT_VERSION, OLDEST_READABLE_VERSION};
use std::path::PathBuf;

/// Writing or reading a recording failed. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created.
    #[error("{path}: cannot create the recording: {source}")]
    Create { path: PathBuf, source: std::io::Error },
    /// The file could not be opened or read.
    #[error("{path}: cannot read the recording: {source}")]
    Open { path: PathBuf, source: std::io::Error },
    /// Writing to the file failed (disk full, I/O error, or an earlier failure on this file).
    #[error("{path}: writing {topic}: {source}")]
    Write {
        path: PathBuf,
        /// The topic being written, or what was being written (`header`, `flush`, `summary`).
        topic: String,
        source: mcap::McapError,
    },
    /// A message could not be encoded (protobuf or JSON).
    #[error("{path}: {topic}: cannot encode the message: {reason}")]
    Encode { path: PathBuf, topic: String, reason: String },
    /// [`Recorder::json`](super::Recorder::json) was given a topic the recorder writes itself, or an empty one.
    #[error("{path}: topic {topic:?} is reserved for the recorder's own messages")]
    ReservedTopic { path: PathBuf, topic: String },
    /// The file is not an MCAP file (it does not start with the MCAP magic).
    #[error("{path}: not an MCAP file")]
    NotMcap { path: PathBuf },
    /// The file is MCAP but not a dsloc recording (no `dsloc` metadata record at its start).
    #[error("{path}: not a dsloc recording: {reason}")]
    NotDsloc {
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The recording is of a format version this build does not read.
    #[error(
        "{path}: dsloc recording format version {found:?}; this build reads versions {OLDEST_READABLE_VERSION} to {FORMAT_VERSION}"
    )]
    UnsupportedVersion {
        path: PathBuf,
        /// The version the file declares.
        found: String,
    },
    /// The file ends before its footer: its writer was killed, or it is being written. Every
    /// event of every complete chunk was delivered before this error, which ends the events.
    #[error(
        "{path}: the recording is truncated (its writer did not finish it); {events} complete \
         events were read"
    )]
    Truncated {
        path: PathBuf,
        /// How many events were delivered before the end.
        events: u64,
    },
    /// The MCAP structure is damaged somewhere other than at a truncated end (bad CRC, bad
    /// record). Reading stops there.
    #[error("{path}: damaged MCAP data after {events} events: {source}")]
    Mcap {
        path: PathBuf,
        /// How many events were delivered before the damage.
        events: u64,
        /// What the MCAP reader found.
        source: mcap::McapError,
    },
    /// A message does not decode, or does not fit where it stands (an image without its frame
    /// record, a frame record without its images, a wrong schema on one of dsloc's topics).
    #[error("{path}: message {index} on {topic}: {reason}")]
    Corrupt {
        path: PathBuf,
        /// The message's index in the file, counting every message from 0 in file order.
        index: u64,
        /// The message's topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
}
