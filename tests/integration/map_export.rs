//! The maps exported: PLY headers that match the maps, PNG and SVG pictures in the manner of
//! the paper's Fig. 9 (three panels), and errors that name the file.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::laser::{Profile, ProfilePoint};
use dsloc::map::{write_picture, FeatureMap, LaserMap, MapError, MapParams, Panel, PictureStyle};
use dsloc::vision::{Landmark, StereoView};
use dsloc_hal::Pose2;
use nalgebra::Vector3;
use std::path::Path;

/// The walls of a 5 m × 3 m room, the robot-frame profile seen from `pose`.
fn room_profile(pose: &Pose2) -> Profile {
    let inv = pose.inverse();
    let mut points = Vec::new();
    let mut add = |z: f64, y: f64| {
        let [z_mm, y_mm] = inv.transform_point([z, y]);
        if z_mm > 100.0 {
            points.push(ProfilePoint { z_mm, y_mm, column: 0, row: 0.0, quality: 10.0 });
        }
    };
    for i in 0..=250 {
        let t = -500.0 + 20.0 * f64::from(i);
        add(t, 1500.0);
        add(t, -1500.0);
    }
    for i in 0..=150 {
        add(4500.0, -1500.0 + 20.0 * f64::from(i));
    }
    Profile { points, ..Profile::default() }
}

/// Twelve textured points on the walls, as landmarks seen from `pose`.
fn landmarks(pose: &Pose2) -> StereoView {
    let inv = pose.inverse();
    let landmarks = (0..12u32)
        .map(|i| {
            let (z, y) = if i < 6 {
                (400.0 * f64::from(i), 1500.0)
            } else {
                (4500.0, 400.0 * (f64::from(i) - 9.0))
            };
            let [f, l] = inv.transform_point([z, y]);
            let mut descriptor = [0f32; 128];
            descriptor
                .iter_mut()
                .enumerate()
                .for_each(|(k, d)| *d = ((i as usize * 29 + k * 7) % 53) as f32 * 4.0);
            Landmark {
                left_px: [0.0; 2],
                right_px: [0.0; 2],
                position_mm: Vector3::new(f, l, 250.0 + 50.0 * f64::from(i % 3)),
                descriptor,
                size: 4.0,
            }
        })
        .collect();
    StereoView { landmarks, ..StereoView::default() }
}

fn route() -> Vec<Pose2> {
    let mut poses = vec![Pose2::default()];
    for motion in [(500.0, 0.0), (0.0, 0.35), (600.0, 0.0), (0.0, -0.6), (500.0, 0.0)] {
        let last = *poses.last().unwrap();
        poses.push(last.compose(&Pose2::new(motion.0, 0.0, motion.1)));
    }
    poses
}

/// Maps built along `route` from poses off by `drift` per step.
fn build(drift: Pose2) -> (LaserMap, FeatureMap, Vec<Pose2>) {
    let params = MapParams::default();
    let (mut laser, mut features) = (LaserMap::new(&params), FeatureMap::new(&params));
    let mut estimate = Vec::new();
    let mut error = Pose2::default();
    for truth in route() {
        let believed = truth.compose(&error);
        laser.insert(&believed, &room_profile(&truth));
        features.insert(&believed, &landmarks(&truth));
        estimate.push(believed);
        error = error.compose(&drift);
    }
    (laser, features, estimate)
}

fn ply_vertices(path: &Path) -> (usize, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (header, body) = text.split_once("end_header\n").unwrap();
    assert!(header.starts_with("ply\nformat ascii 1.0\n"), "{header}");
    let count =
        header.lines().find_map(|l| l.strip_prefix("element vertex ")).unwrap().parse().unwrap();
    (count, body.lines().map(String::from).collect())
}

#[test]
fn ply_files_hold_every_point_with_its_count() {
    let dir = tempfile::tempdir().unwrap();
    let (laser, features, _) = build(Pose2::default());
    let (laser_ply, feature_ply) = (dir.path().join("laser.ply"), dir.path().join("features.ply"));
    laser.write_ply(&laser_ply, 120.0).unwrap();
    features.write_ply(&feature_ply).unwrap();

    let (n, rows) = ply_vertices(&laser_ply);
    assert_eq!((n, rows.len()), (laser.len(), laser.len()));
    let header = std::fs::read_to_string(&laser_ply).unwrap();
    assert!(header.contains("property uint count\n"));
    let total: u64 =
        rows.iter().map(|r| r.split(' ').nth(3).unwrap().parse::<u64>().unwrap()).sum();
    assert_eq!(total, laser.points().map(|p| p.count).sum::<u64>());
    assert!(rows.iter().all(|r| r.split(' ').nth(2) == Some("120.00")));

    let (n, rows) = ply_vertices(&feature_ply);
    assert_eq!((n, rows.len(), n), (features.len(), features.len(), 12));
    assert!(std::fs::read_to_string(&feature_ply)
        .unwrap()
        .contains("property uint observations\n"));
    // Every wall point was seen from all six poses, the true poses: one feature each.
    assert!(rows.iter().all(|r| r.ends_with(" 6")), "{rows:?}");
}

