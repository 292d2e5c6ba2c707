//! Opening V4L2 devices that are not there, or are not cameras: every failure is immediate,
//! typed, and names the device as configured. (This machine has no V4L2 device.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::{Duration, Instant};

use dsloc_hal::v4l2::{V4l2Camera, V4l2Config};
use dsloc_hal::{CameraError, ErrorKind};

fn open_err(path: &str) -> CameraError {
    let start = Instant::now();
    let err = V4l2Camera::open(&V4l2Config::with_path(path)).unwrap_err();
    assert!(start.elapsed() < Duration::from_secs(1), "open of {path} took {:?}", start.elapsed());
    assert_eq!(err.device(), path);
    assert!(err.to_string().contains(path), "message does not name {path}: {err}");
    err
}

#[test]
fn a_missing_device_is_not_found_at_once() {
    let err = open_err("/dev/video_does_not_exist");
    assert_eq!(err.kind(), ErrorKind::NotFound, "{err}");
}

#[test]
fn a_dangling_by_id_link_is_not_found_under_its_configured_name() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("usb-Camera_1234-video-index0");
    std::os::unix::fs::symlink("/dev/video_does_not_exist", &link).unwrap();
    let err = open_err(link.to_str().unwrap());
    assert_eq!(err.kind(), ErrorKind::NotFound, "{err}");
}

#[test]
fn a_regular_file_is_not_a_device() {
    let file = tempfile::NamedTempFile::new().unwrap();
    let err = open_err(file.path().to_str().unwrap());
    assert_eq!(err.kind(), ErrorKind::NotFound, "{err}");
    assert!(err.to_string().contains("not a device node"), "{err}");
}

#[test]
fn a_directory_is_not_a_device() {
    let dir = tempfile::tempdir().unwrap();
    let err = open_err(dir.path().to_str().unwrap());
    assert_eq!(err.kind(), ErrorKind::NotFound, "{err}");
}

#[test]
fn dev_null_is_not_a_v4l2_device() {
    let err = open_err("/dev/null");
    assert_eq!(err.kind(), ErrorKind::NotFound, "{err}");
    assert!(err.to_string().contains("not a V4L2 device"), "{err}");
}

#[test]
fn a_symlink_to_dev_null_keeps_the_configured_name() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("camera");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let name = link.to_str().unwrap();
    let err = open_err(name);
    // The message names both: what was configured and what it resolved to.
    assert!(err.to_string().contains("/dev/null"), "{err}");
}

#[test]
fn an_invalid_configuration_is_refused_before_touching_the_device() {
    let config = V4l2Config { width: 0, buffers: 1, ..V4l2Config::with_path("/dev/null") };
    let err = V4l2Camera::open(&config).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported, "{err}");
    let text = err.to_string();
    assert!(
        text.contains("width") && text.contains("buffers") && text.contains("/dev/null"),
        "{text}"
    );
}
