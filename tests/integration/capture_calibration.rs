//! `dsloc capture --calibration DIR` with the simulator backend (no V4L2 device here): the
//! frame sets land in the layouts the calibration commands read, readable and of the
//! configured size; a world with boards shows board k on view k, and `calibrate extrinsics`
//! recovers the camera's mount from the captured files.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc, repo, temp_dir};
use dsloc::config::Config;
use dsloc_hal::GrayImage;
use std::path::Path;

fn capture(config: &Path, out: &Path, views: &str) -> std::process::Output {
    let (config, out) = (config.to_str().unwrap(), out.to_str().unwrap());
    dsloc(&[
        "capture",
        "--calibration",
        out,
        "--config",
        config,
        "--views",
        views,
        "--interval-s",
        "0",
    ])
}

#[test]
fn two_views_of_the_lab_are_written_in_the_calibration_layouts() {
    let config_path = repo().join("config/sim.toml");
    let config = Config::load(&config_path).unwrap();
    let dir = temp_dir("lab");
    let out = dir.join("views");
    let run = capture(&config_path, &out, "2");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stereo = (config.calibration.stereo.left.width, config.calibration.stereo.left.height);
    let k = config.calibration.laser.intrinsics;
    for (folder, size) in [
        ("left", stereo),
        ("right", stereo),
        ("off", (k.width, k.height)),
        ("on", (k.width, k.height)),
    ] {
        let mut names: Vec<String> = std::fs::read_dir(out.join(folder))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["000.png", "001.png"], "{folder}");
        for name in names {
            let image = GrayImage::load(&out.join(folder).join(name)).unwrap();
            assert_eq!((image.width(), image.height()), size, "{folder}");
        }
    }
    // A second session into the same directory would mix views: refused, naming the folder.
    let again = capture(&config_path, &out, "1");
    assert!(!again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains(&out.join("left").display().to_string()) && stderr.contains("already"),
        "{stderr}"
    );
}

const WORLD: &str = r#"
name = "two boards"

# View 0: for the left camera (50, 60, 600 mm), 1 m ahead.
[[boards]]
cols = 9
rows = 6
square_mm = 50.0
center_mm = [1000.0, 40.0, 620.0]
yaw_deg = 8.0
pitch_deg = -5.0
roll_deg = 3.0

# View 1: for the laser camera (100, 0, 300 mm, pitched 15° down), 0.8 m ahead.
[[boards]]
cols = 9
rows = 6
square_mm = 30.0
center_mm = [800.0, 0.0, 120.0]
yaw_deg = -5.0
pitch_deg = 15.0
roll_deg = 2.0
"#;

#[test]
fn a_world_of_boards_shows_one_per_view_and_the_mounts_follow() {
    let dir = temp_dir("boards");
    std::fs::write(dir.join("world.toml"), WORLD).unwrap();
    let config = dir.join("dsloc.toml");
    std::fs::write(&config, "[sim]\nworld = \"world.toml\"\n").unwrap();
    let out = dir.join("views");
    let run = capture(&config, &out, "2");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rig = dsloc_hal::sim::default_rig();
    for (camera, square, pose, truth) in [
        ("left", "50", "1000,40,620,8,-5,3", rig.stereo.left_mount),
        ("laser", "30", "800,0,120,-5,15,2", rig.laser.mount),
    ] {
        let frag = dir.join(format!("{camera}.toml"));
        let (images, config, frag_s) =
            (out.to_str().unwrap(), config.to_str().unwrap(), frag.to_str().unwrap());
        let run = dsloc(&[
            "calibrate",
            "extrinsics",
            "--images",
            images,
            "--board",
            "9x6",
            "--square",
            square,
            "--board-pose",
            pose,
            "--camera",
            camera,
            "--config",
            config,
            "--min-views",
            "1",
            "--out",
            frag_s,
        ]);
        let stdout = String::from_utf8_lossy(&run.stdout);
        assert!(run.status.success(), "{camera}: {}{stdout}", String::from_utf8_lossy(&run.stderr));
        // Each camera sees only its own board: the other view is rejected, naming its file.
        assert!(stdout.contains("rejected: no 9×6 chessboard found"), "{stdout}");
        let table: toml::Table = toml::from_str(&std::fs::read_to_string(&frag).unwrap()).unwrap();
        let section = if camera == "left" {
            &table["calibration"]["stereo"]["left_mount"]
        } else {
            &table["calibration"]["laser"]["mount"]
        };
        let mount: dsloc_hal::Mount = section.clone().try_into().unwrap();
        let d: f64 = mount
            .position_mm
            .iter()
            .zip(truth.position_mm)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let angle = (mount.yaw_deg - truth.yaw_deg)
            .abs()
            .max((mount.pitch_deg - truth.pitch_deg).abs())
            .max((mount.roll_deg - truth.roll_deg).abs());
        assert!(d < 2.0 && angle < 0.2, "{camera}: {mount:?} vs {truth:?}");
    }
}

