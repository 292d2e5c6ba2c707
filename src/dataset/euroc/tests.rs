use super::yaml::Document;
use super::*;
use nalgebra::{Point3, Vector3};

/// `mav0/cam0/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM0: &str = include_str!("../../../tests/data/euroc/cam0-sensor.yaml");

/// `mav0/cam1/sensor.yaml` of EuRoC V1_01_easy, verbatim.
const CAM1: &str = include_str!("../../../tests/data/euroc/cam1-sensor.yaml");

fn doc(text: &str) -> Result<Document, EurocError> {
    Document::parse(text, Path::new("cam0/sensor.yaml"))
}

fn camera(text: &str) -> Result<(Intrinsics, Isometry3<f64>), EurocError> {
    parse_camera(text, Path::new("cam0/sensor.yaml"))
}

fn message(result: Result<impl std::fmt::Debug, EurocError>) -> String {
    result.unwrap_err().to_string()
}

#[test]
fn parses_the_opencv_dialect() {
    let d = doc(CAM0).unwrap();
    assert_eq!(d.scalar("sensor_type").unwrap(), ("camera", 3));
    assert_eq!(d.scalar("comment").unwrap().0, "VI-Sensor cam0 (MT9M034)");
    assert_eq!(d.scalar("T_BS.rows").unwrap(), ("4", 9));
    let (data, line) = d.numbers::<16>("T_BS.data").unwrap();
    assert_eq!((data[0], data[4], data[15], line), (0.0148655429818, 0.999557249008, 1.0, 10));
    // The trailing comment is not part of the list.
    assert_eq!(d.numbers::<4>("intrinsics").unwrap().0[3], 248.375);
    assert_eq!(d.numbers::<4>("distortion_coefficients").unwrap().0[3], 1.76187114e-05);
    // `#` inside a value is a comment only after white space; quotes are removed.
    let d = doc("a: x#y # note\nb: 'q # r'\nc: []\nd: [ 1 ,\n\n  # a comment line\n 2 ]").unwrap();
    assert_eq!(d.scalar("a").unwrap().0, "x#y");
    assert_eq!(d.scalar("b").unwrap().0, "q # r");
    assert_eq!(d.numbers::<0>("c").unwrap().0, [0.0; 0]);
    assert_eq!(d.numbers::<2>("d").unwrap().0, [1.0, 2.0]);
}

#[test]
fn yaml_directive_only_before_content() {
    assert!(doc("%YAML:1.0\n---\nk: 1\n").is_ok());
    let e = message(doc("k: 1\n%YAML:1.0\n"));
    assert_eq!(e, "cam0/sensor.yaml:2: expected `key: value`, found `%YAML:1.0`");
}

#[test]
fn syntax_errors_name_the_line() {
    let cases = [
        ("a: 1\n  b: 2\n", "cam0/sensor.yaml:2: unexpected indentation before `b`"),
        ("a: [1, 2,\n3\nb: 4\n", "cam0/sensor.yaml:1: `a`: list opened here is never closed"),
        ("a: [1,, 2]\n", "cam0/sensor.yaml:1: `a`: empty list element"),
        ("a: [1, [2]]\n", "cam0/sensor.yaml:1: `a`: nested lists are not supported"),
        // Found by tests/parse_euroc.rs: a list without its `]` ran into the next key's list
        // and was reported there.
        (
            "a: [1, 2,\n  3\nb: [4]\n",
            "cam0/sensor.yaml:1: `a`: list opened here is not closed before the `[` on line 3 \
             (nested lists are not supported)",
        ),
        ("a: [1] x\n", "cam0/sensor.yaml:1: `a`: unexpected `x` after `]`"),
        ("a: 1\nb: 2\na: 3\n", "cam0/sensor.yaml:3: duplicate key `a`"),
        ("m:\n  a: 1\n   b: 2\n", "cam0/sensor.yaml:3: `b` is not aligned with its map"),
        ("m:\n  a:\n    b: 1\n", "cam0/sensor.yaml:2: `a`: maps nest one level only"),
        ("m: {a: 1}\n", "cam0/sensor.yaml:1: `m`: `{`: flow maps"),
        ("just text\n", "cam0/sensor.yaml:1: expected `key: value`, found `just text`"),
    ];
    for (text, expected) in cases {
        let e = message(doc(text));
        assert!(e.starts_with(expected), "{text:?}: {e}");
    }
}

