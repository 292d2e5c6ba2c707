//! Pixel conversions from what V4L2 drivers deliver to 8-bit gray. Pure functions over
//! untrusted bytes: every failure is a [`CameraError::BadFrame`] naming the device, never a
//! panic.

use std::fmt;

use crate::error::CameraError;
use crate::image::GrayImage;

pub use super::mjpg::{mjpg_to_gray, with_default_huffman_tables};

/// A pixel format this driver converts to gray.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CaptureFormat {
    /// 8-bit gray, fourcc `GREY`.
    Grey,
    /// Packed YUV 4:2:2, fourcc `YUYV`: Y0 U Y1 V for every two pixels.
    Yuyv,
    /// Motion JPEG, fourcc `MJPG`.
    Mjpg,
}

impl CaptureFormat {
    /// The V4L2 fourcc code.
    pub fn fourcc(self) -> [u8; 4] {
        match self {
            CaptureFormat::Grey => *b"GREY",
            CaptureFormat::Yuyv => *b"YUYV",
            CaptureFormat::Mjpg => *b"MJPG",
        }
    }

    /// The format with this fourcc code, if the driver can convert it.
    pub fn from_fourcc(code: [u8; 4]) -> Option<Self> {
        [CaptureFormat::Grey, CaptureFormat::Yuyv, CaptureFormat::Mjpg]
            .into_iter()
            .find(|f| f.fourcc() == code)
    }
}

impl fmt::Display for CaptureFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&fourcc_str(self.fourcc()))
    }
}

/// A fourcc code for messages; unprintable bytes as `?`.
pub fn fourcc_str(code: [u8; 4]) -> String {
    code.iter().map(|&b| if b.is_ascii_graphic() || b == b' ' { b as char } else { '?' }).collect()
}

/// Size and row pitch of the frames, as the driver negotiated them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameLayout {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Bytes from one row to the next (V4L2 `bytesperline`); 0 means tightly packed.
    pub stride: u32,
}

/// Convert one buffer of `format` to gray.
pub fn to_gray(
    device: &str,
    format: CaptureFormat,
    layout: FrameLayout,
    data: &[u8],
) -> Result<GrayImage, CameraError> {
    match format {
        CaptureFormat::Grey => grey_to_gray(device, layout, data),
        CaptureFormat::Yuyv => yuyv_to_gray(device, layout, data),
        CaptureFormat::Mjpg => mjpg_to_gray(device, layout, data),
    }
}

/// GREY: copy each row, skipping the padding at the end of rows.
pub fn grey_to_gray(
    device: &str,
    layout: FrameLayout,
    data: &[u8],
) -> Result<GrayImage, CameraError> {
    strided(device, "GREY", layout, data, 1)
}

/// YUYV: keep the Y bytes (every other byte), skipping the padding at the end of rows.
pub fn yuyv_to_gray(
    device: &str,
    layout: FrameLayout,
    data: &[u8],
) -> Result<GrayImage, CameraError> {
    strided(device, "YUYV", layout, data, 2)
}

pub(crate) fn bad_frame(device: &str, reason: impl Into<String>) -> CameraError {
    CameraError::BadFrame { device: device.to_string(), reason: reason.into() }
}

