//! Writing a message: encoded into the recorder's reused buffer, then written as the next
//! message of its channel, logged at its stamp.

use super::Recorder;
use crate::record::{Fixed, RecordError};
use dsloc_hal::{GrayImage, Stamp};
use foxglove::bytes::Bytes;
use foxglove::messages::{RawImage, Timestamp};
use foxglove::Encode;

impl Recorder {
    /// Write `self.buf` as the next message of a channel.
    pub(super) fn write_buf(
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

    pub(super) fn write_fixed(&mut self, kind: Fixed, stamp: Stamp) -> Result<(), RecordError> {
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

    pub(super) fn write_json<T: serde::Serialize>(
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

    pub(super) fn write_protobuf<T: Encode>(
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

    pub(super) fn write_image(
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
pub(super) fn timestamp(stamp: Stamp) -> Timestamp {
    let sec = stamp.0 / 1_000_000_000;
    let nsec = (stamp.0 % 1_000_000_000) as u32;
    match u32::try_from(sec) {
        Ok(sec) => Timestamp::new(sec, nsec),
        Err(_) => Timestamp::MAX,
    }
}
