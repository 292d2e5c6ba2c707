//! The formats and frame sizes a V4L2 device offers, for the probe report and for
//! error messages when negotiation fails.

use std::fmt;
use std::io;

use v4l::framesize::FrameSizeEnum;
use v4l::video::Capture;
use v4l::Device;

use super::guarded;
use super::pixfmt::fourcc_str;

/// One pixel format a device offers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatInfo {
    /// Fourcc code, e.g. "YUYV".
    pub fourcc: String,
    /// The driver's description, e.g. "YUYV 4:2:2".
    pub description: String,
    /// Frame sizes offered in this format; empty when the driver does not list them.
    pub sizes: Vec<FrameSizeInfo>,
}

/// Frame sizes of one format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSizeInfo {
    /// Exactly this size.
    Discrete {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// Any size in a range, in steps, pixels: the widths `min_width`, `min_width +
    /// step_width`, … up to `max_width`, and likewise the heights.
    Stepwise {
        min_width: u32,
        max_width: u32,
        step_width: u32,
        min_height: u32,
        max_height: u32,
        step_height: u32,
    },
}

/// The capture formats of an open device, with their frame sizes.
pub(crate) fn formats_of(dev: &Device) -> io::Result<Vec<FormatInfo>> {
    let mut formats = Vec::new();
    for desc in guarded("VIDIOC_ENUM_FMT", || dev.enum_formats())? {
        // Drivers without VIDIOC_ENUM_FRAMESIZES answer EINVAL/ENOTTY: no sizes listed.
        let sizes = guarded("VIDIOC_ENUM_FRAMESIZES", || dev.enum_framesizes(desc.fourcc))
            .unwrap_or_default();
        let sizes = sizes
            .into_iter()
            .map(|s| match s.size {
                FrameSizeEnum::Discrete(d) => {
                    FrameSizeInfo::Discrete { width: d.width, height: d.height }
                }
                FrameSizeEnum::Stepwise(s) => FrameSizeInfo::Stepwise {
                    min_width: s.min_width,
                    max_width: s.max_width,
                    step_width: s.step_width,
                    min_height: s.min_height,
                    max_height: s.max_height,
                    step_height: s.step_height,
                },
            })
            .collect();
        formats.push(FormatInfo {
            fourcc: fourcc_str(desc.fourcc.repr),
            description: desc.description,
            sizes,
        });
    }
    Ok(formats)
}

impl fmt::Display for FormatInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} '{}'", self.fourcc, self.description)?;
        let sizes: Vec<String> = self.sizes.iter().map(|s| s.to_string()).collect();
        if !sizes.is_empty() {
            write!(f, ": {}", sizes.join(", "))?;
        }
        Ok(())
    }
}

impl fmt::Display for FrameSizeInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FrameSizeInfo::Discrete { width, height } => write!(f, "{width}x{height}"),
            FrameSizeInfo::Stepwise {
                min_width,
                max_width,
                step_width,
                min_height,
                max_height,
                step_height,
            } => {
                write!(f, "{min_width}x{min_height}..{max_width}x{max_height} step {step_width}/{step_height}")
            }
        }
    }
}
