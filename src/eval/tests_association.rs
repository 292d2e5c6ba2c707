//! The scan-index header of TUM files and the association of two trajectories.

use super::*;
use dsloc_hal::Pose2;
use std::path::{Path, PathBuf};

fn index(first: usize, every: usize, count: usize) -> ScanIndex {
    ScanIndex { first, every, count, log_scans: 10, log_id: 0xabc, log: "a b.log.gz".into() }
}

/// Poses at x = `t` · 10 mm, one a line from line 1, declaring `scans`.
fn trajectory(name: &str, times: &[f64], scans: Option<ScanIndex>) -> Trajectory {
    Trajectory {
        path: PathBuf::from(name),
        poses: times
            .iter()
            .map(|&t| StampedPose { t, pose: Pose2::new(t * 10.0, 0.0, 0.0) })
            .collect(),
        lines: (1..=times.len()).collect(),
        scans,
    }
}

fn xs(poses: &[Pose2]) -> Vec<f64> {
    poses.iter().map(|p| p.z_mm).collect()
}

#[test]
fn the_scan_header_round_trips_and_tells_the_scans() {
    let i = index(2, 3, 3);
    assert_eq!((i.scan(0), i.scan(2), i.scan(3)), (Some(2), Some(8), None));
    assert_eq!(
        (i.pose_of(5), i.pose_of(6), i.pose_of(1), i.pose_of(11)),
        (Some(1), None, None, None)
    );
    let poses = [StampedPose { t: 1.5, pose: Pose2::new(1000.0, 0.0, 0.25) }; 3];
    let text = format_trajectory(&poses, Some(&i));
    assert!(text.starts_with("# dsloc-scans: first=2 every=3 count=3 log_scans=10 log_id=0000000000000abc log=a b.log.gz\n"), "{text}");
    let back = parse_trajectory(&text, Path::new("t.tum")).unwrap();
    assert_eq!(back.scans, Some(i));
    assert_eq!((back.poses.len(), back.lines.clone()), (3, vec![4, 5, 6]));
    // Other TUM readers see comments and eight numbers a line; so does ours without the header.
    assert_eq!(parse_tum(&text, Path::new("t.tum")).unwrap().len(), 3);
    // CRLF reads the same.
    assert_eq!(parse_trajectory(&text.replace('\n', "\r\n"), Path::new("t.tum")).unwrap(), back);
    // A line end in the log's name cannot end the comment.
    let odd = ScanIndex { log: "x\ny".into(), ..index(0, 1, 1) };
    assert!(odd.header().ends_with("log=x?y"), "{}", odd.header());
}

#[test]
fn bad_scan_headers_name_the_line() {
    let p = Path::new("t.tum");
    let bad = |h: &str| parse_trajectory(&format!("# c\n{h}\n"), p).unwrap_err().to_string();
    let ok = "first=0 every=1 count=2 log_scans=2 log_id=ff log=x";
    assert!(parse_trajectory(&format!("# dsloc-scans: {ok}"), p).is_ok());
    for (header, why) in [
        ("first=0 every=0 count=2 log_scans=2 log_id=ff log=x", "`every` must be at least 1"),
        ("first=1 every=1 count=2 log_scans=2 log_id=ff log=x", "beyond the log's 2 scans"),
        ("first=0 every=1 count=2 log_scans=2 log_id=zz log=x", "`log_id`: expected"),
        ("first=0 every=1 count=2 log_scans=2 log=x", "`log_id` missing"),
        ("first=0 every=1 count=2 log_scans=2 log_id=ff", "`log=` missing"),
        ("first=0 first=0 every=1 count=2 log_scans=2 log_id=ff log=x", "given twice"),
        ("first=0 every=1 count=2 size=3 log_scans=2 log_id=ff log=x", "unknown key \"size\""),
        ("first=-1 every=1 count=2 log_scans=2 log_id=ff log=x", "`first`: expected"),
    ] {
        let e = bad(&format!("# dsloc-scans: {header}"));
        assert!(e.starts_with("t.tum:2: # dsloc-scans: ") && e.contains(why), "{header}: {e}");
    }
    let twice = format!("# dsloc-scans: {ok}\n# dsloc-scans: {ok}\n");
    let e = parse_trajectory(&twice, p).unwrap_err().to_string();
    assert!(e.starts_with("t.tum:2: a second"), "{e}");
}

