//! Recording and replay: every frame, odometry, estimate and pose of a run in one MCAP file.
//!
//! [`Recorder`] writes, [`Recording`] reads back. The file is for the Foxglove app as it is:
//! images, poses and laser profiles use Foxglove's well-known protobuf schemas (from the
//! `foxglove` crate), and everything Foxglove has no schema for is JSON with a JSON schema of
//! ours, named `dsloc.*`, within what Foxglove's schema parser reads. The app itself was not
//! run on it; examples/python/check_mcap.py checks a file as Foxglove reads it, with other
//! MCAP implementations (tests/record_foxglove.rs). The reader rebuilds what was written bit
//! for bit, so that a replay re-runs the localization offline exactly as it ran on the robot.
//!
//! # Topics
//!
//! | topic | schema (encoding) | what |
//! |---|---|---|
//! | `/laser/frame` | `dsloc.LaserFrame` (json) | seq, stamp and whether a laser-off image follows |
//! | `/laser/image` | `foxglove.RawImage` (protobuf) | the laser-on image, `mono8`, frame `laser_camera` |
//! | `/laser/image_off` | `foxglove.RawImage` (protobuf) | the laser-off image, where the device has one |
//! | `/stereo/frame` | `dsloc.StereoFrame` (json) | seq and both images' stamps |
//! | `/stereo/left`, `/stereo/right` | `foxglove.RawImage` (protobuf) | the pair, `mono8` |
//! | `/odometry` | `dsloc.Odometry` (json) | the commanded move and what the encoders measured |
//! | `/pose/exact` | `dsloc.Pose` (json) | a pose in the robot's units (mm, rad) and its flags |
//! | `/pose` | `foxglove.PoseInFrame` (protobuf) | the same pose in frame `map`, metres (REP-103) |
//! | `/tf` | `foxglove.FrameTransform` (protobuf) | the same pose as the transform `map` → `base_link` |
//! | `/laser/points` | `foxglove.PointCloud` (protobuf) | a laser profile in frame `base_link`, metres |
//! | `/truth/pose` | `dsloc.Pose` (json) | the simulator's true pose (world frame, mm, rad), each step; simulated devices only |
//! | any other | `dsloc.Json` (json) | a JSON object, e.g. each step's report ([`Recorder::json`]) |
//!
//! A frame is one `dsloc.*Frame` message followed at once by its images; the images carry the
//! pixels, the JSON message the exact sequence number and stamps. Every message's MCAP log time
//! (and publish time) is the device stamp it carries, in nanoseconds of the device's monotonic
//! clock, so Foxglove's timeline is the robot's. `/odometry` is the exception: the wheel
//! controller keeps a clock of its own (the simulator's starts at zero), so its log time is the
//! host's monotonic clock, the cameras' clock, when the recorder writes it after the move; the
//! controller's stamp is in
//! the message. `/pose`, `/tf` and `/laser/points` are for
//! viewing only (with `/tf`, Foxglove's 3D panel places each laser profile in the map): the
//! reader skips them (the exact pose is `/pose/exact`), as it skips channels of other writers.
//!
//! Floating-point values round-trip exactly: JSON numbers are written in the shortest form that
//! parses back to the same `f64` (serde_json with `float_roundtrip`), and the non-finite values
//! JSON has no number for are written as the strings `"inf"`, `"-inf"`, `"NaN"` and, for a NaN
//! other than the default one, `"NaN(0x…)"` with its bits. The JSON schemas keep to what
//! Foxglove's schema parser reads, one type per field, so those strings are outside them (a pose
//! or odometry is never expected to be anything but finite).
//!
//! # Versions
//!
//! The file starts with an MCAP metadata record named `dsloc` whose `version` is
//! [`FORMAT_VERSION`]; the reader refuses files without it or with a version outside
//! [`OLDEST_READABLE_VERSION`]..=[`FORMAT_VERSION`]. Version 2 added `/truth/pose`, so that a
//! build of version 1 refuses such a file by its version, not by an unknown schema; version 1
//! files read as they did (without truth).
//!
//! # Crashes
//!
//! Chunks are compressed in memory and written whole when they end: at
//! [`Recorder::flush`] (the daemon flushes after every step) or when one reaches
//! [`CHUNK_SIZE`]. Everything written before the last flush is in complete chunks in the
//! kernel's hands and survives a SIGKILL of the process (not a power loss: flushing does not
//! fsync, which could stall the loop on slow storage; [`Recorder::finish`] does). A file whose
//! writer died has no summary and no footer and may end inside a chunk; [`Recording::events`]
//! delivers every event of every complete chunk, then ends with [`RecordError::Truncated`].

