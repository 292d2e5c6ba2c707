//! MJPG frames: decode with the `image` crate and keep the luma. Many UVC cameras omit the
//! Huffman tables (MJPG as in AVI1 uses the fixed tables of JPEG Annex K.3), so the standard
//! DHT segment is inserted when a frame has none.

use std::borrow::Cow;
use std::io::Cursor;
use std::sync::OnceLock;

use image::codecs::jpeg::JpegDecoder;
use image::{DynamicImage, ImageDecoder};

use super::pixfmt::{bad_frame, FrameLayout};
use crate::error::CameraError;
use crate::image::GrayImage;

// JPEG Annex K.3 tables: code counts per length 1..=16, then the symbols.
const DC_LUMA_BITS: [u8; 16] = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0];
const DC_CHROMA_BITS: [u8; 16] = [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0];
const DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
const AC_LUMA_BITS: [u8; 16] = [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d];
const AC_LUMA_VALUES: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];
const AC_CHROMA_BITS: [u8; 16] = [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77];
const AC_CHROMA_VALUES: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0,
    0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26,
    0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5,
    0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

/// The DHT segment with all four standard tables (418 bytes of payload).
fn default_dht_segment() -> &'static [u8] {
    static SEGMENT: OnceLock<Vec<u8>> = OnceLock::new();
    SEGMENT.get_or_init(|| {
        let tables: [(u8, &[u8], &[u8]); 4] = [
            (0x00, &DC_LUMA_BITS, &DC_VALUES),
            (0x01, &DC_CHROMA_BITS, &DC_VALUES),
            (0x10, &AC_LUMA_BITS, &AC_LUMA_VALUES),
            (0x11, &AC_CHROMA_BITS, &AC_CHROMA_VALUES),
        ];
        let len: usize = 2 + tables.iter().map(|(_, b, v)| 1 + b.len() + v.len()).sum::<usize>();
        let mut seg = vec![0xff, 0xc4, (len >> 8) as u8, len as u8];
        for (class_id, bits, values) in tables {
            seg.push(class_id);
            seg.extend_from_slice(bits);
            seg.extend_from_slice(values);
        }
        seg
    })
}

/// Where to insert the standard tables: the offset of the first SOS marker when no DHT
/// precedes it. `None` when the frame has tables, or is too malformed to tell (the decoder
/// then reports it).
fn sos_without_dht(data: &[u8]) -> Option<usize> {
    if !data.starts_with(&[0xff, 0xd8]) {
        return None;
    }
    let mut i = 2;
    loop {
        if *data.get(i)? != 0xff {
            return None;
        }
        let at = i;
        while *data.get(i + 1)? == 0xff {
            i += 1; // fill bytes
        }
        match *data.get(i + 1)? {
            0xc4 | 0xd9 => return None,
            0xda => return Some(at),
            0x01 | 0xd0..=0xd7 => i += 2, // markers without a length
            _ => {
                let len = u16::from_be_bytes([*data.get(i + 2)?, *data.get(i + 3)?]) as usize;
                if len < 2 {
                    return None;
                }
                i += 2 + len;
            }
        }
    }
}

/// `data` with the standard Huffman tables inserted before the scan when it has none.
pub fn with_default_huffman_tables(data: &[u8]) -> Cow<'_, [u8]> {
    match sos_without_dht(data) {
        Some(at) => {
            let dht = default_dht_segment();
            let mut fixed = Vec::with_capacity(data.len() + dht.len());
            fixed.extend_from_slice(&data[..at]);
            fixed.extend_from_slice(dht);
            fixed.extend_from_slice(&data[at..]);
            Cow::Owned(fixed)
        }
        None => Cow::Borrowed(data),
    }
}

/// MJPG: decode one frame, which must be `layout.width` × `layout.height`, to luma.
pub fn mjpg_to_gray(
    device: &str,
    layout: FrameLayout,
    data: &[u8],
) -> Result<GrayImage, CameraError> {
    let (width, height) = (layout.width, layout.height);
    if width == 0 || height == 0 {
        return Err(bad_frame(device, format!("MJPG frame of zero size {width}x{height}")));
    }
    if !data.starts_with(&[0xff, 0xd8]) {
        return Err(bad_frame(
            device,
            format!("MJPG frame of {} bytes has no SOI marker", data.len()),
        ));
    }
    let jpeg = with_default_huffman_tables(data);
    // The decoder is third-party code fed with device bytes: a bug there must cost one frame,
    // not the daemon.
    let decoded = std::panic::catch_unwind(|| decode(&jpeg, width, height))
        .map_err(|_| bad_frame(device, "MJPG decoder failed on a corrupt frame"))?;
    let pixels = decoded.map_err(|reason| bad_frame(device, reason))?;
    GrayImage::from_vec(width, height, pixels).map_err(|e| bad_frame(device, e.to_string()))
}

fn decode(jpeg: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    let decoder = JpegDecoder::new(Cursor::new(jpeg)).map_err(|e| format!("corrupt MJPG: {e}"))?;
    let (w, h) = decoder.dimensions();
    // Checked before decoding so that a corrupt header cannot make us allocate gigabytes.
    if (w, h) != (width, height) {
        return Err(format!("MJPG frame is {w}x{h}, expected {width}x{height}"));
    }
    let image = DynamicImage::from_decoder(decoder).map_err(|e| format!("corrupt MJPG: {e}"))?;
    Ok(image.into_luma8().into_raw())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#[path = "mjpg_tests.rs"]
mod tests;
