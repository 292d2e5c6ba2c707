use super::*;
use crate::error::ErrorKind;
use image::codecs::jpeg::JpegEncoder;
use image::ExtendedColorType;
use proptest::prelude::*;

fn layout(width: u32, height: u32) -> FrameLayout {
    FrameLayout { width, height, stride: 0 }
}

fn encode(width: u32, height: u32, color: ExtendedColorType) -> Vec<u8> {
    let channels = if color == ExtendedColorType::L8 { 1 } else { 3 };
    let pixels: Vec<u8> =
        (0..width * height * channels).map(|i| ((i % 251) as u8).wrapping_mul(7)).collect();
    let mut out = Vec::new();
    JpegEncoder::new_with_quality(&mut out, 90).encode(&pixels, width, height, color).unwrap();
    out
}

/// Remove every DHT segment, as UVC cameras send their MJPG frames.
fn strip_dht(jpeg: &[u8]) -> Vec<u8> {
    let mut out = jpeg[..2].to_vec();
    let mut i = 2;
    while jpeg[i + 1] != 0xda {
        let len = u16::from_be_bytes([jpeg[i + 2], jpeg[i + 3]]) as usize;
        if jpeg[i + 1] != 0xc4 {
            out.extend_from_slice(&jpeg[i..i + 2 + len]);
        }
        i += 2 + len;
    }
    out.extend_from_slice(&jpeg[i..]);
    out
}

#[test]
fn the_default_segment_has_the_well_known_header() {
    let seg = default_dht_segment();
    assert_eq!(seg.len(), 420);
    assert_eq!(&seg[..5], [0xff, 0xc4, 0x01, 0xa2, 0x00]);
}

#[test]
fn decodes_gray_and_colour_jpeg() {
    let gray = encode(32, 16, ExtendedColorType::L8);
    let img = mjpg_to_gray("cam", layout(32, 16), &gray).unwrap();
    assert_eq!((img.width(), img.height()), (32, 16));
    let rgb = encode(24, 8, ExtendedColorType::Rgb8);
    let img = mjpg_to_gray("cam", layout(24, 8), &rgb).unwrap();
    assert_eq!(img.as_slice().len(), 24 * 8);
}

#[test]
fn frames_without_huffman_tables_decode_like_the_original() {
    for color in [ExtendedColorType::L8, ExtendedColorType::Rgb8] {
        let full = encode(40, 24, color);
        let stripped = strip_dht(&full);
        assert!(stripped.len() < full.len(), "the encoder wrote a DHT segment");
        assert!(matches!(with_default_huffman_tables(&full), Cow::Borrowed(_)));
        assert!(matches!(with_default_huffman_tables(&stripped), Cow::Owned(_)));
        let want = mjpg_to_gray("cam", layout(40, 24), &full).unwrap();
        let got = mjpg_to_gray("cam", layout(40, 24), &stripped).unwrap();
        assert_eq!(got, want);
    }
}

#[test]
fn wrong_size_is_a_bad_frame() {
    let jpeg = encode(16, 16, ExtendedColorType::L8);
    let err = mjpg_to_gray("/dev/video3", layout(32, 16), &jpeg).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::BadData);
    assert_eq!(err.device(), "/dev/video3");
    assert!(err.to_string().contains("16x16, expected 32x16"), "{err}");
}

#[test]
fn truncated_and_garbage_frames_are_bad_frames() {
    let jpeg = encode(32, 32, ExtendedColorType::L8);
    for cut in [0, 1, 2, 3, 20, jpeg.len() / 2] {
        if let Err(err) = mjpg_to_gray("cam", layout(32, 32), &jpeg[..cut]) {
            assert_eq!(err.kind(), ErrorKind::BadData, "cut at {cut}: {err}");
        }
    }
    assert!(mjpg_to_gray("cam", layout(32, 32), &jpeg[..20]).is_err());
    let err = mjpg_to_gray("cam", layout(4, 4), b"not a jpeg").unwrap_err();
    assert!(err.to_string().contains("no SOI"), "{err}");
}

#[test]
fn marker_walk_stops_on_malformed_headers() {
    assert_eq!(sos_without_dht(&[0xff, 0xd8]), None);
    assert_eq!(sos_without_dht(&[0xff, 0xd8, 0xff, 0xe0, 0x00, 0x01]), None);
    assert_eq!(sos_without_dht(&[0xff, 0xd8, 0x12]), None);
    assert_eq!(sos_without_dht(&[0xff, 0xd8, 0xff, 0xff, 0xda]), Some(2));
    assert_eq!(sos_without_dht(&[0xff, 0xd8, 0xff, 0xc4, 0x00, 0x02, 0xff, 0xda]), None);
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut with_soi = vec![0xff, 0xd8];
        with_soi.extend_from_slice(&data);
        for bytes in [&data[..], &with_soi[..]] {
            if let Err(e) = mjpg_to_gray("cam", layout(8, 8), bytes) {
                prop_assert_eq!(e.kind(), ErrorKind::BadData);
            }
        }
    }

    #[test]
    fn corrupted_real_frames_never_panic(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut jpeg = strip_dht(&encode(16, 16, ExtendedColorType::Rgb8));
        for (at, value) in flips {
            let i = at.index(jpeg.len());
            jpeg[i] = value;
        }
        let end = cut.index(jpeg.len() + 1);
        if let Err(e) = mjpg_to_gray("cam", layout(16, 16), &jpeg[..end]) {
            prop_assert_eq!(e.kind(), ErrorKind::BadData);
        }
    }
}