mod reader;
mod writer;

#[cfg(test)]
mod tests;

pub use reader::Recording;
pub use writer::Recorder;

use dsloc_hal::{LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Version of the recording format, in the file's `dsloc` metadata record.
pub const FORMAT_VERSION: u32 = 2;
/// The oldest version this build reads.
pub const OLDEST_READABLE_VERSION: u32 = 1;

/// Uncompressed size at which a chunk ends without a flush (one step is ≈ 1.2 MB).
pub const CHUNK_SIZE: u64 = 8 << 20;

/// Topic of the laser frames' sequence numbers and stamps (`dsloc.LaserFrame`).
pub const LASER_FRAME_TOPIC: &str = "/laser/frame";
/// Topic of the laser-on images (`foxglove.RawImage`).
pub const LASER_IMAGE_TOPIC: &str = "/laser/image";
/// Topic of the laser-off images (`foxglove.RawImage`).
pub const LASER_IMAGE_OFF_TOPIC: &str = "/laser/image_off";
/// Topic of the stereo pairs' sequence numbers and stamps (`dsloc.StereoFrame`).
pub const STEREO_FRAME_TOPIC: &str = "/stereo/frame";
/// Topic of the left stereo images (`foxglove.RawImage`).
pub const STEREO_LEFT_TOPIC: &str = "/stereo/left";
/// Topic of the right stereo images (`foxglove.RawImage`).
pub const STEREO_RIGHT_TOPIC: &str = "/stereo/right";
/// Topic of the moves and their odometry (`dsloc.Odometry`).
pub const ODOMETRY_TOPIC: &str = "/odometry";
/// Topic of the poses in mm and rad, with their flags (`dsloc.Pose`).
pub const POSE_EXACT_TOPIC: &str = "/pose/exact";
/// Topic of the poses for Foxglove (`foxglove.PoseInFrame`, frame `map`, metres).
pub const POSE_TOPIC: &str = "/pose";
/// Topic of the poses as transforms `map` → `base_link` for Foxglove (`foxglove.FrameTransform`).
pub const TF_TOPIC: &str = "/tf";
/// Topic of the laser profiles for Foxglove (`foxglove.PointCloud`, frame `base_link`).
pub const LASER_POINTS_TOPIC: &str = "/laser/points";
/// Topic of the simulator's true poses (`dsloc.Pose`, world frame), for calibration.
pub const TRUTH_POSE_TOPIC: &str = "/truth/pose";

/// The topics [`Recorder`] writes itself; [`Recorder::json`] refuses them.
pub const RESERVED_TOPICS: [&str; 12] = [
    LASER_FRAME_TOPIC,
    LASER_IMAGE_TOPIC,
    LASER_IMAGE_OFF_TOPIC,
    STEREO_FRAME_TOPIC,
    STEREO_LEFT_TOPIC,
    STEREO_RIGHT_TOPIC,
    ODOMETRY_TOPIC,
    POSE_EXACT_TOPIC,
    POSE_TOPIC,
    TF_TOPIC,
    LASER_POINTS_TOPIC,
    TRUTH_POSE_TOPIC,
];

/// The channels every recording has, registered (and flushed) when it is created, in the
/// order of [`Fixed::ALL`]; the index is the discriminant. The writer and the reader share it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fixed {
    LaserFrame,
    LaserImage,
    LaserImageOff,
    StereoFrame,
    StereoLeft,
    StereoRight,
    Odometry,
    PoseExact,
    Pose,
    Tf,
    LaserPoints,
    TruthPose,
}

impl Fixed {
    pub(crate) const ALL: [Fixed; 12] = [
        Fixed::LaserFrame,
        Fixed::LaserImage,
        Fixed::LaserImageOff,
        Fixed::StereoFrame,
        Fixed::StereoLeft,
        Fixed::StereoRight,
        Fixed::Odometry,
        Fixed::PoseExact,
        Fixed::Pose,
        Fixed::Tf,
        Fixed::LaserPoints,
        Fixed::TruthPose,
    ];

