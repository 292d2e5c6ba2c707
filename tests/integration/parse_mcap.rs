//! Generated bad input for the recording reader (issue 17): a recording of a few small steps
//! (uncompressed, LZ4 and zstd, a chunk per step as the daemon flushes) cut at every byte and
//! with its bytes edited. [`Recording`] must give events that are the recording's own, in
//! order, and at least every event of the chunks before the damage, then stop with a
//! [`RecordError`] naming the file; a file cut anywhere ends with [`RecordError::Truncated`].
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{fuzz, temp_dir, TestDir};

use dsloc::record::{Compression, RecordError, Recorded, Recorder, Recording};
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// Steps in each recording.
const STEPS: u64 = 4;

fn image(width: u32, height: u32, seed: u64) -> GrayImage {
    let data = (0..u64::from(width * height)).map(|i| (i.wrapping_mul(31) ^ seed) as u8).collect();
    GrayImage::from_vec(width, height, data).unwrap()
}

/// One step's events, as the daemon records them.
fn step(step: u64) -> Vec<Recorded> {
    let t = 1_000_000_000 * (step + 1);
    vec![
        Recorded::Odometry {
            step,
            mv: Move::Translate { mm: 700.0 },
            odometry: Odometry { dz_mm: 698.5, dy_mm: -1.25, dtheta_rad: 0.003, stamp: Stamp(t) },
        },
        Recorded::Laser(LaserFrame {
            meta: FrameMeta { seq: step, stamp: Stamp(t + 1) },
            laser_on: image(16, 8, step),
            laser_off: step.is_multiple_of(2).then(|| image(16, 8, step + 100)),
        }),
        Recorded::Stereo(StereoFrame {
            meta: FrameMeta { seq: step, stamp: Stamp(t + 2) },
            right_stamp: Stamp(t + 3),
            left: image(12, 10, step + 200),
            right: image(12, 10, step + 300),
        }),
        Recorded::Pose {
            stamp: Stamp(t + 4),
            pose: Pose2::new(700.0 * step as f64, 1.5, 0.25),
            flags: 3,
        },
        Recorded::Truth { stamp: Stamp(t + 5), pose: Pose2::new(700.0 * step as f64, 1.0, 0.2) },
        Recorded::Json {
            topic: "/step".into(),
            stamp: Stamp(t + 6),
            value: serde_json::json!({ "step": step, "u_icp": 0.25 }),
        },
    ]
}

/// A recording as bytes: its events, and after each flush the file's length and the events
/// written so far.
struct Fixture {
    compression: Compression,
    bytes: Vec<u8>,
    events: Vec<Recorded>,
    flushed: Vec<(usize, usize)>,
}

impl std::fmt::Debug for Fixture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the {:?} recording ({} bytes)", self.compression, self.bytes.len())
    }
}

impl Fixture {
    fn new(compression: Compression) -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let mut rec = Recorder::create_with(&path, compression).unwrap();
        let len = |p: &Path| std::fs::metadata(p).unwrap().len() as usize;
        let mut flushed = vec![(len(&path), 0)];
        let mut events = Vec::new();
        for s in 0..STEPS {
            for e in step(s) {
                write(&mut rec, &e);
                events.push(e);
            }
            rec.flush().unwrap();
            flushed.push((len(&path), events.len()));
        }
        rec.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let (read, error) = Recording::open(&path).unwrap().read_all();
        assert!(error.is_none(), "{error:?}");
        assert_eq!(read, events);
        Fixture { compression, bytes, events, flushed }
    }

    /// The events of the chunks wholly before byte `offset`.
    fn complete_before(&self, offset: usize) -> usize {
        self.flushed.iter().filter(|(len, _)| *len <= offset).map(|(_, n)| *n).max().unwrap_or(0)
    }

    /// Where the recording's first chunk (with the header, metadata and channels) ends: a
    /// damage before it may refuse the file at opening.
    fn opening(&self) -> usize {
        self.flushed[0].0
    }
}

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

static FIXTURES: LazyLock<Vec<Fixture>> = LazyLock::new(|| {
    [Compression::None, Compression::Lz4, Compression::Zstd].map(Fixture::new).into()
});

thread_local! {
    /// Each test thread's file.
    static FILE: (TestDir, PathBuf) = {
        let dir = temp_dir("parse_mcap");
        let path = dir.path().join("case.mcap");
        (dir, path)
    };
}

/// What reading `bytes` as a recording gave: the events, and the error that ended them or
/// refused the file (`opened` false).
struct Read {
    opened: bool,
    events: Vec<Recorded>,
    error: Option<RecordError>,
    path: PathBuf,
}

