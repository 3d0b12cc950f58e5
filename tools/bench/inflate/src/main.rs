//! Times one PNG's decoding with the `png` crate (what seamark uses) and its zlib stream's
//! inflation with each pure-Rust inflater, 40 times per round, four rounds; every inflater's
//! output is checked against the first's.

use std::io::Read;
use std::time::Instant;

/// The concatenated IDAT chunks (the zlib stream).
fn zlib_stream(png: &[u8]) -> Vec<u8> {
    let mut pos = 8;
    let mut out = Vec::new();
    while let Some(head) = png.get(pos..pos + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        if &head[4..8] == b"IDAT" {
            out.extend_from_slice(&png[pos + 8..pos + 8 + len]);
        }
        pos += 12 + len;
    }
    out
}

/// Mean milliseconds per call of `f` over `n` calls.
fn time(n: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..n {
        f();
    }
    t.elapsed().as_secs_f64() * 1e3 / n as f64
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: inflate-compare FILE.png");
    let png_bytes = std::fs::read(&path).expect("cannot read the file");
    let z = zlib_stream(&png_bytes);
    let mut reference = Vec::new();
    flate2::read::ZlibDecoder::new(&z[..])
        .read_to_end(&mut reference)
        .expect("not a zlib stream");
    println!(
        "{path}: zlib stream {} bytes, inflated {} bytes",
        z.len(),
        reference.len()
    );
    let n = 40;
    for round in 0..4 {
        let png_ms = time(n, || {
            let mut r = png::Decoder::new(std::io::Cursor::new(&png_bytes))
                .read_info()
                .unwrap();
            let mut buf = vec![0u8; r.output_buffer_size().unwrap()];
            r.next_frame(&mut buf).unwrap();
        });
        let fdeflate_ms = time(n, || {
            let mut out = vec![0u8; reference.len()];
            let (_, written) = fdeflate::Decompressor::new()
                .read(&z, &mut out, 0, true)
                .unwrap();
            assert!(written == reference.len() && out == reference);
        });
        let zlib_rs_ms = time(n, || {
            let mut out = vec![0u8; reference.len()];
            let mut d = flate2::Decompress::new(true);
            d.decompress(&z, &mut out, flate2::FlushDecompress::Finish)
                .unwrap();
            assert!(out == reference);
        });
        let miniz_ms = time(n, || {
            let out = miniz_oxide::inflate::decompress_to_vec_zlib(&z).unwrap();
            assert!(out == reference);
        });
        let zune_ms = time(n, || {
            let out = zune_inflate::DeflateDecoder::new(&z).decode_zlib().unwrap();
            assert!(out == reference);
        });
        println!(
            "round {round}: png (whole decode) {png_ms:.2} ms | inflate only: fdeflate {fdeflate_ms:.2}, \
             zlib-rs {zlib_rs_ms:.2}, miniz_oxide {miniz_ms:.2}, zune-inflate {zune_ms:.2} ms"
        );
    }
}
