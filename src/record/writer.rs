//! The writing side: [`Recorder`] and the file's life: created with every channel, flushed,
//! finished. The messages of each topic and their encoding are in the submodules.

use super::{Compression, Fixed, RecordError, CHUNK_SIZE, FORMAT_VERSION, METADATA_NAME};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

mod channels;
mod encode;
mod topics;

/// A channel of the file: its MCAP id and the sequence number of its last message.
#[derive(Debug, Clone, Copy)]
struct Channel {
    id: u16,
    sequence: u32,
}

/// Writes one recording (module docs: the topics and what survives a crash).
///
/// Every method writes into the current chunk in memory (compressing as it goes) and returns;
/// only [`Recorder::flush`], a chunk reaching [`CHUNK_SIZE`] and [`Recorder::finish`] write
/// to the file. Dropping a recorder without [`Recorder::finish`] still writes the summary, but
/// reports no error.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    /// The channels of [`Fixed::ALL`], by index.
    fixed: Vec<Channel>,
    /// The channels of [`Recorder::json`], by topic.
    json: HashMap<String, Channel>,
    /// The schema id of `dsloc.Json`, once registered.
    json_schema: Option<u16>,
    /// Encoding buffer, reused.
    buf: Vec<u8>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("path", &self.path).finish_non_exhaustive()
    }
}

impl Recorder {
    /// Create (or truncate) `path` and start a recording compressed with zstd level 1, the
    /// default. The header, the `dsloc` metadata record and every channel are on disk when
    /// this returns.
    pub fn create(path: &Path) -> Result<Recorder, RecordError> {
        Self::create_with(path, Compression::default())
    }

    /// [`Recorder::create`] with a choice of compression.
    pub fn create_with(path: &Path, compression: Compression) -> Result<Recorder, RecordError> {
        let file = File::create(path)
            .map_err(|source| RecordError::Create { path: path.to_path_buf(), source })?;
        // Level 1 for zstd (0 would mean its default, 3), the fastest level for LZ4; zstd on
        // the calling thread: worker threads only add overhead at one chunk a step on 2 cores.
        let (compression, level) = match compression {
            Compression::None => (None, 0),
            Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
            Compression::Zstd => (Some(mcap::Compression::Zstd), 1),
        };
        // Without seeking, chunks are compressed into memory and written whole when they end,
        // so the file never holds a chunk whose header is still a placeholder.
        let options = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(level)
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE))
            .disable_seeking(true)
            .library(format!("dsloc {} / {}", env!("CARGO_PKG_VERSION"), mcap::LIBRARY_IDENTIFIER));
        let write_err = |topic: &str, source| RecordError::Write {
            path: path.to_path_buf(),
            topic: topic.to_string(),
            source,
        };
        let mut writer = options
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| write_err("header", e))?;
        let metadata = BTreeMap::from([
            ("version".to_string(), FORMAT_VERSION.to_string()),
            ("writer".to_string(), format!("dsloc {}", env!("CARGO_PKG_VERSION"))),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata { name: METADATA_NAME.into(), metadata })
            .map_err(|e| write_err("metadata", e))?;
        let mut fixed = Vec::with_capacity(Fixed::ALL.len());
        for kind in Fixed::ALL {
            let spec = kind.spec();
            let schema_id = if spec.schema_name.is_empty() {
                0
            } else {
                writer
                    .add_schema(&spec.schema_name, &spec.schema_encoding, &spec.schema)
                    .map_err(|e| write_err(spec.topic, e))?
            };
            let id = writer
                .add_channel(schema_id, spec.topic, &spec.message_encoding, &BTreeMap::new())
                .map_err(|e| write_err(spec.topic, e))?;
            fixed.push(Channel { id, sequence: 0 });
        }
        writer.flush().map_err(|e| write_err("flush", e))?;
        Ok(Recorder {
            path: path.to_path_buf(),
            writer,
            fixed,
            json: HashMap::new(),
            json_schema: None,
            buf: Vec::with_capacity(1 << 20),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// End the current chunk and hand everything written so far to the kernel, so that it
    /// survives a SIGKILL of the process (no fsync: not a power loss). The daemon calls it
    /// once per step; the cost is writing the chunk, compressed as it was recorded.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.writer.flush().map_err(|e| self.write_error("flush", e))
    }

    /// End the recording: the last chunk, the summary (indexes and statistics, for fast
    /// seeking in Foxglove) and the footer, then fsync the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.writer.finish().map_err(|e| self.write_error("summary", e))?;
        let path = self.path.clone();
        let file = self.writer.into_inner().into_inner().map_err(|e| RecordError::Write {
            path: path.clone(),
            topic: "summary".into(),
            source: mcap::McapError::Io(e.into_error()),
        })?;
        file.sync_all().map_err(|e| RecordError::Write {
            path,
            topic: "fsync".into(),
            source: mcap::McapError::Io(e),
        })
    }

    fn write_error(&self, topic: &str, source: mcap::McapError) -> RecordError {
        RecordError::Write { path: self.path.clone(), topic: topic.to_string(), source }
    }

    fn encode_error(&self, topic: &str, e: impl std::fmt::Display) -> RecordError {
        RecordError::Encode {
            path: self.path.clone(),
            topic: topic.to_string(),
            reason: e.to_string(),
        }
    }
}
