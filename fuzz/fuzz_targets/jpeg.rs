//! The JPEG decoder on arbitrary bytes, without the container sniffing in front of it: the
//! header reader, both gray reads and the BGR read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use seamark::decode::Read;
use seamark::io::jpeg;

fuzz_target!(|data: &[u8]| {
    // The decoder allocates from the frame header; keep the fuzzer's images small (512×512 at most).
    let Ok((w, h)) = jpeg::dimensions(data) else {
        return;
    };
    if u64::from(w) * u64::from(h) > 1 << 18 {
        return;
    }
    for read in [Read::Grayscale, Read::Color] {
        if let Ok(g) = jpeg::decode_gray(data, read) {
            assert_eq!(g.pixels.len(), g.width * g.height);
        }
    }
    if let Ok((w, h, bgr)) = jpeg::decode_bgr(data) {
        assert_eq!(bgr.len(), 3 * w * h);
    }
});
