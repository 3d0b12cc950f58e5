//! Bit extraction and identification against OpenCV 4.14 (golden/bits.json, oracle stage `bits`):
//! for every (image, quad, marker size) the perspective matrix bit for bit, the canonical image,
//! `meanStdDev`, the Otsu level, the cell ratios, the border errors and the identification with and
//! without `detectInvertedMarker`; and for every marker OpenCV's detector found, the id, rotation,
//! inversion, corrected corners and confidence from the detector's own candidate.

use crate::common;

use common::random_images;
use image::GrayImage;
use seamark::PredefinedDictionary;
use seamark::bits::{self, BitParams};
use seamark::warp;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The oracle's counts; a golden with fewer cases fails here instead of passing vacuously.
const MIN_CASES: usize = 3_500;
const MIN_DETECTED: usize = 500;

#[derive(Deserialize)]
struct Golden {
    params: Params,
    cell_area: u32,
    images: BTreeMap<String, ImageMeta>,
    quads: Vec<Quad>,
    case_count: usize,
    cases: Vec<Case>,
    detected_count: usize,
    detected: Vec<Detected>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Params {
    markerBorderBits: u32,
    perspectiveRemovePixelPerCell: u32,
    perspectiveRemoveIgnoredMarginPerCell: f64,
    minOtsuStdDev: f64,
    maxErroneousBitsInBorderRate: f64,
    validBitIdThreshold: f64,
    errorCorrectionRate: f64,
}

#[derive(Deserialize)]
struct ImageMeta {
    source: String,
    #[serde(default)]
    fixture: Option<String>,
    #[serde(default)]
    random_index: Option<usize>,
    sha256: String,
    width: u32,
    height: u32,
    dictionaries: BTreeMap<String, String>,
    #[serde(default)]
    gray_patch: Option<String>,
}

#[derive(Deserialize)]
struct Quad {
    image: String,
    origin: String,
    corners: String,
}

#[derive(Deserialize)]
struct Case {
    quad: usize,
    n: usize,
    matrix: String,
    canonical_sha256: String,
    #[serde(default)]
    canonical: Option<String>,
    #[serde(default)]
    svd_fallback: bool,
    mean: f64,
    std_dev: f64,
    otsu: Option<u8>,
    white: String,
    border: String,
    normal: String,
    inverted: String,
}

#[derive(Deserialize)]
struct Detected {
    image: String,
    dictionary: String,
    detect_inverted_marker: bool,
    id: usize,
    rotation: u8,
    inverted: bool,
    candidate: String,
    corners: String,
    confidence: f64,
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace()
        .map(|t| t.parse().unwrap_or_else(|_| panic!("bad number {t:?}")))
        .collect()
}

fn corners(s: &str) -> [[f32; 2]; 4] {
    let v = numbers(s);
    assert_eq!(v.len(), 8, "{s}");
    // The golden stores each float32 as the exact double it represents.
    std::array::from_fn(|i| [v[2 * i] as f32, v[2 * i + 1] as f32])
}

fn golden_params(p: &Params) -> BitParams {
    let params = BitParams {
        marker_border_bits: p.markerBorderBits,
        perspective_remove_pixel_per_cell: p.perspectiveRemovePixelPerCell,
        perspective_remove_ignored_margin_per_cell: p.perspectiveRemoveIgnoredMarginPerCell,
        min_otsu_std_dev: p.minOtsuStdDev,
        max_erroneous_bits_in_border_rate: p.maxErroneousBitsInBorderRate,
        valid_bit_id_threshold: p.validBitIdThreshold as f32,
        error_correction_rate: p.errorCorrectionRate,
        detect_inverted_marker: false,
    };
    assert_eq!(
        params,
        BitParams::default(),
        "the golden uses OpenCV's defaults"
    );
    params
}

/// OpenCV's gray image of a golden image: the corpus' gray PNG for JPEG fixtures, the file itself
/// for 8-bit gray files, BT.601 fixed point plus the oracle's patch of the pixels where IPP's
/// `cvtColor` rounds differently for 8-bit colour files, or the shared random image. Every image
/// is checked against OpenCV's SHA-256.
fn load(meta: &ImageMeta) -> GrayImage {
    let img = match meta.source.as_str() {
        "random" => random_images::generate(meta.random_index.expect("random_index")).0,
        "fixture" => {
            let name = meta.fixture.as_deref().expect("fixture name");
            let grays = common::gray_goldens();
            let fixture = common::fixtures()
                .into_iter()
                .find(|f| f.name == name)
                .unwrap_or_else(|| panic!("fixture {name} not in the manifest"));
            if let Some(png) = &grays[name].png {
                common::read_gray_png(&common::root().join(png))
            } else {
                match image::open(fixture.path()).unwrap_or_else(|e| panic!("{name}: {e}")) {
                    image::DynamicImage::ImageLuma8(g) => g,
                    image::DynamicImage::ImageRgb8(rgb) => {
                        let mut g = GrayImage::from_fn(rgb.width(), rgb.height(), |x, y| {
                            let [r, gr, b] = rgb.get_pixel(x, y).0.map(u32::from);
                            image::Luma([
                                ((b * 1868 + gr * 9617 + r * 4899 + (1 << 13)) >> 14) as u8
                            ])
                        });
                        let patch = meta.gray_patch.as_deref().unwrap_or("");
                        for item in patch.split_whitespace() {
                            let (i, v) = item.split_once(':').expect("index:value");
                            let (i, v): (usize, u8) = (i.parse().unwrap(), v.parse().unwrap());
                            let w = g.width() as usize;
                            g.put_pixel((i % w) as u32, (i / w) as u32, image::Luma([v]));
                        }
                        g
                    }
                    other => panic!("{name}: unexpected colour type {:?}", other.color()),
                }
            }
        }
        other => panic!("unknown image source {other}"),
    };
    assert_eq!(
        (img.width(), img.height()),
        (meta.width, meta.height),
        "{:?}",
        meta.fixture
    );
    assert_eq!(
        common::sha256_hex(img.as_raw()),
        meta.sha256,
        "image {:?} / {:?} is not OpenCV's gray image",
        meta.fixture,
        meta.random_index
    );
    img
}

fn dictionary(name: &str) -> &'static seamark::Dictionary {
    PredefinedDictionary::from_name(name)
        .unwrap_or_else(|e| panic!("{e}"))
        .get()
}

