//! The daemon's recording read as the Foxglove app reads it, without the app (there is no GUI
//! here): the real `dsloc run --record` on the simulated lab, then
//! examples/python/check_mcap.py, which reads the file with other implementations of the MCAP
//! spec (the official `mcap` reader, `mcap-protobuf-support`, `jsonschema`; target/pyvenv,
//! `make pyvenv`), must pass with every topic and count expected. And on a hand-made file the
//! checker must fail where Foxglove would, naming the topic.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::pyvenv;
use crate::support::{dsloc_command, one_at_a_time, repo, Prefix};

use foxglove::messages::RawImage;
use foxglove::Encode;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const STEPS: usize = 3;

/// The interpreter of `make pyvenv`, with the checker's packages: missing is a failure.
fn pyvenv_python() -> PathBuf {
    pyvenv::python(
        "mcap, mcap_protobuf, jsonschema",
        "the mcap, mcap-protobuf-support and jsonschema packages",
    )
}

/// examples/python/check_mcap.py on `file`.
fn check_mcap(file: &Path) -> Output {
    let python = pyvenv_python();
    Command::new(python)
        .env("PYTHONDONTWRITEBYTECODE", "1") // no __pycache__ in examples/python
        .arg(repo().join("examples/python/check_mcap.py"))
        .arg(file)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn text(out: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A row of the checker's table.
#[derive(Debug)]
struct Row {
    schema: String,
    encoding: String,
    messages: usize,
    /// First and last log time, seconds; `None` for a topic without messages.
    times: Option<(f64, f64)>,
}

/// The checker's table, by topic: the lines after the header `topic schema encoding ...` up to
/// the notes and the verdict.
fn table(stdout: &str) -> BTreeMap<String, Row> {
    let mut lines = stdout.lines().skip_while(|l| !l.starts_with("topic "));
    let header: Vec<&str> = lines.next().expect("no table").split_whitespace().collect();
    assert_eq!(header[..4], ["topic", "schema", "encoding", "messages"], "{stdout}");
    lines
        .take_while(|l| !l.starts_with("note:") && !l.starts_with("check_mcap:"))
        .map(|l| {
            let cells: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(cells.len(), 6, "{l:?}");
            let times = match (cells[4], cells[5]) {
                ("-", "-") => None,
                (a, b) => Some((a.parse().unwrap(), b.parse().unwrap())),
            };
            let row = Row {
                schema: cells[1].to_string(),
                encoding: cells[2].to_string(),
                messages: cells[3].parse().unwrap(),
                times,
            };
            (cells[0].to_string(), row)
        })
        .collect()
}

/// `dsloc run` on the simulated lab for `STEPS` steps, recording to `file`; its stdout.
fn record_a_run(dir: &Path, file: &Path) -> String {
    let prefix = Prefix::new("dsloc_rf_run");
    let (stdout, stderr) = (dir.join("run.stdout"), dir.join("run.stderr"));
    let mut child = dsloc_command()
        .arg("run")
        .arg("--config")
        .arg(repo().join("config/sim.toml"))
        .args(["--speedup", "20", "--ipc-prefix", &*prefix])
        .args(["--max-steps", &STEPS.to_string()])
        .arg("--record")
        .arg(file)
        .env("DSLOC_LOG", "info")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(File::create(&stdout).unwrap())
        .stderr(File::create(&stderr).unwrap())
        .spawn()
        .unwrap();
    let end = Instant::now() + Duration::from_secs(180);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > end {
            let _ = child.kill();
            let _ = child.wait();
            panic!("dsloc run did not end within 180 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (out, err) =
        (std::fs::read_to_string(&stdout).unwrap(), std::fs::read_to_string(&stderr).unwrap());
    assert!(status.success(), "dsloc run: {status}\nstdout:\n{out}\nstderr:\n{err}");
    out
}

#[test]
fn the_daemons_recording_reads_as_foxglove_reads_it() {
    let _one = one_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let run = record_a_run(dir.path(), &file);
    // Every step localized: a frame pair, a pose and a laser profile a step, a move between.
    let summary = format!("{STEPS} steps, {STEPS} poses published, 0 faults");
    assert!(run.lines().any(|l| l == summary), "expected {summary:?}:\n{run}");

    let out = check_mcap(&file);
    let report = text(&out);
    assert!(out.status.success(), "check_mcap.py failed on the daemon's recording:\n{report}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!stdout.contains("FAIL"), "{report}");
    let verdict = stdout.lines().last().unwrap();
    assert!(verdict.starts_with("check_mcap: OK: "), "{report}");
    assert!(verdict.ends_with("transforms rooted at map"), "{report}");

    let rows = table(&stdout);
    let per_step = |schema: &str, encoding: &str| (schema.to_string(), encoding.to_string(), STEPS);
    let expected: BTreeMap<&str, (String, String, usize)> = [
        ("/dsloc/step", per_step("dsloc.Json", "json")),
        ("/laser/frame", per_step("dsloc.LaserFrame", "json")),
        ("/laser/image", per_step("foxglove.RawImage", "protobuf")),
        ("/laser/image_off", per_step("foxglove.RawImage", "protobuf")),
        ("/laser/points", per_step("foxglove.PointCloud", "protobuf")),
        ("/odometry", ("dsloc.Odometry".into(), "json".into(), STEPS - 1)),
        ("/pose", per_step("foxglove.PoseInFrame", "protobuf")),
        ("/pose/exact", per_step("dsloc.Pose", "json")),
        ("/stereo/frame", per_step("dsloc.StereoFrame", "json")),
        ("/stereo/left", per_step("foxglove.RawImage", "protobuf")),
        ("/stereo/right", per_step("foxglove.RawImage", "protobuf")),
        ("/tf", per_step("foxglove.FrameTransform", "protobuf")),
        ("/truth/pose", per_step("dsloc.Pose", "json")),
    ]
    .into_iter()
    .collect();
    let got: BTreeMap<&str, (String, String, usize)> = rows
        .iter()
        .map(|(t, r)| (t.as_str(), (r.schema.clone(), r.encoding.clone(), r.messages)))
        .collect();
    assert_eq!(got, expected, "{report}");
    for (topic, row) in &rows {
        let (first, last) = row.times.unwrap_or_else(|| panic!("{topic}: no times\n{report}"));
        assert!(first <= last, "{topic}: {first} > {last}\n{report}");
    }
    // The images, the poses and the laser profiles are stamped with the same step's frames.
    let laser = rows["/laser/frame"].times;
    let same_time = ["/laser/image", "/laser/points", "/pose", "/pose/exact", "/tf", "/truth/pose"];
    for topic in same_time.into_iter().chain(["/dsloc/step"]) {
        assert_eq!(rows[topic].times, laser, "{topic}\n{report}");
    }
}

/// A hand-made MCAP file: a good `foxglove.RawImage` and one whose bytes do not decode, a JSON
/// message against its schema, a JSON schema Foxglove would refuse, a channel without a schema.
fn write_bad_file(path: &Path) {
    let mut w =
        mcap::WriteOptions::new().create(BufWriter::new(File::create(path).unwrap())).unwrap();
    let meta = BTreeMap::new();
    let s = RawImage::get_schema().unwrap();
    let image_schema = w.add_schema(&s.name, &s.encoding, &s.data).unwrap();
    let image = w.add_channel(image_schema, "/laser/image", "protobuf", &meta).unwrap();
    let strict = br#"{"title": "t.Strict", "type": "object", "required": ["n"],
        "properties": {"n": {"type": "integer"}}}"#;
    let strict_schema = w.add_schema("t.Strict", "jsonschema", strict).unwrap();
    let strict = w.add_channel(strict_schema, "/strict", "json", &meta).unwrap();
    let untyped = w.add_schema("t.Untyped", "jsonschema", br#"{"title": "t.Untyped"}"#).unwrap();
    let untyped = w.add_channel(untyped, "/untyped", "json", &meta).unwrap();
    let bare = w.add_channel(0, "/no/schema", "json", &meta).unwrap();

    let mut sequence = 0;
    let mut put = |w: &mut mcap::Writer<_>, channel_id, log_time: u64, data: &[u8]| {
        sequence += 1;
        let header =
            mcap::records::MessageHeader { channel_id, sequence, log_time, publish_time: log_time };
        w.write_to_known_channel(&header, data).unwrap();
    };
    let good = RawImage {
        timestamp: None,
        frame_id: "camera".into(),
        width: 4,
        height: 2,
        encoding: "mono8".into(),
        step: 4,
        data: vec![7u8; 8].into(),
    };
    let mut buf = Vec::new();
    good.encode(&mut buf).unwrap();
    put(&mut w, image, 1_000_000_000, &buf);
    // Field 1 (the timestamp, length-delimited) claims 2^32 - 1 bytes: truncated.
    put(&mut w, image, 2_000_000_000, &[0x0a, 0xff, 0xff, 0xff, 0xff, 0x0f]);
    put(&mut w, strict, 3_000_000_000, br#"{"n": 1}"#);
    put(&mut w, strict, 4_000_000_000, br#"{"n": "one"}"#);
    put(&mut w, untyped, 5_000_000_000, br#"{"n": 1}"#);
    put(&mut w, bare, 6_000_000_000, br#"{"n": 1}"#);
    w.finish().unwrap();
}

#[test]
fn the_checker_fails_where_foxglove_would_naming_the_topic() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.mcap");
    write_bad_file(&file);
    let out = check_mcap(&file);
    let report = text(&out);
    assert_eq!(out.status.code(), Some(1), "{report}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let fails: Vec<&str> = stdout.lines().filter(|l| l.starts_with("FAIL ")).collect();
    for expected in [
        "FAIL /laser/image at log time 2.000000000: does not decode as foxglove.RawImage",
        "FAIL /strict at log time 4.000000000: does not validate against t.Strict at n",
        "FAIL /untyped: Foxglove needs \"type\": \"object\" for t.Untyped",
        "FAIL /no/schema: the channel has no schema",
    ] {
        assert!(fails.iter().any(|l| l.starts_with(expected)), "no {expected:?}:\n{report}");
    }
    assert_eq!(fails.len(), 4, "{report}");
    assert!(
        stdout.lines().last().unwrap().starts_with("check_mcap: FAILED: 4 failures"),
        "{report}"
    );
    // The good messages are counted all the same.
    let rows = table(&stdout);
    assert_eq!(rows["/laser/image"].messages, 2, "{report}");
    assert_eq!(rows["/no/schema"].schema, "-", "{report}");
}
