//! The whole detector never panics (issue 16, "Hostile input"): any image up to 256×256 —
//! empty, one pixel wide, noise, blocks that make many quadrilateral contours, constant, a real
//! marker (normal or inverted) on any of those — with
//! any valid parameters (every field drawn over its valid range, `DetectorParameters::validate`
//! passing), any dictionary, every pre-processing method and both selections. `detect` returns
//! a result (markers or an error) for all of them.

use image::GrayImage;
use proptest::prelude::*;
use seamark::{
    CornerRefineMethod, Detector, DetectorParameters, Method, PredefinedDictionary, Select,
};

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A `w`×`h` image of the given kind from `seed`: 0 noise, 1 random blocks of `cell` pixels
/// (edges everywhere, many quads), 2 blocks with noise on top, 3 constant.
fn image(w: u32, h: u32, kind: u8, cell: u32, seed: u64) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let i = u64::from(y) * 256 + u64::from(x);
        let block = splitmix64(seed ^ (u64::from(y / cell) << 32 | u64::from(x / cell))) as u8;
        let noise = splitmix64(seed.wrapping_add(i)) as u8;
        image::Luma([match kind {
            0 => noise,
            1 => {
                if block & 1 == 0 {
                    20
                } else {
                    235
                }
            }
            2 => (if block & 1 == 0 { 40u8 } else { 210 }).wrapping_add(noise % 24),
            _ => seed as u8,
        }])
    })
}

/// Draws the marker `bits` (n×n, 1 = white) with its one-cell black border and a two-cell
/// white quiet zone, from half to all of the image's smaller side, at a position from `seed`;
/// `invert` swaps the colours (a 3D marker's white-on-black pattern).
fn draw_marker(img: &mut GrayImage, bits: &[u8], n: usize, seed: u64, invert: bool) {
    let (w, h) = img.dimensions();
    let fit = w.min(h) / (n as u32 + 6);
    let cell = (fit * (2 + (seed % 3) as u32) / 4).max(1);
    let side = (n as u32 + 6) * cell;
    let x0 = (splitmix64(seed ^ 1) as u32) % (w.saturating_sub(side) + 1);
    let y0 = (splitmix64(seed ^ 2) as u32) % (h.saturating_sub(side) + 1);
    for cy in 0..n as u32 + 6 {
        for cx in 0..n as u32 + 6 {
            let (bx, by) = (cx as i64 - 3, cy as i64 - 3);
            let white = if bx < -1 || by < -1 || bx > n as i64 || by > n as i64 {
                true // quiet zone
            } else if bx < 0 || by < 0 || bx == n as i64 || by == n as i64 {
                false // border
            } else {
                bits[by as usize * n + bx as usize] == 1
            };
            let v = if white != invert { 230 } else { 25 };
            for y in y0 + cy * cell..(y0 + (cy + 1) * cell).min(h) {
                for x in x0 + cx * cell..(x0 + (cx + 1) * cell).min(w) {
                    img.put_pixel(x, y, image::Luma([v]));
                }
            }
        }
    }
}

