//! `seamark::generate::marker_image` against OpenCV 4.14's `cv2.aruco.generateImageMarker`
//! (tools/oracle/seamark_oracle/markers.py → tests/fixtures/golden/markers.json): every
//! predefined dictionary × six ids × border widths 1–4 × 21 sides, byte for byte (64 bits of
//! each image's sha256), and the same refusals.

mod common;

use seamark::PredefinedDictionary;
use seamark::generate::marker_image;
use serde::Deserialize;

#[derive(Deserialize)]
struct Golden {
    image_count: usize,
    cases: Vec<Case>,
    refusals: Vec<Refusal>,
}

#[derive(Deserialize)]
struct Case {
    dictionary: String,
    id: usize,
    border_bits: u32,
    sides: Vec<u32>,
    sha256_64: Vec<String>,
}

#[derive(Deserialize)]
struct Refusal {
    dictionary: String,
    id: usize,
    border_bits: u32,
    side: u32,
    opencv: String,
}

fn golden() -> Golden {
    let path = common::root().join("tests/fixtures/golden/markers.json");
    let text = std::fs::read_to_string(&path).expect("tests/fixtures/golden/markers.json");
    serde_json::from_str(&text).expect("markers.json")
}

/// The first 64 bits of the pixels' sha256, as the oracle stores them.
fn hash64(pixels: &[u8]) -> String {
    common::sha256_hex(pixels)[..16].to_string()
}

#[test]
fn marker_images_are_opencvs_byte_for_byte() {
    let g = golden();
    let mut compared = 0;
    let mut dictionaries = std::collections::BTreeSet::new();
    let mut bad = Vec::new();
    for case in &g.cases {
        let dict = PredefinedDictionary::from_name(&case.dictionary)
            .expect("dictionary")
            .get();
        dictionaries.insert(case.dictionary.clone());
        assert_eq!(case.sides.len(), case.sha256_64.len());
        for (&side, want) in case.sides.iter().zip(&case.sha256_64) {
            let img = marker_image(dict, case.id, side, case.border_bits).unwrap_or_else(|e| {
                panic!(
                    "{} id {} border {} side {side}: {e}",
                    case.dictionary, case.id, case.border_bits
                )
            });
            assert_eq!((img.width(), img.height()), (side, side));
            if &hash64(img.as_raw()) != want {
                bad.push(format!(
                    "{} id {} border {} side {side}",
                    case.dictionary, case.id, case.border_bits
                ));
            }
            compared += 1;
        }
    }
    // The golden must hold what the oracle says it does, over every dictionary.
    assert_eq!(compared, g.image_count);
    assert!(compared >= 10_000, "only {compared} images");
    assert_eq!(dictionaries.len(), PredefinedDictionary::ALL.len());
    assert!(
        bad.is_empty(),
        "{} of {compared} images differ from OpenCV's; first: {:?}",
        bad.len(),
        &bad[..bad.len().min(10)]
    );
}

#[test]
fn marker_refusals_are_opencvs() {
    let g = golden();
    assert!(g.refusals.len() >= 4 * PredefinedDictionary::ALL.len());
    for r in &g.refusals {
        let dict = PredefinedDictionary::from_name(&r.dictionary)
            .expect("dictionary")
            .get();
        let ours = marker_image(dict, r.id, r.side, r.border_bits);
        assert_eq!(
            ours.is_err(),
            r.opencv == "refused",
            "{} id {} border {} side {}: OpenCV {}, seamark {:?}",
            r.dictionary,
            r.id,
            r.border_bits,
            r.side,
            r.opencv,
            ours.as_ref().map(|_| "accepted")
        );
    }
}

/// Every dictionary's generated markers, on a white margin (black on white, and inverted on a
/// black margin), are detected by seamark with their own id and corners at the marker's corners.
#[test]
fn generated_markers_are_detected_as_themselves() {
    use seamark::{Detector, DetectorParameters};
    for d in PredefinedDictionary::ALL {
        let dict = d.get();
        for id in [0, dict.len() / 2, dict.len() - 1] {
            for inverted in [false, true] {
                let side = 200u32;
                let pad = 40u32;
                let marker = marker_image(dict, id, side, 1).unwrap();
                let ground = if inverted { 0u8 } else { 255 };
                let mut img = image::GrayImage::from_pixel(
                    side + 2 * pad,
                    side + 2 * pad,
                    image::Luma([ground]),
                );
                for (x, y, p) in marker.enumerate_pixels() {
                    let v = if inverted { 255 - p[0] } else { p[0] };
                    img.put_pixel(x + pad, y + pad, image::Luma([v]));
                }
                let params = DetectorParameters {
                    detect_inverted_marker: inverted,
                    ..Default::default()
                };
                let found = Detector::new(dict, params)
                    .unwrap()
                    .detect(&img)
                    .unwrap()
                    .markers;
                assert_eq!(found.len(), 1, "{d} id {id} inverted {inverted}: {found:?}");
                assert_eq!(found[0].id as usize, id, "{d} inverted {inverted}");
                // OpenCV's corners: top-left first, clockwise, at the outer pixel edges (−0.5).
                let (a, b) = (pad as f32 - 0.5, (pad + side) as f32 - 0.5);
                let want = [[a, a], [b, a], [b, b], [a, b]];
                for (c, w) in found[0].corners.iter().zip(want) {
                    assert!(
                        (c[0] - w[0]).abs() <= 1.0 && (c[1] - w[1]).abs() <= 1.0,
                        "{d} id {id} inverted {inverted}: corners {:?}",
                        found[0].corners
                    );
                }
            }
        }
    }
}
