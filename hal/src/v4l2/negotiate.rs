//! Opening a node and agreeing with its driver on size and pixel format.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

use v4l::capability::Flags;
use v4l::video::Capture;
use v4l::{Device, Format, FourCC};

use super::config::V4l2Config;
use super::formats::formats_of;
use super::guarded;
use super::pixfmt::{fourcc_str, CaptureFormat, FrameLayout};
use crate::error::{CameraError, ErrorKind};

const ENOTTY: i32 = 25;
const EINVAL: i32 = 22;

/// What the driver agreed to deliver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Negotiated {
    pub format: CaptureFormat,
    pub layout: FrameLayout,
}

/// The device node behind `name`, following /dev/v4l/by-id symlinks.
pub(super) fn resolve(name: &str) -> Result<PathBuf, CameraError> {
    let node = std::fs::canonicalize(name).map_err(|e| CameraError::from_io(name, e))?;
    let meta = std::fs::metadata(&node).map_err(|e| CameraError::from_io(name, e))?;
    if !meta.file_type().is_char_device() {
        return Err(CameraError::NotFound {
            device: name.to_string(),
            reason: format!("{} is not a device node", node.display()),
        });
    }
    Ok(node)
}

/// Open the node (non-blocking, so that no call waits longer than we ask) and check that it
/// is a streaming video capture device.
pub(super) fn open_capture(name: &str, node: &Path) -> Result<Device, CameraError> {
    let device = Device::with_path(node).map_err(|e| CameraError::from_io(name, e))?;
    let caps =
        guarded("VIDIOC_QUERYCAP", || device.query_caps()).map_err(|e| match e.raw_os_error() {
            Some(ENOTTY) | Some(EINVAL) => CameraError::NotFound {
                device: name.to_string(),
                reason: format!("{} is not a V4L2 device (VIDIOC_QUERYCAP: {e})", node.display()),
            },
            _ => CameraError::from_io(name, e),
        })?;
    let flags = caps.capabilities;
    if !flags.contains(Flags::VIDEO_CAPTURE) {
        if flags.contains(Flags::VIDEO_CAPTURE_MPLANE) {
            return Err(CameraError::Unsupported {
                device: name.to_string(),
                reason: format!("'{}' offers only multi-planar capture", caps.card),
            });
        }
        return Err(CameraError::NotFound {
            device: name.to_string(),
            reason: format!(
                "'{}' ({}) is not a video capture node (capabilities {}); UVC cameras also \
                 have a metadata node, configure the other one",
                caps.card, caps.driver, flags
            ),
        });
    }
    if !flags.contains(Flags::STREAMING) {
        return Err(CameraError::Unsupported {
            device: name.to_string(),
            reason: format!("'{}' has no streaming I/O", caps.card),
        });
    }
    Ok(device)
}

/// Ask for the configured size in each acceptable format until the driver agrees exactly.
pub(super) fn negotiate(
    name: &str,
    device: &Device,
    config: &V4l2Config,
) -> Result<Negotiated, CameraError> {
    let (width, height) = (config.width, config.height);
    let offered: Vec<[u8; 4]> = match guarded("VIDIOC_ENUM_FMT", || device.enum_formats()) {
        Ok(list) => list.iter().map(|d| d.fourcc.repr).collect(),
        Err(e) => return Err(CameraError::from_io(name, e)),
    };
    let wanted = config.pixel_format.candidates();
    // Some drivers list nothing; then just try what was asked for.
    let candidates: Vec<CaptureFormat> = wanted
        .iter()
        .copied()
        .filter(|f| offered.is_empty() || offered.contains(&f.fourcc()))
        .collect();
    let mut tried = Vec::new();
    for format in &candidates {
        let ask = Format::new(width, height, FourCC::new(&format.fourcc()));
        match guarded("VIDIOC_S_FMT", || device.set_format(&ask)) {
            Ok(got)
                if got.fourcc.repr == format.fourcc()
                    && (got.width, got.height) == (width, height) =>
            {
                let layout = FrameLayout { width, height, stride: got.stride };
                return Ok(Negotiated { format: *format, layout });
            }
            Ok(got) => tried.push(format!(
                "{format} gave {}x{} {}",
                got.width,
                got.height,
                fourcc_str(got.fourcc.repr)
            )),
            Err(e) => {
                let err = CameraError::from_io(name, e);
                if matches!(err.kind(), ErrorKind::Busy | ErrorKind::Disconnected) {
                    return Err(err);
                }
                tried.push(format!("{format} failed: {err}"));
            }
        }
    }
    let asked: Vec<String> = wanted.iter().map(|f| f.to_string()).collect();
    let offers = match formats_of(device) {
        Ok(formats) if !formats.is_empty() => {
            formats.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("; ")
        }
        Ok(_) => "no formats listed".to_string(),
        Err(e) => format!("formats unreadable: {e}"),
    };
    let tried = if tried.is_empty() { String::new() } else { format!(" ({})", tried.join(", ")) };
    Err(CameraError::Unsupported {
        device: name.to_string(),
        reason: format!(
            "asked {width}x{height} {}{tried}; device offers {offers}",
            asked.join("/")
        ),
    })
}
