//! The `underwater` method's guarantees: no false marker on the fixture corpus (every marker it
//! reports is one the ground truth or OpenCV found there), none on random and blurred-noise
//! images, and on simulated underwater scenes no false marker and at least the markers of the
//! paper's best method.

use crate::common;

use image::GrayImage;
use seamark::simulate::{Simulation, SimulationOptions};
use seamark::{Detector, DetectorParameters, Method, PredefinedDictionary, Select};
use serde_json::Value;

/// The matching rule of issue 12: mean corner distance under the best cyclic correspondence.
fn corner_error(found: &[[f32; 2]; 4], truth: &[[f64; 2]; 4]) -> f64 {
    (0..4)
        .map(|s| {
            (0..4)
                .map(|i| {
                    let (a, b) = (found[i], truth[(i + s) % 4]);
                    ((f64::from(a[0]) - b[0]).powi(2) + (f64::from(a[1]) - b[1]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / 4.0
        })
        .fold(f64::INFINITY, f64::min)
}

fn underwater(dict: PredefinedDictionary) -> Detector {
    Detector::new(dict.get(), DetectorParameters::default())
        .unwrap()
        .with_method(Method::Underwater, Select::First)
}

/// Every `(id, corners)` that a golden detection file holds, at any depth (parameter sets and
/// methods alike).
fn golden_markers(v: &Value, out: &mut Vec<(u32, [[f64; 2]; 4])>) {
    match v {
        Value::Object(map) => {
            if let (Some(Value::Array(ids)), Some(Value::Array(corners))) =
                (map.get("ids"), map.get("corners"))
            {
                for (id, c) in ids.iter().zip(corners) {
                    let c: [[f64; 2]; 4] = serde_json::from_value(c.clone()).unwrap();
                    out.push((id.as_u64().unwrap() as u32, c));
                }
            }
            for value in map.values() {
                golden_markers(value, out);
            }
        }
        Value::Array(items) => items.iter().for_each(|i| golden_markers(i, out)),
        _ => {}
    }
}

/// Markers in the photographs that OpenCV misses and the underwater method finds, checked by eye
/// (fixture, id, centre): the tag on the right face of the middle cube in NASA's AprilTag cube
/// photo, fully visible, the same pattern as its left face, which OpenCV finds as id 0 (every
/// tag in that photo is id 0).
const SEEN_IN_PHOTOS: &[(&str, u32, [f64; 2])] =
    &[("real_apriltag_33369213973_9d9bb4cc96_c", 0, [388.7, 345.4])];

fn centre(c: &[[f32; 2]; 4]) -> [f64; 2] {
    let x = c.iter().map(|p| f64::from(p[0])).sum::<f64>() / 4.0;
    let y = c.iter().map(|p| f64::from(p[1])).sum::<f64>() / 4.0;
    [x, y]
}

#[test]
fn no_false_marker_on_the_fixture_corpus() {
    let mut checked = 0;
    let mut found = 0;
    let stride = common::stride();
    for f in common::fixtures().into_iter().step_by(stride) {
        let path = common::root().join(format!("tests/fixtures/golden/detect/{}.json", f.name));
        let golden: Option<Value> = std::fs::read_to_string(&path)
            .ok()
            .map(|t| serde_json::from_str(&t).unwrap());
        let dict_name = golden
            .as_ref()
            .and_then(|g| g["dictionary"].as_str().map(str::to_owned))
            .or(f.dictionary.clone())
            .unwrap_or_else(|| "DICT_4X4_50".into());
        let dict = PredefinedDictionary::from_name(&dict_name).unwrap();
        let gray = common::opencv_gray(&f);
        let result = underwater(dict).detect(&gray);
        if gray.width() == 0 || gray.height() == 0 {
            assert!(result.is_err(), "{}", f.name);
            continue;
        }
        let markers = result.unwrap_or_else(|e| panic!("{}: {e}", f.name)).markers;
        let mut known: Vec<(u32, [[f64; 2]; 4])> =
            f.markers.iter().map(|m| (m.id, m.corners)).collect();
        if let Some(g) = &golden {
            golden_markers(g, &mut known);
        }
        for m in &markers {
            let seen = SEEN_IN_PHOTOS.iter().any(|(name, id, c)| {
                let p = centre(&m.corners);
                *name == f.name && *id == m.id && (p[0] - c[0]).hypot(p[1] - c[1]) < 3.0
            });
            assert!(
                seen || known
                    .iter()
                    .any(|(id, c)| *id == m.id && corner_error(&m.corners, c) <= 4.0),
                "{}: marker {} at {:?} is neither in the truth nor found by OpenCV",
                f.name,
                m.id,
                m.corners
            );
        }
        checked += 1;
        found += markers.len();
    }
    // At least this many fixtures and markers (a share of them under a stride): the corpus
    // holds hundreds of markers, and a method that finds none proves nothing.
    assert!(checked >= 60 / stride, "{checked} fixtures");
    assert!(
        found >= 100 / stride,
        "only {found} markers found on the corpus"
    );
}

#[test]
fn no_marker_in_random_images() {
    let detector = underwater(PredefinedDictionary::Dict4x4_50);
    for i in (0..common::random_images::COUNT).step_by(common::stride()) {
        let (img, kind) = common::random_images::generate(i);
        let d = detector.detect(&img).unwrap();
        assert!(
            d.markers.is_empty(),
            "random image {i} ({kind}): {:?}",
            d.markers
        );
    }
}

/// Uniform noise box-blurred `passes` times with radius `r`: blobs of every size up to a few
/// cells, the texture where one threshold most easily cuts a valid code.
fn blurred_noise(seed: u64, w: u32, h: u32, r: u32, passes: u32) -> GrayImage {
    let mut rng = seamark::simulate::rng::Rng::new(seed);
    let mut img = GrayImage::from_fn(w, h, |_, _| image::Luma([(rng.next_u64() & 255) as u8]));
    for _ in 0..passes {
        let params = seamark::preprocess::BlurParams::square(2 * r + 1);
        img = seamark::preprocess::box_blur(&img, &params).unwrap();
    }
    // Stretch back to the full range.
    seamark::preprocess::min_max_normalize(&img, &Default::default()).unwrap()
}

#[test]
fn no_marker_in_blurred_noise() {
    for dict in [
        PredefinedDictionary::Dict4x4_50,
        PredefinedDictionary::Dict4x4_1000,
        PredefinedDictionary::Dict6x6_250,
        PredefinedDictionary::from_name("DICT_ARUCO_ORIGINAL").unwrap(),
    ] {
        let detector = underwater(dict);
        for (k, (r, passes)) in [(1, 1), (2, 2), (3, 2), (5, 3), (8, 3)]
            .into_iter()
            .enumerate()
        {
            let img = blurred_noise(100 + k as u64, 640, 480, r, passes);
            let d = detector.detect(&img).unwrap();
            assert!(
                d.markers.is_empty(),
                "{} on noise blurred r={r}×{passes}: {:?}",
                dict.name(),
                d.markers
            );
        }
    }
}

#[test]
fn simulated_scenes_no_false_marker_and_at_least_the_iterative_methods_markers() {
    let sim = Simulation::new(
        4242,
        SimulationOptions {
            width: 640,
            height: 360,
            ..Default::default()
        },
    )
    .unwrap();
    let dict = PredefinedDictionary::Dict4x4_50;
    let params = DetectorParameters {
        detect_inverted_marker: true,
        ..Default::default()
    };
    let iterative = Detector::new(dict.get(), params)
        .unwrap()
        .with_method(Method::Iterative, Select::First);
    let uw = underwater(dict);
    let (mut truth_n, mut uw_found, mut it_found) = (0, 0, 0);
    for i in 0..8 {
        let image = sim.image(i);
        let gray = seamark::preprocess::rgb_to_gray(&image.image);
        let truth: Vec<(u32, [[f64; 2]; 4])> = image.truth["markers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| {
                let c: [[f64; 2]; 4] = serde_json::from_value(m["corners"].clone()).unwrap();
                (m["id"].as_u64().unwrap() as u32, c)
            })
            .collect();
        truth_n += truth.len();
        let matches = |m: &seamark::Marker| {
            truth
                .iter()
                .any(|(id, c)| *id == m.id && corner_error(&m.corners, c) <= 4.0)
        };
        for m in uw.detect(&gray).unwrap().markers {
            assert!(matches(&m), "image {i}: false marker {m:?}");
            uw_found += 1;
        }
        it_found += iterative
            .detect(&gray)
            .unwrap()
            .markers
            .iter()
            .filter(|m| matches(m))
            .count();
    }
    assert!(truth_n > 0);
    assert!(
        uw_found >= it_found && uw_found > 0,
        "underwater found {uw_found}, iterative --inverted {it_found} of {truth_n}"
    );
}
