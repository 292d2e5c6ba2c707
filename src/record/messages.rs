//! The recording's own messages (JSON with schemas named `dsloc.*`) and their schemas.

use dsloc_hal::Move;
use serde::{Deserialize, Serialize};

/// The name of the file-level metadata record.
pub(super) const METADATA_NAME: &str = "dsloc";
/// The schema of [`Recorder::json`](super::Recorder::json) messages.
pub(super) const JSON_SCHEMA_NAME: &str = "dsloc.Json";
pub(super) const LASER_FRAME_SCHEMA: &str = "dsloc.LaserFrame";
pub(super) const STEREO_FRAME_SCHEMA: &str = "dsloc.StereoFrame";
pub(super) const ODOMETRY_SCHEMA: &str = "dsloc.Odometry";
pub(super) const POSE_SCHEMA: &str = "dsloc.Pose";

/// Body of `/laser/frame`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LaserFrameMsg {
    pub(super) seq: u64,
    pub(super) stamp_ns: u64,
    /// Whether `/laser/image_off` follows `/laser/image`.
    pub(super) laser_off: bool,
}

/// Body of `/stereo/frame`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StereoFrameMsg {
    pub(super) seq: u64,
    pub(super) stamp_ns: u64,
    pub(super) right_stamp_ns: u64,
}

/// A move, tagged by kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum MoveMsg {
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
pub(super) struct OdometryMsg {
    pub(super) step: u64,
    #[serde(rename = "move")]
    pub(super) mv: MoveMsg,
    #[serde(with = "exact_f64")]
    pub(super) dz_mm: f64,
    #[serde(with = "exact_f64")]
    pub(super) dy_mm: f64,
    #[serde(with = "exact_f64")]
    pub(super) dtheta_rad: f64,
    pub(super) stamp_ns: u64,
}

/// Body of `/pose/exact`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PoseMsg {
    pub(super) stamp_ns: u64,
    #[serde(with = "exact_f64")]
    pub(super) z_mm: f64,
    #[serde(with = "exact_f64")]
    pub(super) y_mm: f64,
    #[serde(with = "exact_f64")]
    pub(super) theta_rad: f64,
    pub(super) flags: u32,
}

/// An `f64` as a JSON number, or where JSON has no number as `"inf"`, `"-inf"`, `"NaN"` (the
/// default NaN) or `"NaN(0x7ff8000000000001)"` (any other NaN, its bits in hex).
pub(super) mod exact_f64 {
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
pub(super) mod json_schema {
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
