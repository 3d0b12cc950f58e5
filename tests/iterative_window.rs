//! The iterative method searches each swept image for candidates only where its thresholded
//! image is not constant (a provably equivalent shortcut, `Extent::search_window` in
//! src/detector.rs). This proves the equivalence on every fixture: each threshold's result of
//! `detect_iterative` — markers, corners and rejected candidates — equals `detect_markers` on
//! the whole swept image, for parameter sets that change the windows and the stages after the
//! contours.

use crate::common;

use seamark::preprocess::inverse_threshold_blur;
use seamark::{
    CornerRefineMethod, Detector, DetectorParameters, Method, PredefinedDictionary, Select,
};

fn dictionary_of(name: &str) -> String {
    let path = common::root().join(format!("tests/fixtures/golden/detect/{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).expect("detect golden");
    v["dictionary"].as_str().expect("dictionary").to_string()
}

#[test]
fn windowed_search_equals_whole_image_search() {
    let variants: Vec<(&str, DetectorParameters)> = vec![
        ("default", DetectorParameters::default()),
        (
            "inverted + contour refinement",
            DetectorParameters {
                detect_inverted_marker: true,
                corner_refinement_method: CornerRefineMethod::Contour,
                ..DetectorParameters::default()
            },
        ),
        (
            "windows 5..=61 by 8, subpix",
            DetectorParameters {
                adaptive_thresh_win_size_min: 5,
                adaptive_thresh_win_size_max: 61,
                adaptive_thresh_win_size_step: 8,
                corner_refinement_method: CornerRefineMethod::Subpix,
                ..DetectorParameters::default()
            },
        ),
    ];
    let (mut runs, mut with_markers, mut with_rejected) = (0usize, 0usize, 0usize);
    for (k, f) in common::fixtures()
        .into_iter()
        .step_by(common::stride())
        .enumerate()
    {
        let gray = common::opencv_gray(&f);
        let dict = PredefinedDictionary::from_name(&dictionary_of(&f.name))
            .expect("dictionary")
            .get();
        // The default parameters on every fixture, the others on every third (test time).
        for (label, params) in variants.iter().take(if k % 3 == 0 { 3 } else { 1 }) {
            let det = Detector::new(dict, params.clone())
                .expect("parameters")
                .with_method(Method::Iterative, Select::First);
            let it = det.detect_iterative(&gray).expect("iterative");
            for (t, run) in it.thresholds.iter().zip(&it.runs) {
                let swept = inverse_threshold_blur(&gray, *t);
                let whole = det.detect_markers(&swept).expect("detect");
                assert_eq!(
                    run.markers, whole.markers,
                    "{} [{label}] t={t}: markers",
                    f.name
                );
                assert_eq!(
                    run.rejected, whole.rejected,
                    "{} [{label}] t={t}: rejected",
                    f.name
                );
                runs += 1;
                with_markers += usize::from(!whole.markers.is_empty());
                with_rejected += usize::from(!whole.rejected.is_empty());
            }
        }
    }
    eprintln!("{runs} runs, {with_markers} with markers, {with_rejected} with rejected candidates");
    // Every fixture's 52 thresholds with the default parameters, a third with the others (a
    // share of the fixtures under a stride).
    let stride = common::stride();
    assert!(
        runs >= 83 * 52 * 5 / 3 / stride
            && with_markers >= 1000 / stride
            && with_rejected >= 1000 / stride,
        "{runs} runs, {with_markers} with markers, {with_rejected} with rejected (stride {stride})"
    );
}

/// Small and thin images (down to 1×1), where the grown box reaches every border, with the
/// default windows and with windows larger than the image: same results, no panic.
#[test]
fn windowed_search_on_small_images() {
    let dict = PredefinedDictionary::from_name("4x4_50")
        .expect("dictionary")
        .get();
    let big = DetectorParameters {
        adaptive_thresh_win_size_min: 3,
        adaptive_thresh_win_size_max: 99,
        adaptive_thresh_win_size_step: 32,
        ..DetectorParameters::default()
    };
    // SplitMix64: deterministic content.
    let mut state = 0x5EA_3A2Cu64;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut compared = 0usize;
    for (w, h) in [
        (1, 1),
        (1, 40),
        (40, 1),
        (2, 3),
        (7, 5),
        (33, 17),
        (64, 64),
        (120, 90),
    ] {
        for params in [DetectorParameters::default(), big.clone()] {
            // Sparse bright specks on a dark ground, and a bright square: small boxes.
            let mut img = image::GrayImage::new(w, h);
            for p in img.pixels_mut() {
                p.0[0] = if next() % 23 == 0 {
                    (next() % 256) as u8
                } else {
                    20
                };
            }
            if w >= 40 && h >= 40 {
                for y in h / 4..h / 2 {
                    for x in w / 4..w / 2 {
                        img.put_pixel(x, y, image::Luma([230]));
                    }
                }
            }
            let det = Detector::new(dict, params)
                .expect("parameters")
                .with_method(Method::Iterative, Select::First);
            let it = det.detect_iterative(&img).expect("iterative");
            for (t, run) in it.thresholds.iter().zip(&it.runs) {
                let whole = det
                    .detect_markers(&inverse_threshold_blur(&img, *t))
                    .expect("detect");
                assert_eq!(run.markers, whole.markers, "{w}x{h} t={t}");
                assert_eq!(run.rejected, whole.rejected, "{w}x{h} t={t}");
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 8 * 2 * 52);
}
