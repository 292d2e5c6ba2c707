//! Unit tests of the recorder and the reader: the fixtures they share here, the tests by
//! subject in the submodules.

use super::*;
use dsloc_hal::{FrameMeta, GrayImage};
use std::path::Path;

mod crash;
mod errors;
mod foxglove_view;
mod roundtrip;

/// A `width` × `height` image with pixels from `seed`.
fn image(width: u32, height: u32, seed: u64) -> GrayImage {
    let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let data = (0..width as usize * height as usize)
        .map(|_| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect();
    GrayImage::from_vec(width, height, data).unwrap()
}

fn laser(seq: u64, off: bool) -> LaserFrame {
    LaserFrame {
        meta: FrameMeta { seq, stamp: Stamp(1_000_000_007 * (seq + 1)) },
        laser_on: image(16, 8, seq),
        laser_off: off.then(|| image(16, 8, seq + 1000)),
    }
}

fn stereo(seq: u64) -> StereoFrame {
    StereoFrame {
        meta: FrameMeta { seq, stamp: Stamp(2_000_000_011 * (seq + 1)) },
        right_stamp: Stamp(2_000_000_011 * (seq + 1) + 333),
        left: image(12, 10, seq + 2000),
        right: image(12, 10, seq + 3000),
    }
}

/// Write `events` in order (`Recorded` as the writer's input).
fn write(rec: &mut Recorder, event: &Recorded) {
    match event {
        Recorded::Laser(f) => rec.laser(f).unwrap(),
        Recorded::Stereo(f) => rec.stereo(f).unwrap(),
        Recorded::Odometry { step, mv, odometry } => rec.odometry(*step, mv, odometry).unwrap(),
        Recorded::Pose { stamp, pose, flags } => rec.pose(*stamp, pose, *flags).unwrap(),
        Recorded::Truth { stamp, pose } => rec.truth(*stamp, pose).unwrap(),
        Recorded::Json { topic, stamp, value } => rec.json(topic, *stamp, value).unwrap(),
    }
}

/// One step's worth of events.
fn step_events(step: u64) -> Vec<Recorded> {
    vec![
        Recorded::Laser(laser(step, step.is_multiple_of(2))),
        Recorded::Stereo(stereo(step)),
        Recorded::Odometry {
            step,
            mv: if step.is_multiple_of(2) {
                Move::Translate { mm: 700.0 + step as f64 / 3.0 }
            } else {
                Move::Rotate { rad: 0.1 * std::f64::consts::PI / 3.0 }
            },
            odometry: Odometry {
                dz_mm: 699.123456789 + 1.0 / 7.0,
                dy_mm: -1e-300,
                dtheta_rad: 0.1f64.sin(),
                stamp: Stamp(5_000_000_000 + step),
            },
        },
        Recorded::Pose {
            stamp: Stamp(6_000_000_000 + step),
            pose: Pose2::new(step as f64 * 700.1, -3.25, 1.0 / 3.0),
            flags: 0xdead_beef,
        },
        Recorded::Json {
            topic: "/step".into(),
            stamp: Stamp(7_000_000_000 + step),
            value: serde_json::json!({"step": step, "u_icp": 0.1 + 0.2, "est": [1.0 / 3.0, -0.0]}),
        },
    ]
}

/// Every event of `path`, and the error that ended the reading, if one did.
fn read_all(path: &Path) -> (Vec<Recorded>, Option<RecordError>) {
    Recording::open(path).unwrap().read_all()
}

/// Every message of a finished file, with mcap's own reader: (topic, schema, log time, data).
fn raw_messages(path: &Path) -> Vec<(String, String, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
            (m.channel.topic.clone(), schema, m.log_time, m.data.into_owned())
        })
        .collect()
}

#[test]
fn the_recorder_can_move_to_another_thread() {
    fn send<T: Send>() {}
    send::<Recorder>();
    send::<Recording>();
}
