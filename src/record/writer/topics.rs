//! What each kind of event becomes: the methods of [`Recorder`] that record one, each on its
//! topics.

use super::encode::timestamp;
use super::Recorder;
use crate::record::{
    Fixed, LaserFrameMsg, OdometryMsg, PoseMsg, RecordError, StereoFrameMsg, RESERVED_TOPICS,
};
use dsloc_hal::{LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};
use foxglove::bytes::Bytes;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{
    FrameTransform, PackedElementField, PointCloud, Pose, PoseInFrame, Quaternion, Vector3,
};

/// Frame of the laser camera's images.
const LASER_CAMERA_FRAME: &str = "laser_camera";
/// Frames of the stereo cameras' images.
const STEREO_LEFT_FRAME: &str = "stereo_left";
const STEREO_RIGHT_FRAME: &str = "stereo_right";
/// Frame of the poses.
const MAP_FRAME: &str = "map";
/// Frame of the laser profiles: the robot.
const ROBOT_FRAME: &str = "base_link";

impl Recorder {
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
    /// ([`RESERVED_TOPICS`]) and the empty topic are refused, and so is a value that is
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
        let channel = self.json_channel(topic)?;
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, value).map_err(|e| self.encode_error(topic, e))?;
        let sequence = channel.sequence.wrapping_add(1);
        self.write_buf(channel.id, sequence, stamp, topic)?;
        if let Some(c) = self.json.get_mut(topic) {
            c.sequence = sequence;
        }
        Ok(())
    }
}

fn identity_pose() -> Pose {
    Pose {
        position: Some(Vector3 { x: 0.0, y: 0.0, z: 0.0 }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
    }
}
