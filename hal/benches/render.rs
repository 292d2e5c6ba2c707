//! Rendering cost of one simulated capture: the stereo pair and the laser frame (laser-on and
//! laser-off), 640 × 480, in the lab world at the start pose; and one stereo pair alone three
//! ways: the default (rectified) rig, a distorted EuRoC-like rig rendered through its virtual
//! rectified cameras and then distorted (`render_unrectified_stereo`), and that virtual rig
//! rendered directly (`render_stereo` on `virtual_rectified`). "every camera source on": the
//! capture with the sensor model at its realistic values on all three cameras (shot and read
//! noise, vignetting, gain jitter) and every image through the MJPG round trip. "the realistic
//! profile": every source of config/sim-realistic.toml on, read from that file's `[sim]` tables
//! (the true rig of `[sim.mismatch]`, the stripe physics, the sensor, MJPG, the vibration at a
//! stop) in its changing lab, with a person walking.
#![allow(clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use dsloc_hal::geometry::{Intrinsics, Pose2, StereoCalibration};
use dsloc_hal::sim::laser::{render_laser, render_laser_at, LaserSimParams};
use dsloc_hal::sim::mismatch::SimMismatch;
use dsloc_hal::sim::sensor::{as_streamed_pair, SensorSimParams};
use dsloc_hal::sim::stereo::{render_stereo, render_stereo_at, StereoSimParams};
use dsloc_hal::sim::unrectified::{render_unrectified_stereo, virtual_rectified};
use dsloc_hal::sim::vibration::{Shutter, VibrationParams};
use dsloc_hal::sim::world::World;
use dsloc_hal::v4l2::PixelFormat;
use nalgebra::{UnitQuaternion, Vector3};
use std::hint::black_box;
use std::path::PathBuf;

/// The distorted rig of `hal/tests/sim_unrectified.rs`: fx ≈ fy ≈ 480 with strong barrel
/// distortion, the right camera rotated by (0.5°, 0.3°, 0.2°) and centred 120 mm to the right.
fn distorted_rig() -> StereoCalibration {
    let mut calib = dsloc_hal::sim::default_rig().stereo;
    let distortion = [-0.28, 0.07, 0.0002, 0.00002, 0.0];
    calib.left =
        Intrinsics { fx: 480.0, fy: 481.0, cx: 318.5, cy: 243.0, distortion, ..calib.left };
    calib.right =
        Intrinsics { fx: 478.0, fy: 479.5, cx: 322.0, cy: 238.5, distortion, ..calib.left };
    let r = Vector3::new(0.5f64, 0.3, 0.2).map(f64::to_radians);
    let t = -(UnitQuaternion::from_scaled_axis(r) * Vector3::new(120.0, 0.0, 0.0));
    calib.rotation_right_from_left = r.into();
    calib.translation_right_from_left_mm = t.into();
    calib.rectified = false;
    calib
}

fn lab() -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml");
    World::load(&path).expect("the lab world loads")
}

fn bench_render(c: &mut Criterion) {
    let world = lab();
    let rig = dsloc_hal::sim::default_rig();
    let (laser, stereo) = (LaserSimParams::default(), StereoSimParams::default());
    let pose = Pose2::default();
    let mut seq = 0;
    c.bench_function("render stereo pair + laser frame 640x480", |b| {
        b.iter(|| {
            seq += 1;
            let pair = render_stereo(&world, &rig.stereo, &stereo, &pose, seq).expect("rectified");
            let frame = render_laser(&world, &rig.laser, &laser, &pose, seq);
            black_box((pair, frame))
        })
    });
}

/// The realistic sensor of config/dsloc.toml's comments.
fn realistic_sensor() -> SensorSimParams {
    SensorSimParams {
        full_well_e: 20_000.0,
        read_noise_e: 12.0,
        vignetting: 0.5,
        gain_jitter_frac: 0.02,
        jpeg_quality: 80,
    }
}

