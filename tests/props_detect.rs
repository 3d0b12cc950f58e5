//! Properties of the whole detector on rendered markers: a marker drawn at a random pose, rotation
//! and scale into a random image is found with its id and corners; rotating the image by 90°
//! rotates the corners and keeps the id; bit errors up to the dictionary's correction capacity
//! are corrected, one more is not.

use image::GrayImage;
use proptest::prelude::*;
use seamark::{Detector, DetectorParameters, PredefinedDictionary};
use std::f64::consts::PI;

/// Draws `cells` ((n+2)², 1 = white, border included) into `img` on the quad `q` (TL, TR, BR, BL
/// of the marker's outer border, pixel-centre coordinates) with 4×4 supersampling, a white quiet
/// zone of two cells (black for `inverted`) around it. The quiet zone must stay clear of the
/// image border: OpenCV groups its outline with the marker's, keeps the larger (the quiet zone)
/// and drops the whole group when that outline is within `minDistanceToBorder` of the border —
/// seamark does the same, as parity requires, so the properties keep markers well inside.
fn render(img: &mut GrayImage, q: [[f64; 2]; 4], cells: &[u8], m: usize, inverted: bool) {
    // unit square -> quad (Heckbert), then its adjugate for the inverse map
    let [(x0, y0), (x1, y1), (x2, y2), (x3, y3)] = q.map(|p| (p[0], p[1]));
    let (dx1, dx2, dx3) = (x1 - x2, x3 - x2, x0 - x1 + x2 - x3);
    let (dy1, dy2, dy3) = (y1 - y2, y3 - y2, y0 - y1 + y2 - y3);
    let den = dx1 * dy2 - dx2 * dy1;
    let g = (dx3 * dy2 - dx2 * dy3) / den;
    let h = (dx1 * dy3 - dx3 * dy1) / den;
    let a = [
        [x1 - x0 + g * x1, x3 - x0 + h * x3, x0],
        [y1 - y0 + g * y1, y3 - y0 + h * y3, y0],
        [g, h, 1.0],
    ];
    let inv = [
        [
            a[1][1] * a[2][2] - a[1][2] * a[2][1],
            a[0][2] * a[2][1] - a[0][1] * a[2][2],
            a[0][1] * a[1][2] - a[0][2] * a[1][1],
        ],
        [
            a[1][2] * a[2][0] - a[1][0] * a[2][2],
            a[0][0] * a[2][2] - a[0][2] * a[2][0],
            a[0][2] * a[1][0] - a[0][0] * a[1][2],
        ],
        [
            a[1][0] * a[2][1] - a[1][1] * a[2][0],
            a[0][1] * a[2][0] - a[0][0] * a[2][1],
            a[0][0] * a[1][1] - a[0][1] * a[1][0],
        ],
    ];
    let quiet = 2.0 / m as f64;
    let (white, black) = if inverted {
        (30.0, 220.0)
    } else {
        (230.0, 25.0)
    };
    let (w, hgt) = img.dimensions();
    for y in 0..hgt {
        for x in 0..w {
            let mut acc = 0.0;
            let mut hits = 0;
            for sy in 0..4 {
                for sx in 0..4 {
                    let (px, py) = (
                        x as f64 + (sx as f64 + 0.5) / 4.0 - 0.5,
                        y as f64 + (sy as f64 + 0.5) / 4.0 - 0.5,
                    );
                    let d = inv[2][0] * px + inv[2][1] * py + inv[2][2];
                    let u = (inv[0][0] * px + inv[0][1] * py + inv[0][2]) / d;
                    let v = (inv[1][0] * px + inv[1][1] * py + inv[1][2]) / d;
                    if !(-quiet..1.0 + quiet).contains(&u) || !(-quiet..1.0 + quiet).contains(&v) {
                        continue;
                    }
                    hits += 1;
                    let inside = (0.0..1.0).contains(&u) && (0.0..1.0).contains(&v);
                    let bit = if inside {
                        cells[(v * m as f64) as usize * m + (u * m as f64) as usize]
                    } else {
                        1
                    };
                    acc += if bit == 1 { white } else { black };
                }
            }
            if hits > 0 {
                let p = img.get_pixel_mut(x, y);
                let bg = p[0] as f64;
                p[0] = ((acc + bg * (16 - hits) as f64) / 16.0).round() as u8;
            }
        }
    }
}

/// The marker's cells with border: `(n+2)²`, 1 = white, with `flips` inner cells inverted.
fn cells(dict: &seamark::Dictionary, id: usize, flips: &[usize]) -> (Vec<u8>, usize) {
    let n = dict.marker_size();
    let m = n + 2;
    let mut bits = dict.marker_bits(id, 0);
    for &f in flips {
        bits[f % (n * n)] ^= 1;
    }
    let mut c = vec![0u8; m * m];
    for r in 0..n {
        for k in 0..n {
            c[(r + 1) * m + k + 1] = bits[r * n + k];
        }
    }
    (c, m)
}

/// A noisy mid-grey background.
fn background(w: u32, h: u32, seed: u64, level: u8) -> GrayImage {
    let mut s = seed | 1;
    GrayImage::from_fn(w, h, |_, _| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        image::Luma([level.saturating_add((s % 9) as u8)])
    })
}

