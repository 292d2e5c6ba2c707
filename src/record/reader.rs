//! The reading side: [`Recording`].

use super::{
    Fixed, LaserFrameMsg, OdometryMsg, PoseMsg, RecordError, Recorded, StereoFrameMsg,
    FORMAT_VERSION, JSON_SCHEMA_NAME, LASER_FRAME_TOPIC, LASER_IMAGE_OFF_TOPIC, LASER_IMAGE_TOPIC,
    METADATA_NAME, OLDEST_READABLE_VERSION, STEREO_FRAME_TOPIC, STEREO_LEFT_TOPIC,
    STEREO_RIGHT_TOPIC,
};
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Odometry, Pose2, Stamp, StereoFrame};
use foxglove::messages::RawImage;
use foxglove::Decode;
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// No record of a recording is larger than this (a corrupt length fails instead of
/// allocating it).
const RECORD_LENGTH_LIMIT: usize = 1 << 30;

/// A recording opened for reading. [`Recording::open`] checks that the file is a dsloc
/// recording of a version this build reads; [`Recording::events`] streams it from the disk
/// (one chunk in memory at a time), as often as wanted.
#[derive(Debug, Clone)]
pub struct Recording {
    path: PathBuf,
}

impl Recording {
    /// Open `path`: it must start with the MCAP magic ([`RecordError::NotMcap`]), then the
    /// `dsloc` metadata record ([`RecordError::NotDsloc`]) of version
    /// [`super::FORMAT_VERSION`] ([`RecordError::UnsupportedVersion`]). A file cut before the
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
    /// Any other error (a damaged chunk, a message that does not decode) is also the last
    /// item: the iterator ends after the first error.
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

/// What the event reader needs of a record, owned.
enum Owned {
    Header,
    Metadata { name: String, version: Option<String> },
    Schema { id: u16, name: String },
    Channel { id: u16, schema_id: u16, topic: String, message_encoding: String },
    Message { channel_id: u16, log_time: u64, data: Vec<u8> },
    Footer,
    Other,
}

/// Why reading records stopped.
enum Stop {
    /// The file could not be read.
    Io(std::io::Error),
    /// The MCAP reader failed.
    Mcap(McapError),
}

/// The records of a file, streamed with mcap's linear reader. Chunk CRCs are checked before
/// any record of the chunk is given out, so a half-written chunk gives nothing.
struct Records {
    path: PathBuf,
    file: File,
    reader: LinearReader,
}

impl Records {
    fn open(path: &Path) -> Result<Records, RecordError> {
        let file = File::open(path)
            .map_err(|source| RecordError::Open { path: path.to_path_buf(), source })?;
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT);
        Ok(Records {
            path: path.to_path_buf(),
            file,
            reader: LinearReader::new_with_options(options),
        })
    }