fn read(bytes: &[u8]) -> Read {
    FILE.with(|(_, path)| {
        fuzz::overwrite(path, bytes);
        let path = path.clone();
        match Recording::open(&path) {
            Err(e) => Read { opened: false, events: Vec::new(), error: Some(e), path },
            Ok(r) => {
                let (events, error) = r.read_all();
                Read { opened: true, events, error, path }
            }
        }
    })
}

/// `r` for `f` damaged from byte `first` on: its events are the recording's first ones, at
/// least those of the chunks before the damage; an error names the file; a refusal at
/// opening comes from damage to the first chunk.
fn check_read(f: &Fixture, r: &Read, first: usize) -> Result<(), TestCaseError> {
    if let Some(e) = &r.error {
        prop_assert!(e.to_string().contains(&r.path.display().to_string()), "{e}");
    }
    if !r.opened {
        prop_assert!(first < f.opening(), "{:?}: refused for damage at {first}", r.error);
        return Ok(());
    }
    let n = r.events.len();
    prop_assert!(n <= f.events.len());
    prop_assert!(r.events[..] == f.events[..n], "events not the recording's: {:?}", r.error);
    let complete = f.complete_before(first);
    prop_assert!(
        n >= complete,
        "{n} events, {complete} before the damage at {first}: {:?}",
        r.error
    );
    Ok(())
}

fn any_fixture() -> impl Strategy<Value = &'static Fixture> {
    (0..FIXTURES.len()).prop_map(|i| &FIXTURES[i])
}

proptest! {
    #![proptest_config(fuzz::config("parse_mcap", 0.7))]

    /// Bytes flipped, set, inserted, deleted or cut anywhere.
    #[test]
    fn edited_bytes_keep_the_events_before_the_damage(f in any_fixture(), edits in fuzz::edits(4)) {
        let (bytes, first) = fuzz::apply(&f.bytes, &edits);
        let r = read(&bytes);
        check_read(f, &r, first)?;
    }
}

proptest! {
    #![proptest_config(fuzz::config("parse_mcap", 0.3))]

    /// One to three bytes flipped or set in the header of a step's chunk (its opcode, length,
    /// times, sizes, CRC and compression), where a damaged field can make the reader allocate,
    /// misframe or pass over the chunk.
    #[test]
    fn a_damaged_chunk_header_keeps_the_steps_before(
        f in any_fixture(),
        chunk in 1..=STEPS as usize,
        damage in proptest::collection::vec((0..64usize, any::<u8>(), any::<bool>()), 1..=3),
    ) {
        let start = f.flushed[chunk - 1].0;
        let mut bytes = f.bytes.clone();
        for &(offset, byte, flip) in &damage {
            let k = start + offset;
            bytes[k] = if flip { bytes[k] ^ (1 << (byte % 8)) } else { byte };
        }
        let first = start + damage.iter().map(|d| d.0).min().unwrap_or(0);
        let r = read(&bytes);
        check_read(f, &r, first)?;
    }
}

/// Each recording cut at every byte: every event of every chunk before the cut, then the
/// truncation, which counts them.
#[test]
fn a_cut_anywhere_keeps_every_complete_step() {
    let mut cuts = 0;
    for f in FIXTURES.iter() {
        for cut in 0..f.bytes.len() {
            let r = read(&f.bytes[..cut]);
            cuts += 1;
            match &r.error {
                Some(RecordError::NotMcap { .. }) if cut < 8 => continue,
                Some(RecordError::NotDsloc { .. } | RecordError::Truncated { events: 0, .. })
                    if !r.opened && cut < f.opening() =>
                {
                    continue
                }
                Some(RecordError::Truncated { events, .. }) => {
                    assert_eq!(*events as usize, r.events.len(), "{f:?} cut at {cut}")
                }
                other => panic!("{f:?} cut at {cut}: {other:?}"),
            }
            assert!(r.events.len() >= f.complete_before(cut), "{f:?} cut at {cut}");
            assert_eq!(r.events[..], f.events[..r.events.len()], "{f:?} cut at {cut}");
        }
    }
    assert!(cuts > 10_000, "{cuts} cuts");
    eprintln!("{cuts} cuts");
}

/// Found by this file: a chunk whose opcode is damaged reads as an unknown record, which MCAP
/// readers pass over; the events after it were given out as if the step were not missing.
#[test]
fn a_chunk_passed_over_is_not_hidden() {
    for f in FIXTURES.iter() {
        let mut bytes = f.bytes.clone();
        let (second_chunk, before) = f.flushed[1];
        assert_eq!(bytes[second_chunk], 0x06, "{f:?}: a chunk starts there");
        bytes[second_chunk] = 0x50;
        let r = read(&bytes);
        assert_eq!(r.events[..], f.events[..before], "{f:?}");
        let e = r.error.unwrap();
        assert!(matches!(&e, RecordError::Corrupt { topic, .. } if topic == "/odometry"), "{e}");
        assert!(e.to_string().contains("message 3 of the topic follows message 1"), "{e}");
    }
}