/// Found by tests/parse_euroc.rs: blanks inside a list took time quadratic in their number
/// (a 50 kB line: 1 s; this one would take hours).
#[test]
fn a_long_line_in_a_list_reads_in_linear_time() {
    let text = format!("a: [1,{}\n 2]\n", " ".repeat(2_000_000));
    let t = std::time::Instant::now();
    let d = doc(&text).unwrap();
    assert_eq!(d.numbers::<2>("a").unwrap(), ([1.0, 2.0], 1));
    assert!(t.elapsed() < std::time::Duration::from_secs(2), "{:?}", t.elapsed());
}

#[test]
fn missing_keys_wrong_counts_and_bad_numbers() {
    let d = doc(CAM0).unwrap();
    assert_eq!(message(d.scalar("nope")), "cam0/sensor.yaml: missing key `nope`");
    assert_eq!(message(d.scalar("T_BS.nope")), "cam0/sensor.yaml:7: missing key `T_BS.nope`");
    assert_eq!(
        message(d.numbers::<3>("intrinsics")),
        "cam0/sensor.yaml:19: key `intrinsics`: expected 3 numbers, found 4"
    );
    assert_eq!(
        message(d.numbers::<2>("camera_model")),
        "cam0/sensor.yaml:18: key `camera_model`: expected a list of 2 numbers, found a single value"
    );
    let bad = CAM0.replace("0.025715529948", "0.02571x");
    assert_eq!(
        message(camera(&bad)),
        "cam0/sensor.yaml:11: key `T_BS.data`: `0.02571x` is not a finite number (element 7)"
    );
    let short = CAM0.replace("[458.654, 457.296, 367.215, 248.375]", "[458.654, 457.296, 367.2]");
    assert_eq!(
        message(camera(&short)),
        "cam0/sensor.yaml:19: key `intrinsics`: expected 4 numbers, found 3"
    );
    let e = message(camera(&CAM0.replace("intrinsics: [", "intrinsic: [")));
    assert_eq!(e, "cam0/sensor.yaml: missing key `intrinsics`");
    let e = message(camera(&CAM0.replace("[752, 480]", "[752.5, 480]")));
    assert_eq!(e, "cam0/sensor.yaml:17: key `resolution`: 752.5 is not a whole number ≥ 0");
    let e = message(camera(&CAM0.replace("rows: 4", "rows: 3")));
    assert_eq!(e, "cam0/sensor.yaml:9: key `T_BS.rows`: expected 4, found `3`");
}

#[test]
fn unsupported_models_are_typed_errors() {
    let e = camera(&CAM0.replace("radial-tangential", "equidistant")).unwrap_err();
    assert!(
        matches!(&e, EurocError::Unsupported { key, found, line: 20, .. }
            if key == "distortion_model" && found == "equidistant"),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "cam0/sensor.yaml:20: key `distortion_model`: `equidistant` is not supported \
         (only `radial-tangential`)"
    );
    let e = camera(&CAM0.replace("pinhole", "omni")).unwrap_err();
    assert!(matches!(&e, EurocError::Unsupported { key, .. } if key == "camera_model"), "{e}");
    let e = camera(&CAM0.replace("sensor_type: camera", "sensor_type: imu")).unwrap_err();
    assert!(matches!(&e, EurocError::Unsupported { key, .. } if key == "sensor_type"), "{e}");
}