#[test]
fn by_scan_index_pairs_the_same_scans() {
    // The reference has every scan 0..9, the estimate every other from scan 1; timestamps
    // repeat (coarse), which does not matter here.
    let times = [5.0, 5.0, 5.0, 5.0, 5.0, 9.0, 9.0, 9.0, 9.0, 9.0];
    let reference = trajectory("ref.tum", &times, Some(index(0, 1, 10)));
    let est_times = [times[1], times[3], times[5], times[7]];
    let estimate = trajectory("est.tum", &est_times, Some(index(1, 2, 4)));
    let a = associate(&reference, &estimate, AssociateBy::Auto, 0.01).unwrap();
    assert_eq!(a.by, AssociatedBy::ScanIndex);
    assert_eq!((a.reference.len(), a.unmatched), (4, 0));
    // Reference poses are those of lines 2, 4, 6, 8 (scans 1, 3, 5, 7).
    assert_eq!(a.reference, [1usize, 3, 5, 7].map(|k| reference.poses[k].pose).to_vec());
    // By time the same files are ambiguous, and say so instead of guessing.
    let e = associate(&reference, &estimate, AssociateBy::Timestamp, 0.01).unwrap_err();
    assert!(matches!(e, AssociationError::AmbiguousReference { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("est.tum:1 (t = 5.000000 s) is as near to ref.tum:1 as to line 2"),
        "{e}"
    );
}

#[test]
fn by_scan_index_refuses_what_is_not_the_same_scans() {
    let times: Vec<f64> = (0..10).map(f64::from).collect();
    let reference = trajectory("ref.tum", &times, Some(index(0, 1, 10)));
    let other_log = ScanIndex { log_id: 0xdef, ..index(0, 1, 10) };
    let e = associate_by_scan(&reference, &trajectory("est.tum", &times, Some(other_log)));
    let e = e.unwrap_err().to_string();
    assert!(e.contains("id 0000000000000abc") && e.contains("not the same log"), "{e}");
    // Lines dropped from a declared file: its indices no longer hold.
    let e =
        associate_by_scan(&reference, &trajectory("est.tum", &times[..9], Some(index(0, 1, 10))));
    assert!(e
        .unwrap_err()
        .to_string()
        .starts_with("est.tum: declares 10 poses of its log but holds 9"));
    // A scan stamped differently in the two files is not the same scan.
    let mut shifted = times.clone();
    shifted[4] += 0.5;
    let e = associate_by_scan(&reference, &trajectory("est.tum", &shifted, Some(index(0, 1, 10))));
    let e = e.unwrap_err().to_string();
    assert!(e.starts_with("scan 4: est.tum:5 is stamped 4.500000 s, ref.tum:5 4.000000 s"), "{e}");
    let plain = trajectory("est.tum", &times, None);
    let e = associate(&reference, &plain, AssociateBy::ScanIndex, 0.01).unwrap_err().to_string();
    assert!(e.starts_with("est.tum: declares no scan index"), "{e}");
    // Auto without both declarations goes by time, here unambiguous.
    let a = associate(&reference, &plain, AssociateBy::Auto, 0.01).unwrap();
    assert_eq!((a.by, a.reference.len()), (AssociatedBy::Timestamp, 10));
}

#[test]
fn by_time_each_the_others_nearest_within_tolerance() {
    let reference = trajectory("ref.tum", &[3.0, 0.0, 1.0, 2.0], None);
    let estimate = trajectory("est.tum", &[0.005, 1.5, 2.004, 2.001, 0.0095], None);
    let a = associate_by_time(&reference, &estimate, 0.01).unwrap();
    // 1.5 is too far from any; 2.0 keeps 2.001 (nearer than 2.004, though later in the file),
    // 0.0 keeps 0.005 (nearer than 0.0095).
    assert_eq!((a.unmatched, a.times.clone()), (3, vec![0.005, 2.001]));
    assert_eq!(xs(&a.reference), vec![0.0, 20.0]);
    assert_eq!(a.estimate, vec![estimate.poses[0].pose, estimate.poses[3].pose]);
    // Two estimate poses of one timestamp for one reference pose: refused, lines named.
    let twins = trajectory("est.tum", &[0.0, 1.002, 1.002], None);
    let e = associate_by_time(&reference, &twins, 0.01).unwrap_err().to_string();
    assert!(e.starts_with("est.tum:2 and line 3 share the timestamp 1.002000 s"), "{e}");
    assert!(e.contains("(ref.tum:3)"), "{e}");
    // A shared reference timestamp far from every estimate pose is harmless.
    let far = trajectory("ref.tum", &[0.0, 1.0, 7.0, 7.0], None);
    let near = trajectory("est.tum", &[0.0, 1.0], None);
    assert_eq!(associate_by_time(&far, &near, 0.01).unwrap().reference.len(), 2);
}
