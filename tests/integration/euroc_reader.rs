//! The EuRoC reader on folders written by its own writer: the calibration and the images come
//! back, and bad inputs give errors that name the file.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use dsloc::dataset::{write_folder, EurocError, EurocStereo};
use dsloc_hal::{GrayImage, Intrinsics, Mount, Stamp, StereoCalibration};
use std::path::Path;

fn calibration() -> StereoCalibration {
    let left = Intrinsics {
        width: 64,
        height: 48,
        fx: 60.5,
        fy: 60.25,
        cx: 31.5,
        cy: 23.75,
        distortion: [-0.12, 0.02, 0.001, -0.0005, 0.0],
    };
    StereoCalibration {
        left,
        right: Intrinsics { fx: 61.0, cx: 32.1, distortion: [-0.1, 0.01, 0.0, 0.0, 0.0], ..left },
        rotation_right_from_left: [0.01, -0.02, 0.003],
        translation_right_from_left_mm: [-120.0, 1.5, -0.75],
        left_mount: Mount { position_mm: [0.0; 3], yaw_deg: 0.0, pitch_deg: 0.0, roll_deg: 0.0 },
        rectified: false,
    }
}

/// A gradient with a per-frame offset, so every image differs.
fn image(seed: u8) -> GrayImage {
    let data = (0..64 * 48u32).map(|i| ((i % 64) * 3 + i / 64 + u32::from(seed)) as u8).collect();
    GrayImage::from_vec(64, 48, data).unwrap()
}

fn frames() -> Vec<(u64, GrayImage, GrayImage)> {
    (0..4u8)
        .map(|i| (1_403_715_273_262_142_976 + u64::from(i) * 50_000_000, image(i), image(100 + i)))
        .collect()
}

#[test]
fn writes_opens_and_loads_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let frames = frames();
    let mav0 = write_folder(dir.path(), &calibration(), &frames).unwrap();
    assert_eq!(mav0, dir.path().join("mav0"));
    for opened in [dir.path(), mav0.as_path()] {
        let e = EurocStereo::open(opened).unwrap();
        assert_eq!(e.root, mav0);
        assert_eq!((e.pairs.len(), e.unpaired), (4, 0));
        let (c, want) = (e.calibration, calibration());
        assert_eq!(
            (c.left, c.right, c.left_mount, c.rectified),
            (want.left, want.right, want.left_mount, false)
        );
        for i in 0..3 {
            let (r, w) = (c.rotation_right_from_left[i], want.rotation_right_from_left[i]);
            assert!((r - w).abs() < 1e-12, "rotation {i}: {r} vs {w}");
            let (t, w) =
                (c.translation_right_from_left_mm[i], want.translation_right_from_left_mm[i]);
            assert!((t - w).abs() < 1e-9, "translation {i}: {t} vs {w}");
        }
    }
    let e = EurocStereo::open(dir.path()).unwrap();
    for (i, (stamp, left, right)) in frames.iter().enumerate() {
        let f = e.load_pair(i).unwrap();
        assert_eq!(
            (f.meta.seq, f.meta.stamp, f.right_stamp),
            (i as u64, Stamp(*stamp), Stamp(*stamp))
        );
        assert_eq!((&f.left, &f.right), (left, right), "pair {i}");
    }
}

fn written() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let mav0 = write_folder(dir.path(), &calibration(), &frames()[..2]).unwrap();
    (dir, mav0)
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{}: no {from:?} in\n{text}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn bad_sensor_yaml_names_file_line_and_key() {
    let (_dir, mav0) = written();
    let yaml = mav0.join("cam1/sensor.yaml");
    edit(&yaml, "intrinsics: [61, ", "intrinsics: [");
    let e = EurocStereo::open(&mav0).unwrap_err().to_string();
    let line = std::fs::read_to_string(&yaml)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("intrinsics:"))
        .unwrap()
        + 1;
    assert_eq!(
        e,
        format!("{}:{line}: key `intrinsics`: expected 4 numbers, found 3", yaml.display())
    );

    edit(&yaml, "distortion_model: radial-tangential", "distortion_model: equidistant");
    edit(&yaml, "intrinsics: [", "intrinsics: [61, ");
    let e = EurocStereo::open(&mav0).unwrap_err();
    assert!(matches!(&e, EurocError::Unsupported { path, .. } if *path == yaml), "{e:?}");
    assert!(e.to_string().contains("`equidistant` is not supported"), "{e}");
}

#[test]
fn missing_files_and_folders_are_named() {
    let (dir, mav0) = written();
    let e = EurocStereo::open(&dir.path().join("nope")).unwrap_err();
    assert!(e.to_string().starts_with(&format!("{}: ", dir.path().join("nope").display())), "{e}");
    let e = EurocStereo::open(&mav0.join("cam0")).unwrap_err();
    assert!(matches!(e, EurocError::NotEuroc { .. }), "{e:?}");

    let image = mav0.join("cam0/data").read_dir().unwrap().next().unwrap().unwrap().path();
    std::fs::remove_file(&image).unwrap();
    let e = EurocStereo::open(&mav0).unwrap();
    let index = e.pairs.iter().position(|p| p.left == image).unwrap();
    let err = e.load_pair(index).unwrap_err();
    assert!(matches!(&err, EurocError::Image { path, .. } if *path == image), "{err:?}");
    assert!(err.to_string().contains(&image.display().to_string()), "{err}");

    let csv = mav0.join("cam1/data.csv");
    std::fs::remove_file(&csv).unwrap();
    let e = EurocStereo::open(&mav0).unwrap_err();
    assert!(matches!(&e, EurocError::Io { path, .. } if *path == csv), "{e:?}");
    std::fs::remove_dir_all(mav0.join("cam1")).unwrap();
    let e = EurocStereo::open(&mav0).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: ", mav0.join("cam1/sensor.yaml").display())), "{e}");
}

/// The reader on a real EuRoC sequence: `EUROC_DIR=<folder> cargo test --test euroc_reader --
/// --ignored --nocapture`.
#[test]
#[ignore = "needs EUROC_DIR, a real EuRoC folder"]
fn real_folder() {
    let dir = std::env::var_os("EUROC_DIR").expect("set EUROC_DIR");
    let e = EurocStereo::open(Path::new(&dir)).unwrap();
    let c = e.calibration;
    let angle = nalgebra::Vector3::from(c.rotation_right_from_left).norm();
    println!("root {}", e.root.display());
    println!("pairs {}, unpaired {}", e.pairs.len(), e.unpaired);
    println!(
        "baseline {:.4} mm, rotation {angle:.6} rad ({:.4}°)",
        c.baseline_mm(),
        angle.to_degrees()
    );
    println!("rodrigues {:?}", c.rotation_right_from_left);
    println!("translation mm {:?}", c.translation_right_from_left_mm);
    println!("left {:?}\nright {:?}", c.left, c.right);
    for i in 0..e.pairs.len() {
        let f = e.load_pair(i).unwrap();
        assert_eq!((f.left.width(), f.left.height()), (c.left.width, c.left.height));
    }
}
