//! The reading side: [`Recording`], opening a file and checking that it is a dsloc recording
//! this build reads. The records, the events and each message's decoding are in the submodules.

use super::{RecordError, Recorded, FORMAT_VERSION, METADATA_NAME, OLDEST_READABLE_VERSION};
use events::Events;
use records::{Owned, Records};
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

mod decode;
mod events;
mod records;

/// A recording opened for reading. [`Recording::open`] checks that the file is a dsloc
/// recording of a version this build reads; [`Recording::events`] streams it from the disk
/// (one chunk in memory at a time), as often as wanted.
#[derive(Debug, Clone)]
pub struct Recording {
    path: PathBuf,
}

impl Recording {
    /// Open `path`: it must start with the MCAP magic ([`RecordError::NotMcap`]), then the
    /// `dsloc` metadata record ([`RecordError::NotDsloc`]) of a version from
    /// [`super::OLDEST_READABLE_VERSION`] to [`super::FORMAT_VERSION`]
    /// ([`RecordError::UnsupportedVersion`]). A file cut before the
    /// end of that record is [`RecordError::Truncated`] with no events; one too short for the
    /// magic (an empty file, say) is [`RecordError::NotMcap`].
    pub fn open(path: &Path) -> Result<Recording, RecordError> {
        let mut file = File::open(path)
            .map_err(|source| RecordError::Open { path: path.to_path_buf(), source })?;
        let mut magic = [0u8; 8];
        let n = read_full(&mut file, &mut magic)
            .map_err(|source| RecordError::Open { path: path.to_path_buf(), source })?;
        if n < magic.len() || magic[..] != *mcap::MAGIC {
            return Err(RecordError::NotMcap { path: path.to_path_buf() });
        }
        drop(file);
        let mut records = Records::open(path)?;
        match records.next_record() {
            Ok(Some(Owned::Header)) => {}
            Ok(Some(_)) => return Err(not_dsloc(path, "the first record is not a header")),
            Ok(None) => return Err(not_dsloc(path, "no records")),
            Err(e) => return Err(records.error(e, 0)),
        }
        match records.next_record() {
            Ok(Some(Owned::Metadata { name, version })) if name == METADATA_NAME => {
                check_version(path, version)?;
            }
            Ok(Some(_)) => {
                return Err(not_dsloc(path, "no dsloc metadata record after the header"))
            }
            Ok(None) => return Err(not_dsloc(path, "no records after the header")),
            Err(e) => return Err(records.error(e, 0)),
        }
        Ok(Recording { path: path.to_path_buf() })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every event of the recording, in the order it was written.
    ///
    /// A file that ends before its footer (its writer was killed or is still writing) gives
    /// every event of every complete chunk, then [`RecordError::Truncated`] as its last item.
    /// Any other error (a damaged chunk, a message that does not decode, a message of a
    /// recorder channel whose predecessors are missing because damage made the reader pass
    /// over their records) is also the last item: the iterator ends after the first error, and
    /// every event before it is one the recorder wrote, in order.
    pub fn events(&self) -> impl Iterator<Item = Result<Recorded, RecordError>> + '_ {
        Events {
            path: &self.path,
            records: None,
            done: false,
            delivered: 0,
            messages: 0,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            pending: None,
        }
    }

    /// Every event, and the error that ended the reading, if one did (a file whose writer was
    /// killed ends with [`RecordError::Truncated`] after its last complete chunk).
    pub fn read_all(&self) -> (Vec<Recorded>, Option<RecordError>) {
        let mut events = Vec::new();
        for item in self.events() {
            match item {
                Ok(e) => events.push(e),
                Err(e) => return (events, Some(e)),
            }
        }
        (events, None)
    }
}

fn not_dsloc(path: &Path, reason: &str) -> RecordError {
    RecordError::NotDsloc { path: path.to_path_buf(), reason: reason.to_string() }
}

fn check_version(path: &Path, version: Option<String>) -> Result<(), RecordError> {
    match version {
        Some(v)
            if v.parse()
                .is_ok_and(|n: u32| (OLDEST_READABLE_VERSION..=FORMAT_VERSION).contains(&n)) =>
        {
            Ok(())
        }
        Some(v) => Err(RecordError::UnsupportedVersion { path: path.to_path_buf(), found: v }),
        None => Err(not_dsloc(path, "the dsloc metadata record has no version")),
    }
}

/// Read until `buf` is full or the end of the file; the number of bytes read.
fn read_full(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}
