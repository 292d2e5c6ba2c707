//! The `[camera]`-style configuration of one V4L2 capture device.

use serde::{Deserialize, Serialize};

use super::pixfmt::CaptureFormat;

/// Upper bound on the capture timeout: v4l keeps it as an `i32` of milliseconds, and a
/// minute without a frame means the camera is broken, not slow.
pub const MAX_CAPTURE_TIMEOUT_MS: u64 = 60_000;
/// Largest width or height accepted; V4L2 sizes beyond this are configuration typos.
pub const MAX_DIMENSION: u32 = 16_384;
/// Most reopen attempts accepted; each waits a little longer than the last.
pub const MAX_REOPEN_ATTEMPTS: u32 = 20;

/// Which pixel format to ask the driver for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PixelFormat {
    /// The best format the device offers: GREY, then YUYV, then MJPG.
    #[default]
    Auto,
    /// 8-bit gray (`GREY`), as industrial monochrome cameras deliver.
    Grey,
    /// Packed YUV 4:2:2 (`YUYV`); the luma bytes are the gray image.
    Yuyv,
    /// Motion JPEG (`MJPG`), decoded and converted to luma.
    Mjpg,
}

impl PixelFormat {
    /// The formats to try, in order of preference.
    pub fn candidates(self) -> &'static [CaptureFormat] {
        match self {
            PixelFormat::Auto => &[CaptureFormat::Grey, CaptureFormat::Yuyv, CaptureFormat::Mjpg],
            PixelFormat::Grey => &[CaptureFormat::Grey],
            PixelFormat::Yuyv => &[CaptureFormat::Yuyv],
            PixelFormat::Mjpg => &[CaptureFormat::Mjpg],
        }
    }
}

/// One V4L2 capture device, as the user configures it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct V4l2Config {
    /// Device node, e.g. "/dev/video0", or better a stable name such as
    /// "/dev/v4l/by-id/usb-...-video-index0" that survives replugging.
    pub path: String,
    /// Image width in pixels; the driver must deliver exactly this size.
    pub width: u32,
    /// Image height in pixels; the driver must deliver exactly this size.
    pub height: u32,
    /// Pixel format to ask for: "auto" (GREY, then YUYV, then MJPG), "grey", "yuyv" or "mjpg".
    pub pixel_format: PixelFormat,
    /// How long one capture may wait for a frame, in milliseconds (1..=60000).
    pub capture_timeout_ms: u64,
    /// Number of mmap buffers the driver fills in turn (2..=32).
    pub buffers: u32,
    /// How often to reopen the device after it went away (unplugged) before giving up (0..=20).
    pub reopen_attempts: u32,
}

impl Default for V4l2Config {
    fn default() -> Self {
        V4l2Config {
            path: "/dev/video0".into(),
            width: 640,
            height: 480,
            pixel_format: PixelFormat::Auto,
            capture_timeout_ms: 1000,
            buffers: 4,
            reopen_attempts: 3,
        }
    }
}

impl V4l2Config {
    /// A default configuration for the device at `path`.
    pub fn with_path(path: impl Into<String>) -> Self {
        V4l2Config { path: path.into(), ..V4l2Config::default() }
    }

    /// Every problem with this configuration, as (key path, reason); empty when it is usable.
    /// `key_prefix` is where the table sits in the user's file, e.g. "laser.camera".
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = crate::problems::Problems::new(key_prefix);
        p.check("path", !self.path.trim().is_empty(), "must name a device node, e.g. /dev/video0");
        for (name, value) in [("width", self.width), ("height", self.height)] {
            p.check(
                name,
                (1..=MAX_DIMENSION).contains(&value),
                format!("{value} is outside 1..={MAX_DIMENSION}"),
            );
        }
        p.check(
            "width",
            !(self.pixel_format == PixelFormat::Yuyv && self.width % 2 == 1),
            "YUYV needs an even width",
        );
        p.check(
            "capture_timeout_ms",
            (1..=MAX_CAPTURE_TIMEOUT_MS).contains(&self.capture_timeout_ms),
            format!("{} is outside 1..={MAX_CAPTURE_TIMEOUT_MS}", self.capture_timeout_ms),
        );
        p.check(
            "buffers",
            (2..=32).contains(&self.buffers),
            format!("{} is outside 2..=32", self.buffers),
        );
        p.check(
            "reopen_attempts",
            self.reopen_attempts <= MAX_REOPEN_ATTEMPTS,
            format!("{} is outside 0..={MAX_REOPEN_ATTEMPTS}", self.reopen_attempts),
        );
        p.into_vec()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(V4l2Config::default().validate("camera").is_empty());
    }

    #[test]
    fn problems_name_their_keys() {
        let cfg = V4l2Config {
            path: " ".into(),
            width: 0,
            height: 480,
            pixel_format: PixelFormat::Auto,
            capture_timeout_ms: 0,
            buffers: 1,
            reopen_attempts: 99,
        };
        let keys: Vec<String> = cfg.validate("laser.camera").into_iter().map(|(k, _)| k).collect();
        assert_eq!(
            keys,
            [
                "laser.camera.path",
                "laser.camera.width",
                "laser.camera.capture_timeout_ms",
                "laser.camera.buffers",
                "laser.camera.reopen_attempts"
            ]
        );
    }

    #[test]
    fn empty_prefix_gives_bare_keys() {
        let cfg = V4l2Config { buffers: 33, ..V4l2Config::default() };
        assert_eq!(cfg.validate(""), [("buffers".to_string(), "33 is outside 2..=32".to_string())]);
    }

    #[test]
    fn auto_prefers_grey_then_yuyv_then_mjpg() {
        assert_eq!(
            PixelFormat::Auto.candidates(),
            [CaptureFormat::Grey, CaptureFormat::Yuyv, CaptureFormat::Mjpg]
        );
    }
}
