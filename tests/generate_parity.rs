//! `seamark::generate::marker_image` against OpenCV 4.14's `cv2.aruco.generateImageMarker`
//! (tools/oracle/seamark_oracle/markers.py → tests/fixtures/golden/markers.json): every
//! predefined dictionary × six ids × border widths 1–4 × 21 sides, byte for byte (64 bits of
//! each image's sha256), and the same refusals.

use crate::common;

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

#[derive(Deserialize)]
struct BoardGolden {
    widths: Vec<u32>,
    heights: Vec<u32>,
    drawn: usize,
    refused: usize,
    cases: Vec<BoardCase>,
}

#[derive(Deserialize)]
struct BoardCase {
    dictionary: String,
    markers_x: u32,
    markers_y: u32,
    marker_length: f64,
    separation: f64,
    /// boards.json: ids `first_id, first_id + 1, …`.
    first_id: Option<u32>,
    /// board_ids.json: the ids, row by row.
    ids: Option<Vec<u32>>,
    margin: u32,
    border_bits: u32,
    /// Per height, per width: the image's hash, or `None` where OpenCV refused.
    sha256_64: Vec<Vec<Option<String>>>,
}

/// Draws every case of a board golden with seamark and compares: the same bytes where OpenCV
/// draws, an error where it refuses. Returns the drawn and refused counts (checked against the
/// file's) and the dictionaries seen.
fn check_board_golden(file: &str) -> (usize, usize, usize) {
    use seamark::generate::{GridBoard, board_image, board_image_with_ids};
    let path = common::root().join("tests/fixtures/golden").join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
    let g: BoardGolden = serde_json::from_str(&text).expect(file);
    let (mut drawn, mut refused) = (0, 0);
    let mut dictionaries = std::collections::BTreeSet::new();
    let mut bad = Vec::new();
    for c in &g.cases {
        let dict = PredefinedDictionary::from_name(&c.dictionary)
            .expect("dictionary")
            .get();
        dictionaries.insert(c.dictionary.clone());
        let board = GridBoard {
            markers_x: c.markers_x,
            markers_y: c.markers_y,
            marker_length: c.marker_length,
            separation: c.separation,
            first_id: c.first_id.unwrap_or(0),
        };
        let ids = match (&c.ids, c.first_id) {
            (Some(ids), None) => format!("ids {ids:?}"),
            (None, Some(first)) => format!("from {first}"),
            _ => panic!("{file}: a case has either first_id or ids"),
        };
        assert_eq!(c.sha256_64.len(), g.heights.len());
        for (&h, row) in g.heights.iter().zip(&c.sha256_64) {
            assert_eq!(row.len(), g.widths.len());
            for (&w, want) in g.widths.iter().zip(row) {
                let ours = match &c.ids {
                    Some(ids) => {
                        board_image_with_ids(dict, &board, ids, w, h, c.margin, c.border_bits)
                    }
                    None => board_image(dict, &board, w, h, c.margin, c.border_bits),
                };
                let what = format!(
                    "{} {}x{} L {} S {} {ids} at {w}x{h} margin {} border {}",
                    c.dictionary,
                    c.markers_x,
                    c.markers_y,
                    c.marker_length,
                    c.separation,
                    c.margin,
                    c.border_bits
                );
                match (want, ours) {
                    (Some(want), Ok(img)) => {
                        assert_eq!((img.width(), img.height()), (w, h));
                        if &hash64(img.as_raw()) != want {
                            bad.push(what);
                        }
                        drawn += 1;
                    }
                    (None, Err(_)) => refused += 1,
                    (Some(_), Err(e)) => bad.push(format!("{what}: OpenCV draws, seamark: {e}")),
                    (None, Ok(_)) => bad.push(format!("{what}: OpenCV refuses, seamark draws")),
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{file}: {} cases differ from OpenCV; first: {:#?}",
        bad.len(),
        &bad[..bad.len().min(10)]
    );
    assert_eq!((drawn, refused), (g.drawn, g.refused), "{file}");
    (drawn, refused, dictionaries.len())
}

/// `seamark::generate::board_image` against `cv2.aruco.GridBoard(...).generateImage` (oracle stage
/// `boards` → golden/boards.json): every dictionary × two boards × widths × heights × margins ×
/// border widths; the same bytes where OpenCV draws, an error where it refuses.
#[test]
fn board_images_are_opencvs_byte_for_byte() {
    let (drawn, refused, dictionaries) = check_board_golden("boards.json");
    assert!(
        drawn >= 4_000 && refused >= 1_000,
        "{drawn} drawn, {refused} refused"
    );
    assert_eq!(dictionaries, PredefinedDictionary::ALL.len());
}

/// `seamark::generate::board_image_with_ids` against `cv2.aruco.GridBoard(..., ids)` (oracle
/// stage `boards` → golden/board_ids.json): per dictionary a board of random ids, one with an id
/// repeated, and one with an id past the dictionary (refused), at every width × height.
#[test]
fn boards_of_listed_ids_are_opencvs_byte_for_byte() {
    let (drawn, refused, dictionaries) = check_board_golden("board_ids.json");
    assert!(
        drawn >= 500 && refused >= 660,
        "{drawn} drawn, {refused} refused"
    );
    assert_eq!(dictionaries, PredefinedDictionary::ALL.len());
}

/// A board generated at a proportional size is detected whole: every marker with its id, at the
/// place the rig puts it (pixels per metre times its object corners, plus the margin).
#[test]
fn generated_boards_are_detected_as_their_rig() {
    use seamark::generate::{GridBoard, board_image, board_size_at_scale};
    use seamark::{Detector, DetectorParameters};
    for (d, board) in [
        (
            PredefinedDictionary::Dict4x4_50,
            GridBoard {
                markers_x: 5,
                markers_y: 7,
                marker_length: 0.04,
                separation: 0.01,
                first_id: 3,
            },
        ),
        (
            PredefinedDictionary::Dict6x6_250,
            GridBoard {
                markers_x: 4,
                markers_y: 2,
                marker_length: 0.05,
                separation: 0.0125,
                first_id: 200,
            },
        ),
        (
            PredefinedDictionary::AprilTag36h11,
            GridBoard {
                markers_x: 3,
                markers_y: 3,
                marker_length: 0.03,
                separation: 0.01,
                first_id: 0,
            },
        ),
    ] {
        let dict = d.get();
        let px_per_m = 4000.0;
        let margin = 40;
        let (width, height) = board_size_at_scale(dict, &board, px_per_m, margin, 1).unwrap();
        let img = board_image(dict, &board, width, height, margin, 1).unwrap();
        let found = Detector::new(dict, DetectorParameters::default())
            .unwrap()
            .detect(&img)
            .unwrap()
            .markers;
        let rig = board.rig().unwrap();
        assert_eq!(found.len(), rig.markers().len(), "{d}: {found:?}");
        for m in rig.markers() {
            let f = found.iter().find(|f| f.id == m.id).unwrap_or_else(|| {
                panic!("{d}: marker {} not found", m.id);
            });
            for (c, o) in f.corners.iter().zip(&m.corners) {
                let want = [
                    o[0] * px_per_m + f64::from(margin) - 0.5,
                    o[1] * px_per_m + f64::from(margin) - 0.5,
                ];
                assert!(
                    (f64::from(c[0]) - want[0]).abs() <= 1.0
                        && (f64::from(c[1]) - want[1]).abs() <= 1.0,
                    "{d} marker {}: corners {:?}, rig {:?}",
                    m.id,
                    f.corners,
                    m.corners
                );
            }
        }
    }
}