prop_compose! {
    fn valid_params()(
        win_min in 3i32..40,
        win_extra in 0i32..40,
        win_step in 1i32..25,
        constant in -40.0f64..40.0,
        min_perimeter in prop_oneof![0.001f64..0.1, 0.001f64..2.0],
        max_perimeter in prop_oneof![0.5f64..8.0, 0.001f64..8.0],
        approx in prop_oneof![0.01f64..0.1, 0.001f64..0.5],
        min_corner_distance in prop_oneof![0.0f64..0.1, 0.0f64..1.0],
        min_distance_to_border in prop_oneof![0i32..4, 0i32..40],
        min_marker_distance in 0.0f64..1.0,
        min_group_distance in 0.0f32..1.0,
        refine in 0u8..3,
        refine_win in 1i32..12,
        refine_iterations in 1i32..60,
        refine_accuracy in 0.001f64..1.0,
        relative_win in 0.0f32..1.0,
        border_bits in 1i32..4,
        pixel_per_cell in 1i32..12,
        margin in 0.0f64..=0.5,
        border_errors in 0.0f64..1.0,
        otsu in 0.0f64..20.0,
        correction in 0.0f64..1.0,
        inverted in any::<bool>(),
        aruco3 in prop::bool::weighted(0.25),
        canonical in 1i32..64,
        length_ratio in 0.0f32..0.3,
    ) -> DetectorParameters {
        let mut p = DetectorParameters {
            adaptive_thresh_win_size_min: win_min,
            adaptive_thresh_win_size_max: win_min + win_extra,
            adaptive_thresh_win_size_step: win_step,
            adaptive_thresh_constant: constant,
            min_marker_perimeter_rate: min_perimeter,
            max_marker_perimeter_rate: max_perimeter,
            polygonal_approx_accuracy_rate: approx,
            min_corner_distance_rate: min_corner_distance,
            min_distance_to_border,
            min_marker_distance_rate: min_marker_distance,
            min_group_distance,
            corner_refinement_method: [
                CornerRefineMethod::None,
                CornerRefineMethod::Subpix,
                CornerRefineMethod::Contour,
            ][refine as usize],
            corner_refinement_win_size: refine_win,
            corner_refinement_max_iterations: refine_iterations,
            corner_refinement_min_accuracy: refine_accuracy,
            relative_corner_refinment_win_size: relative_win,
            marker_border_bits: border_bits,
            perspective_remove_pixel_per_cell: pixel_per_cell,
            perspective_remove_ignored_margin_per_cell: margin,
            max_erroneous_bits_in_border_rate: border_errors,
            min_otsu_std_dev: otsu,
            error_correction_rate: correction,
            detect_inverted_marker: inverted,
            ..DetectorParameters::default()
        };
        p.use_aruco3_detection = aruco3;
        p.min_side_length_canonical_img = canonical;
        p.min_marker_length_ratio_original_img = length_ratio;
        p
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn the_detector_never_panics(
        w in prop_oneof![1 => 0u32..4, 3 => 0u32..=256],
        h in prop_oneof![1 => 0u32..4, 3 => 0u32..=256],
        kind in 0u8..6,
        cell in 1u32..40,
        seed in any::<u64>(),
        // The defaults (inverted markers on) a third of the time, so that real markers are
        // found and the decoding, refinement and selection paths run on them too.
        params in prop_oneof![
            1 => Just(DetectorParameters { detect_inverted_marker: true,
                                           ..DetectorParameters::default() }),
            2 => valid_params(),
        ],
        dictionary in 0usize..PredefinedDictionary::ALL.len(),
        method in 0usize..5,
        middle in any::<bool>(),
    ) {
        prop_assert!(params.validate().is_ok(), "{params:?}");
        let dictionary = PredefinedDictionary::ALL[dictionary].get();
        let method = [Method::None, Method::Clahe, Method::Normalize, Method::Iterative,
                      Method::Underwater][method];
        let select = if middle { Select::Middle } else { Select::First };
        let detector = Detector::new(dictionary, params).unwrap().with_method(method, select);
        let mut img = image(w, h, kind.min(3), cell, seed);
        if kind >= 4 {
            // A real marker, so that decoding, refinement and the methods' selection run too.
            let id = (seed % dictionary.len() as u64) as usize;
            draw_marker(&mut img, &dictionary.marker_bits(id, 0), dictionary.marker_size(),
                        seed, kind == 5);
        }
        // Ok or Err, never a panic (proptest reports a panic as a failure with its input).
        if let Ok(d) = detector.detect(&img) {
            for m in &d.markers {
                prop_assert!(m.corners.iter().all(|c| c[0].is_finite() && c[1].is_finite()));
            }
        }
    }
}
