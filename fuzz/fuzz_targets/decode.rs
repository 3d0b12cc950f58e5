//! Image decoding of arbitrary bytes, every format seamark reads (PNG, JPEG, TIFF, BMP, PNM),
//! both OpenCV reads, EXIF orientation on: an error or an image, never a crash, a hang or a huge
//! allocation (the pixel limit is checked against the header first).
#![no_main]

use libfuzzer_sys::fuzz_target;
use seamark::decode::{DecodeParams, Read, decode_with};

fuzz_target!(|data: &[u8]| {
    for read in [Read::Grayscale, Read::Color] {
        let params = DecodeParams {
            read: Some(read),
            // 512×512: bigger claims must be refused before allocation (and a smaller image
            // keeps the executions fast; the decoders' code does not depend on the size).
            max_pixels: 1 << 18,
            ..DecodeParams::default()
        };
        if let Ok(d) = decode_with(data, &params) {
            assert!(u64::from(d.image.width()) * u64::from(d.image.height()) <= 1 << 18);
            let _ = d.capture_time();
        }
    }
});
