//! `bits::identify_candidate` on the real candidates OpenCV's detector produces on 1920×1080
//! fixtures (the quads recorded in tests/fixtures/golden/bits.json: accepted markers in the
//! detector's order and rejected candidates); `bits::identify` scanning a whole dictionary; and
//! the warp alone at 1024 × 1024. tools/bench/bits.py times OpenCV on the same inputs
//! (`warpPerspective`, `Dictionary.identify`, and the per-candidate call sequence).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use seamark::PredefinedDictionary;
use seamark::bits::{self, BitParams};
use seamark_benches::repo;
use serde_json::Value;
use std::hint::black_box;

fn corners(s: &str) -> [[f32; 2]; 4] {
    let v: Vec<f32> = s
        .split_whitespace()
        .map(|t| t.parse::<f64>().unwrap() as f32)
        .collect();
    std::array::from_fn(|i| [v[2 * i], v[2 * i + 1]])
}

/// (gray image, dictionary, candidate quads) of one fixture from the golden.
fn load(
    golden: &Value,
    name: &str,
) -> (
    image::GrayImage,
    &'static seamark::Dictionary,
    Vec<[[f32; 2]; 4]>,
) {
    let meta = &golden["images"][name];
    let gray_json: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("tests/fixtures/golden/gray.json")).unwrap(),
    )
    .unwrap();
    let path = match gray_json[name]["png"].as_str() {
        Some(png) => repo().join(png),
        None => repo().join(format!("tests/fixtures/images/synthetic/{name}.png")),
    };
    let image = image::open(&path).unwrap().into_luma8();
    assert_eq!(image.width(), 1920, "{name} is a 1080p fixture");
    let dict = PredefinedDictionary::from_name(meta["dictionary"].as_str().unwrap())
        .unwrap()
        .get();
    let quads = golden["quads"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|q| {
            q["image"] == name && matches!(q["origin"].as_str(), Some("candidate" | "rejected"))
        })
        .map(|q| corners(q["corners"].as_str().unwrap()))
        .collect();
    (image, dict, quads)
}

fn bench(c: &mut Criterion) {
    let golden: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("tests/fixtures/golden/bits.json")).unwrap(),
    )
    .unwrap();
    let mut group = c.benchmark_group("identify_candidate");
    for (name, inverted) in [("air_1080p_10", false), ("uw_1080p_10_inv", true)] {
        let (image, dict, quads) = load(&golden, name);
        let params = BitParams {
            detect_inverted_marker: inverted,
            ..BitParams::default()
        };
        let found = quads
            .iter()
            .filter(|q| {
                bits::identify_candidate(&image, q, dict, &params, 1.0)
                    .unwrap()
                    .is_some()
            })
            .count();
        group.throughput(Throughput::Elements(quads.len() as u64));
        group.bench_function(
            format!(
                "{name} ({} candidates, {found} markers, {})",
                quads.len(),
                dict.name()
            ),
            |b| {
                b.iter(|| {
                    for q in &quads {
                        black_box(bits::identify_candidate(&image, q, dict, &params, 1.0).unwrap());
                    }
                })
            },
        );
    }
    group.finish();

    // Dictionary search alone on a code that matches nothing (full scan), as tools/bench/bits.py
    // times Dictionary.identify.
    let mut group = c.benchmark_group("identify_full_scan");
    for name in ["DICT_4X4_50", "DICT_6X6_250", "DICT_APRILTAG_36h10"] {
        let dict = PredefinedDictionary::from_name(name).unwrap().get();
        let n = dict.marker_size();
        let mut z = 0x9E37_79B9_7F4A_7C15u64;
        let code: Vec<f32> = (0..n * n)
            .map(|_| {
                z = z.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                (z >> 63) as f32
            })
            .collect();
        let p = BitParams::default();
        group.bench_function(format!("{name} ({} markers)", dict.len()), |b| {
            b.iter(|| {
                black_box(
                    bits::identify(
                        dict,
                        &code,
                        p.error_correction_rate,
                        p.valid_bit_id_threshold,
                    )
                    .unwrap(),
                )
            })
        });
    }
    group.finish();

    // The warp alone, large enough that per-call costs vanish: ns per output pixel, to compare
    // with OpenCV's warpPerspective from tools/bench/bits.py (same quad, same size).
    let (image, _, quads) = load(&golden, "air_1080p_10");
    let mut group = c.benchmark_group("warp_perspective_nearest");
    let side = 1024;
    let m = seamark::warp::perspective_transform(quads[0], bits::canonical_corners(side)).unwrap();
    group.throughput(Throughput::Elements((side * side) as u64));
    group.bench_function(format!("{side}"), |b| {
        b.iter(|| {
            black_box(seamark::warp::warp_perspective_nearest(
                &image,
                &m,
                side as u32,
                side as u32,
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
