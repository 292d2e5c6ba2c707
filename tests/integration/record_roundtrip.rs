//! Recording a run to MCAP and reading it back, through the public API only: every kind of
//! event round-trips exactly and in order, a recording whose writer was killed gives every
//! flushed step, and bad files are typed errors naming the file.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use dsloc::record::{Compression, RecordError, Recorded, Recorder, Recording};
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Move, Odometry, Pose2, Stamp, StereoFrame};
use std::path::Path;
use std::time::Instant;

/// A 640 × 480 image: a smooth pattern with some noise, as a camera gives.
fn camera_image(seed: u64) -> GrayImage {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut data = Vec::with_capacity(640 * 480);
    for row in 0..480u32 {
        for col in 0..640u32 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let base = ((col / 20 + row / 30 + seed as u32) % 7) as u8 * 30;
            data.push(base.wrapping_add((x >> 61) as u8));
        }
    }
    GrayImage::from_vec(640, 480, data).unwrap()
}

/// The events of one step of a run, in the order the daemon records them.
fn step(step: u64) -> Vec<Recorded> {
    let t = 1_000_000_000 * (step + 1);
    vec![
        Recorded::Odometry {
            step,
            mv: if step % 3 == 2 {
                Move::Rotate { rad: 30f64.to_radians() }
            } else {
                Move::Translate { mm: 700.0 }
            },
            odometry: Odometry {
                dz_mm: 698.7 + step as f64 * 0.01,
                dy_mm: -2.1 / 3.0,
                dtheta_rad: 0.003_f64.atan(),
                stamp: Stamp(t - 1),
            },
        },
        Recorded::Laser(LaserFrame {
            meta: FrameMeta { seq: step, stamp: Stamp(t) },
            laser_on: camera_image(4 * step),
            laser_off: Some(camera_image(4 * step + 1)),
        }),
        Recorded::Stereo(StereoFrame {
            meta: FrameMeta { seq: step + 100, stamp: Stamp(t + 5_000_000) },
            right_stamp: Stamp(t + 5_250_000),
            left: camera_image(4 * step + 2),
            right: camera_image(4 * step + 3),
        }),
        Recorded::Json {
            topic: "/step".into(),
            stamp: Stamp(t + 90_000_000),
            value: serde_json::json!({
                "step": step,
                "tricp": {"z_mm": 701.25, "y_mm": -1.5, "theta_rad": 0.001},
                "u_icp": 0.12, "u_sift": 0.3, "k": 0.05, "ms": {"laser": 12.5, "vision": 160.0},
            }),
        },
        Recorded::Pose {
            stamp: Stamp(t + 100_000_000),
            pose: Pose2::new(700.0 * step as f64 + 0.1, 1.0 / 3.0, 0.2 * step as f64),
            flags: step as u32 & 3,
        },
    ]
}

fn record(rec: &mut Recorder, event: &Recorded) -> Result<(), RecordError> {
    match event {
        Recorded::Laser(f) => rec.laser(f),
        Recorded::Stereo(f) => rec.stereo(f),
        Recorded::Odometry { step, mv, odometry } => rec.odometry(*step, mv, odometry),
        Recorded::Pose { stamp, pose, flags } => rec.pose(*stamp, pose, *flags),
        Recorded::Truth { stamp, pose } => rec.truth(*stamp, pose),
        Recorded::Json { topic, stamp, value } => rec.json(topic, *stamp, value),
    }
}

/// Every event of `path`, and the error that ended the reading, if one did.
fn read(path: &Path) -> (Vec<Recorded>, Option<RecordError>) {
    Recording::open(path).unwrap().read_all()
}

