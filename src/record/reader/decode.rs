//! Decoding each kind of message into the event it is, or into the part of a frame whose
//! images are still to come.

use super::events::{Events, Kind};
use crate::record::{
    Fixed, LaserFrameMsg, OdometryMsg, PoseMsg, RecordError, Recorded, StereoFrameMsg,
    LASER_FRAME_TOPIC, LASER_IMAGE_OFF_TOPIC, LASER_IMAGE_TOPIC, STEREO_FRAME_TOPIC,
    STEREO_LEFT_TOPIC, STEREO_RIGHT_TOPIC,
};
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Odometry, Pose2, Stamp, StereoFrame};
use foxglove::messages::RawImage;
use foxglove::Decode;

/// A frame whose images are still to come.
pub(super) enum Pending {
    Laser { meta: LaserFrameMsg, on: Option<GrayImage> },
    Stereo { meta: StereoFrameMsg, left: Option<GrayImage> },
}

impl Events<'_> {
    /// One message: an event, nothing (a frame's first part, a skipped channel), or an error.
    pub(super) fn message(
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
            Err(reason) => return Err(self.corrupt(&topic, reason.to_string())),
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

pub(super) fn pending_topic(p: &Pending) -> &'static str {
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
