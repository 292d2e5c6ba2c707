//! The errors: files that are not dsloc recordings of a version this build reads, unknown
//! dsloc schemas, and what [`Recorder::json`] refuses.

use super::*;
use std::collections::BTreeMap;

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
