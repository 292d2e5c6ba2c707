//! Recording and replay: every frame, odometry, estimate and pose of a run in one MCAP file,
//! laid out for the Foxglove app. [`Recorder`] writes, [`Recording`] reads back bit for bit,
//! so that a replay re-runs the localization offline exactly as it ran on the robot.
//!
//! The format (topics and schemas, log times, exact floats, versions, what survives a crash)
//! is in docs/recording.md.

mod error;
mod messages;
mod reader;
mod writer;

#[cfg(test)]
mod tests;

pub use error::RecordError;
use messages::*;
pub use reader::Recording;
pub use writer::Recorder;

use dsloc_hal::{LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};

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
        value: serde_json::Value,
    },
}
