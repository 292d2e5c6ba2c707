//! The events of a recording, read record by record: the schemas and channels as they come,
//! each channel classified by what it carries, and each message handed to its decoding.

use super::check_version;
use super::decode::{pending_topic, Pending};
use super::records::{Owned, Records};
use crate::record::{Fixed, RecordError, Recorded, JSON_SCHEMA_NAME, METADATA_NAME};
use std::collections::HashMap;
use std::path::Path;

/// What a channel carries, from its topic and schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    /// One of the recorder's own channels.
    Fixed(Fixed),
    /// A [`Recorder::json`](crate::record::Recorder::json) channel.
    Json,
    /// Another writer's channel: skipped.
    Foreign,
}

/// A channel as the reader sees it.
#[derive(Debug, Clone)]
pub(super) struct ChannelInfo {
    pub(super) topic: String,
    /// What it carries, or why it cannot be read (reported at its first message).
    pub(super) kind: Result<Kind, ChannelError>,
    /// The sequence number of its last message read (0 before the first).
    pub(super) last_sequence: u32,
}

/// The iterator of [`Recording::events`](super::Recording::events).
pub(super) struct Events<'a> {
    pub(super) path: &'a Path,
    /// Opened at the first `next()`.
    pub(super) records: Option<Records>,
    pub(super) done: bool,
    /// Events delivered so far.
    pub(super) delivered: u64,
    /// Messages read so far (the index of the next one).
    pub(super) messages: u64,
    pub(super) schemas: HashMap<u16, String>,
    pub(super) channels: HashMap<u16, ChannelInfo>,
    pub(super) pending: Option<Pending>,
}

impl Iterator for Events<'_> {
    type Item = Result<Recorded, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = self.step();
        match &item {
            Some(Ok(_)) => self.delivered += 1,
            _ => self.done = true,
        }
        item
    }
}

impl Events<'_> {
    pub(super) fn corrupt(&self, topic: &str, reason: impl Into<String>) -> RecordError {
        RecordError::Corrupt {
            path: self.path.to_path_buf(),
            index: self.messages,
            topic: topic.to_string(),
            reason: reason.into(),
        }
    }

    /// The next event, an error, or the end.
    fn step(&mut self) -> Option<Result<Recorded, RecordError>> {
        if self.records.is_none() {
            match Records::open(self.path) {
                Ok(r) => self.records = Some(r),
                Err(e) => return Some(Err(e)),
            }
        }
        loop {
            let records = self.records.as_mut()?;
            let record = match records.next_record() {
                Ok(Some(record)) => record,
                Ok(None) => {
                    let pending = self.pending.take()?;
                    let reason = "the file ends before the frame's images";
                    return Some(Err(self.corrupt(pending_topic(&pending), reason)));
                }
                Err(stop) => {
                    // A frame cut off by the end of the data is part of the truncation.
                    return Some(Err(records.error(stop, self.delivered)));
                }
            };
            match record {
                Owned::Metadata { name, version } if name == METADATA_NAME => {
                    if let Err(e) = check_version(self.path, version) {
                        return Some(Err(e));
                    }
                }
                Owned::Schema { id, name } => {
                    self.schemas.insert(id, name);
                }
                Owned::Channel { id, schema_id, topic, message_encoding } => {
                    let schema = self.schemas.get(&schema_id).map(String::as_str).unwrap_or("");
                    let kind = classify(&topic, schema, &message_encoding);
                    // The summary repeats the channels; the count goes on.
                    let last_sequence = self.channels.get(&id).map_or(0, |c| c.last_sequence);
                    self.channels.insert(id, ChannelInfo { topic, kind, last_sequence });
                }
                Owned::Message { channel_id, sequence, log_time, data } => {
                    let result = self
                        .follows(channel_id, sequence)
                        .and_then(|()| self.message(channel_id, log_time, &data));
                    self.messages += 1;
                    match result {
                        Ok(Some(event)) => return Some(Ok(event)),
                        Ok(None) => {}
                        Err(e) => return Some(Err(e)),
                    }
                }
                Owned::Header | Owned::Metadata { .. } | Owned::Footer | Owned::Other => {}
            }
        }
    }
}

impl Events<'_> {
    /// The recorder numbers each of its channels' messages 1, 2, 3, ...: a gap means that
    /// damage made the reader skip records (a chunk whose opcode or length is damaged reads as
    /// another record, which is passed over), and the events after it must not be given out
    /// as if none were missing. Other writers' channels are not checked.
    fn follows(&mut self, channel_id: u16, sequence: u32) -> Result<(), RecordError> {
        let Some(channel) = self.channels.get_mut(&channel_id) else { return Ok(()) };
        if !matches!(channel.kind, Ok(Kind::Fixed(_) | Kind::Json)) {
            return Ok(());
        }
        let last = channel.last_sequence;
        if sequence == last.wrapping_add(1) {
            channel.last_sequence = sequence;
            return Ok(());
        }
        let topic = channel.topic.clone();
        let reason = format!(
            "message {sequence} of the topic follows message {last}: messages are missing \
             (damaged data)"
        );
        Err(self.corrupt(&topic, reason))
    }
}

/// Why a channel of the recording cannot be read (reported at its first message).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(super) enum ChannelError {
    /// A recorder topic with another schema or encoding than the recorder writes.
    #[error("schema {schema:?} ({encoding}); expected {want:?} ({want_encoding})")]
    WrongSchema {
        schema: String,
        encoding: String,
        want: &'static str,
        want_encoding: &'static str,
    },
    /// The JSON schema in another encoding.
    #[error("{} in {encoding:?}, expected json", JSON_SCHEMA_NAME)]
    JsonEncoding { encoding: String },
    /// A dsloc schema this reader does not know (a newer recorder's).
    #[error("unknown dsloc schema {schema:?}")]
    UnknownSchema { schema: String },
}

/// What a channel carries; an error for a recorder topic with the wrong schema or encoding,
/// or an unknown dsloc schema.
fn classify(topic: &str, schema: &str, message_encoding: &str) -> Result<Kind, ChannelError> {
    if let Some(fixed) = Fixed::ALL.into_iter().find(|f| f.topic() == topic) {
        let (want, kind) = (fixed.schema(), Kind::Fixed(fixed));
        let want_encoding = if want.starts_with("foxglove.") { "protobuf" } else { "json" };
        if schema != want || message_encoding != want_encoding {
            return Err(ChannelError::WrongSchema {
                schema: schema.to_string(),
                encoding: message_encoding.to_string(),
                want,
                want_encoding,
            });
        }
        return Ok(kind);
    }
    if schema == JSON_SCHEMA_NAME {
        if message_encoding != "json" {
            return Err(ChannelError::JsonEncoding { encoding: message_encoding.to_string() });
        }
        return Ok(Kind::Json);
    }
    if schema.starts_with("dsloc.") {
        return Err(ChannelError::UnknownSchema { schema: schema.to_string() });
    }
    Ok(Kind::Foreign)
}