    /// The next record, or `None` after the end magic.
    fn next_record(&mut self) -> Result<Option<Owned>, Stop> {
        loop {
            let event = match self.reader.next_event() {
                None => return Ok(None),
                Some(Err(e)) => return Err(Stop::Mcap(e)),
                Some(Ok(event)) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(n) => {
                    let buf = self.reader.insert(n);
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
    fn error(&self, stop: Stop, events: u64) -> RecordError {
        let path = self.path.clone();
        match stop {
            Stop::Io(source) => RecordError::Open { path, source },
            Stop::Mcap(McapError::UnexpectedEof) => RecordError::Truncated { path, events },
            Stop::Mcap(source) => RecordError::Mcap { path, events, source },
        }
    }
}

/// What a channel carries, from its topic and schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// One of the recorder's own channels.
    Fixed(Fixed),
    /// A [`super::Recorder::json`] channel.
    Json,
    /// Another writer's channel: skipped.
    Foreign,
}

/// A channel as the reader sees it.
#[derive(Debug, Clone)]
struct ChannelInfo {
    topic: String,
    /// What it carries, or why it cannot be read (reported at its first message).
    kind: Result<Kind, String>,
}

/// A frame whose images are still to come.
enum Pending {
    Laser { meta: LaserFrameMsg, on: Option<GrayImage> },
    Stereo { meta: StereoFrameMsg, left: Option<GrayImage> },
}

/// The iterator of [`Recording::events`].
struct Events<'a> {
    path: &'a Path,
    /// Opened at the first `next()`.
    records: Option<Records>,
    done: bool,
    /// Events delivered so far.
    delivered: u64,
    /// Messages read so far (the index of the next one).
    messages: u64,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, ChannelInfo>,
    pending: Option<Pending>,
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
    fn corrupt(&self, topic: &str, reason: impl Into<String>) -> RecordError {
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
                    self.channels.insert(id, ChannelInfo { topic, kind });
                }
                Owned::Message { channel_id, log_time, data } => {
                    let result = self.message(channel_id, log_time, &data);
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

    /// One message: an event, nothing (a frame's first part, a skipped channel), or an error.
    fn message(
        &mut self,
        channel_id: u16,
        log_time: u64,
        data: &[u8],
    ) -> Result<Option<Recorded>, RecordError> {
        let Some(channel) = self.channels.get(&channel_id) else {
            return Err(self.corrupt(&format!("channel {channel_id}"), "unknown channel"));
        };
        let topic = channel.topic.clone();
        let kind = match &channel.kind {
            Ok(kind) => *kind,
            Err(reason) => return Err(self.corrupt(&topic, reason.clone())),
        };
        if matches!(kind, Kind::Foreign) || matches!(kind, Kind::Fixed(f) if f.view_only()) {
            return Ok(None);
        }
        let pending = self.pending.take();
        match (kind, pending) {
            (Kind::Fixed(Fixed::LaserFrame), None) => {
                let meta: LaserFrameMsg = self.json(&topic, data)?;
                self.pending = Some(Pending::Laser { meta, on: None });
                Ok(None)
            }
            (Kind::Fixed(Fixed::StereoFrame), None) => {
                let meta: StereoFrameMsg = self.json(&topic, data)?;
                self.pending = Some(Pending::Stereo { meta, left: None });
                Ok(None)
            }
            (Kind::Fixed(Fixed::LaserImage), Some(Pending::Laser { meta, on: None })) => {
                let image = self.image(&topic, data)?;
                if meta.laser_off {
                    self.pending = Some(Pending::Laser { meta, on: Some(image) });
                    return Ok(None);
                }
                Ok(Some(Recorded::Laser(LaserFrame {
                    meta: FrameMeta { seq: meta.seq, stamp: Stamp(meta.stamp_ns) },
                    laser_on: image,
                    laser_off: None,
                })))
            }
            (Kind::Fixed(Fixed::LaserImageOff), Some(Pending::Laser { meta, on: Some(on) }))
                if meta.laser_off =>
            {
                let off = self.image(&topic, data)?;
                Ok(Some(Recorded::Laser(LaserFrame {
                    meta: FrameMeta { seq: meta.seq, stamp: Stamp(meta.stamp_ns) },
                    laser_on: on,
                    laser_off: Some(off),
                })))
            }
            (Kind::Fixed(Fixed::StereoLeft), Some(Pending::Stereo { meta, left: None })) => {
                let left = self.image(&topic, data)?;
                self.pending = Some(Pending::Stereo { meta, left: Some(left) });
                Ok(None)
            }
            (Kind::Fixed(Fixed::StereoRight), Some(Pending::Stereo { meta, left: Some(left) })) => {
                let right = self.image(&topic, data)?;
                Ok(Some(Recorded::Stereo(StereoFrame {
                    meta: FrameMeta { seq: meta.seq, stamp: Stamp(meta.stamp_ns) },
                    right_stamp: Stamp(meta.right_stamp_ns),
                    left,
                    right,
                })))
            }
            (Kind::Fixed(Fixed::Odometry), None) => {
                let m: OdometryMsg = self.json(&topic, data)?;
                Ok(Some(Recorded::Odometry {
                    step: m.step,
                    mv: m.mv.into(),
                    odometry: Odometry {
                        dz_mm: m.dz_mm,
                        dy_mm: m.dy_mm,
                        dtheta_rad: m.dtheta_rad,
                        stamp: Stamp(m.stamp_ns),
                    },
                }))
            }
            (Kind::Fixed(Fixed::PoseExact), None) => {
                let m: PoseMsg = self.json(&topic, data)?;
                Ok(Some(Recorded::Pose {
                    stamp: Stamp(m.stamp_ns),
                    pose: Pose2 { z_mm: m.z_mm, y_mm: m.y_mm, theta_rad: m.theta_rad },
                    flags: m.flags,
                }))
            }
            (Kind::Fixed(Fixed::TruthPose), None) => {
                let m: PoseMsg = self.json(&topic, data)?;
                let pose = Pose2 { z_mm: m.z_mm, y_mm: m.y_mm, theta_rad: m.theta_rad };
                Ok(Some(Recorded::Truth { stamp: Stamp(m.stamp_ns), pose }))
            }
            (Kind::Json, None) => {
                let value: serde_json::Value = self.json(&topic, data)?;
                Ok(Some(Recorded::Json { topic, stamp: Stamp(log_time), value }))
            }
            (_, Some(p)) => Err(self.corrupt(
                &topic,
                format!("in the middle of a frame: {} expected next", expected_next(&p)),
            )),
            (_, None) => Err(self.corrupt(&topic, "an image without its frame record")),
        }
    }

    fn json<T: serde::de::DeserializeOwned>(
        &self,
        topic: &str,
        data: &[u8],
    ) -> Result<T, RecordError> {
        serde_json::from_slice(data).map_err(|e| self.corrupt(topic, format!("bad JSON: {e}")))
    }

    fn image(&self, topic: &str, data: &[u8]) -> Result<GrayImage, RecordError> {
        let msg = RawImage::decode(data)
            .map_err(|e| self.corrupt(topic, format!("bad foxglove.RawImage: {e}")))?;
        if msg.encoding != "mono8" || msg.step != msg.width {
            return Err(self.corrupt(
                topic,
                format!(
                    "image encoding {:?} with step {} for width {}; expected mono8, step = width",
                    msg.encoding, msg.step, msg.width
                ),
            ));
        }
        GrayImage::from_vec(msg.width, msg.height, Vec::from(msg.data))
            .map_err(|e| self.corrupt(topic, e.to_string()))
    }
}

/// What a channel carries; an error (reported at its first message) for a recorder topic
/// with the wrong schema or encoding, or an unknown dsloc schema.
fn classify(topic: &str, schema: &str, message_encoding: &str) -> Result<Kind, String> {
    if let Some(fixed) = Fixed::ALL.into_iter().find(|f| f.topic() == topic) {
        let (want, kind) = (fixed.schema(), Kind::Fixed(fixed));
        let want_encoding = if want.starts_with("foxglove.") { "protobuf" } else { "json" };
        if schema != want || message_encoding != want_encoding {
            return Err(format!(
                "schema {schema:?} ({message_encoding}); expected {want:?} ({want_encoding})"
            ));
        }
        return Ok(kind);
    }
    if schema == JSON_SCHEMA_NAME {
        if message_encoding != "json" {
            return Err(format!("{JSON_SCHEMA_NAME} in {message_encoding:?}, expected json"));
        }
        return Ok(Kind::Json);
    }
    if schema.starts_with("dsloc.") {
        return Err(format!("unknown dsloc schema {schema:?}"));
    }
    Ok(Kind::Foreign)
}

fn pending_topic(p: &Pending) -> &'static str {
    match p {
        Pending::Laser { .. } => LASER_FRAME_TOPIC,
        Pending::Stereo { .. } => STEREO_FRAME_TOPIC,
    }
}

fn expected_next(p: &Pending) -> &'static str {
    match p {
        Pending::Laser { on: None, .. } => LASER_IMAGE_TOPIC,
        Pending::Laser { on: Some(_), .. } => LASER_IMAGE_OFF_TOPIC,
        Pending::Stereo { left: None, .. } => STEREO_LEFT_TOPIC,
        Pending::Stereo { left: Some(_), .. } => STEREO_RIGHT_TOPIC,
    }
}