fn panels<'a>(maps: &'a [(LaserMap, FeatureMap, Vec<Pose2>); 3]) -> Vec<Panel<'a>> {
    let titles = ["fusion", "TrICP only", "SIFT only"];
    maps.iter()
        .zip(titles)
        .enumerate()
        .map(|(i, ((laser, features, trajectory), title))| Panel {
            title: title.to_string(),
            laser,
            features: (i == 0).then_some(features),
            trajectory: trajectory.clone(),
        })
        .collect()
}

fn three_maps() -> [(LaserMap, FeatureMap, Vec<Pose2>); 3] {
    [
        build(Pose2::default()),
        build(Pose2::new(15.0, 10.0, 0.012)),
        build(Pose2::new(-20.0, -15.0, -0.02)),
    ]
}

fn colour_pixels(image: &image::RgbImage, rgb: [u8; 3]) -> usize {
    image.pixels().filter(|p| p.0 == rgb).count()
}

#[test]
fn png_has_three_panels_with_laser_and_feature_points() {
    let dir = tempfile::tempdir().unwrap();
    let maps = three_maps();
    let truth = route();
    let style = PictureStyle::default();
    let path = dir.path().join("maps.png");
    write_picture(&path, &panels(&maps), Some(&truth), &style).unwrap();
    if let Ok(keep) = std::env::var("DSLOC_KEEP_MAP_PICTURE") {
        std::fs::copy(&path, keep).unwrap();
    }
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (3 * style.panel_width_px, style.panel_height_px));
    assert!(colour_pixels(&image, style.laser_rgb) > 500);
    assert!(colour_pixels(&image, style.feature_rgb) > 12);
    assert!(colour_pixels(&image, style.trajectory_rgb) > 100);
    assert!(colour_pixels(&image, style.ground_truth_rgb) > 100);
    // Laser points in every panel, features only in the first.
    let w = style.panel_width_px;
    for k in 0..3 {
        let panel =
            image::imageops::crop_imm(&image, k * w, 0, w, style.panel_height_px).to_image();
        assert!(colour_pixels(&panel, style.laser_rgb) > 100, "panel {k}");
        assert_eq!(colour_pixels(&panel, style.feature_rgb) > 0, k == 0, "panel {k}");
    }
}

#[test]
fn svg_has_one_element_per_point_and_pose() {
    let dir = tempfile::tempdir().unwrap();
    let maps = three_maps();
    let truth = route();
    let style = PictureStyle::default();
    let path = dir.path().join("maps.svg");
    write_picture(&path, &panels(&maps), Some(&truth), &style).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches('<').count(), svg.matches('>').count());
    let hex = |[r, g, b]: [u8; 3]| format!("#{r:02X}{g:02X}{b:02X}");
    let circles = |rgb, fill: bool| {
        let attr = if fill {
            format!(r#"fill="{}""#, hex(rgb))
        } else {
            format!(r#"stroke="{}""#, hex(rgb))
        };
        svg.lines().filter(|l| l.starts_with("<circle") && l.contains(&attr)).count()
    };
    let laser_points: usize = maps.iter().map(|m| m.0.len()).sum();
    assert_eq!(circles(style.laser_rgb, true), laser_points);
    assert_eq!(circles(style.feature_rgb, true), maps[0].1.len());
    let poses = route().len();
    assert_eq!(circles(style.trajectory_rgb, true), 3 * poses);
    assert_eq!(circles(style.ground_truth_rgb, false), 3 * poses);
    // One trajectory polyline and one heading tick per pose, in each panel.
    let stroke = format!(r#"stroke="{}""#, hex(style.trajectory_rgb));
    let polylines =
        svg.lines().filter(|l| l.starts_with("<polyline") && l.contains(&stroke)).count();
    assert_eq!(polylines, 3 * (1 + poses));
}

#[test]
fn writing_into_a_missing_directory_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (laser, features, trajectory) = build(Pose2::default());
    let panel =
        [Panel { title: "fusion".into(), laser: &laser, features: Some(&features), trajectory }];
    let style = PictureStyle::default();
    for name in ["laser.ply", "features.ply", "maps.png", "maps.svg", "maps.gif"] {
        let path = dir.path().join("missing").join(name);
        let err: MapError = match name {
            "laser.ply" => laser.write_ply(&path, 0.0).unwrap_err(),
            "features.ply" => features.write_ply(&path).unwrap_err(),
            _ => write_picture(&path, &panel, None, &style).unwrap_err(),
        };
        assert_eq!(err.path(), path);
        assert!(err.to_string().contains(&path.display().to_string()), "{err}");
        assert!(!path.exists());
    }
    let path = dir.path().join("empty.png");
    assert!(write_picture(&path, &[], None, &style).is_err());
}
