//! On real hardware only: `DSLOC_TEST_V4L2_DEVICE=/dev/video0 cargo test -p dsloc-hal
//! --test v4l2_hardware -- --ignored`. Optional: `DSLOC_TEST_V4L2_SIZE=640x480`,
//! `DSLOC_TEST_V4L2_FORMAT=auto|grey|yuyv|mjpg`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::v4l2::{PixelFormat, V4l2Camera, V4l2Config};

fn config_from_env() -> V4l2Config {
    let path = std::env::var("DSLOC_TEST_V4L2_DEVICE").unwrap_or_else(|_| {
        panic!("set DSLOC_TEST_V4L2_DEVICE to a V4L2 capture device (e.g. /dev/video0) to run this test")
    });
    let mut config = V4l2Config::with_path(path);
    if let Ok(size) = std::env::var("DSLOC_TEST_V4L2_SIZE") {
        let (w, h) = size.split_once('x').expect("DSLOC_TEST_V4L2_SIZE is WIDTHxHEIGHT");
        config.width = w.parse().expect("width");
        config.height = h.parse().expect("height");
    }
    if let Ok(format) = std::env::var("DSLOC_TEST_V4L2_FORMAT") {
        config.pixel_format = match format.as_str() {
            "auto" => PixelFormat::Auto,
            "grey" => PixelFormat::Grey,
            "yuyv" => PixelFormat::Yuyv,
            "mjpg" => PixelFormat::Mjpg,
            other => panic!("DSLOC_TEST_V4L2_FORMAT={other}: expected auto, grey, yuyv or mjpg"),
        };
    }
    config
}

#[test]
#[ignore = "needs a V4L2 camera: set DSLOC_TEST_V4L2_DEVICE"]
fn captures_five_frames_of_the_configured_size_with_increasing_stamps() {
    let config = config_from_env();
    let mut camera = V4l2Camera::open(&config).unwrap_or_else(|e| panic!("open: {e}"));
    eprintln!("{camera:?}");
    let mut last: Option<dsloc_hal::FrameMeta> = None;
    for i in 0..5 {
        let (meta, image) = camera.capture().unwrap_or_else(|e| panic!("frame {i}: {e}"));
        assert_eq!((image.width(), image.height()), (config.width, config.height));
        if let Some(prev) = last {
            assert!(
                meta.stamp > prev.stamp,
                "frame {i}: stamp {:?} after {:?}",
                meta.stamp,
                prev.stamp
            );
            assert!(meta.seq > prev.seq, "frame {i}: seq {} after {}", meta.seq, prev.seq);
        }
        last = Some(meta);
    }
}
