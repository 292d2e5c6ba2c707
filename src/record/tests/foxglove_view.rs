//! The file as Foxglove reads it: its messages, its summary and the dsloc JSON schemas.

use super::*;
use foxglove::messages::{FrameTransform, PointCloud, PoseInFrame, RawImage};
use foxglove::Decode;

#[test]
fn foxglove_messages_carry_the_device_time_and_metres() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fox.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let frame = laser(3, true);
    rec.laser(&frame).unwrap();
    rec.stereo(&stereo(4)).unwrap();
    let theta = 60f64.to_radians();
    rec.pose(Stamp(12_345_678_901), &Pose2::new(1200.0, -300.0, theta), 1).unwrap();
    rec.laser_points(Stamp(77), &[(1000.0, 250.0), (2000.0, -500.0)]).unwrap();
    rec.finish().unwrap();

    let msgs = raw_messages(&path);
    let topics: Vec<&str> = msgs.iter().map(|m| m.0.as_str()).collect();
    assert_eq!(
        topics,
        [
            "/laser/frame",
            "/laser/image",
            "/laser/image_off",
            "/stereo/frame",
            "/stereo/left",
            "/stereo/right",
            "/pose/exact",
            "/pose",
            "/tf",
            "/laser/points"
        ]
    );
    let (_, schema, log_time, data) = &msgs[1];
    assert_eq!((schema.as_str(), *log_time), ("foxglove.RawImage", frame.meta.stamp.0));
    let img = RawImage::decode(data.as_slice()).unwrap();
    assert_eq!((img.width, img.height, img.step, img.encoding.as_str()), (16, 8, 16, "mono8"));
    assert_eq!(&img.data[..], frame.laser_on.as_slice());
    let ts = img.timestamp.unwrap();
    assert_eq!(ts.total_nanos(), frame.meta.stamp.0);
    assert_eq!(msgs[5].2, stereo(4).right_stamp.0, "the right image at its own time");

    let (_, schema, log_time, data) = &msgs[7];
    assert_eq!((schema.as_str(), *log_time), ("foxglove.PoseInFrame", 12_345_678_901));
    let pose = PoseInFrame::decode(data.as_slice()).unwrap();
    assert_eq!(pose.frame_id, "map");
    let p = pose.pose.unwrap();
    let (pos, q) = (p.position.unwrap(), p.orientation.unwrap());
    assert_eq!((pos.x, pos.y, pos.z), (1.2, -0.3, 0.0));
    let yaw = 2.0 * q.z.atan2(q.w);
    assert!((yaw - theta).abs() < 1e-12 && q.x == 0.0 && q.y == 0.0, "{q:?}");

    let (_, schema, log_time, data) = &msgs[8];
    assert_eq!((schema.as_str(), *log_time), ("foxglove.FrameTransform", 12_345_678_901));
    let tf = FrameTransform::decode(data.as_slice()).unwrap();
    assert_eq!((tf.parent_frame_id.as_str(), tf.child_frame_id.as_str()), ("map", "base_link"));
    assert_eq!(tf.translation.unwrap(), pos);
    assert_eq!(tf.rotation.unwrap(), q);

    let (_, schema, _, data) = &msgs[9];
    assert_eq!(schema, "foxglove.PointCloud");
    let cloud = PointCloud::decode(data.as_slice()).unwrap();
    assert_eq!((cloud.frame_id.as_str(), cloud.point_stride), ("base_link", 12));
    let floats: Vec<f32> =
        cloud.data.chunks(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
    assert_eq!(floats, [1.0, 0.25, 0.0, 2.0, -0.5, 0.0]);
}

#[test]
fn a_finished_file_has_a_summary_with_every_channel() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("summary.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    for e in step_events(0) {
        write(&mut rec, &e);
    }
    rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    let mut want: Vec<String> = RESERVED_TOPICS.iter().map(|t| t.to_string()).collect();
    want.push("/step".into());
    want.sort();
    assert_eq!(topics, want);
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_count, 3 + 3 + 1 + 3 + 1);
}

#[test]
fn the_json_schemas_are_json() {
    for schema in [
        json_schema::LASER_FRAME,
        json_schema::STEREO_FRAME,
        json_schema::ODOMETRY,
        json_schema::POSE,
        json_schema::JSON,
    ] {
        let v: serde_json::Value = serde_json::from_str(schema).unwrap();
        assert!(v.get("title").is_some(), "{schema}");
        foxglove_reads(&v, "root");
    }
}

/// What Foxglove's JSON-schema parser (`parseJsonSchema` of @foxglove/mcap-support) maps to
/// fields, or it refuses the channel: objects with `properties`, each property of one type it
/// knows, `oneOf` only of numeric constants. examples/python/check_mcap.py checks the same.
fn foxglove_reads(schema: &serde_json::Value, at: &str) {
    assert_eq!(schema["type"], "object", "{at}: {schema}");
    let properties = schema["properties"].as_object().unwrap_or_else(|| panic!("{at}: {schema}"));
    for (name, p) in properties {
        let at = format!("{at}.{name}");
        if let Some(alternatives) = p.get("oneOf") {
            let alternatives = alternatives.as_array().unwrap();
            assert!(alternatives.iter().all(|a| a["const"].is_number()), "{at}: {p}");
            continue;
        }
        match p["type"].as_str() {
            Some("boolean" | "integer" | "number" | "string") => {}
            Some("object") => foxglove_reads(p, &at),
            Some("array") => match p["items"]["type"].as_str() {
                Some("object") => foxglove_reads(&p["items"], &at),
                Some("boolean" | "integer" | "number" | "string") => {}
                _ => panic!("{at}: {p}"),
            },
            _ => panic!("{at}: Foxglove maps no such type: {p}"),
        }
    }
}
