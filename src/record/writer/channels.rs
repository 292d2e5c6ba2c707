//! The channels of a recording: the schema and message encoding each fixed channel is
//! registered with, and a [`Recorder::json`] topic's channel, registered at its first message.

use super::{Channel, Recorder};
use crate::record::{
    json_schema, Fixed, RecordError, JSON_SCHEMA_NAME, LASER_FRAME_SCHEMA, ODOMETRY_SCHEMA,
    POSE_SCHEMA, STEREO_FRAME_SCHEMA,
};
use foxglove::messages::{FrameTransform, PointCloud, PoseInFrame, RawImage};
use foxglove::Encode;
use std::collections::BTreeMap;

/// A schema and the encoding of the messages that follow it.
pub(super) struct ChannelSpec {
    pub(super) topic: &'static str,
    pub(super) schema_name: String,
    pub(super) schema_encoding: String,
    pub(super) schema: Vec<u8>,
    pub(super) message_encoding: String,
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
    pub(super) fn spec(self) -> ChannelSpec {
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

impl Recorder {
    /// The channel of `topic` for [`Recorder::json`], registered at its first message (and
    /// the `dsloc.Json` schema at the first of any topic).
    pub(super) fn json_channel(&mut self, topic: &str) -> Result<Channel, RecordError> {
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
        Ok(channel)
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
