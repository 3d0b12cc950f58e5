//! Differential: seamark's gray read of an 8-bit gray PNG (colour type 0, depth 8) against the
//! `image` crate's. For such files OpenCV's gray read is the stored samples, and so is the
//! crate's; seamark reads most of them directly (`io::png_gray8`: its own chunk walk and
//! unfiltering, ancillary chunks skipped) and the rest through the crate. Both must give the
//! same pixels, and seamark must not read a file the crate refuses, but for the kinds that
//! OpenCV reads and the crate refuses (`io::png_benign`): a malformed `cICP` chunk before the
//! data, animation chunks the crate finds inconsistent.
#![no_main]

use libfuzzer_sys::fuzz_target;
use seamark::decode::{DecodeParams, Read, decode_with};

fuzz_target!(|data: &[u8]| {
    // The PNG signature, then the IHDR chunk (as both readers require): bit depth at byte 24,
    // colour type at 25.
    if data.len() < 33
        || data[..8] != [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n']
        || &data[12..16] != b"IHDR"
        || data[24] != 8
        || data[25] != 0
    {
        return;
    }
    let params = DecodeParams {
        read: Some(Read::Grayscale),
        max_pixels: 1 << 18,
        apply_orientation: false,
        ..DecodeParams::default()
    };
    let Ok(ours) = decode_with(data, &params) else {
        return;
    };
    match image::load_from_memory_with_format(data, image::ImageFormat::Png) {
        Ok(theirs) => assert_eq!(
            ours.image.as_raw(),
            theirs.into_luma8().as_raw(),
            "pixels differ from the crate's"
        ),
        Err(_) if malformed_cicp_before_data(data) || has_animation_chunks(data) => {}
        Err(e) => panic!("seamark read a file the crate refuses: {e}"),
    }
});

/// Whether the file has an `acTL`, `fcTL` or `fdAT` chunk (up to the first one that does not fit).
fn has_animation_chunks(data: &[u8]) -> bool {
    let mut pos = 8;
    while let Some(head) = data.get(pos..pos + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        if matches!(&head[4..8], b"acTL" | b"fcTL" | b"fdAT") {
            return true;
        }
        pos = match pos.checked_add(12 + len) {
            Some(p) => p,
            None => return false,
        };
    }
    false
}

/// Whether the first 4-byte `cICP` chunk before the first `IDAT` has a range flag above 1 or
/// matrix coefficients other than 0 (the crate's `parse_cicp` then fails the whole file).
fn malformed_cicp_before_data(data: &[u8]) -> bool {
    let mut pos = 8;
    while let Some(head) = data.get(pos..pos + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let kind = &head[4..8];
        let Some(body) = data.get(pos + 8..(pos + 8).saturating_add(len)) else {
            return false;
        };
        match kind {
            b"IDAT" => return false,
            b"cICP" if len == 4 => return body[2] != 0 || body[3] > 1,
            _ => pos += 12 + len,
        }
    }
    false
}
