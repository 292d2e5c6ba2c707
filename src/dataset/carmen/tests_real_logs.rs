//! What real logs bring: CRLF line ends, a gzip stream cut short, coarse or unordered
//! timestamps, no ODOM lines, FLASER and ROBOTLASER1 in one log.

use super::tests::{flaser, odom};
use super::*;
use std::io::Write;

fn parse(text: &str) -> CarmenLog {
    CarmenLog::parse(text, Path::new("test.log")).unwrap()
}

/// A ROBOTLASER1 line: `n` beams over 180° from −90°, the laser `mount_m` ahead of the robot.
fn robotlaser1(n: usize, robot: [f64; 3], mount_m: f64, t: f64) -> String {
    let (s, c) = robot[2].sin_cos();
    let laser = [robot[0] + mount_m * c, robot[1] + mount_m * s, robot[2]];
    let res = std::f64::consts::PI / (n - 1) as f64;
    let ranges = vec!["1.5"; n].join(" ");
    format!(
        "ROBOTLASER1 0 {} 3.14159 {res} 20 0.01 0 {n} {ranges} 0 {} {} {} {} {} {} 0 0 0.5 0.3 0 \
         {t} host {t}",
        -std::f64::consts::FRAC_PI_2,
        laser[0],
        laser[1],
        laser[2],
        robot[0],
        robot[1],
        robot[2]
    )
}

/// Three scans with an ODOM reading before each, at 0.5 m steps along x.
fn three_scans(times: [f64; 3]) -> String {
    let mut lines = Vec::new();
    for (k, t) in times.iter().enumerate() {
        let p = [0.5 * k as f64, 0.0, 0.0];
        lines.push(odom(p, *t));
        lines.push(flaser(&[1.0; 180], p, p, *t));
    }
    lines.join("\n") + "\n"
}

fn gzip(text: &str) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(text.as_bytes()).unwrap();
    enc.finish().unwrap()
}

#[test]
fn crlf_lines_parse_the_same() {
    let lf = three_scans([1.0, 2.0, 3.0]);
    let crlf = lf.replace('\n', "\r\n");
    let (a, b) = (parse(&lf), parse(&crlf));
    assert_eq!(a.scans, b.scans);
    assert_eq!(a.odometry, b.odometry);
    assert_eq!(a.fingerprint(), b.fingerprint());
    // The last line without its LF keeps its CR: still the same.
    let c = parse(crlf.trim_end_matches('\n'));
    assert_eq!(a.scans, c.scans);
}

#[test]
fn a_cut_gzip_stream_gives_the_lines_before_the_cut() {
    let dir = tempfile::tempdir().unwrap();
    let text: String = (0..40)
        .map(|k| three_scans([3.0 * k as f64, 3.0 * k as f64 + 1.0, 3.0 * k as f64 + 2.0]))
        .collect();
    let full = parse(&text);
    let bytes = gzip(&text);
    for keep in [bytes.len() / 3, bytes.len() / 2, bytes.len() - 4] {
        let path = dir.path().join(format!("cut{keep}.log.gz"));
        std::fs::write(&path, &bytes[..keep]).unwrap();
        let log = CarmenLog::open(&path).unwrap();
        let cut = log.cut.unwrap();
        assert_eq!(cut.compressed_bytes, keep);
        // What was used is a prefix of the text ending at a line end, and those are its lines.
        let used = &text[..cut.used_bytes];
        assert!(used.ends_with('\n'), "{keep}");
        assert_eq!(cut.lines, used.lines().count());
        assert_eq!(log.scans[..], full.scans[..log.scans.len()], "{keep}");
        if keep == bytes.len() - 4 {
            // Only the trailer is missing: every line is there, none dropped.
            assert_eq!((log.scans.len(), cut.dropped_bytes), (full.scans.len(), 0));
        } else {
            assert!(log.scans.len() < full.scans.len() && cut.used_bytes > 0, "{keep}");
        }
    }
    // A whole stream is no cut; a corrupt one (bytes changed, not cut) is an error.
    let whole = dir.path().join("whole.log.gz");
    std::fs::write(&whole, &bytes).unwrap();
    assert_eq!(CarmenLog::open(&whole).unwrap().cut, None);
    let mut corrupt = bytes.clone();
    let n = corrupt.len();
    for b in &mut corrupt[n / 2..n / 2 + 16] {
        *b ^= 0x5a;
    }
    let bad = dir.path().join("corrupt.log.gz");
    std::fs::write(&bad, &corrupt).unwrap();
    let e = CarmenLog::open(&bad).unwrap_err();
    assert!(matches!(e, CarmenError::Io { .. }), "{e}");
    assert!(e.to_string().contains("corrupt.log.gz"), "{e}");
}

#[test]
fn scan_times_count_repeats_and_going_back() {
    let increasing = parse(&three_scans([1.0, 2.0, 3.0])).scan_times();
    assert!(increasing.strictly_increasing() && increasing.all_distinct(3));
    // `%g` at epoch seconds: all three print as 1.13486e+09.
    let coarse = parse(&three_scans([1.13486e9; 3]));
    let times = coarse.scan_times();
    assert_eq!((times.repeated, times.backwards, times.distinct), (2, 0, 1));
    assert_eq!(times.first_line, Some(coarse.scans[1].line));
    let back = parse(&three_scans([1.0, 3.0, 2.0])).scan_times();
    assert_eq!((back.repeated, back.backwards, back.distinct), (0, 1, 3));
    assert!(!back.strictly_increasing() && back.all_distinct(3));
}