/// Take the first byte of each `bytes_per_pixel` group in every row.
fn strided(
    device: &str,
    name: &str,
    layout: FrameLayout,
    data: &[u8],
    bytes_per_pixel: usize,
) -> Result<GrayImage, CameraError> {
    let FrameLayout { width, height, stride } = layout;
    if width == 0 || height == 0 {
        return Err(bad_frame(device, format!("{name} frame of zero size {width}x{height}")));
    }
    let too_large = || bad_frame(device, format!("{name} frame size {width}x{height} overflows"));
    let row_bytes = (width as usize).checked_mul(bytes_per_pixel).ok_or_else(too_large)?;
    let stride = if stride == 0 { row_bytes } else { stride as usize };
    if stride < row_bytes {
        return Err(bad_frame(
            device,
            format!("{name} bytesperline {stride} is less than {row_bytes} for width {width}"),
        ));
    }
    // The last row need not carry its padding.
    let needed = stride
        .checked_mul(height as usize - 1)
        .and_then(|n| n.checked_add(row_bytes))
        .ok_or_else(too_large)?;
    if data.len() < needed {
        return Err(bad_frame(
            device,
            format!(
                "truncated {name} frame: {} bytes, {width}x{height} with bytesperline {stride} \
                 needs {needed}",
                data.len()
            ),
        ));
    }
    let mut pixels = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height as usize {
        let start = y * stride;
        let row = data.get(start..start + row_bytes).ok_or_else(too_large)?;
        pixels.extend(row.iter().step_by(bytes_per_pixel));
    }
    GrayImage::from_vec(width, height, pixels).map_err(|e| bad_frame(device, e.to_string()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use proptest::prelude::*;

    fn layout(width: u32, height: u32, stride: u32) -> FrameLayout {
        FrameLayout { width, height, stride }
    }

    #[test]
    fn yuyv_takes_the_luma_bytes() {
        let img = yuyv_to_gray("cam", layout(2, 1, 0), &[10, 128, 20, 128]).unwrap();
        assert_eq!(img.as_slice(), [10, 20]);
    }

    #[test]
    fn yuyv_honours_stride() {
        // 2x2, rows of 4 bytes padded to 6.
        let data = [1, 0, 2, 0, 99, 99, 3, 0, 4, 0];
        let img = yuyv_to_gray("cam", layout(2, 2, 6), &data).unwrap();
        assert_eq!(img.as_slice(), [1, 2, 3, 4]);
    }

    #[test]
    fn grey_copies_packed_rows() {
        let img = grey_to_gray("cam", layout(3, 2, 0), &[1, 2, 3, 4, 5, 6]).unwrap();
        assert_eq!((img.width(), img.height()), (3, 2));
        assert_eq!(img.as_slice(), [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn grey_skips_row_padding_and_trailing_bytes() {
        let data = [1, 2, 3, 0, 4, 5, 6, 0, 7, 7];
        let img = grey_to_gray("cam", layout(3, 2, 4), &data).unwrap();
        assert_eq!(img.as_slice(), [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn truncated_buffers_are_bad_frames_naming_the_device() {
        let err = grey_to_gray("/dev/video7", layout(4, 4, 0), &[0; 15]).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::BadData);
        assert_eq!(err.device(), "/dev/video7");
        assert!(err.to_string().contains("truncated"), "{err}");
        let err = yuyv_to_gray("/dev/video7", layout(4, 1, 0), &[0; 7]).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::BadData);
    }

    #[test]
    fn stride_below_row_size_is_rejected() {
        let err = yuyv_to_gray("cam", layout(4, 2, 6), &[0; 64]).unwrap_err();
        assert!(err.to_string().contains("bytesperline 6"), "{err}");
    }

    #[test]
    fn zero_and_huge_sizes_are_rejected() {
        assert!(grey_to_gray("cam", layout(0, 4, 0), &[0; 16]).is_err());
        assert!(grey_to_gray("cam", layout(4, 0, 0), &[0; 16]).is_err());
        assert!(grey_to_gray("cam", layout(u32::MAX, u32::MAX, u32::MAX), &[0; 16]).is_err());
    }

    #[test]
    fn fourcc_round_trips() {
        for f in [CaptureFormat::Grey, CaptureFormat::Yuyv, CaptureFormat::Mjpg] {
            assert_eq!(CaptureFormat::from_fourcc(f.fourcc()), Some(f));
        }
        assert_eq!(CaptureFormat::from_fourcc(*b"RGB3"), None);
        assert_eq!(CaptureFormat::Yuyv.to_string(), "YUYV");
        assert_eq!(fourcc_str([b'Y', 0, 0xff, b' ']), "Y?? ");
    }

    proptest! {
        #[test]
        fn converters_never_panic(
            data in proptest::collection::vec(any::<u8>(), 0..512),
            width in 0u32..40,
            height in 0u32..40,
            stride in prop_oneof![Just(0u32), 0u32..100, Just(u32::MAX)],
        ) {
            let l = layout(width, height, stride);
            for format in [CaptureFormat::Grey, CaptureFormat::Yuyv, CaptureFormat::Mjpg] {
                match to_gray("cam", format, l, &data) {
                    Ok(img) => prop_assert_eq!((img.width(), img.height()), (width, height)),
                    Err(e) => prop_assert_eq!(e.kind(), ErrorKind::BadData),
                }
            }
        }

        #[test]
        fn packed_grey_is_the_identity(width in 1u32..20, height in 1u32..20, seed in any::<u8>()) {
            let data: Vec<u8> = (0..width * height).map(|i| (i as u8).wrapping_mul(seed)).collect();
            let img = grey_to_gray("cam", layout(width, height, 0), &data).unwrap();
            prop_assert_eq!(img.as_slice(), &data[..]);
        }
    }
}