const SEQUENCE_WORLD: &str = r#"
name = "one board"

# For the left camera (50, 60, 600 mm): 1.6 m ahead, in view on turns of ±15°.
[[boards]]
cols = 9
rows = 6
square_mm = 50.0
center_mm = [1600.0, 60.0, 600.0]
yaw_deg = -10.0
pitch_deg = -5.0
roll_deg = 2.0
"#;

/// The robot makes the moves through the serial driver and the simulated controller; the
/// poses come from its wheel odometry (with the simulated base's slip and drift), the images
/// from where it really is. Measured: 3.4 mm and 0.46° from the rig's mount, the error of
/// the odometry over the straight move.
#[test]
fn a_rotation_sequence_is_captured_with_its_odometry_and_gives_the_mount() {
    let dir = temp_dir("sequence");
    std::fs::write(dir.join("world.toml"), SEQUENCE_WORLD).unwrap();
    let config = dir.join("dsloc.toml");
    std::fs::write(&config, "[sim]\nworld = \"world.toml\"\n[sim.base]\ntime_scale = 0.02\n")
        .unwrap();
    let out = dir.join("views");
    let (config_s, out_s) = (config.to_str().unwrap(), out.to_str().unwrap());
    let moves = "R15,R-30,R15,T300,R15,R-30";
    let args = ["capture", "--calibration", out_s, "--config", config_s, "--interval-s", "0"];
    let run = dsloc(&[&args[..], &["--moves", moves]].concat());
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let poses = std::fs::read_to_string(out.join("poses.csv")).unwrap();
    let rows: Vec<Vec<f64>> = poses
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 7, "{poses}");
    for (row, want_deg) in rows.iter().zip([0.0, 15.0, -15.0, 0.0, 0.0, 15.0, -15.0]) {
        assert!((row[2] - want_deg).abs() < 1.0, "{poses}");
    }
    assert!((rows[4][0] - 300.0).abs() < 15.0, "{poses}");

    let frag = dir.join("mount.toml");
    let run = dsloc(&[
        "calibrate",
        "extrinsics-sequence",
        "--images",
        out_s,
        "--board",
        "9x6",
        "--square",
        "50",
        "--config",
        config_s,
        "--out",
        frag.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{}{stdout}", String::from_utf8_lossy(&run.stderr));
    let frag: toml::Table = toml::from_str(&std::fs::read_to_string(&frag).unwrap()).unwrap();
    let mount: dsloc_hal::Mount =
        frag["calibration"]["stereo"]["left_mount"].clone().try_into().unwrap();
    let truth = dsloc_hal::sim::default_rig().stereo.left_mount;
    let off_mm = (0..3).map(|i| (mount.position_mm[i] - truth.position_mm[i]).powi(2)).sum::<f64>();
    let off_deg =
        (mount.yaw_deg - truth.yaw_deg).abs().max((mount.pitch_deg - truth.pitch_deg).abs());
    println!("mount {mount:?}: {:.2} mm, {off_deg:.3}° off", off_mm.sqrt());
    assert!(off_mm.sqrt() < 10.0 && off_deg < 1.5, "{mount:?}\n{stdout}");

    // A move the controller cannot make: the views before it and their poses are kept.
    let out2 = dir.join("refused");
    let out2_s = out2.to_str().unwrap();
    let args = ["capture", "--calibration", out2_s, "--config", config_s, "--interval-s", "0"];
    let run = dsloc(&[&args[..], &["--moves", "R15,R400"]].concat());
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("move R400 before view 2") && stderr.contains("2 views"), "{stderr}");
    let kept = std::fs::read_to_string(out2.join("poses.csv")).unwrap();
    assert_eq!(kept.lines().count(), 3, "{kept}");
}
