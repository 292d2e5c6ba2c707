//! `dsloc sim render`: the PNG files it writes, and its errors.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::dsloc;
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
