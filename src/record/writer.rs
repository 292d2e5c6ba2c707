//! The writing side: [`Recorder`].

use super::{
    json_schema, Compression, Fixed, LaserFrameMsg, OdometryMsg, PoseMsg, RecordError,
    StereoFrameMsg, CHUNK_SIZE, FORMAT_VERSION, JSON_SCHEMA_NAME, LASER_FRAME_SCHEMA,
    METADATA_NAME, ODOMETRY_SCHEMA, POSE_SCHEMA, RESERVED_TOPICS, STEREO_FRAME_SCHEMA,
};
use dsloc_hal::{GrayImage, LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};
use foxglove::bytes::Bytes;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{
    FrameTransform, PackedElementField, PointCloud, Pose, PoseInFrame, Quaternion, RawImage,
    Timestamp, Vector3,
};
use foxglove::Encode;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Frame of the laser camera's images.
const LASER_CAMERA_FRAME: &str = "laser_camera";
/// Frames of the stereo cameras' images.
const STEREO_LEFT_FRAME: &str = "stereo_left";
const STEREO_RIGHT_FRAME: &str = "stereo_right";
/// Frame of the poses.
const MAP_FRAME: &str = "map";
/// Frame of the laser profiles: the robot.
const ROBOT_FRAME: &str = "base_link";

/// A schema and the encoding of the messages that follow it.
struct ChannelSpec {
    topic: &'static str,
    schema_name: String,
    schema_encoding: String,
    schema: Vec<u8>,
    message_encoding: String,
}

fn foxglove_spec<T: Encode>(topic: &'static str) -> ChannelSpec {
    let (schema_name, schema_encoding, schema) = match T::get_schema() {
        Some(s) => (s.name, s.encoding, s.data.into_owned()),
        None => (String::new(), String::new(), Vec::new()),
    };
    ChannelSpec {
        topic,
        schema_name,
        schema_encoding,
        schema,
        message_encoding: T::get_message_encoding(),
    }
}

fn json_spec(topic: &'static str, name: &str, schema: &str) -> ChannelSpec {
    ChannelSpec {
        topic,
        schema_name: name.to_string(),
        schema_encoding: "jsonschema".to_string(),
        schema: schema.as_bytes().to_vec(),
        message_encoding: "json".to_string(),
    }
}

