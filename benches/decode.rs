//! Reading 1920×1080 JPEGs as OpenCV's `imread` does (seamark::decode, both reads), one file
//! per `cv2.imwrite` setting the oracle wrote at 1080p, plus the synthetic 1080p fixtures, and
//! two 1080p 8-bit gray PNGs written by `cv2.imwrite` (mostly Average and Paeth rows, read by
//! `io::png_gray8`).
//! `tools/bench/decode_vs_opencv.py` runs this and times OpenCV 4.14's `imread` on the same
//! files in the same run. Each iteration reads the file (page-cached) and decodes it, as
//! `imread(path)` does.

use criterion::{Criterion, criterion_group, criterion_main};
use seamark::decode::{DecodeParams, Read, decode_with};
use std::hint::black_box;
use std::time::Duration;

/// (benchmark name, file under the repository).
pub const FILES: &[(&str, &str)] = &[
    (
        "q95_420",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_q95_s420.jpg",
    ),
    (
        "q75_420_progressive",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_q75_s420_prog.jpg",
    ),
    (
        "q90_444",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_q90_s444.jpg",
    ),
    (
        "q90_gray",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_c1_q90.jpg",
    ),
    (
        "q90_422_restart8",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_q90_s422_rst8.jpg",
    ),
    (
        "q85_411_optimized",
        "tests/fixtures/images/jpeg/1080p_1920x1080_collage_q85_s411_opt.jpg",
    ),
    (
        "uw_1080p_10_inv",
        "tests/fixtures/images/synthetic/uw_1080p_10_inv.jpg",
    ),
    (
        "png_gray_air_1080p_10",
        "tests/fixtures/images/synthetic/air_1080p_10.png",
    ),
    (
        "png_gray_uw_1080p_10_inv",
        "tests/fixtures/gray/uw_1080p_10_inv.png",
    ),
];

fn bench(c: &mut Criterion) {
    let mut grp = c.benchmark_group("decode");
    grp.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for &(name, file) in FILES {
        let path = seamark_benches::repo_file(file);
        for read in [Read::Grayscale, Read::Color] {
            let params = DecodeParams {
                read: Some(read),
                ..DecodeParams::default()
            };
            grp.bench_function(format!("{name}/{}", read.name()), |b| {
                b.iter(|| {
                    let bytes = std::fs::read(black_box(&path)).expect("fixture");
                    decode_with(&bytes, &params).expect("decodes")
                })
            });
        }
    }
    grp.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
