//! Contour finding (and the detector's quad test) on the detector's real input: the
//! adaptive-threshold images of a 1080p frame stored by the oracle in
//! tests/fixtures/golden/contours/. Compare with OpenCV: tools/bench/contours_vs_opencv.py.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use image::GrayImage;
use seamark::Point;
use seamark::contours::{ContourFinder, Contours, find_contours};
use seamark::polygon::{approx_poly_dp_into, is_contour_convex};
use std::hint::black_box;

const IMAGES: [&str; 3] = [
    "uw_1080p_10_inv_at23",
    "uw_1080p_10_inv_noisy_at3",
    "uw_1080p_10_inv_noisy_at23",
];

fn load(name: &str) -> GrayImage {
    let path = seamark_benches::repo_file(&format!("tests/fixtures/golden/contours/{name}.png"));
    image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_luma8()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("contours");
    group.sample_size(30);
    for name in IMAGES {
        let img = load(name);
        let side = img.width().max(img.height()) as f64;
        // The detector's perimeter limits with default minMarkerPerimeterRate / max...Rate.
        let (min_len, max_len) = ((0.03 * side) as usize, (4.0 * side) as usize);
        let mut finder = ContourFinder::new();
        let mut set = Contours::new();

        group.bench_with_input(BenchmarkId::new("finder_all", name), &img, |b, img| {
            b.iter(|| {
                finder.find(img, 0, usize::MAX, &mut set).unwrap();
                black_box(set.len())
            })
        });
        group.bench_with_input(BenchmarkId::new("find_contours", name), &img, |b, img| {
            b.iter(|| black_box(find_contours(img).unwrap().len()))
        });
        group.bench_with_input(BenchmarkId::new("finder_filtered", name), &img, |b, img| {
            b.iter(|| {
                finder.find(img, min_len, max_len, &mut set).unwrap();
                black_box(set.len())
            })
        });
        // The detector's path: the image written into the finder's buffer, each kept contour
        // tested as soon as it is traced (no stored list).
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut approx_v: Vec<Point> = Vec::new();
        group.bench_with_input(
            BenchmarkId::new("finder_visit_quads", name),
            &img,
            |b, img| {
                b.iter(|| {
                    let buf = finder.padded_buffer(w as u32, h as u32).unwrap();
                    for (y, row) in img.as_raw().chunks_exact(w).enumerate() {
                        buf[(y + 1) * (w + 2) + 1..][..w].copy_from_slice(row);
                    }
                    let mut quads = 0usize;
                    finder
                        .visit_written(min_len, max_len, |contour| {
                            approx_poly_dp_into(
                                contour,
                                0.03 * contour.len() as f64,
                                true,
                                &mut approx_v,
                            )
                            .unwrap();
                            quads +=
                                usize::from(approx_v.len() == 4 && is_contour_convex(&approx_v));
                        })
                        .unwrap();
                    black_box(quads)
                })
            },
        );
        // Contours in the perimeter range → approxPolyDP(0.03·len) → convex quads: the part of
        // `_findMarkerContours` after findContours.
        finder.find(&img, min_len, max_len, &mut set).unwrap();
        let mut approx: Vec<Point> = Vec::new();
        group.bench_with_input(BenchmarkId::new("approx_quads", name), &set, |b, set| {
            b.iter(|| {
                let mut quads = 0usize;
                for contour in set.iter() {
                    approx_poly_dp_into(contour, 0.03 * contour.len() as f64, true, &mut approx)
                        .unwrap();
                    quads += usize::from(approx.len() == 4 && is_contour_convex(&approx));
                }
                black_box(quads)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