impl Fixed {
    fn spec(self) -> ChannelSpec {
        let topic = self.topic();
        match self {
            Fixed::LaserFrame => json_spec(topic, LASER_FRAME_SCHEMA, json_schema::LASER_FRAME),
            Fixed::StereoFrame => json_spec(topic, STEREO_FRAME_SCHEMA, json_schema::STEREO_FRAME),
            Fixed::Odometry => json_spec(topic, ODOMETRY_SCHEMA, json_schema::ODOMETRY),
            Fixed::PoseExact | Fixed::TruthPose => json_spec(topic, POSE_SCHEMA, json_schema::POSE),
            Fixed::LaserImage | Fixed::LaserImageOff | Fixed::StereoLeft | Fixed::StereoRight => {
                foxglove_spec::<RawImage>(topic)
            }
            Fixed::Pose => foxglove_spec::<PoseInFrame>(topic),
            Fixed::Tf => foxglove_spec::<FrameTransform>(topic),
            Fixed::LaserPoints => foxglove_spec::<PointCloud>(topic),
        }
    }
}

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

    /// Record a laser-line frame: `/laser/frame`, then the laser-on image on `/laser/image`
    /// and, when the frame has one, the laser-off image on `/laser/image_off`.
    pub fn laser(&mut self, frame: &LaserFrame) -> Result<(), RecordError> {
        let stamp = frame.meta.stamp;
        let msg = LaserFrameMsg {
            seq: frame.meta.seq,
            stamp_ns: stamp.0,
            laser_off: frame.laser_off.is_some(),
        };
        self.write_json(Fixed::LaserFrame, stamp, &msg)?;
        self.write_image(Fixed::LaserImage, stamp, LASER_CAMERA_FRAME, &frame.laser_on)?;
        if let Some(off) = &frame.laser_off {
            self.write_image(Fixed::LaserImageOff, stamp, LASER_CAMERA_FRAME, off)?;
        }
        Ok(())
    }

    /// Record a stereo pair: `/stereo/frame`, then `/stereo/left` and `/stereo/right` (the
    /// right image stamped with its own time).
    pub fn stereo(&mut self, frame: &StereoFrame) -> Result<(), RecordError> {
        let stamp = frame.meta.stamp;
        let msg = StereoFrameMsg {
            seq: frame.meta.seq,
            stamp_ns: stamp.0,
            right_stamp_ns: frame.right_stamp.0,
        };
        self.write_json(Fixed::StereoFrame, stamp, &msg)?;
        self.write_image(Fixed::StereoLeft, stamp, STEREO_LEFT_FRAME, &frame.left)?;
        self.write_image(Fixed::StereoRight, frame.right_stamp, STEREO_RIGHT_FRAME, &frame.right)
    }

    /// Record the move of step `step` and the odometry measured over it, on `/odometry`,
    /// logged now on the host's monotonic clock (the controller's stamp is on its own clock).
    pub fn odometry(&mut self, step: u64, mv: &Move, odo: &Odometry) -> Result<(), RecordError> {
        let msg = OdometryMsg {
            step,
            mv: (*mv).into(),
            dz_mm: odo.dz_mm,
            dy_mm: odo.dy_mm,
            dtheta_rad: odo.dtheta_rad,
            stamp_ns: odo.stamp.0,
        };
        self.write_json(Fixed::Odometry, dsloc_hal::clock::now(), &msg)
    }

    /// Record a pose of the robot in the map (mm, rad; Z forward, Y left, θ CCW) with the
    /// caller's flags: exactly on `/pose/exact`, and for Foxglove on `/pose` as a
    /// `foxglove.PoseInFrame` in frame `map` (metres, x = Z, y = Y, yaw θ about z) and on
    /// `/tf` as the transform `map` → `base_link`. Record the one pose the robot believes,
    /// once a step; estimates belong in [`Recorder::json`].
    pub fn pose(&mut self, stamp: Stamp, pose: &Pose2, flags: u32) -> Result<(), RecordError> {
        let msg = PoseMsg {
            stamp_ns: stamp.0,
            z_mm: pose.z_mm,
            y_mm: pose.y_mm,
            theta_rad: pose.theta_rad,
            flags,
        };
        self.write_json(Fixed::PoseExact, stamp, &msg)?;
        let (s, c) = (pose.theta_rad / 2.0).sin_cos();
        let position = Vector3 { x: pose.z_mm / 1000.0, y: pose.y_mm / 1000.0, z: 0.0 };
        let orientation = Quaternion { x: 0.0, y: 0.0, z: s, w: c };
        let msg = PoseInFrame {
            timestamp: Some(timestamp(stamp)),
            frame_id: MAP_FRAME.to_string(),
            pose: Some(Pose { position: Some(position), orientation: Some(orientation) }),
        };
        self.write_protobuf(Fixed::Pose, stamp, &msg)?;
        let msg = FrameTransform {
            timestamp: Some(timestamp(stamp)),
            parent_frame_id: MAP_FRAME.to_string(),
            child_frame_id: ROBOT_FRAME.to_string(),
            translation: Some(position),
            rotation: Some(orientation),
        };
        self.write_protobuf(Fixed::Tf, stamp, &msg)
    }

    /// Record the simulator's true pose (world frame, mm, rad) on `/truth/pose`, stamped as
    /// the step's frames: the ground truth a calibration fits the error models against.
    pub fn truth(&mut self, stamp: Stamp, pose: &Pose2) -> Result<(), RecordError> {
        let msg = PoseMsg {
            stamp_ns: stamp.0,
            z_mm: pose.z_mm,
            y_mm: pose.y_mm,
            theta_rad: pose.theta_rad,
            flags: 0,
        };
        self.write_json(Fixed::TruthPose, stamp, &msg)
    }

    /// Record a laser profile, points `(z_mm, y_mm)` in the robot frame (forward, left), as a
    /// `foxglove.PointCloud` on `/laser/points` in frame `base_link` (metres, x forward, y
    /// left, z = 0; `float32` fields x, y, z), for Foxglove's 3D panel. For viewing only: the
    /// reader does not return it (a replay recomputes the profile from the frames).
    pub fn laser_points(
        &mut self,
        stamp: Stamp,
        points_mm: &[(f64, f64)],
    ) -> Result<(), RecordError> {
        let mut data = Vec::with_capacity(points_mm.len() * 12);
        for &(z, y) in points_mm {
            for v in [z / 1000.0, y / 1000.0, 0.0] {
                data.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
        let field = |name: &str, offset| PackedElementField {
            name: name.to_string(),
            offset,
            r#type: NumericType::Float32 as i32,
        };
        let msg = PointCloud {
            timestamp: Some(timestamp(stamp)),
            frame_id: ROBOT_FRAME.to_string(),
            pose: Some(identity_pose()),
            point_stride: 12,
            fields: vec![field("x", 0), field("y", 4), field("z", 8)],
            data: Bytes::from(data),
        };
        self.write_protobuf(Fixed::LaserPoints, stamp, &msg)
    }

    /// Record a JSON object on `topic`, its own channel (schema `dsloc.Json`), logged at
    /// `stamp`: each step's report, say. The topics of the recorder itself
    /// ([`super::RESERVED_TOPICS`]) and the empty topic are refused, and so is a value that is
    /// not an object ([`RecordError::Encode`]): Foxglove reads JSON messages with a schema only
    /// as objects.
    pub fn json(
        &mut self,
        topic: &str,
        stamp: Stamp,
        value: &serde_json::Value,
    ) -> Result<(), RecordError> {
        if topic.is_empty() || RESERVED_TOPICS.contains(&topic) {
            return Err(RecordError::ReservedTopic {
                path: self.path.clone(),
                topic: topic.to_string(),
            });
        }
        if !value.is_object() {
            return Err(self.encode_error(
                topic,
                "a dsloc.Json message must be a JSON object (Foxglove reads no other)",
            ));
        }
        let channel = match self.json.get(topic) {
            Some(&channel) => channel,
            None => {
                let schema_id = match self.json_schema {
                    Some(id) => id,
                    None => {
                        let id = self
                            .writer
                            .add_schema(
                                JSON_SCHEMA_NAME,
                                "jsonschema",
                                json_schema::JSON.as_bytes(),
                            )
                            .map_err(|e| self.write_error(topic, e))?;
                        self.json_schema = Some(id);
                        id
                    }
                };
                let id = self
                    .writer
                    .add_channel(schema_id, topic, "json", &BTreeMap::new())
                    .map_err(|e| self.write_error(topic, e))?;
                let channel = Channel { id, sequence: 0 };
                self.json.insert(topic.to_string(), channel);
                channel
            }
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, value).map_err(|e| self.encode_error(topic, e))?;
        let sequence = channel.sequence.wrapping_add(1);
        self.write_buf(channel.id, sequence, stamp, topic)?;
        if let Some(c) = self.json.get_mut(topic) {
            c.sequence = sequence;
        }
        Ok(())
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

    /// Write `self.buf` as the next message of a channel.
    fn write_buf(
        &mut self,
        channel_id: u16,
        sequence: u32,
        stamp: Stamp,
        topic: &str,
    ) -> Result<(), RecordError> {
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: stamp.0,
            publish_time: stamp.0,
        };
        let result = self.writer.write_to_known_channel(&header, &self.buf);
        result.map_err(|e| self.write_error(topic, e))
    }

    fn write_fixed(&mut self, kind: Fixed, stamp: Stamp) -> Result<(), RecordError> {
        let topic = kind.topic();
        let Some(channel) = self.fixed.get_mut(kind as usize) else {
            return Err(RecordError::Encode {
                path: self.path.clone(),
                topic: topic.into(),
                reason: "channel not registered".into(),
            });
        };
        channel.sequence = channel.sequence.wrapping_add(1);
        let (id, sequence) = (channel.id, channel.sequence);
        self.write_buf(id, sequence, stamp, topic)
    }

    fn write_json<T: serde::Serialize>(
        &mut self,
        kind: Fixed,
        stamp: Stamp,
        msg: &T,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg)
            .map_err(|e| self.encode_error(kind.topic(), e))?;
        self.write_fixed(kind, stamp)
    }

    fn write_protobuf<T: Encode>(
        &mut self,
        kind: Fixed,
        stamp: Stamp,
        msg: &T,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        if let Some(len) = msg.encoded_len() {
            self.buf.reserve(len);
        }
        msg.encode(&mut self.buf).map_err(|e| self.encode_error(kind.topic(), e))?;
        self.write_fixed(kind, stamp)
    }

    fn write_image(
        &mut self,
        kind: Fixed,
        stamp: Stamp,
        frame_id: &str,
        image: &GrayImage,
    ) -> Result<(), RecordError> {
        let msg = RawImage {
            timestamp: Some(timestamp(stamp)),
            frame_id: frame_id.to_string(),
            width: image.width(),
            height: image.height(),
            encoding: "mono8".to_string(),
            step: image.width(),
            data: Bytes::copy_from_slice(image.as_slice()),
        };
        self.write_protobuf(kind, stamp, &msg)
    }
}

/// A device stamp as a protobuf timestamp (seconds saturate past year 2106 of the device
/// clock; the exact stamp is in the MCAP log time and the dsloc messages).
fn timestamp(stamp: Stamp) -> Timestamp {
    let sec = stamp.0 / 1_000_000_000;
    let nsec = (stamp.0 % 1_000_000_000) as u32;
    match u32::try_from(sec) {
        Ok(sec) => Timestamp::new(sec, nsec),
        Err(_) => Timestamp::MAX,
    }
}

fn identity_pose() -> Pose {
    Pose {
        position: Some(Vector3 { x: 0.0, y: 0.0, z: 0.0 }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
    }
}

#[cfg(test)]
mod fixed_tests {
    use super::Fixed;

    #[test]
    fn every_channel_is_written_with_the_schema_the_reader_expects() {
        for f in Fixed::ALL {
            let spec = f.spec();
            assert_eq!(spec.topic, f.topic());
            assert_eq!(spec.schema_name, f.schema(), "{f:?}");
            let encoding = if f.schema().starts_with("foxglove.") { "protobuf" } else { "json" };
            assert_eq!(spec.message_encoding, encoding, "{f:?}");
        }
    }
}
