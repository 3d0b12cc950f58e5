//! The iterative method searches each swept image for candidates only where its thresholded
//! image is not constant (a provably equivalent shortcut, `Extent::search_window` in
//! src/detector.rs). This proves the equivalence on every fixture: each threshold's result of
//! `detect_iterative` — markers, corners and rejected candidates — equals `detect_markers` on
//! the whole swept image, for parameter sets that change the windows and the stages after the
//! contours.

mod common;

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
    for (k, f) in common::fixtures().into_iter().enumerate() {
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
    // Every fixture's 52 thresholds with the default parameters, a third with the others.
    assert!(runs >= 83 * 52 * 5 / 3 && with_markers >= 1000 && with_rejected >= 1000);
}
