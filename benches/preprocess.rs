//! Every pre-processing operation on a 1920×1080 frame (OpenCV's gray image of the
//! `uw_1080p_10_inv` fixture). `tools/bench/preprocess_vs_opencv.py` runs this and times
//! OpenCV 4.14 on the same frame in the same run.
//!
//! Single-threaded comparison: run with `RAYON_NUM_THREADS=1` (the script does) or
//! `--no-default-features`.

use criterion::{Criterion, criterion_group, criterion_main};
use image::GrayImage;
use seamark::preprocess::*;
use std::hint::black_box;
use std::time::Duration;

fn frame() -> GrayImage {
    let path = seamark_benches::repo_file("tests/fixtures/gray/uw_1080p_10_inv.png");
    match image::open(&path).expect("fixture frame") {
        image::DynamicImage::ImageLuma8(g) => g,
        _ => panic!("{}: not 8-bit gray", path.display()),
    }
}

fn bench(c: &mut Criterion) {
    let g = frame();
    assert_eq!(g.dimensions(), (1920, 1080));
    let colour = image::open(seamark_benches::repo_file(
        "tests/fixtures/images/synthetic/uw_1080p_10_inv.jpg",
    ))
    .expect("fixture")
    .to_rgb8();
    let mut grp = c.benchmark_group("preprocess");
    grp.sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    grp.bench_function("gray", |b| b.iter(|| rgb_to_gray(black_box(&colour))));
    let cl = ClaheParams {
        clip_limit: 2.0,
        tiles_x: 8,
        tiles_y: 8,
    };
    grp.bench_function("clahe", |b| b.iter(|| clahe(black_box(&g), &cl).unwrap()));
    grp.bench_function("normalize", |b| {
        b.iter(|| min_max_normalize(black_box(&g), &NormalizeParams::default()).unwrap())
    });
    grp.bench_function("invert", |b| b.iter(|| invert(black_box(&g))));
    grp.bench_function("blur3", |b| {
        b.iter(|| box_blur(black_box(&g), &BlurParams::square(3)).unwrap())
    });
    grp.bench_function("blur7", |b| {
        b.iter(|| box_blur(black_box(&g), &BlurParams::square(7)).unwrap())
    });
    let t = ThresholdParams {
        thresh: 127.0,
        inverse: false,
    };
    grp.bench_function("threshold", |b| {
        b.iter(|| threshold(black_box(&g), &t).unwrap())
    });
    grp.bench_function("otsu", |b| {
        b.iter(|| otsu(black_box(&g), &OtsuParams { inverse: false }))
    });
    for block in [3u32, 13, 23] {
        let p = AdaptiveThresholdParams {
            block_size: block,
            c: 7.0,
            inverse: true,
        };
        grp.bench_function(format!("adaptive{block}"), |b| {
            b.iter(|| adaptive_threshold(black_box(&g), &p).unwrap())
        });
    }
    grp.bench_function("method_clahe", |b| {
        b.iter(|| method_clahe(black_box(&g), &MethodClaheParams::default()).unwrap())
    });
    grp.bench_function("method_normalize", |b| {
        b.iter(|| method_normalize(black_box(&g)))
    });
    grp.bench_function("sweep", |b| {
        b.iter(|| {
            iterative_threshold(black_box(&g), &IterativeThresholdParams::default())
                .unwrap()
                .map(|(_, img)| img.as_raw()[0])
                .fold(0u32, |a, v| a + u32::from(v))
        })
    });
    grp.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
