//! Every kind of event, every float and every compression read back as written.

use super::*;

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