#[test]
fn a_recorded_run_reads_back_exactly_and_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let mut written = Vec::new();
    for k in 0..3 {
        for event in step(k) {
            record(&mut rec, &event).unwrap();
            written.push(event);
        }
        rec.laser_points(Stamp(k), &[(900.0, 300.0), (950.0, 0.0), (900.0, -300.0)]).unwrap();
        rec.flush().unwrap();
    }
    // A frame without a laser-off image stays without one.
    let bare = LaserFrame {
        meta: FrameMeta { seq: 3, stamp: Stamp(u64::MAX) },
        laser_on: GrayImage::filled(320, 240, 7),
        laser_off: None,
    };
    rec.laser(&bare).unwrap();
    written.push(Recorded::Laser(bare));
    rec.finish().unwrap();

    let recording = Recording::open(&path).unwrap();
    assert_eq!(recording.path(), path);
    let (events, error) = read(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(events.len(), written.len());
    for (i, (got, want)) in events.iter().zip(&written).enumerate() {
        assert_eq!(got, want, "event {i}");
    }
    // Twice over, the same.
    let again: Vec<Recorded> = recording.events().map(Result::unwrap).collect();
    assert_eq!(again, written);
}

#[test]
fn a_killed_recorder_leaves_every_flushed_step() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let mut written = Vec::new();
    let mut ends = Vec::new();
    for k in 0..3 {
        for event in step(k) {
            record(&mut rec, &event).unwrap();
            written.push(event);
        }
        rec.flush().unwrap();
        ends.push((std::fs::metadata(&path).unwrap().len(), written.len()));
    }
    for event in step(3) {
        record(&mut rec, &event).unwrap(); // not flushed: lost in a SIGKILL
    }
    // What a SIGKILL now would leave on disk.
    let killed = dir.path().join("killed-copy.mcap");
    std::fs::copy(&path, &killed).unwrap();
    let (events, error) = read(&killed);
    assert_eq!(events, written);
    match error {
        Some(e @ RecordError::Truncated { events: 15, .. }) => {
            assert!(e.to_string().contains("killed-copy.mcap"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    rec.finish().unwrap();

    // The finished file cut inside a step's chunk: the steps before it, then the truncation.
    for event in step(3) {
        written.push(event);
    }
    let full = std::fs::read(&path).unwrap();
    let cut_path = dir.path().join("cut.mcap");
    for (i, &(end, n)) in ends.iter().enumerate() {
        let end = end as usize;
        let mut cuts = vec![end + 1, end + 1000];
        if let Some(&(next, _)) = ends.get(i + 1) {
            cuts.extend([(end + next as usize) / 2, next as usize - 1]);
        }
        for cut in cuts {
            std::fs::write(&cut_path, &full[..cut]).unwrap();
            let (events, error) = read(&cut_path);
            // At least the steps flushed before the cut (a cut in the message indexes that
            // follow a chunk keeps the chunk).
            assert!(events.len() >= n, "cut at {cut}: {} events", events.len());
            assert_eq!(events[..], written[..events.len()], "cut at {cut}");
            assert!(matches!(error, Some(RecordError::Truncated { .. })), "{error:?}");
        }
    }
    // Cut in the footer: every event, then the truncation.
    std::fs::write(&cut_path, &full[..full.len() - 1]).unwrap();
    let (events, error) = read(&cut_path);
    assert_eq!(events, written);
    assert!(matches!(error, Some(RecordError::Truncated { events: 20, .. })), "{error:?}");
}

#[test]
fn bad_files_are_errors_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.mcap");
    let e = Recording::open(&missing).unwrap_err();
    assert!(matches!(e, RecordError::Open { .. }), "{e:?}");
    assert!(e.to_string().contains("missing.mcap"), "{e}");

    let png = dir.path().join("picture.mcap");
    GrayImage::filled(4, 4, 0).save_png(&dir.path().join("picture.png")).unwrap();
    std::fs::rename(dir.path().join("picture.png"), &png).unwrap();
    let e = Recording::open(&png).unwrap_err();
    assert!(matches!(e, RecordError::NotMcap { .. }), "{e:?}");
    assert!(e.to_string().contains("picture.mcap"), "{e}");

    let e = Recorder::create(&dir.path().join("nowhere/run.mcap")).unwrap_err();
    assert!(matches!(e, RecordError::Create { .. }), "{e:?}");
    assert!(e.to_string().contains("nowhere/run.mcap"), "{e}");
}

/// Renders the 20 steps of the lab route with the simulator, records them with each
/// compression and prints what a step costs the loop thread and how big the file gets.
/// `cargo test --release --test record_roundtrip -- --ignored --nocapture`
#[test]
#[ignore = "a measurement; run by hand"]
fn write_cost_per_step() {
    use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
    use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
    use dsloc_hal::sim::world::World;

    let world = World::load(&repo().join("config/worlds/lab.toml")).unwrap();
    let rig = dsloc_hal::sim::default_rig();
    let route = [700.0, 500.0, -20.0, -40.0, -30.0, 600.0, 400.0, -30.0, -30.0, -30.0];
    let mut pose = Pose2::default();
    let mut steps = Vec::new();
    for k in 0..20u64 {
        let r = route[k as usize % route.len()];
        let mv = if r > 0.0 {
            Move::Translate { mm: r }
        } else {
            Move::Rotate { rad: (-r).to_radians() }
        };
        pose = match mv {
            Move::Translate { mm } => pose.compose(&Pose2::new(mm, 0.0, 0.0)),
            Move::Rotate { rad } => pose.compose(&Pose2::new(0.0, 0.0, rad)),
        };
        let (on, off) = render_laser(&world, &rig.laser, &LaserSimParams::default(), &pose, k);
        let (left, right) =
            render_stereo(&world, &rig.stereo, &StereoSimParams::default(), &pose, k).unwrap();
        let t = 2_000_000_000 * (k + 1);
        let laser = LaserFrame {
            meta: FrameMeta { seq: k, stamp: Stamp(t) },
            laser_on: on,
            laser_off: off,
        };
        let stereo = StereoFrame {
            meta: FrameMeta { seq: k, stamp: Stamp(t + 1000) },
            right_stamp: Stamp(t + 2000),
            left,
            right,
        };
        let odo = Odometry { dz_mm: 1.0, dy_mm: 2.0, dtheta_rad: 0.1, stamp: Stamp(t - 1) };
        steps.push((mv, odo, laser, stereo, pose));
    }
    let points: Vec<(f64, f64)> = (0..640).map(|i| (1500.0, i as f64 - 320.0)).collect();
    let report = serde_json::json!({"u_icp": 0.1, "u_sift": 0.2, "k": 0.05, "ms": [1.0, 2.0]});
    let dir = tempfile::tempdir().unwrap();
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let path = dir.path().join(format!("{compression:?}.mcap"));
        let mut rec = Recorder::create_with(&path, compression).unwrap();
        let mut times = Vec::new();
        for (k, (mv, odo, laser, stereo, pose)) in steps.iter().enumerate() {
            let start = Instant::now();
            rec.odometry(k as u64, mv, odo).unwrap();
            rec.laser(laser).unwrap();
            rec.stereo(stereo).unwrap();
            rec.laser_points(laser.meta.stamp, &points).unwrap();
            rec.json("/step", laser.meta.stamp, &report).unwrap();
            rec.pose(laser.meta.stamp, pose, 0).unwrap();
            rec.flush().unwrap();
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let start = Instant::now();
        rec.finish().unwrap();
        let finish_ms = start.elapsed().as_secs_f64() * 1e3;
        let size = std::fs::metadata(&path).unwrap().len();
        let start = Instant::now();
        let n = Recording::open(&path).unwrap().events().map(Result::unwrap).count();
        let read_ms = start.elapsed().as_secs_f64() * 1e3;
        times.sort_by(f64::total_cmp);
        let mean = times.iter().sum::<f64>() / times.len() as f64;
        println!(
            "{compression:?}: step mean {mean:.2} ms, median {:.2}, max {:.2}; finish {finish_ms:.1} ms; \
             {} bytes for 20 steps ({:.0} kB/step); read back {n} events in {read_ms:.0} ms",
            times[times.len() / 2],
            times[times.len() - 1],
            size,
            size as f64 / 20.0 / 1000.0,
        );
    }
}