    pub(crate) fn topic(self) -> &'static str {
        match self {
            Fixed::LaserFrame => LASER_FRAME_TOPIC,
            Fixed::LaserImage => LASER_IMAGE_TOPIC,
            Fixed::LaserImageOff => LASER_IMAGE_OFF_TOPIC,
            Fixed::StereoFrame => STEREO_FRAME_TOPIC,
            Fixed::StereoLeft => STEREO_LEFT_TOPIC,
            Fixed::StereoRight => STEREO_RIGHT_TOPIC,
            Fixed::Odometry => ODOMETRY_TOPIC,
            Fixed::PoseExact => POSE_EXACT_TOPIC,
            Fixed::Pose => POSE_TOPIC,
            Fixed::Tf => TF_TOPIC,
            Fixed::LaserPoints => LASER_POINTS_TOPIC,
            Fixed::TruthPose => TRUTH_POSE_TOPIC,
        }
    }

    /// The schema the channel is written with.
    pub(crate) fn schema(self) -> &'static str {
        match self {
            Fixed::LaserFrame => LASER_FRAME_SCHEMA,
            Fixed::StereoFrame => STEREO_FRAME_SCHEMA,
            Fixed::Odometry => ODOMETRY_SCHEMA,
            Fixed::PoseExact | Fixed::TruthPose => POSE_SCHEMA,
            Fixed::LaserImage | Fixed::LaserImageOff | Fixed::StereoLeft | Fixed::StereoRight => {
                "foxglove.RawImage"
            }
            Fixed::Pose => "foxglove.PoseInFrame",
            Fixed::Tf => "foxglove.FrameTransform",
            Fixed::LaserPoints => "foxglove.PointCloud",
        }
    }

    /// For viewing in Foxglove only: the reader skips it (`/pose/exact` has the exact pose).
    pub(crate) fn view_only(self) -> bool {
        matches!(self, Fixed::Pose | Fixed::Tf | Fixed::LaserPoints)
    }
}

/// How chunks are compressed. Measured with the lab route's 20 simulated steps (two laser
/// images and a stereo pair of 640 × 480, 1.24 MB a step; `write_cost_per_step` in
/// tests/record_roundtrip.rs) on the 2-core target, a step recorded and flushed: zstd level 1
/// in ≈ 4.7 ms to 0.81 MB; LZ4 as slow for 1.14 MB (the sensor noise defeats it); zstd at its
/// default level 3 on worker threads ≈ 25 ms for 0.75 MB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Not compressed (≈ 1.4 ms a step).
    None,
    /// LZ4 at its fastest.
    Lz4,
    /// Zstandard level 1 on the calling thread (the default).
    #[default]
    Zstd,
}

/// One thing read back from a recording, in the order it was written.
#[derive(Debug, Clone, PartialEq)]
pub enum Recorded {
    /// A laser-line frame, exactly as [`Recorder::laser`] got it.
    Laser(LaserFrame),
    /// A stereo pair, exactly as [`Recorder::stereo`] got it.
    Stereo(StereoFrame),
    /// A move and its odometry, as [`Recorder::odometry`] got them.
    Odometry {
        /// The step the move belongs to, as the caller numbered it.
        step: u64,
        /// The move that was commanded.
        mv: Move,
        /// What the encoders measured.
        odometry: Odometry,
    },
    /// A pose, as [`Recorder::pose`] got it.
    Pose {
        /// When the pose holds, on the device clock.
        stamp: Stamp,
        /// The pose, mm and rad, in the robot convention.
        pose: Pose2,
        /// The caller's flags.
        flags: u32,
    },
    /// The simulator's true pose, as [`Recorder::truth`] got it. A replay ignores it.
    Truth {
        /// The stamp of the step's frames.
        stamp: Stamp,
        /// The true pose in the world frame, mm and rad.
        pose: Pose2,
    },
    /// A JSON value, as [`Recorder::json`] got it.
    Json {
        /// The topic it was written on.
        topic: String,
        /// The stamp it was written with (its MCAP log time).
        stamp: Stamp,
        /// The value.
        value: serde_json::Value,
    },
}

