//! Times one PNG's decoding with the `png` crate (what seamark used before `png_gray8`) and its
//! zlib stream's inflation with each pure-Rust inflater, 40 times per round, four rounds; every
//! inflater's output is checked against the first's. Also `fdeflate` into one buffer followed by
//! the Sub filter's prefix sum, scalar and SSE2 (what `src/io/png_gray8.rs` does; frames written
//! by OpenCV have Sub rows only), checked against the `png` crate's pixels. With a second
//! argument (`png`, `inflate`, `scalar` or `sse2`) it runs that way alone 40 times, for timing
//! whole processes.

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

/// Sub-filtered rows (bpp 1) of `w` pixels in `buf` (each after its filter byte), unfiltered
/// and packed to the front in place, scalar.
fn unfilter_sub_scalar(buf: &mut [u8], w: usize, h: usize) {
    for r in 0..h {
        let src = r * (w + 1) + 1;
        let dst = r * w;
        let mut acc = 0u8;
        for i in 0..w {
            acc = acc.wrapping_add(buf[src + i]);
            buf[dst + i] = acc;
        }
    }
}

/// The same, 16 bytes at a time with SSE2 (prefix sums by byte shifts).
fn unfilter_sub_sse2(buf: &mut [u8], w: usize, h: usize) {
    use core::arch::x86_64::__m128i;
    let sse2 = pulp::core_arch::x86::Sse2::try_new().unwrap();
    for r in 0..h {
        let src = r * (w + 1) + 1;
        let dst = r * w;
        let mut carry: __m128i = pulp::cast([0u8; 16]);
        let mut i = 0;
        while i + 16 <= w {
            let bytes: [u8; 16] = buf[src + i..src + i + 16].try_into().unwrap();
            let mut v: __m128i = pulp::cast(bytes);
            v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<1>(v));
            v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<2>(v));
            v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<4>(v));
            v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<8>(v));
            let out = sse2._mm_add_epi8(v, carry);
            let top = sse2._mm_srli_si128::<15>(v);
            let top = sse2._mm_unpacklo_epi8(top, top);
            let top = sse2._mm_unpacklo_epi16(top, top);
            let top = sse2._mm_shuffle_epi32::<0>(top);
            carry = sse2._mm_add_epi8(carry, top);
            let o: [u8; 16] = pulp::cast(out);
            buf[dst + i..dst + i + 16].copy_from_slice(&o);
            i += 16;
        }
        let c: [u8; 16] = pulp::cast(carry);
        let mut acc = c[0];
        while i < w {
            acc = acc.wrapping_add(buf[src + i]);
            buf[dst + i] = acc;
            i += 1;
        }
    }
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
    // An 8-bit gray file: one byte a pixel, a filter byte a row.
    let w = u32::from_be_bytes(png_bytes[16..20].try_into().unwrap()) as usize;
    let h = reference.len() / (w + 1);
    let all_sub = (0..h).all(|r| reference[r * (w + 1)] == 1);
    let n = 40;
    // One way only, for counting with `perf stat` (cycles and instructions of that way alone).
    if let Some(mode) = std::env::args().nth(2) {
        for _ in 0..n {
            match mode.as_str() {
                "png" => {
                    let mut r = png::Decoder::new(std::io::Cursor::new(&png_bytes))
                        .read_info()
                        .unwrap();
                    let mut buf = vec![0u8; r.output_buffer_size().unwrap()];
                    r.next_frame(&mut buf).unwrap();
                    std::hint::black_box(&buf);
                }
                "inflate" | "scalar" | "sse2" => {
                    let mut out = vec![0u8; reference.len()];
                    fdeflate::Decompressor::new()
                        .read(&z, &mut out, 0, true)
                        .unwrap();
                    match mode.as_str() {
                        "scalar" => unfilter_sub_scalar(&mut out, w, h),
                        "sse2" => unfilter_sub_sse2(&mut out, w, h),
                        _ => {}
                    }
                    out.truncate(w * h);
                    std::hint::black_box(&out);
                }
                _ => panic!("mode: png, inflate, scalar or sse2"),
            }
        }
        return;
    }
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
        let mut expect = vec![0u8; w * h];
        {
            let mut r = png::Decoder::new(std::io::Cursor::new(&png_bytes))
                .read_info()
                .unwrap();
            r.next_frame(&mut expect).unwrap();
        }
        // fdeflate into one buffer, then `unfilter` in place (rows all Sub).
        let own = |unfilter: fn(&mut [u8], usize, usize)| {
            time(n, || {
                let mut out = vec![0u8; reference.len()];
                let (_, written) = fdeflate::Decompressor::new()
                    .read(&z, &mut out, 0, true)
                    .unwrap();
                assert!(written == reference.len());
                unfilter(&mut out, w, h);
                out.truncate(w * h);
                assert!(out == expect);
            })
        };
        if all_sub {
            let (scalar_ms, sse2_ms) = (own(unfilter_sub_scalar), own(unfilter_sub_sse2));
            println!("round {round}: fdeflate + own unfilter: scalar {scalar_ms:.2}, sse2 {sse2_ms:.2} ms");
        } else {
            println!("round {round}: not every row is Sub-filtered: no fdeflate + own unfilter");
        }
        println!(
            "round {round}: png (whole decode) {png_ms:.2} ms | inflate only: fdeflate {fdeflate_ms:.2}, \
             zlib-rs {zlib_rs_ms:.2}, miniz_oxide {miniz_ms:.2}, zune-inflate {zune_ms:.2} ms"
        );
    }
}