#[test]
fn t_bs_must_be_rigid() {
    let e = camera(&CAM0.replace("0.999557249008", "0.9")).unwrap_err();
    assert!(matches!(e, EurocError::NotRigid { line: 10, .. }), "{e}");
    assert!(e.to_string().contains("not orthonormal"), "{e}");
    let e = camera(&CAM0.replace("0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 0.5, 1.0]")).unwrap_err();
    assert!(e.to_string().ends_with("last row is [0, 0, 0.5, 1], not [0, 0, 0, 1]"), "{e}");
    let mirrored = CAM0.replace("0.999660727178, 0.00981", "-0.999660727178, 0.00981");
    assert!(camera(&mirrored).is_err());
    // Within tolerance the rotation is re-orthonormalized.
    let (_, t) = camera(&CAM0.replace("0.999557249008", "0.9996")).unwrap();
    let r = t.rotation.to_rotation_matrix().into_inner();
    assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-12);
}

#[test]
fn intrinsics_problems_name_the_sensor_yaml_key() {
    let e = camera(&CAM0.replace("367.215", "900")).unwrap_err();
    let EurocError::InvalidIntrinsics { problems, .. } = &e else { panic!("{e:?}") };
    assert_eq!(problems[0].0, "intrinsics[2] (cu)");
    assert!(e.to_string().starts_with("cam0/sensor.yaml: 1 problem(s):\n  intrinsics[2] (cu)"));
}

#[test]
fn relative_pose_from_two_body_poses() {
    let (left, _) = camera(CAM0).unwrap();
    // right_from_left: 2° about a tilted axis, camera 0.12 m to the right (so X_right =
    // X_left - 0.12 x̂ roughly), in metres.
    let rodrigues = Vector3::new(0.01, -0.03, 0.02);
    let rfl = Isometry3::from_parts(
        Translation3::new(-0.12, 0.004, -0.002),
        UnitQuaternion::from_scaled_axis(rodrigues),
    );
    let body_from_left = Isometry3::from_parts(
        Translation3::new(0.3, -0.1, 0.05),
        UnitQuaternion::from_euler_angles(0.4, -1.2, 2.0),
    );
    let body_from_right = body_from_left * rfl.inverse();
    let c = stereo_calibration(left, left, &body_from_left, &body_from_right);
    let r = Vector3::from(c.rotation_right_from_left);
    assert!((r - rodrigues).norm() < 1e-12, "{r}");
    let t = Vector3::from(c.translation_right_from_left_mm);
    assert!((t - Vector3::new(-120.0, 4.0, -2.0)).norm() < 1e-9, "{t}");
    // The calibration maps points as the two body poses do.
    let p = Point3::new(0.2, -0.1, 3.0);
    let via_body = body_from_right.inverse() * (body_from_left * p) * 1000.0;
    let via_calibration = c.right_from_left() * (p * 1000.0);
    assert!((via_body - via_calibration).norm() < 1e-9);
    assert_eq!(c.left_mount.position_mm, [0.0; 3]);
    assert!(!c.rectified);
}

#[test]
fn euroc_v101_calibration() {
    let (left, b0) = camera(CAM0).unwrap();
    let (right, b1) = parse_camera(CAM1, Path::new("cam1/sensor.yaml")).unwrap();
    assert_eq!((left.width, left.height, left.fx, left.cy), (752, 480, 458.654, 248.375));
    assert_eq!(right.distortion, [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05, 0.0]);
    let c = stereo_calibration(left, right, &b0, &b1);
    // Matches T_cn_cnm1 of EuRoC's Kalibr camchain: 110.07 mm, 0.82° mostly about x.
    let angle = Vector3::from(c.rotation_right_from_left).norm();
    assert!((c.baseline_mm() - 110.0778).abs() < 1e-3, "{}", c.baseline_mm());
    assert!((angle - 0.014284).abs() < 1e-5, "{angle}");
    let r = Vector3::from(c.rotation_right_from_left);
    assert!((r - Vector3::new(-0.014091, 0.000360, -0.002315)).amax() < 1e-5, "{r}");
    // The right camera sits to the left camera's right: X_right = X_left - baseline · x̂.
    let [tx, ty, tz] = c.translation_right_from_left_mm;
    assert!(tx < -109.0 && ty.abs() < 1.0 && tz.abs() < 1.0, "{tx} {ty} {tz}");
}