fn bench_sensor(c: &mut Criterion) {
    let world = lab();
    let rig = dsloc_hal::sim::default_rig();
    let laser = LaserSimParams { sensor: realistic_sensor(), ..Default::default() };
    let stereo = StereoSimParams { sensor: realistic_sensor(), ..Default::default() };
    let pose = Pose2::default();
    let mjpg = |a, b| as_streamed_pair("bench", [PixelFormat::Mjpg; 2], 80, a, b).expect("encodes");
    let mut seq = 0;
    c.bench_function("render stereo pair + laser frame 640x480, every camera source on", |b| {
        b.iter(|| {
            seq += 1;
            let (l, r) =
                render_stereo(&world, &rig.stereo, &stereo, &pose, seq).expect("rectified");
            let (on, off) = render_laser(&world, &rig.laser, &laser, &pose, seq);
            let off = off.expect("a laser-off frame");
            black_box((mjpg(l, r), mjpg(on, off)))
        })
    });
    // The sensor model alone, and the MJPG round trip alone.
    c.bench_function("render stereo pair + laser frame 640x480, sensor model, no MJPG", |b| {
        b.iter(|| {
            seq += 1;
            let pair = render_stereo(&world, &rig.stereo, &stereo, &pose, seq).expect("rectified");
            black_box((pair, render_laser(&world, &rig.laser, &laser, &pose, seq)))
        })
    });
    let (l, r) = render_stereo(&world, &rig.stereo, &stereo, &pose, 0).expect("rectified");
    c.bench_function("mjpg round trip of two 640x480 images", |b| {
        b.iter(|| black_box(mjpg(l.clone(), r.clone())))
    });
}

/// The `[sim]` tables of config/sim-realistic.toml this bench renders with.
#[derive(serde::Deserialize)]
struct RealisticSim {
    world: PathBuf,
    laser: LaserSimParams,
    stereo: StereoSimParams,
    vibration: VibrationParams,
    mismatch: SimMismatch,
}

#[derive(serde::Deserialize)]
struct RealisticProfile {
    sim: RealisticSim,
}

fn bench_realistic(c: &mut Criterion) {
    let config = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config");
    let text = std::fs::read_to_string(config.join("sim-realistic.toml")).expect("the profile");
    // Only the keys above are read; the rest (base, daemon, ...) is not rendering's.
    let profile: RealisticProfile = toml::from_str(&text).expect("the profile's [sim] tables");
    let p = profile.sim;
    let world = World::load(&config.join(&p.world)).expect("the profile's world");
    let rig = p.mismatch.true_rig(&dsloc_hal::sim::default_rig());
    let pose = Pose2::default();
    let (lq, sq) = (p.laser.sensor.jpeg_quality, p.stereo.sensor.jpeg_quality);
    let mut seq = 0;
    c.bench_function("render stereo pair + laser frame 640x480, the realistic profile", |b| {
        b.iter(|| {
            seq += 1;
            // A walking person: the world at a time that moves with each capture.
            let world = world.at(seq, seq as f64 * 3.0);
            let robot = p.vibration.robot_pose(&pose, seq, Shutter::Stereo);
            let (l, r) =
                render_stereo_at(&world, &rig.stereo, &p.stereo, &robot, seq).expect("the pair");
            let robot = p.vibration.robot_pose(&pose, seq, Shutter::Laser);
            let (on, off) = render_laser_at(&world, &rig.laser, &p.laser, &robot, seq);
            let off = off.expect("a laser-off frame");
            let stereo = as_streamed_pair("bench", [PixelFormat::Mjpg; 2], sq, l, r);
            let laser = as_streamed_pair("bench", [PixelFormat::Mjpg; 2], lq, on, off);
            black_box((stereo.expect("encodes"), laser.expect("encodes")))
        })
    });
}

fn bench_stereo_pair(c: &mut Criterion) {
    let world = lab();
    let rig = dsloc_hal::sim::default_rig().stereo;
    let distorted = distorted_rig();
    let virt = virtual_rectified(&distorted).expect("the distorted rig has a virtual camera");
    let (params, pose) = (StereoSimParams::default(), Pose2::default());
    let mut group = c.benchmark_group("stereo_pair");
    group.bench_function("rectified_640x480", |b| {
        b.iter(|| black_box(render_stereo(&world, &rig, &params, &pose, 0).expect("rectified")))
    });
    let name = format!("virtual_{}x{}", virt.left.width, virt.left.height);
    group.bench_function(name.as_str(), |b| {
        b.iter(|| black_box(render_stereo(&world, &virt, &params, &pose, 0).expect("virtual")))
    });
    group.bench_function("unrectified_640x480", |b| {
        b.iter(|| {
            black_box(
                render_unrectified_stereo(&world, &distorted, &params, &pose, 0)
                    .expect("unrectified"),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench_render, bench_sensor, bench_realistic, bench_stereo_pair);
criterion_main!(benches);
