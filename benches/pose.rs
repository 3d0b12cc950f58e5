//! Pose per marker: IPPE_SQUARE and ITERATIVE on the 120 marker cases of the oracle goldens
//! (tests/fixtures/golden/pose/markers.json: random cameras with 0, 4, 5, 8 distortion
//! coefficients, float32 corners with and without noise). `tools/bench/pose_opencv.py` times
//! OpenCV on the same inputs and prints the ratio table.
//!
//! cargo bench -p seamark-benches --bench pose

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use seamark::pose::{
    Camera, Distortion, solve_ippe_square, solve_pnp_iterative, square_object_points,
};
use serde::Deserialize;
use std::hint::black_box;

#[derive(Deserialize)]
struct Cam {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    dist: Vec<f64>,
}

#[derive(Deserialize)]
struct Case {
    camera: Cam,
    marker_length: f64,
    corners: Vec<[f64; 2]>,
}

fn cases() -> Vec<(Camera, f64, [[f32; 2]; 4])> {
    let text = std::fs::read_to_string(seamark_benches::repo_file(
        "tests/fixtures/golden/pose/markers.json",
    ))
    .expect("markers.json (run the oracle stage `pose`)");
    let cases: Vec<Case> = serde_json::from_str(&text).unwrap();
    cases
        .into_iter()
        .map(|c| {
            let cam = Camera::new(c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy)
                .unwrap()
                .with_distortion(Distortion::new(&c.camera.dist).unwrap());
            let k: [[f32; 2]; 4] =
                std::array::from_fn(|i| [c.corners[i][0] as f32, c.corners[i][1] as f32]);
            (cam, c.marker_length, k)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let cases = cases();
    let mut g = c.benchmark_group("pose");
    g.throughput(Throughput::Elements(cases.len() as u64));
    g.bench_function("ippe_square_120_markers", |b| {
        b.iter(|| {
            for (cam, len, k) in &cases {
                black_box(solve_ippe_square(cam, *len, black_box(k)).unwrap());
            }
        })
    });
    g.bench_function("iterative_120_markers", |b| {
        b.iter(|| {
            for (cam, len, k) in &cases {
                let obj = square_object_points(*len);
                black_box(solve_pnp_iterative(cam, &obj, black_box(&k[..])).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