/// Writing or reading a recording failed. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created.
    #[error("{path}: cannot create the recording: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file could not be opened or read.
    #[error("{path}: cannot read the recording: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing to the file failed (disk full, I/O error, or an earlier failure on this file).
    #[error("{path}: writing {topic}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The topic being written, or what was being written (`header`, `flush`, `summary`).
        topic: String,
        /// Why.
        source: mcap::McapError,
    },
    /// A message could not be encoded (protobuf or JSON).
    #[error("{path}: {topic}: cannot encode the message: {reason}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Why.
        reason: String,
    },
    /// [`Recorder::json`] was given a topic the recorder writes itself, or an empty one.
    #[error("{path}: topic {topic:?} is reserved for the recorder's own messages")]
    ReservedTopic {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
    },
    /// The file is not an MCAP file (it does not start with the MCAP magic).
    #[error("{path}: not an MCAP file")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file is MCAP but not a dsloc recording (no `dsloc` metadata record at its start).
    #[error("{path}: not a dsloc recording: {reason}")]
    NotDsloc {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The recording is of a format version this build does not read.
    #[error(
        "{path}: dsloc recording format version {found:?}; this build reads versions {OLDEST_READABLE_VERSION} to {FORMAT_VERSION}"
    )]
    UnsupportedVersion {
        /// The file.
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
        /// The file.
        path: PathBuf,
        /// How many events were delivered before the end.
        events: u64,
    },
    /// The MCAP structure is damaged somewhere other than at a truncated end (bad CRC, bad
    /// record). Reading stops there.
    #[error("{path}: damaged MCAP data after {events} events: {source}")]
    Mcap {
        /// The file.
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
        /// The file.
        path: PathBuf,
        /// The message's index in the file, counting every message from 0 in file order.
        index: u64,
        /// The message's topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
}

/// The name of the file-level metadata record.
const METADATA_NAME: &str = "dsloc";
/// The schema of [`Recorder::json`] messages.
const JSON_SCHEMA_NAME: &str = "dsloc.Json";
const LASER_FRAME_SCHEMA: &str = "dsloc.LaserFrame";
const STEREO_FRAME_SCHEMA: &str = "dsloc.StereoFrame";
const ODOMETRY_SCHEMA: &str = "dsloc.Odometry";
const POSE_SCHEMA: &str = "dsloc.Pose";

/// Body of `/laser/frame`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LaserFrameMsg {
    seq: u64,
    stamp_ns: u64,
    /// Whether `/laser/image_off` follows `/laser/image`.
    laser_off: bool,
}

/// Body of `/stereo/frame`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StereoFrameMsg {
    seq: u64,
    stamp_ns: u64,
    right_stamp_ns: u64,
}

/// A move, tagged by kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum MoveMsg {
    Translate {
        #[serde(with = "exact_f64")]
        mm: f64,
    },
    Rotate {
        #[serde(with = "exact_f64")]
        rad: f64,
    },
}

impl From<Move> for MoveMsg {
    fn from(mv: Move) -> Self {
        match mv {
            Move::Translate { mm } => MoveMsg::Translate { mm },
            Move::Rotate { rad } => MoveMsg::Rotate { rad },
        }
    }
}

impl From<MoveMsg> for Move {
    fn from(mv: MoveMsg) -> Self {
        match mv {
            MoveMsg::Translate { mm } => Move::Translate { mm },
            MoveMsg::Rotate { rad } => Move::Rotate { rad },
        }
    }
}

/// Body of `/odometry`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OdometryMsg {
    step: u64,
    #[serde(rename = "move")]
    mv: MoveMsg,
    #[serde(with = "exact_f64")]
    dz_mm: f64,
    #[serde(with = "exact_f64")]
    dy_mm: f64,
    #[serde(with = "exact_f64")]
    dtheta_rad: f64,
    stamp_ns: u64,
}

/// Body of `/pose/exact`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseMsg {
    stamp_ns: u64,
    #[serde(with = "exact_f64")]
    z_mm: f64,
    #[serde(with = "exact_f64")]
    y_mm: f64,
    #[serde(with = "exact_f64")]
    theta_rad: f64,
    flags: u32,
}

/// An `f64` as a JSON number, or where JSON has no number as `"inf"`, `"-inf"`, `"NaN"` (the
/// default NaN) or `"NaN(0x7ff8000000000001)"` (any other NaN, its bits in hex).
mod exact_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else if v.is_nan() && v.to_bits() == f64::NAN.to_bits() {
            s.serialize_str("NaN")
        } else if v.is_nan() {
            s.serialize_str(&format!("NaN(0x{:016x})", v.to_bits()))
        } else if *v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(v) => Ok(v),
            Repr::Text(t) => match t.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => t
                    .strip_prefix("NaN(0x")
                    .and_then(|hex| hex.strip_suffix(')'))
                    .filter(|hex| hex.len() == 16)
                    .and_then(|hex| u64::from_str_radix(hex, 16).ok())
                    .map(f64::from_bits)
                    .filter(|v| v.is_nan())
                    .ok_or_else(|| serde::de::Error::custom(format!("{t:?} is not a number"))),
            },
        }
    }
}

