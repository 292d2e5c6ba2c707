//! Unit tests of the recorder and the reader.

use super::*;
use dsloc_hal::{FrameMeta, GrayImage};
use foxglove::messages::{FrameTransform, PointCloud, PoseInFrame, RawImage};
use foxglove::Decode;
use std::collections::BTreeMap;
use std::path::Path;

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

#[test]
fn every_kind_round_trips_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let mut written = Vec::new();
    for step in 0..4 {
        for e in step_events(step) {
            write(&mut rec, &e);
            written.push(e);
        }
        rec.laser_points(Stamp(step), &[(1000.0, -200.0), (1500.0, 0.0)]).unwrap();
        rec.flush().unwrap();
    }
    rec.finish().unwrap();
    let (events, error) = read_all(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(events, written);
}

#[test]
fn truth_poses_round_trip_on_their_own_topic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("truth.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let truth = Recorded::Truth { stamp: Stamp(42), pose: Pose2::new(1.0 / 3.0, -2.5, 1e-9) };
    write(&mut rec, &truth);
    write(&mut rec, &step_events(0)[3]);
    rec.finish().unwrap();
    let (events, error) = read_all(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(events, [truth, step_events(0)[3].clone()]);
    let topics: Vec<String> = raw_messages(&path).into_iter().map(|m| m.0).collect();
    assert_eq!(topics[0], TRUTH_POSE_TOPIC);
    assert!(rec_refuses(TRUTH_POSE_TOPIC));
}

/// Whether [`Recorder::json`] refuses `topic`.
fn rec_refuses(topic: &str) -> bool {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = Recorder::create(&dir.path().join("r.mcap")).unwrap();
    matches!(
        rec.json(topic, Stamp(0), &serde_json::json!({})),
        Err(RecordError::ReservedTopic { .. })
    )
}

#[test]
fn floats_round_trip_bit_for_bit() {
    let mut x = 0x1234_5678_9abc_def0u64;
    let mut values = vec![
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1.0 / 3.0,
        0.1 + 0.2,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for _ in 0..3000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        values.push(f64::from_bits(x));
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("floats.mcap");
    let mut rec = Recorder::create_with(&path, Compression::None).unwrap();
    for (i, w) in values.windows(3).enumerate() {
        let odo = Odometry { dz_mm: w[0], dy_mm: w[1], dtheta_rad: w[2], stamp: Stamp(i as u64) };
        rec.odometry(i as u64, &Move::Rotate { rad: w[1] }, &odo).unwrap();
        rec.pose(Stamp(u64::MAX - i as u64), &Pose2::new(w[2], w[0], w[1]), i as u32).unwrap();
    }
    rec.finish().unwrap();
    let (events, error) = read_all(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(events.len(), 2 * (values.len() - 2));
    let bits = |v: f64| v.to_bits();
    for (i, w) in values.windows(3).enumerate() {
        let Recorded::Odometry { step, mv: Move::Rotate { rad }, odometry } = &events[2 * i] else {
            panic!("{:?}", events[2 * i]);
        };
        assert_eq!(*step, i as u64);
        assert_eq!(bits(*rad), bits(w[1]));
        assert_eq!(
            [bits(odometry.dz_mm), bits(odometry.dy_mm), bits(odometry.dtheta_rad)],
            [bits(w[0]), bits(w[1]), bits(w[2])],
            "{w:?}"
        );
        let Recorded::Pose { stamp, pose, flags } = &events[2 * i + 1] else {
            panic!("{:?}", events[2 * i + 1]);
        };
        assert_eq!((*stamp, *flags), (Stamp(u64::MAX - i as u64), i as u32));
        assert_eq!(
            [bits(pose.z_mm), bits(pose.y_mm), bits(pose.theta_rad)],
            [bits(w[2]), bits(w[0]), bits(w[1])]
        );
    }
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

/// Length of the file after each flush, and every event written before it.
struct Flushed {
    len: u64,
    events: usize,
}

#[test]
fn a_killed_writer_leaves_every_flushed_chunk_readable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let mut written = Vec::new();
    let mut flushed = vec![Flushed { len: std::fs::metadata(&path).unwrap().len(), events: 0 }];
    for step in 0..3 {
        for e in step_events(step) {
            write(&mut rec, &e);
            written.push(e);
        }
        rec.flush().unwrap();
        let len = std::fs::metadata(&path).unwrap().len();
        flushed.push(Flushed { len, events: written.len() });
    }
    // More, not flushed: a SIGKILL now loses it.
    for e in step_events(3) {
        write(&mut rec, &e);
    }
    let killed = dir.path().join("copy.mcap");
    std::fs::copy(&path, &killed).unwrap();
    let (events, error) = read_all(&killed);
    assert_eq!(events, written);
    assert!(
        matches!(&error, Some(RecordError::Truncated { path, events: 15 }) if *path == killed),
        "{error:?}"
    );
    assert!(error.unwrap().to_string().contains("copy.mcap"));
    drop(rec); // writes the summary, without reporting errors

    // A file cut anywhere gives a prefix of the events, at least those of the complete
    // chunks before the cut, then ends cleanly with the truncation.
    let full = std::fs::read(&path).unwrap();
    let (all, error) = read_all(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(all.len(), written.len() + 5);
    let cut_path = dir.path().join("cut.mcap");
    // Every byte around the ends of the flushed chunks and of the data, a stride elsewhere.
    let mut cuts: Vec<usize> = (0..full.len()).step_by(41).collect();
    for end in flushed.iter().map(|f| f.len as usize).chain([full.len()]) {
        cuts.extend(end.saturating_sub(64)..(end + 64).min(full.len()));
    }
    cuts.sort_unstable();
    cuts.dedup();
    eprintln!("{} bytes, {} cuts", full.len(), cuts.len());
    for cut in cuts {
        std::fs::write(&cut_path, &full[..cut]).unwrap();
        let recording = match Recording::open(&cut_path) {
            Ok(r) => r,
            Err(RecordError::NotMcap { .. }) if cut < 8 => continue,
            Err(RecordError::NotDsloc { .. } | RecordError::Truncated { events: 0, .. })
                if cut < flushed[0].len as usize =>
            {
                continue
            }
            Err(e) => panic!("cut at {cut}: {e}"),
        };
        let mut events = Vec::new();
        let mut end = None;
        for item in recording.events() {
            match item {
                Ok(e) => events.push(e),
                Err(e) => {
                    assert!(end.is_none(), "cut at {cut}: an item after the error");
                    end = Some(e);
                }
            }
        }
        let complete = flushed.iter().filter(|f| f.len as usize <= cut).map(|f| f.events).max();
        assert!(events.len() >= complete.unwrap_or(0), "cut at {cut}: {} events", events.len());
        assert_eq!(events[..], all[..events.len()], "cut at {cut}");
        match end {
            Some(RecordError::Truncated { events: n, .. }) => assert_eq!(n as usize, events.len()),
            other => panic!("cut at {cut} of {}: {other:?}", full.len()),
        }
    }
}

#[test]
fn opening_names_the_file_on_every_error() {
    let dir = tempfile::tempdir().unwrap();
    let check = |path: &Path, want: fn(&RecordError) -> bool| {
        let e = Recording::open(path).unwrap_err();
        assert!(want(&e), "{e:?}");
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    };
    let missing = dir.path().join("missing.mcap");
    check(&missing, |e| matches!(e, RecordError::Open { .. }));

    let text = dir.path().join("text.mcap");
    std::fs::write(&text, "this is not MCAP at all, just text\n").unwrap();
    check(&text, |e| matches!(e, RecordError::NotMcap { .. }));
    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, "").unwrap();
    check(&empty, |e| matches!(e, RecordError::NotMcap { .. }));

    // MCAP from another writer.
    let other = dir.path().join("other.mcap");
    let mut w = mcap::Writer::new(std::fs::File::create(&other).unwrap()).unwrap();
    w.finish().unwrap();
    drop(w);
    check(&other, |e| matches!(e, RecordError::NotDsloc { .. }));

    // A dsloc recording of a version from the future.
    let future = dir.path().join("future.mcap");
    let mut w = mcap::Writer::new(std::fs::File::create(&future).unwrap()).unwrap();
    let metadata = BTreeMap::from([("version".to_string(), "999".to_string())]);
    w.write_metadata(&mcap::records::Metadata { name: "dsloc".into(), metadata }).unwrap();
    w.finish().unwrap();
    drop(w);
    check(
        &future,
        |e| matches!(e, RecordError::UnsupportedVersion { found, .. } if found == "999"),
    );

    // Version 1 (before /truth/pose) still reads; the error for 999 names what this reads.
    let old = dir.path().join("v1.mcap");
    let mut w = mcap::Writer::new(std::fs::File::create(&old).unwrap()).unwrap();
    let metadata = BTreeMap::from([("version".to_string(), "1".to_string())]);
    w.write_metadata(&mcap::records::Metadata { name: "dsloc".into(), metadata }).unwrap();
    w.finish().unwrap();
    drop(w);
    let (events, stop) = Recording::open(&old).unwrap().read_all();
    assert!(events.is_empty() && stop.is_none(), "{stop:?}");
    let e = Recording::open(&future).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("reads versions 1 to 2"), "{e}");

    let bad_dir = dir.path().join("no/such/dir/run.mcap");
    let e = Recorder::create(&bad_dir).unwrap_err();
    assert!(matches!(e, RecordError::Create { .. }), "{e:?}");
    assert!(e.to_string().contains("no/such/dir/run.mcap"), "{e}");
}

#[test]
fn an_unknown_dsloc_schema_is_an_error_naming_file_topic_and_message() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("newer.mcap");
    let mut w = mcap::Writer::new(std::fs::File::create(&path).unwrap()).unwrap();
    let metadata = BTreeMap::from([("version".to_string(), FORMAT_VERSION.to_string())]);
    w.write_metadata(&mcap::records::Metadata { name: "dsloc".into(), metadata }).unwrap();
    let foreign = w.add_schema("acme.Thing", "jsonschema", b"{}").unwrap();
    let foreign = w.add_channel(foreign, "/acme", "json", &BTreeMap::new()).unwrap();
    let schema = w.add_schema("dsloc.Odometry2", "jsonschema", b"{}").unwrap();
    let channel = w.add_channel(schema, "/odometry2", "json", &BTreeMap::new()).unwrap();
    let header = |channel_id| mcap::records::MessageHeader {
        channel_id,
        sequence: 1,
        log_time: 5,
        publish_time: 5,
    };
    w.write_to_known_channel(&header(foreign), b"{}").unwrap();
    w.write_to_known_channel(&header(channel), b"{}").unwrap();
    w.finish().unwrap();
    drop(w);
    let (events, error) = read_all(&path);
    assert!(events.is_empty(), "another writer's channel is skipped");
    let error = error.unwrap();
    assert!(
        matches!(&error, RecordError::Corrupt { index: 1, topic, .. } if topic == "/odometry2"),
        "{error:?}"
    );
    let text = error.to_string();
    assert!(text.contains("newer.mcap") && text.contains("dsloc.Odometry2"), "{text}");
}

#[test]
fn json_refuses_the_recorders_own_topics() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("reserved.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    for topic in ["/pose", "/laser/image", ""] {
        let e = rec.json(topic, Stamp(1), &serde_json::json!({})).unwrap_err();
        assert!(matches!(e, RecordError::ReservedTopic { .. }), "{e:?}");
        assert!(e.to_string().contains("reserved.mcap"), "{e}");
    }
    // A value that is not an object is refused (Foxglove reads no other), and nothing written.
    for value in [
        serde_json::json!(1),
        serde_json::json!([1]),
        serde_json::json!("a"),
        serde_json::Value::Null,
    ] {
        let e = rec.json("/t", Stamp(1), &value).unwrap_err();
        assert!(matches!(&e, RecordError::Encode { topic, .. } if topic == "/t"), "{e:?}");
        assert!(e.to_string().contains("JSON object"), "{e}");
    }
    // Many topics are fine.
    for i in 0..5 {
        rec.json(&format!("/t{i}"), Stamp(i), &serde_json::json!({ "i": i })).unwrap();
    }
    rec.finish().unwrap();
    let (events, error) = read_all(&path);
    assert!(error.is_none());
    assert_eq!(events.len(), 5);
    assert!(matches!(&events[4], Recorded::Json { topic, stamp: Stamp(4), value }
        if topic == "/t4" && *value == serde_json::json!({ "i": 4 })));
}

#[test]
fn every_compression_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let path = dir.path().join(format!("{compression:?}.mcap"));
        let mut rec = Recorder::create_with(&path, compression).unwrap();
        let written = step_events(1);
        for e in &written {
            write(&mut rec, e);
        }
        rec.finish().unwrap();
        let (events, error) = read_all(&path);
        assert!(error.is_none(), "{compression:?}: {error:?}");
        assert_eq!(events, written, "{compression:?}");
    }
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

#[test]
fn the_recorder_can_move_to_another_thread() {
    fn send<T: Send>() {}
    send::<Recorder>();
    send::<Recording>();
}
