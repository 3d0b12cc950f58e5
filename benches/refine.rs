//! Corner refinement and Aruco3 scaling on a 1920×1080 frame (fixture air_1080p_1, OpenCV's
//! gray image). `tools/bench/refine_vs_opencv.py` times OpenCV on the same inputs and prints the
//! ratios against these estimates.

use criterion::{Criterion, criterion_group, criterion_main};
use seamark::pyramid::{aruco3_plan, pyr_down, resize_linear};
use seamark::refine::{TermCriteria, corner_sub_pix, refine_candidate_lines};
use seamark_benches::repo;
use std::hint::black_box;

fn frame() -> image::GrayImage {
    let p = repo().join("tests/fixtures/gray/air_1080p_1.png");
    image::open(&p).expect("air_1080p_1 gray png").into_luma8()
}

/// The first marker OpenCV detects in air_1080p_1 (golden/refine_detect.json, refinement NONE).
fn marker_corners() -> [[f32; 2]; 4] {
    let text = std::fs::read_to_string(repo().join("tests/fixtures/golden/refine_detect.json"))
        .expect("refine_detect.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let det = v["detections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["image"] == "air_1080p_1")
        .expect("air_1080p_1 detection");
    let c = &det["none"]["corners"][0];
    std::array::from_fn(|k| {
        [
            c[k][0].as_f64().unwrap() as f32,
            c[k][1].as_f64().unwrap() as f32,
        ]
    })
}

/// A contour and its four corners.
type Quad = (Vec<[i32; 2]>, [[f32; 2]; 4]);

/// The detector marker contour with the most points (golden/refine_contour.json).
fn longest_marker_contour() -> Quad {
    let text = std::fs::read_to_string(repo().join("tests/fixtures/golden/refine_contour.json"))
        .expect("refine_contour.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let mut best: Option<Quad> = None;
    for img in v["images"].as_array().unwrap() {
        for c in img["cases"].as_array().unwrap() {
            if !c["origin"].as_str().unwrap().starts_with("marker:") {
                continue;
            }
            let mut p = [
                c["start"][0].as_i64().unwrap() as i32,
                c["start"][1].as_i64().unwrap() as i32,
            ];
            let dirs = [
                [1, 0],
                [1, -1],
                [0, -1],
                [-1, -1],
                [-1, 0],
                [-1, 1],
                [0, 1],
                [1, 1],
            ];
            let mut pts = vec![p];
            for ch in c["chain"].as_str().unwrap().bytes() {
                let d = dirs[(ch - b'0') as usize];
                p = [p[0] + d[0], p[1] + d[1]];
                pts.push(p);
            }
            let corners = std::array::from_fn(|k| {
                [
                    c["corners"][k][0].as_f64().unwrap() as f32,
                    c["corners"][k][1].as_f64().unwrap() as f32,
                ]
            });
            if best.as_ref().is_none_or(|b| b.0.len() < pts.len()) {
                best = Some((pts, corners));
            }
        }
    }
    best.expect("a marker contour")
}

fn benches(c: &mut Criterion) {
    let img = frame();
    let corners = marker_corners();
    c.bench_function("corner_sub_pix_marker_win5", |b| {
        b.iter(|| {
            let mut p = corners;
            corner_sub_pix(
                black_box(&img),
                &mut p,
                (5, 5),
                (-1, -1),
                TermCriteria::new(30, 0.1),
            )
            .unwrap();
            p
        })
    });
    let plan = aruco3_plan(img.width(), img.height(), 32, 0.02).unwrap();
    let (w, h) = plan.segmentation_size;
    c.bench_function("resize_1080p_aruco3_0.02", |b| {
        b.iter(|| resize_linear(black_box(&img), w, h).unwrap())
    });
    c.bench_function("pyr_down_1080p", |b| {
        b.iter(|| pyr_down(black_box(&img)).unwrap())
    });
    let (contour, quad) = longest_marker_contour();
    c.bench_function("refine_candidate_lines_longest", |b| {
        b.iter(|| {
            let mut q = quad;
            refine_candidate_lines(black_box(&contour), &mut q).unwrap();
            q
        })
    });
}

criterion_group!(refine, benches);
criterion_main!(refine);
