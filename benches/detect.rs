//! Marker detection on 1920×1080 fixture frames (1 and 10 markers, normal and inverted 3D-style),
//! with default parameters, with detectInvertedMarker, and the paper's iterative method.
//! `tools/bench/detect_vs_opencv.py` runs this single-threaded (`RAYON_NUM_THREADS=1`) and times
//! OpenCV 4.14 on the same frames in the same run.

use criterion::{Criterion, criterion_group, criterion_main};
use image::GrayImage;
use seamark::{Detector, DetectorParameters, Method, PredefinedDictionary, Select};
use std::hint::black_box;
use std::time::Duration;

/// OpenCV's gray image of a fixture (the oracle's PNG for JPEGs).
fn frame(name: &str) -> GrayImage {
    let root = seamark_benches::repo().display();
    let gray = format!("{root}/tests/fixtures/gray/{name}.png");
    let path = if std::path::Path::new(&gray).exists() {
        gray
    } else {
        format!("{root}/tests/fixtures/images/synthetic/{name}.png")
    };
    image::open(&path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .into_luma8()
}

/// (frame, dictionary) pairs of the benchmark.
pub const FRAMES: [(&str, &str); 4] = [
    ("air_1080p_1", "6x6_250"),
    ("air_1080p_10", "6x6_250"),
    ("uw_1080p_1_inv", "4x4_50"),
    ("uw_1080p_10_inv", "4x4_50"),
];

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("detect");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (name, dict) in FRAMES {
        let img = frame(name);
        let dict = PredefinedDictionary::from_name(dict).unwrap().get();
        let default = Detector::new(dict, DetectorParameters::default()).unwrap();
        g.bench_function(format!("default/{name}"), |b| {
            b.iter(|| default.detect(black_box(&img)).unwrap())
        });
        if name.starts_with("uw_") {
            let inverted = Detector::new(
                dict,
                DetectorParameters {
                    detect_inverted_marker: true,
                    ..Default::default()
                },
            )
            .unwrap();
            g.bench_function(format!("inverted/{name}"), |b| {
                b.iter(|| inverted.detect(black_box(&img)).unwrap())
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("iterative");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for (name, dict) in FRAMES.into_iter().filter(|(n, _)| n.starts_with("uw_")) {
        let img = frame(name);
        let dict = PredefinedDictionary::from_name(dict).unwrap().get();
        let it = Detector::new(dict, DetectorParameters::default())
            .unwrap()
            .with_method(Method::Iterative, Select::First);
        g.bench_function(name, |b| b.iter(|| it.detect(black_box(&img)).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
