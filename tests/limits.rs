//! Limits checked before allocation (issue 16, "Hostile input"): a file that claims a huge image
//! in a few bytes (a decompression bomb) is a clear error in every format, the pixel limit is
//! exact and configurable, and y4m streams obey the same limit.

use crate::common;

use seamark::decode::{DecodeParams, decode_with};
use seamark::io::limits::DEFAULT_MAX_PIXELS;
use seamark::y4m::{Y4mLimits, Y4mReader};

fn fixture(rel: &str) -> Vec<u8> {
    std::fs::read(common::root().join("tests/fixtures/images").join(rel)).unwrap()
}

/// CRC-32 (ISO 3309, as PNG chunks use it).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A valid 1×1 gray PNG whose IHDR then claims `w`×`h` (with a correct CRC): a few dozen bytes.
fn png_claiming(w: u32, h: u32) -> Vec<u8> {
    let mut png = Vec::new();
    image::GrayImage::new(1, 1)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    // Signature (8), IHDR length (4), "IHDR" (4), width, height, ..., CRC over type and data.
    assert_eq!(&png[12..16], b"IHDR");
    png[16..20].copy_from_slice(&w.to_be_bytes());
    png[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

/// A real JPEG fixture whose SOF0 then claims `w`×`h`.
fn jpeg_claiming(w: u16, h: u16) -> Vec<u8> {
    let mut jpg = fixture("jpeg/cross_101x67_marker_q30_s444_opt.jpg");
    let sof = jpg.windows(2).position(|m| m == [0xFF, 0xC0]).unwrap();
    // FF C0, length (2), precision (1), height (2), width (2).
    jpg[sof + 5..sof + 7].copy_from_slice(&h.to_be_bytes());
    jpg[sof + 7..sof + 9].copy_from_slice(&w.to_be_bytes());
    jpg
}

fn assert_over_limit(bytes: &[u8], format: &str, w: u32, h: u32) {
    let e = decode_with(bytes, &DecodeParams::default())
        .map(|d| d.image.dimensions())
        .unwrap_err()
        .to_string();
    let want = format!(
        "{format}: {w}x{h} is {} pixels, over the limit of {DEFAULT_MAX_PIXELS} pixels",
        u64::from(w) * u64::from(h)
    );
    assert!(e.contains(&want), "{format}: {e}");
}

#[test]
fn decompression_bombs_are_errors_in_every_format() {
    let png = png_claiming(60_000, 60_000);
    assert!(png.len() < 100);
    assert_over_limit(&png, "PNG", 60_000, 60_000);
    assert_over_limit(&jpeg_claiming(65_000, 65_000), "JPEG", 65_000, 65_000);
    // PNM: the header is text.
    assert_over_limit(b"P5\n50000 50000\n255\n\0\0\0", "PNM", 50_000, 50_000);
    // BMP: width and height are at bytes 18 and 22 of the headers.
    let mut bmp = fixture("formats/fmt_bmp.bmp");
    bmp[18..22].copy_from_slice(&40_000i32.to_le_bytes());
    bmp[22..26].copy_from_slice(&40_000i32.to_le_bytes());
    assert_over_limit(&bmp, "BMP", 40_000, 40_000);
    // Both reads and the gray PNG path check the limit too.
    for read in [
        seamark::decode::Read::Grayscale,
        seamark::decode::Read::Color,
    ] {
        let params = DecodeParams {
            read: Some(read),
            ..DecodeParams::default()
        };
        assert!(decode_with(&png, &params).is_err());
    }
}

#[test]
fn the_pixel_limit_is_exact_and_configurable() {
    for rel in [
        "jpeg/cross_101x67_marker_q30_s444_opt.jpg",
        "formats/fmt_bmp.bmp",
        "formats/fmt_pgm.pgm",
        "formats/fmt_ppm.ppm",
    ] {
        let bytes = fixture(rel);
        let (w, h) = decode_with(&bytes, &DecodeParams::default())
            .unwrap()
            .image
            .dimensions();
        let pixels = u64::from(w) * u64::from(h);
        let at = DecodeParams {
            max_pixels: pixels,
            ..DecodeParams::default()
        };
        assert_eq!(decode_with(&bytes, &at).unwrap().image.dimensions(), (w, h));
        let below = DecodeParams {
            max_pixels: pixels - 1,
            ..DecodeParams::default()
        };
        let e = decode_with(&bytes, &below).unwrap_err().to_string();
        assert!(e.contains("over the limit"), "{rel}: {e}");
    }
    // A bomb within a raised limit is decoded as far as the data goes (here: an error about
    // the missing data, not the size).
    let raised = DecodeParams {
        max_pixels: 1 << 34,
        ..DecodeParams::default()
    };
    let e = decode_with(b"P5\n50000 50000\n255\n\0\0\0", &raised)
        .unwrap_err()
        .to_string();
    assert!(!e.contains("over the limit"), "{e}");
}

#[test]
fn y4m_frames_obey_the_pixel_limit() {
    let header = b"YUV4MPEG2 W20000 H20000 F25:1 Cmono\nFRAME\n".to_vec();
    let e = Y4mReader::new(std::io::Cursor::new(header.clone()))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("exceeds the limit of 134217728 pixels"), "{e}");
    let limits = Y4mLimits {
        max_pixels: 1000,
        ..Y4mLimits::default()
    };
    let small = b"YUV4MPEG2 W40 H30 F25:1 Cmono\n".to_vec();
    let e = Y4mReader::with_limits(std::io::Cursor::new(small), limits)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("40x30 (1200 pixels) exceeds the limit of 1000 pixels"),
        "{e}"
    );
}