/// `typ id rotation` as `_identifyOneCandidate` reports it (typ 0: rejected, id and rotation −1).
fn outcome(found: &Option<bits::Identified>) -> String {
    match found {
        None => "0 -1 -1".into(),
        Some(f) => format!("{} {} {}", if f.inverted { 2 } else { 1 }, f.id, f.rotation),
    }
}

fn diff_pixels(ours: &[u8], theirs: &[u8], side: usize) -> String {
    let diffs: Vec<String> = ours
        .iter()
        .zip(theirs)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .take(8)
        .map(|(i, (a, b))| format!("({}, {}): {a} vs {b}", i % side, i / side))
        .collect();
    diffs.join(", ")
}

#[test]
fn bits_match_opencv_on_every_case() {
    let g: Golden = common::read_golden("bits.json");
    assert_eq!(g.cases.len(), g.case_count);
    assert!(g.case_count >= MIN_CASES, "only {} cases", g.case_count);
    let params = golden_params(&g.params);
    let images: BTreeMap<&str, GrayImage> = g
        .images
        .iter()
        .map(|(k, meta)| (k.as_str(), load(meta)))
        .collect();

    let mut failures: Vec<String> = Vec::new();
    let mut failing_by_origin: BTreeMap<String, usize> = BTreeMap::new();
    let mut checked = 0;
    let mut svd_cases = 0;
    let mut with_canonical = 0;
    let mut shortcut = 0;
    let mut identified = 0;
    for (ci, c) in g.cases.iter().enumerate() {
        let quad = &g.quads[c.quad];
        let img = &images[quad.image.as_str()];
        let q = corners(&quad.corners);
        let dict = dictionary(&g.images[&quad.image].dictionaries[&c.n.to_string()]);
        assert_eq!(dict.marker_size(), c.n);
        let what = format!(
            "case {ci} ({} quad {} {}, n = {}, corners {q:?})",
            quad.image, c.quad, quad.origin, c.n
        );
        let failures_before = failures.len();
        let mut fail = |m: String| failures.push(format!("{what}: {m}"));

        // getPerspectiveTransform, bit for bit.
        let side = (c.n + 2) * params.perspective_remove_pixel_per_cell as usize;
        let expected: Vec<u64> = numbers(&c.matrix).iter().map(|v| v.to_bits()).collect();
        let m = warp::perspective_transform(q, bits::canonical_corners(side)).unwrap();
        // OpenCV's singular-system fallback (SVD null vector) is reproduced bit for bit too;
        // count the cases that exercise it.
        svd_cases += c.svd_fallback as usize;
        if c.svd_fallback == (m[8] == 1.0) {
            fail(format!(
                "LU path {}, OpenCV's {}",
                m[8] == 1.0,
                !c.svd_fallback
            ));
        }
        if m.iter().map(|v| v.to_bits()).collect::<Vec<_>>() != expected {
            fail(format!("matrix {m:?}, OpenCV {}", c.matrix));
        }

        // warpPerspective INTER_NEAREST.
        let (canonical, m2) = bits::canonical_image(img, &q, c.n, &params).unwrap();
        assert_eq!(m, m2);
        if common::sha256_hex(canonical.as_raw()) != c.canonical_sha256 {
            let detail = match &c.canonical {
                Some(hex) => {
                    let theirs: Vec<u8> = (0..hex.len() / 2)
                        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
                        .collect();
                    diff_pixels(canonical.as_raw(), &theirs, side)
                }
                None => "(full image not stored)".into(),
            };
            fail(format!("canonical image differs: {detail}"));
        }
        if let Some(hex) = &c.canonical {
            with_canonical += 1;
            let ours: String = canonical
                .as_raw()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect();
            if &ours != hex {
                fail("stored canonical image differs".into());
            }
        }

        // meanStdDev, Otsu, countNonZero per cell.
        let cells = bits::cell_pixel_ratio(img, &q, c.n, &params).unwrap();
        if cells.mean.to_bits() != c.mean.to_bits()
            || cells.std_dev.to_bits() != c.std_dev.to_bits()
        {
            fail(format!(
                "meanStdDev {} {}, OpenCV {} {}",
                cells.mean, cells.std_dev, c.mean, c.std_dev
            ));
        }
        if cells.otsu_level != c.otsu {
            fail(format!("Otsu {:?}, OpenCV {:?}", cells.otsu_level, c.otsu));
        }
        shortcut += c.otsu.is_none() as usize;
        let expected_ratios: Vec<f32> = c
            .white
            .chars()
            .map(|ch| ch.to_digit(36).expect("base-36 count") as f32 / g.cell_area as f32)
            .collect();
        if cells.ratios.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
            != expected_ratios
                .iter()
                .map(|r| r.to_bits())
                .collect::<Vec<_>>()
        {
            fail(format!(
                "ratios {:?}, OpenCV {expected_ratios:?}",
                cells.ratios
            ));
        }

        // _getBorderErrors.
        let e = bits::border_errors(&cells, 1, params.valid_bit_id_threshold).unwrap();
        if format!("{} {}", e.black, e.white) != c.border {
            fail(format!(
                "border errors {} {}, OpenCV {}",
                e.black, e.white, c.border
            ));
        }

        // _identifyOneCandidate with and without detectInvertedMarker.
        for (inverted, want) in [(false, &c.normal), (true, &c.inverted)] {
            let p = BitParams {
                detect_inverted_marker: inverted,
                ..params
            };
            let found = bits::identify_candidate(img, &q, dict, &p, 1.0).unwrap();
            identified += found.is_some() as usize;
            if &outcome(&found) != want {
                fail(format!(
                    "detectInvertedMarker={inverted}: {}, OpenCV {want}",
                    outcome(&found)
                ));
            }
        }
        if failures.len() > failures_before {
            *failing_by_origin.entry(quad.origin.clone()).or_default() += 1;
        }
        checked += 1;
    }
    eprintln!(
        "bits parity: {checked} cases ({svd_cases} on OpenCV's SVD fallback, {with_canonical} with \
         the whole canonical image, {shortcut} below minOtsuStdDev, {identified} identifications), \
         {} failures",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} differences in {} of {checked} cases (by quad origin: {failing_by_origin:?}); first ones:\n{}",
        failures.len(),
        failing_by_origin.values().sum::<usize>(),
        failures[..failures.len().min(20)].join("\n")
    );
    assert_eq!(checked, g.case_count);
    assert!(identified > 0 && shortcut > 0 && with_canonical > 0 && svd_cases > 0);
}