fn quad(cx: f64, cy: f64, side: f64, angle: f64, tilt: [f64; 8]) -> [[f64; 2]; 4] {
    let (c, s) = (angle.cos(), angle.sin());
    let base = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)];
    std::array::from_fn(|i| {
        let (x, y) = (
            base[i].0 * side + tilt[2 * i] * side,
            base[i].1 * side + tilt[2 * i + 1] * side,
        );
        [cx + c * x - s * y, cy + s * x + c * y]
    })
}

const DICTS: [PredefinedDictionary; 4] = [
    PredefinedDictionary::Dict4x4_50,
    PredefinedDictionary::Dict5x5_100,
    PredefinedDictionary::Dict6x6_250,
    PredefinedDictionary::AprilTag36h11,
];

fn max_corner_error(got: &[[f32; 2]; 4], want: &[[f64; 2]; 4]) -> f64 {
    (0..4)
        .map(|i| {
            ((got[i][0] as f64 - want[i][0]).powi(2) + (got[i][1] as f64 - want[i][1]).powi(2))
                .sqrt()
        })
        .fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn a_rendered_marker_is_found_with_its_id_and_corners(
        d in 0usize..4, id_seed in 0usize..1000, side in 60.0f64..140.0, angle in -PI..PI,
        tilt in prop::array::uniform8(-0.05f64..0.05), seed in any::<u64>(), inverted in any::<bool>(),
    ) {
        let dict = DICTS[d].get();
        let id = id_seed % dict.len();
        // The marker and its quiet zone reach at most 1.2·side·√2 / 2 ≈ 170 px from the centre.
        let (w, h) = (400u32, 400u32);
        let mut img = background(w, h, seed, if inverted { 150 } else { 110 });
        let q = quad(200.0, 200.0, side, angle, tilt);
        let (c, m) = cells(dict, id, &[]);
        render(&mut img, q, &c, m, inverted);
        let params = DetectorParameters { detect_inverted_marker: inverted, ..Default::default() };
        let det = Detector::new(dict, params).unwrap().detect(&img).unwrap();
        prop_assert_eq!(det.markers.len(), 1, "{:?}", det.markers);
        let marker = &det.markers[0];
        prop_assert_eq!(marker.id as usize, id);
        // The outline is found on the contour of the thresholded image: within two pixels.
        prop_assert!(max_corner_error(&marker.corners, &q) < 2.5, "{:?} vs {:?}", marker.corners, q);
    }

    #[test]
    fn rotating_the_image_by_90_degrees_rotates_the_corners_and_keeps_the_id(
        id in 0usize..50, side in 60.0f64..120.0, angle in -PI..PI,
        tilt in prop::array::uniform8(-0.04f64..0.04), seed in any::<u64>(),
    ) {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let (w, h) = (400u32, 360u32);
        let mut img = background(w, h, seed, 110);
        let (c, m) = cells(dict, id, &[]);
        render(&mut img, quad(200.0, 180.0, side, angle, tilt), &c, m, false);
        // Sub-pixel corners: the unrefined ones are contour pixels that approxPolyDP picks from
        // a start point that moves with the rotation (a blunt corner can shift by 2 px), while
        // cornerSubPix converges to the image corner itself.
        let params = DetectorParameters { corner_refinement_method: seamark::CornerRefineMethod::Subpix, ..Default::default() };
        let detector = Detector::new(dict, params).unwrap();
        let a = detector.detect(&img).unwrap();
        let rotated = image::imageops::rotate90(&img);
        let b = detector.detect(&rotated).unwrap();
        prop_assert_eq!(a.markers.len(), 1);
        prop_assert_eq!(b.markers.len(), 1);
        prop_assert_eq!(a.markers[0].id, b.markers[0].id);
        // rotate90 (clockwise) maps (x, y) to (h - 1 - y, x); the corners keep their order.
        let mapped = a.markers[0].corners.map(|[x, y]| [(h - 1) as f64 - y as f64, x as f64]);
        prop_assert!(max_corner_error(&b.markers[0].corners, &mapped) <= 0.5, "{:?} vs {:?}", b.markers[0].corners, mapped);
    }

    #[test]
    fn bit_errors_up_to_the_capacity_are_corrected_and_beyond_it_are_not(
        d in 0usize..4, id_seed in 0usize..1000, flip_seed in any::<u64>(), seed in any::<u64>(),
    ) {
        let dict = DICTS[d].get();
        let id = id_seed % dict.len();
        let n = dict.marker_size();
        // int(maxCorrectionBits · errorCorrectionRate), OpenCV's rule with the default rate 0.6.
        let capacity = (dict.max_correction_bits() as f64 * 0.6) as usize;
        let mut order: Vec<usize> = (0..n * n).collect();
        let mut s = flip_seed | 1;
        for i in (1..order.len()).rev() {
            s ^= s << 13; s ^= s >> 7; s ^= s << 17;
            order.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let detector = Detector::new(dict, DetectorParameters::default()).unwrap();
        for k in [capacity, capacity + 1] {
            let mut img = background(360, 360, seed, 110);
            let (c, m) = cells(dict, id, &order[..k]);
            render(&mut img, quad(180.0, 180.0, 140.0, 0.3, [0.0; 8]), &c, m, false);
            let det = detector.detect(&img).unwrap();
            let found_original = det.markers.iter().any(|mk| mk.id as usize == id);
            if k <= capacity {
                prop_assert!(found_original, "{} errors (capacity {}) not corrected: {:?}", k, capacity, det.markers);
            } else {
                prop_assert!(!found_original, "{} errors exceed the capacity {} but id {} was found", k, capacity, id);
            }
        }
    }
}
