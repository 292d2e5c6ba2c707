//! The device probe (`dsloc probe`). This machine has no /dev/video* node, so the video list
//! is expected empty; the formatting is checked on constructed values.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use dsloc_hal::probe::{
    report, serial_ports, video_devices, FormatInfo, FrameSizeInfo, SerialPortInfo, SerialPortKind,
    VideoDeviceInfo,
};

fn video_nodes_in_dev() -> usize {
    std::fs::read_dir("/dev")
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| {
                    let name = e.file_name();
                    let name = name.to_string_lossy();
                    name.strip_prefix("video").is_some_and(|n| n.parse::<u32>().is_ok())
                })
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn lists_every_video_node_and_nothing_else() {
    let found = video_devices();
    assert_eq!(found.len(), video_nodes_in_dev(), "{found:?}");
    if found.is_empty() {
        assert!(report().contains("V4L2 devices:\n  (none)\n"), "{}", report());
    }
}

#[test]
fn serial_ports_are_listed_without_panicking() {
    let ports = serial_ports();
    let text = report();
    for port in &ports {
        assert!(text.contains(&port.name), "{text}");
    }
}

#[test]
fn a_video_device_reads_well() {
    let info = VideoDeviceInfo {
        path: PathBuf::from("/dev/video0"),
        links: vec![PathBuf::from("/dev/v4l/by-id/usb-Acme_Cam-video-index0")],
        driver: "uvcvideo".into(),
        card: "Acme Cam".into(),
        bus: "usb-0000:00:14.0-1".into(),
        capture: true,
        formats: vec![
            FormatInfo {
                fourcc: "YUYV".into(),
                description: "YUYV 4:2:2".into(),
                sizes: vec![
                    FrameSizeInfo::Discrete { width: 640, height: 480 },
                    FrameSizeInfo::Discrete { width: 320, height: 240 },
                ],
            },
            FormatInfo {
                fourcc: "GREY".into(),
                description: "8-bit Greyscale".into(),
                sizes: vec![FrameSizeInfo::Stepwise {
                    min_width: 16,
                    max_width: 1280,
                    step_width: 16,
                    min_height: 16,
                    max_height: 960,
                    step_height: 2,
                }],
            },
        ],
        error: None,
    };
    assert_eq!(
        info.to_string(),
        "/dev/video0: uvcvideo 'Acme Cam' (usb-0000:00:14.0-1), capture\n  \
         = /dev/v4l/by-id/usb-Acme_Cam-video-index0\n  \
         YUYV 'YUYV 4:2:2': 640x480, 320x240\n  \
         GREY '8-bit Greyscale': 16x16..1280x960 step 16/2"
    );
    let broken = VideoDeviceInfo {
        path: PathBuf::from("/dev/video3"),
        links: vec![],
        driver: String::new(),
        card: String::new(),
        bus: String::new(),
        capture: false,
        formats: vec![],
        error: Some("Permission denied (os error 13)".into()),
    };
    assert_eq!(broken.to_string(), "/dev/video3: error: Permission denied (os error 13)");
}

#[test]
fn a_serial_port_reads_well() {
    let usb = SerialPortInfo {
        name: "/dev/ttyUSB0".into(),
        kind: SerialPortKind::Usb {
            vid: 0x0403,
            pid: 0x6001,
            manufacturer: Some("FTDI".into()),
            product: Some("FT232R USB UART".into()),
            serial_number: Some("A123".into()),
        },
    };
    assert_eq!(usb.to_string(), "/dev/ttyUSB0: USB 0403:6001 FT232R USB UART FTDI (serial A123)");
    let uart = SerialPortInfo { name: "/dev/ttyS0".into(), kind: SerialPortKind::Other };
    assert_eq!(uart.to_string(), "/dev/ttyS0: other");
}
