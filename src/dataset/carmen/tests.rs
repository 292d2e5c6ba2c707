use super::*;
use std::f64::consts::FRAC_PI_2;
use std::io::Write;

pub(super) fn flaser(ranges: &[f64], pose: [f64; 3], odom: [f64; 3], t: f64) -> String {
    let r: Vec<String> = ranges.iter().map(|r| r.to_string()).collect();
    format!(
        "FLASER {} {} {} {} {} {} {} {} {t} host {t}",
        ranges.len(),
        r.join(" "),
        pose[0],
        pose[1],
        pose[2],
        odom[0],
        odom[1],
        odom[2]
    )
}

pub(super) fn odom(p: [f64; 3], t: f64) -> String {
    format!("ODOM {} {} {} 0 0 0 {t} host {t}", p[0], p[1], p[2])
}

fn parse(text: &str) -> Result<CarmenLog, CarmenError> {
    CarmenLog::parse(text, Path::new("test.log"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn flaser_fields_beams_and_profile() {
    let mut ranges = vec![1.0; 180];
    ranges[90] = 2.0; // straight ahead
    ranges[0] = 81.83; // no return
    ranges[1] = 0.0; // no return
    let text = format!(
        "# comment\nPARAM robot_rearlaser_offset 0.0 nohost 0\nSYNC x\nNEFF 15\n{}\n",
        flaser(&ranges, [1.5, -2.0, 0.25], [1.0, 1.0, 0.5], 12.5)
    );
    let log = parse(&text).unwrap();
    assert_eq!(log.scans.len(), 1);
    assert_eq!(log.skipped, 3);
    let s = &log.scans[0];
    assert_eq!((s.line, s.kind, s.timestamp), (5, ScanKind::Flaser, 12.5));
    assert_eq!(s.laser_pose, Pose2::new(1500.0, -2000.0, 0.25));
    assert_eq!(s.odom_pose, Pose2::new(1000.0, 1000.0, 0.5));
    assert!(close(s.beam_angle(0), -FRAC_PI_2, 1e-12));
    assert!(close(s.beam_angle(90), 0.0, 1e-12));
    assert!(close(s.beam_angle(179), 89f64.to_radians(), 1e-12));
    let p = s.profile(s.max_range_m);
    assert_eq!(p.points.len(), 178);
    let ahead = p.points.iter().find(|q| q.column == 90).unwrap();
    assert!(close(ahead.z_mm, 2000.0, 1e-9) && close(ahead.y_mm, 0.0, 1e-9));
    // Right to left: the first kept beam (2, at −88°) is on the right (Y < 0).
    assert!(p.points[0].y_mm < -999.0 && p.points[177].y_mm > 999.0);
}

#[test]
fn odd_beam_counts_include_both_ends() {
    for (n, res_deg) in [(181, 1.0), (361, 0.5), (360, 0.5)] {
        let log = parse(&flaser(&vec![1.0; n], [0.0; 3], [0.0; 3], 1.0)).unwrap();
        let s = &log.scans[0];
        assert!(close(s.angular_resolution_rad.to_degrees(), res_deg, 1e-12), "{n}");
        let last = s.beam_angle(n - 1).to_degrees();
        let want = if n % 2 == 1 { 90.0 } else { 90.0 - res_deg };
        assert!(close(last, want, 1e-9), "{n}: last beam at {last}°");
    }
}

#[test]
fn robotlaser1_with_remissions_and_mount() {
    let line = "ROBOTLASER1 0 -1.5 3.0 0.75 8.0 0.01 0 5 1 2 3 9 4 2 0.5 0.5 \
                1.0 0.2 1.5707963267948966 1.0 0.0 1.5707963267948966 0.1 0.0 0.5 0.3 0.0 \
                7.0 host 7.1";
    let log = parse(line).unwrap();
    let s = &log.scans[0];
    assert_eq!(s.kind, ScanKind::RobotLaser1);
    assert_eq!(s.ranges_m, vec![1.0, 2.0, 3.0, 9.0, 4.0]);
    assert_eq!((s.max_range_m, s.timestamp), (8.0, 7.0));
    // The laser sits 0.2 m ahead of the robot centre (robot facing +y).
    assert!(close(s.mount.z_mm, 200.0, 1e-6) && close(s.mount.y_mm, 0.0, 1e-6));
    assert!(close(s.beam_angle(4), -1.5 + 3.0, 1e-12));
    let p = s.profile(s.max_range_m);
    assert_eq!(p.points.len(), 4, "the 9 m beam is beyond max_range");
}

#[test]
fn frontlaser_offset_mounts_flaser() {
    let text = format!(
        "PARAM robot_frontlaser_offset 0.25 host 0\n{}",
        flaser(&[1.0; 180], [0.0; 3], [0.0; 3], 1.0)
    );
    let log = parse(&text).unwrap();
    assert_eq!(log.scans[0].mount, Pose2::new(250.0, 0.0, 0.0));
    assert_eq!(log.skipped, 0);
}

#[test]
fn plain_and_gzip_files_read_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{}\n{}\n{}\n",
        odom([0.0; 3], 0.5),
        flaser(&[1.0; 180], [0.0; 3], [0.0; 3], 1.0),
        flaser(&[2.0; 180], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0], 2.0)
    );
    let plain = dir.path().join("a.log");
    std::fs::write(&plain, &text).unwrap();
    let gz = dir.path().join("a.log.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(text.as_bytes()).unwrap();
    std::fs::write(&gz, enc.finish().unwrap()).unwrap();
    let (a, b) = (CarmenLog::open(&plain).unwrap(), CarmenLog::open(&gz).unwrap());
    assert_eq!(a.scans, b.scans);
    assert_eq!(a.odometry, b.odometry);
    assert_eq!(a.scans.len(), 2);
    assert_eq!(a.scans[1].odom_readings_before, 1);
}

#[test]
fn bad_lines_name_file_line_and_field() {
    let good = flaser(&[1.0; 180], [0.0; 3], [0.0; 3], 1.0);
    let truncated = &good[..good.len() / 2];
    let e = parse(&format!("{good}\n{truncated}\n")).unwrap_err().to_string();
    assert!(e.starts_with("test.log:2: FLASER:"), "{e}");
    assert!(e.contains("only") || e.contains("line ends"), "{e}");

    let mut ranges: Vec<String> = vec!["1".into(); 180];
    ranges[3] = "abc".into();
    let bad = format!("FLASER 180 {} 0 0 0 0 0 0 1 h 1", ranges.join(" "));
    let e = parse(&format!("# c\n{bad}")).unwrap_err().to_string();
    assert!(e.starts_with("test.log:2: FLASER: field 6 (`range[3]`)"), "{e}");
    assert!(e.contains("\"abc\""), "{e}");

    let e = parse(&format!("{good} extra")).unwrap_err().to_string();
    assert!(e.contains("1 field(s) more than expected"), "{e}");
    let e = parse("ODOM 1 2 x 0 0 0 1 h 1").unwrap_err().to_string();
    assert!(e.contains("test.log:1: ODOM: field 4 (`theta`)"), "{e}");
    let e = parse("FLASER -3 1").unwrap_err().to_string();
    assert!(e.contains("expected a count"), "{e}");
    let e = parse("ODOM 0 0 0 0 0 0 1 h 1\n").unwrap_err();
    assert!(matches!(e, CarmenError::NoScans { .. }), "{e}");
    let e = CarmenLog::open(Path::new("/nonexistent/x.log")).unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/x.log: "), "{e}");
}

#[test]
fn odom_chain_steps_over_reanchors() {
    // Raw odometry drives 100 mm ahead per reading with heading 0; the "corrected" scans sit
    // elsewhere, and after each scan the log re-anchors the odometry at the corrected pose.
    let corrected = [[5.0, 5.0, 1.0], [5.0, 5.1, 1.1]];
    let mut lines = vec![odom([0.0, 0.0, 0.0], 0.1), odom([0.1, 0.0, 0.0], 0.2)];
    lines.push(flaser(&[1.0; 180], corrected[0], corrected[0], 0.2));
    // The Intel log stamps most re-anchoring lines 0, some with garbage: the pose tells.
    lines.push(odom(corrected[0], 1.08499e-42));
    // Two raw steps of 0.1 m in the anchored frame (heading 1 rad).
    let step = |p: [f64; 3], d: f64| [p[0] + d * p[2].cos(), p[1] + d * p[2].sin(), p[2]];
    let a = step(corrected[0], 0.1);
    let b = step(a, 0.1);
    lines.push(odom(a, 0.3));
    lines.push(flaser(&[1.0; 180], corrected[1], corrected[1], 0.35));
    lines.push(odom(b, 0.4));
    let log = parse(&lines.join("\n")).unwrap();
    assert_eq!(log.scans_with_pose_as_odometry(), 2);
    let odo = log.scan_odometry(OdometrySource::Auto).unwrap();
    assert_eq!((odo.source, odo.reanchors), (OdometrySource::Odom, 1));
    // Scan 0 at the 2nd reading: (100, 0); scan 1 at 0.35 s, half-way between the readings
    // at 0.3 s and 0.4 s: 100 + 150 mm ahead.
    let p = odo.poses.clone();
    assert!(close(p[0].z_mm, 100.0, 1e-6) && close(p[0].y_mm, 0.0, 1e-6), "{:?}", p[0]);
    assert!(close(p[1].z_mm, 250.0, 1e-6) && close(p[1].y_mm, 0.0, 1e-6), "{:?}", p[1]);
    assert!(close(p[1].theta_rad, 0.0, 1e-12));
    let scan = log.scan_odometry(OdometrySource::Scan).unwrap();
    assert_eq!(scan.source, OdometrySource::Scan);
    assert_eq!(scan.poses[1], Pose2::new(5000.0, 5100.0, 1.1));
}

#[test]
fn interpolation_halfway() {
    let a = Pose2::new(0.0, 0.0, 0.0);
    let b = Pose2::new(0.0, 0.0, 3.0);
    let m = odometry::interpolate(a, b, 0.5);
    assert!(close(m.theta_rad, 1.5, 1e-12));
}

/// Found by tests/parse_carmen.rs: finite fields that would make poses, beam angles or the
/// laser's mount infinite once turned into mm or multiplied out.
#[test]
fn fields_that_overflow_are_refused_naming_the_field() {
    let e = parse(&flaser(&[1.0; 3], [5e305, 0.0, 0.0], [0.0; 3], 1.0)).unwrap_err();
    assert!(e.to_string().contains("test.log:1: FLASER: `x` 5e305 m"), "{e}");
    let rl1 = "ROBOTLASER1 0 -1.5708 3.1416 1.7e308 30.0 0.01 0 3 1 1 1 0 0 0 0 0 0 0 \
               0.3 0.0 0.55 0.55 1.0 1.0 host 1.0";
    let e = parse(rl1).unwrap_err();
    assert!(e.to_string().contains("(`angular_res`): 1.7e308 is beyond"), "{e}");
    let param = format!(
        "PARAM robot_frontlaser_offset 1e306 nohost 0\n{}",
        flaser(&[1.0; 3], [0.0; 3], [0.0; 3], 1.0)
    );
    let e = parse(&param).unwrap_err();
    assert!(e.to_string().contains("test.log:1: PARAM robot_frontlaser_offset"), "{e}");
}