#[test]
fn detector_candidates_identify_as_opencv_found_them() {
    let g: Golden = common::read_golden("bits.json");
    assert_eq!(g.detected.len(), g.detected_count);
    assert!(
        g.detected_count >= MIN_DETECTED,
        "only {}",
        g.detected_count
    );
    let params = golden_params(&g.params);
    let mut images: BTreeMap<&str, GrayImage> = BTreeMap::new();
    let mut failures = Vec::new();
    let (mut rotated, mut inverted) = (0, 0);
    for d in &g.detected {
        let img = images
            .entry(d.image.as_str())
            .or_insert_with(|| load(&g.images[&d.image]));
        let p = BitParams {
            detect_inverted_marker: d.detect_inverted_marker,
            ..params
        };
        let candidate = corners(&d.candidate);
        let found =
            bits::identify_candidate(img, &candidate, dictionary(&d.dictionary), &p, 1.0).unwrap();
        let what = format!(
            "{} {} id {} (detectInvertedMarker={})",
            d.image, d.dictionary, d.id, d.detect_inverted_marker
        );
        let Some(f) = found else {
            failures.push(format!("{what}: not identified"));
            continue;
        };
        if (f.id, f.rotation, f.inverted) != (d.id, d.rotation, d.inverted) {
            failures.push(format!(
                "{what}: id {} rotation {} inverted {}, OpenCV rotation {} inverted {}",
                f.id, f.rotation, f.inverted, d.rotation, d.inverted
            ));
        }
        if f.corners != corners(&d.corners) {
            failures.push(format!(
                "{what}: corners {:?}, OpenCV {}",
                f.corners, d.corners
            ));
        }
        if f.confidence.to_bits() != (d.confidence as f32).to_bits() {
            failures.push(format!(
                "{what}: confidence {}, OpenCV {}",
                f.confidence, d.confidence
            ));
        }
        rotated += (d.rotation != 0) as usize;
        inverted += d.inverted as usize;
    }
    eprintln!(
        "detector markers: {} ({rotated} rotated, {inverted} inverted), {} failures",
        g.detected.len(),
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(rotated > 0 && inverted > 0);
}