#[test]
fn shared_timestamps_do_not_interpolate_the_odometry() {
    // A reading at 0 m, a scan, a reading at 1 m, a scan stamped as that reading: placed by
    // time, the first scan half-way between readings stamped 1 and 3 is at 0.5 m; when the
    // scans share a stamp it takes the reading before.
    let text = |t: [f64; 3]| {
        [
            odom([0.0; 3], t[0]),
            flaser(&[1.0; 180], [0.0; 3], [0.0; 3], t[1]),
            odom([1.0, 0.0, 0.0], t[2]),
            flaser(&[1.0; 180], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], t[2]),
        ]
        .join("\n")
    };
    let fine = parse(&text([1.0, 2.0, 3.0])).scan_odometry(OdometrySource::Auto).unwrap();
    assert!(fine.by_time);
    assert!((fine.poses[0].z_mm - 500.0).abs() < 1e-9, "{:?}", fine.poses[0]);
    let coarse = parse(&text([1e9, 1e9, 1e9])).scan_odometry(OdometrySource::Auto).unwrap();
    assert!(!coarse.by_time);
    assert!(coarse.poses[0].z_mm.abs() < 1e-9, "{:?}", coarse.poses[0]);
    // A coarse print that steps between the two readings would put the scan at the second.
    let step = parse(&text([1e9, 1.00001e9, 1.00001e9])).scan_odometry(OdometrySource::Auto);
    assert!(step.unwrap().poses[0].z_mm.abs() < 1e-9);
}

#[test]
fn without_odom_lines_the_scans_fields_are_the_odometry() {
    let text: String = three_scans([1.0, 2.0, 3.0])
        .lines()
        .filter(|l| !l.starts_with("ODOM"))
        .collect::<Vec<_>>()
        .join("\n");
    let log = parse(&text);
    let auto = log.scan_odometry(OdometrySource::Auto).unwrap();
    assert_eq!((auto.source, auto.readings), (OdometrySource::Scan, 0));
    assert_eq!(auto.poses[2], Pose2::new(1000.0, 0.0, 0.0));
    let e = log.scan_odometry(OdometrySource::Odom).unwrap_err().to_string();
    assert!(e.starts_with("test.log: 0 ODOM reading(s)") && e.contains("--odometry scan"), "{e}");
}

#[test]
fn flaser_and_robotlaser1_in_one_log_keep_their_own_geometry() {
    let text = [
        "PARAM robot_frontlaser_offset 0.05 host 0".to_string(),
        odom([0.0; 3], 0.5),
        flaser(&[1.0; 180], [0.05, 0.0, 0.0], [0.0; 3], 1.0),
        odom([0.5, 0.0, 0.0], 1.5),
        robotlaser1(361, [0.5, 0.0, 0.0], 0.2, 2.0),
        odom([1.0, 0.0, 0.0], 2.5),
        flaser(&[1.0; 180], [1.05, 0.0, 0.0], [1.0, 0.0, 0.0], 3.0),
    ]
    .join("\n");
    let log = parse(&text);
    assert_eq!((log.scans_of(ScanKind::Flaser), log.scans_of(ScanKind::RobotLaser1)), (2, 1));
    let [a, b, c] = [&log.scans[0], &log.scans[1], &log.scans[2]];
    assert_eq!(
        (a.kind, b.kind, c.kind),
        (ScanKind::Flaser, ScanKind::RobotLaser1, ScanKind::Flaser)
    );
    assert_eq!((a.ranges_m.len(), b.ranges_m.len()), (180, 361));
    assert!((a.angular_resolution_rad.to_degrees() - 1.0).abs() < 1e-12);
    assert!((b.angular_resolution_rad.to_degrees() - 0.5).abs() < 1e-12);
    assert_eq!((a.max_range_m, b.max_range_m), (parse::FLASER_MAX_RANGE_M, 20.0));
    assert_eq!(a.mount, Pose2::new(50.0, 0.0, 0.0));
    assert!((b.mount.z_mm - 200.0).abs() < 1e-9 && b.mount.y_mm.abs() < 1e-9);
    // Each scan's laser odometry is the robot's composed with its own mount.
    let odo = log.scan_odometry(OdometrySource::Odom).unwrap();
    let z: Vec<f64> = odo.poses.iter().map(|p| p.z_mm).collect();
    // (Scans 0 and 1 lie half-way in time between their readings.)
    let want = [250.0 + 50.0, 750.0 + 200.0, 1000.0 + 50.0];
    assert!(z.iter().zip(want).all(|(z, w)| (z - w).abs() < 1e-9), "{z:?}");
}

#[test]
fn the_fingerprint_follows_the_scans() {
    let a = parse(&three_scans([1.0, 2.0, 3.0]));
    assert_eq!(a.fingerprint(), parse(&three_scans([1.0, 2.0, 3.0])).fingerprint());
    assert_ne!(a.fingerprint(), parse(&three_scans([1.0, 2.0, 3.5])).fingerprint());
    let mut fewer = a.clone();
    fewer.scans.pop();
    assert_ne!(a.fingerprint(), fewer.fingerprint());
}