fn small_calibration() -> StereoCalibration {
    let k = Intrinsics {
        width: 32,
        height: 24,
        fx: 30.0,
        fy: 30.0,
        cx: 16.0,
        cy: 12.0,
        distortion: [-0.1, 0.01, 0.0, 0.0, 0.0],
    };
    stereo_calibration(k, k, &Isometry3::identity(), &Isometry3::translation(0.1, 0.0, 0.0))
}

/// A folder with frames stamped 1000, 2000, ...; the left image of frame i is all i.
fn folder(frames: u8) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<_> = (1..=frames)
        .map(|i| (u64::from(i) * 1000, GrayImage::filled(32, 24, i), GrayImage::filled(32, 24, 0)))
        .collect();
    let mav0 = write_folder(dir.path(), &small_calibration(), &frames).unwrap();
    (dir, mav0)
}

#[test]
fn pairs_are_the_common_stamps_sorted() {
    let (_dir, mav0) = folder(3);
    let left_csv = mav0.join("cam0/data.csv");
    let text = std::fs::read_to_string(&left_csv).unwrap();
    std::fs::write(&left_csv, format!("{text}500,500.png\r\n\n")).unwrap();
    let right_csv = mav0.join("cam1/data.csv");
    std::fs::write(&right_csv, "#timestamp [ns],filename\r\n1000,1000.png\r\n3000, 3000.png\r\n")
        .unwrap();
    let e = EurocStereo::open(&mav0).unwrap();
    assert_eq!(e.root, mav0);
    let stamps: Vec<u64> = e.pairs.iter().map(|p| p.stamp_ns).collect();
    assert_eq!((stamps, e.unpaired), (vec![1000, 3000], 2));
    assert_eq!(e.pairs[1].left, mav0.join("cam0/data/3000.png"));
    assert_eq!(e.pairs[1].right, mav0.join("cam1/data/3000.png"));
    let frame = e.load_pair(1).unwrap();
    assert_eq!(
        (frame.meta.seq, frame.meta.stamp, frame.right_stamp),
        (1, Stamp(3000), Stamp(3000))
    );
    assert_eq!(frame.left.get(0, 0), Some(3));
}

#[test]
fn data_csv_errors_name_file_and_line() {
    let (_dir, mav0) = folder(1);
    let csv = mav0.join("cam1/data.csv");
    let cases = [
        ("1000", "expected `timestamp,filename`, found `1000`"),
        ("1000,a.png,extra", "expected `timestamp,filename`, found `1000,a.png,extra`"),
        ("1000,", "the file name is empty"),
        ("12a4,12a4.png", "`12a4` is not a timestamp in nanoseconds"),
        ("-5,x.png", "`-5` is not a timestamp in nanoseconds"),
        ("1000,1000.png", "timestamp 1000 is listed twice (also on line 2)"),
    ];
    for (line, expected) in cases {
        std::fs::write(&csv, format!("#timestamp [ns],filename\n1000,1000.png\n{line}\n")).unwrap();
        let e = EurocStereo::open(&mav0).unwrap_err();
        assert!(matches!(&e, EurocError::Csv { line: 3, path, .. } if *path == csv), "{e:?}");
        assert_eq!(e.to_string(), format!("{}:3: {expected}", csv.display()));
    }
}

#[test]
fn load_pair_checks_the_image_size() {
    let (_dir, mav0) = folder(2);
    let bad = mav0.join("cam1/data/2000.png");
    GrayImage::filled(24, 32, 7).save_png(&bad).unwrap();
    let e = EurocStereo::open(&mav0).unwrap();
    assert!(e.load_pair(0).is_ok());
    let err = e.load_pair(1).unwrap_err();
    assert!(
        matches!(&err, EurocError::ImageSize { path, camera: "cam1", expected: [32, 24], found: [24, 32] }
            if *path == bad),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        format!("{}: image is 24x32, but cam1's sensor.yaml says 32x24", bad.display())
    );
    let err = e.load_pair(2).unwrap_err();
    assert_eq!(err.to_string(), "no pair 2: the folder has 2 pair(s)");
}
