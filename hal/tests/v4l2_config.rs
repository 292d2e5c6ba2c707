//! The V4L2 camera configuration as the user writes it in TOML.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::v4l2::{PixelFormat, V4l2Config};

#[test]
fn a_full_table_parses() {
    let cfg: V4l2Config = toml::from_str(
        r#"
        path = "/dev/v4l/by-id/usb-Cam-video-index0"
        width = 1280
        height = 960
        pixel_format = "mjpg"
        capture_timeout_ms = 250
        buffers = 2
        reopen_attempts = 0
        "#,
    )
    .unwrap();
    assert_eq!(cfg.path, "/dev/v4l/by-id/usb-Cam-video-index0");
    assert_eq!((cfg.width, cfg.height), (1280, 960));
    assert_eq!(cfg.pixel_format, PixelFormat::Mjpg);
    assert_eq!((cfg.capture_timeout_ms, cfg.buffers, cfg.reopen_attempts), (250, 2, 0));
    assert!(cfg.validate("laser.camera").is_empty());
}

#[test]
fn missing_keys_take_the_defaults() {
    let cfg: V4l2Config = toml::from_str(r#"path = "/dev/video2""#).unwrap();
    assert_eq!(cfg, V4l2Config::with_path("/dev/video2"));
    assert_eq!((cfg.width, cfg.height), (640, 480));
    assert_eq!(cfg.pixel_format, PixelFormat::Auto);
    assert_eq!((cfg.capture_timeout_ms, cfg.buffers, cfg.reopen_attempts), (1000, 4, 3));
}

#[test]
fn pixel_formats_are_lowercase() {
    for (text, want) in [
        ("auto", PixelFormat::Auto),
        ("grey", PixelFormat::Grey),
        ("yuyv", PixelFormat::Yuyv),
        ("mjpg", PixelFormat::Mjpg),
    ] {
        let cfg: V4l2Config = toml::from_str(&format!("pixel_format = \"{text}\"")).unwrap();
        assert_eq!(cfg.pixel_format, want);
    }
    assert!(toml::from_str::<V4l2Config>(r#"pixel_format = "MJPG""#).is_err());
    assert!(toml::from_str::<V4l2Config>(r#"pixel_format = "rgb""#).is_err());
}

#[test]
fn unknown_keys_are_rejected() {
    let err = toml::from_str::<V4l2Config>("widht = 640").unwrap_err();
    assert!(err.to_string().contains("widht"), "{err}");
}

#[test]
fn the_defaults_round_trip_through_toml() {
    let text = toml::to_string(&V4l2Config::default()).unwrap();
    assert!(text.contains("pixel_format = \"auto\""), "{text}");
    assert_eq!(toml::from_str::<V4l2Config>(&text).unwrap(), V4l2Config::default());
}

#[test]
fn validation_names_each_bad_key() {
    let cfg = V4l2Config {
        path: String::new(),
        width: 641,
        height: 0,
        pixel_format: PixelFormat::Yuyv,
        capture_timeout_ms: 0,
        buffers: 33,
        reopen_attempts: 3,
    };
    let problems = cfg.validate("stereo.left");
    let keys: Vec<&str> = problems.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "stereo.left.path",
            "stereo.left.height",
            "stereo.left.width",
            "stereo.left.capture_timeout_ms",
            "stereo.left.buffers"
        ]
    );
    assert!(problems.iter().all(|(_, reason)| !reason.is_empty()));
    let too_slow = V4l2Config { capture_timeout_ms: 60_001, ..V4l2Config::default() };
    assert_eq!(too_slow.validate("c")[0].0, "c.capture_timeout_ms");
    let too_big = V4l2Config { width: 100_000, ..V4l2Config::default() };
    assert_eq!(too_big.validate("c")[0].0, "c.width");
}