/// JSON schemas of the dsloc channels (draft 2020-12), for Foxglove and other readers.
///
/// They keep to what Foxglove's JSON-schema parser maps to fields (it refuses the channel
/// otherwise): an object at the root and in every nested object, with `properties`, each of
/// one `type` (`boolean`, `integer`, `number`, `string`, `object`, `array`) and `oneOf` only
/// for numeric constants; `anyOf`, `enum` and the like it ignores. So a float is
/// `"type": "number"`: the strings a value that is not finite is written as (`"inf"`,
/// `"-inf"`, `"NaN"`, `"NaN(0x…)"`; never expected in a pose or odometry) are outside the
/// schemas, and such a message fails a validation against them, as Foxglove could not plot it.
mod json_schema {
    /// A float (module docs: the non-finite values).
    macro_rules! num {
        () => {
            r#"{"type": "number"}"#
        };
    }
    macro_rules! stamp {
        () => {
            r#"{"type": "integer", "minimum": 0, "description": "ns, device monotonic clock"}"#
        };
    }
    macro_rules! draft {
        () => {
            r#""$schema": "https://json-schema.org/draft/2020-12/schema","#
        };
    }

    pub const LASER_FRAME: &str = concat!(
        r#"{"#,
        draft!(),
        r#" "title": "dsloc.LaserFrame", "type": "object", "additionalProperties": false,
"description": "A laser-line frame; its images follow on /laser/image (and /laser/image_off).",
"required": ["seq", "stamp_ns", "laser_off"], "properties": {
"seq": {"type": "integer", "minimum": 0},
"stamp_ns": "#,
        stamp!(),
        r#",
"laser_off": {"type": "boolean", "description": "whether /laser/image_off follows"}}}"#
    );

    pub const STEREO_FRAME: &str = concat!(
        r#"{"#,
        draft!(),
        r#" "title": "dsloc.StereoFrame", "type": "object", "additionalProperties": false,
"description": "A stereo pair; its images follow on /stereo/left and /stereo/right.",
"required": ["seq", "stamp_ns", "right_stamp_ns"], "properties": {
"seq": {"type": "integer", "minimum": 0},
"stamp_ns": "#,
        stamp!(),
        r#",
"right_stamp_ns": "#,
        stamp!(),
        r#"}}"#
    );

    pub const ODOMETRY: &str = concat!(
        r#"{"#,
        draft!(),
        r#" "title": "dsloc.Odometry", "type": "object", "additionalProperties": false,
"description": "A commanded move and the odometry the wheel encoders measured over it, in the robot frame at the move's start (z forward, y left, theta CCW).",
"required": ["step", "move", "dz_mm", "dy_mm", "dtheta_rad", "stamp_ns"], "properties": {
"step": {"type": "integer", "minimum": 0},
"move": {"type": "object", "additionalProperties": false, "required": ["kind"],
 "description": "translate: mm along z; rotate: rad CCW",
 "properties": {"kind": {"type": "string", "enum": ["translate", "rotate"]}, "mm": "#,
        num!(),
        r#", "rad": "#,
        num!(),
        r#"},
 "anyOf": [
  {"properties": {"kind": {"const": "translate"}}, "required": ["mm"], "not": {"required": ["rad"]}},
  {"properties": {"kind": {"const": "rotate"}}, "required": ["rad"], "not": {"required": ["mm"]}}]},
"dz_mm": "#,
        num!(),
        r#",
"dy_mm": "#,
        num!(),
        r#",
"dtheta_rad": "#,
        num!(),
        r#",
"stamp_ns": "#,
        stamp!(),
        r#"}}"#
    );

    pub const POSE: &str = concat!(
        r#"{"#,
        draft!(),
        r#" "title": "dsloc.Pose", "type": "object", "additionalProperties": false,
"description": "A pose (map frame; /truth/pose: the simulator's world frame) in the robot convention: z forward, y left (mm), theta CCW (rad).",
"required": ["stamp_ns", "z_mm", "y_mm", "theta_rad", "flags"], "properties": {
"stamp_ns": "#,
        stamp!(),
        r#",
"z_mm": "#,
        num!(),
        r#",
"y_mm": "#,
        num!(),
        r#",
"theta_rad": "#,
        num!(),
        r#",
"flags": {"type": "integer", "minimum": 0, "maximum": 4294967295}}}"#
    );

    pub const JSON: &str = concat!(
        r#"{"#,
        draft!(),
        r#" "title": "dsloc.Json", "type": "object", "properties": {},
"description": "A JSON object written by dsloc (e.g. each step's report), of any members; the MCAP log time is the stamp."}"#
    );
}
