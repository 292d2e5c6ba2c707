//! `dsloc sim render`: the PNG files it writes, and its errors.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, repo};
use std::path::Path;

fn size(path: &Path) -> (u32, u32) {
    image::image_dimensions(path).unwrap()
}

#[test]
fn renders_every_sensor_and_a_top_view() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("render");
    let o = dsloc(&["sim", "render", "--pose", "300,-100,-15", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["laser.png", "laser_off.png", "left.png", "right.png"] {
        assert_eq!(size(&dir.join(name)), (640, 480), "{name}");
    }
    let (w, h) = size(&dir.join("top.png"));
    assert!(w > 300 && h > 300, "top view {w}x{h}");
    let laser = image::open(dir.join("laser.png")).unwrap().into_luma8();
    let off = image::open(dir.join("laser_off.png")).unwrap().into_luma8();
    let brighter = laser.pixels().zip(off.pixels()).filter(|(a, b)| a.0[0] > b.0[0] + 60).count();
    assert!(brighter > 50, "the laser-on frame shows a stripe ({brighter} bright pixels)");
}

/// `sim render` into `dir` with a configuration of the lab and `extra`, and the left image.
fn render_left(dir: &Path, extra: &str) -> image::GrayImage {
    let world = repo().join("config/worlds/lab.toml");
    let config = dir.with_extension("toml");
    let text = format!("[sim]\nworld = {:?}\n[sim.stereo]\nnoise_sigma = 0.0\n{extra}", world);
    std::fs::write(&config, text).unwrap();
    let (config, dir) = (config.to_str().unwrap(), dir.to_str().unwrap());
    let o = dsloc(&["sim", "render", "--config", config, "--pose", "0,0,0", "--out", dir]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    image::open(Path::new(dir).join("left.png")).unwrap().into_luma8()
}

#[test]
fn a_camera_that_streams_mjpg_is_rendered_through_the_jpeg_round_trip() {
    let out = tempfile::tempdir().unwrap();
    let plain = render_left(&out.path().join("raw"), "");
    let mjpg =
        "[sim.stereo.sensor]\njpeg_quality = 50\n[devices.stereo_left]\npixel_format = \"mjpg\"\n";
    let jpeg = render_left(&out.path().join("mjpg"), mjpg);
    let diff: Vec<i32> = plain
        .pixels()
        .zip(jpeg.pixels())
        .map(|(a, b)| i32::from(a.0[0]) - i32::from(b.0[0]))
        .collect();
    let changed = diff.iter().filter(|d| **d != 0).count();
    let mean_abs = diff.iter().map(|d| f64::from(d.abs())).sum::<f64>() / diff.len() as f64;
    // JPEG at quality 50 changes most pixels a little, none of the picture's content.
    assert!(changed > diff.len() / 4, "{changed} of {} pixels changed", diff.len());
    assert!(mean_abs > 0.3 && mean_abs < 6.0, "mean |difference| {mean_abs:.2} gray levels");
}

#[test]
fn a_bad_pose_or_world_is_a_clear_error() {
    let out = tempfile::tempdir().unwrap();
    let o = dsloc(&["sim", "render", "--pose", "1,2", "--out", out.path().to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("Z,Y,THETA"));
    let o = dsloc(&[
        "sim",
        "render",
        "--pose",
        "0,0,0",
        "--world",
        "/nonexistent/world.toml",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/world.toml"));
}

#[test]
fn a_simulated_route_runs_the_laser_path_after_every_move() {
    // Its maps into a folder of the test's, not the checkout's out/.
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    let maps = maps.to_str().unwrap();
    let o =
        dsloc(&["sim", "route", "--moves", "T500,R30,T-300", "--speedup", "50", "--maps", maps]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("3 of 3 steps estimated"), "{out}");
    assert!(dir.path().join("maps/maps.png").is_file(), "{out}");
    let o = dsloc(&["sim", "route", "--moves", "T500,X3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("\"X3\""));
}
