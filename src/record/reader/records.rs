//! The records of a file, streamed from the disk with mcap's linear reader, each kept as far
//! as the reader needs it.

use crate::record::RecordError;
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

/// No record of a recording is larger than this, a chunk (uncompressed) at its largest: it
/// ends past [`CHUNK_SIZE`](crate::record::CHUNK_SIZE) with one message, at most an
/// 8192 × 8192 image (the largest the calibration allows), plus the records' framing. A
/// corrupt length beyond fails instead of being allocated (the mcap reader zero-fills the
/// buffer it decompresses into).
const RECORD_LENGTH_LIMIT: usize = crate::record::CHUNK_SIZE as usize + 8192 * 8192 + (1 << 20);

/// The most the file is asked for at a time: the reader wants a record's whole length at
/// once, and a corrupt one would otherwise be allocated (and zero-filled) before reading
/// finds the file shorter.
const READ_PIECE: usize = 1 << 16;

/// What the event reader needs of a record, owned.
pub(super) enum Owned {
    Header,
    Metadata { name: String, version: Option<String> },
    Schema { id: u16, name: String },
    Channel { id: u16, schema_id: u16, topic: String, message_encoding: String },
    Message { channel_id: u16, sequence: u32, log_time: u64, data: Vec<u8> },
    Footer,
    Other,
}

/// Why reading records stopped.
pub(super) enum Stop {
    /// The file could not be read.
    Io(std::io::Error),
    /// The MCAP reader failed.
    Mcap(McapError),
}

/// The records of a file, streamed with mcap's linear reader. Chunk CRCs are checked before
/// any record of the chunk is given out, so a half-written chunk gives nothing.
pub(super) struct Records {
    path: PathBuf,
    /// Buffered: the reader asks for each record's header and body in turn, a few bytes each
    /// for the many small records (message indexes, the summary).
    file: BufReader<File>,
    reader: LinearReader,
}

impl Records {
    pub(super) fn open(path: &Path) -> Result<Records, RecordError> {
        let file = File::open(path)
            .map_err(|source| RecordError::Open { path: path.to_path_buf(), source })?;
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT);
        Ok(Records {
            path: path.to_path_buf(),
            file: BufReader::with_capacity(READ_PIECE, file),
            reader: LinearReader::new_with_options(options),
        })
    }

    /// The next record, or `None` after the end magic.
    pub(super) fn next_record(&mut self) -> Result<Option<Owned>, Stop> {
        loop {
            let event = match self.reader.next_event() {
                None => return Ok(None),
                Some(Err(e)) => return Err(Stop::Mcap(e)),
                Some(Ok(event)) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(n) => {
                    // Asked again for the rest while the file has it.
                    let buf = self.reader.insert(n.min(READ_PIECE));
                    let read = loop {
                        match self.file.read(buf) {
                            Ok(k) => break k,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            Err(e) => return Err(Stop::Io(e)),
                        }
                    };
                    self.reader.notify_read(read);
                }
                LinearReadEvent::Record { data, opcode } => {
                    let record = mcap::parse_record(opcode, data).map_err(Stop::Mcap)?;
                    return Ok(Some(match record {
                        Record::Header(_) => Owned::Header,
                        Record::Metadata(m) => Owned::Metadata {
                            version: m.metadata.get("version").cloned(),
                            name: m.name,
                        },
                        Record::Schema { header, .. } => {
                            Owned::Schema { id: header.id, name: header.name }
                        }
                        Record::Channel(c) => Owned::Channel {
                            id: c.id,
                            schema_id: c.schema_id,
                            topic: c.topic,
                            message_encoding: c.message_encoding,
                        },
                        Record::Message { header, data } => Owned::Message {
                            channel_id: header.channel_id,
                            sequence: header.sequence,
                            log_time: header.log_time,
                            data: data.into_owned(),
                        },
                        Record::Footer(_) => Owned::Footer,
                        _ => Owned::Other,
                    }));
                }
            }
        }
    }

    /// The error for a stop after `events` events: a truncation when the file ends early.
    pub(super) fn error(&self, stop: Stop, events: u64) -> RecordError {
        let path = self.path.clone();
        match stop {
            Stop::Io(source) => RecordError::Open { path, source },
            Stop::Mcap(McapError::UnexpectedEof) => RecordError::Truncated { path, events },
            Stop::Mcap(source) => RecordError::Mcap { path, events, source },
        }
    }
}
