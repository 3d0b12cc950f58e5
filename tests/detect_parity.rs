//! Marker detection against OpenCV 4.14's `ArucoDetector::detectMarkers` on every fixture, for
//! every parameter set of the oracle (tools/oracle/seamark_oracle/detect.py) and for the seed
//! paper's three pre-processing methods: the same ids in the same order, corners bit-identical
//! (within 1e-3 px where cornerSubPix refines them), the same rejected candidates.

use crate::common;

use seamark::{Detection, Detector, DetectorParameters, Method, PredefinedDictionary, Select};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct FixtureGolden {
    dictionary: String,
    width: u32,
    height: u32,
    sets: BTreeMap<String, SetGolden>,
    methods: MethodsGolden,
}

#[derive(Deserialize)]
struct SetGolden {
    params: BTreeMap<String, String>,
    #[serde(flatten)]
    result: ResultGolden,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ResultGolden {
    Ok(Detected),
    Err { error: String },
}

#[derive(Deserialize)]
struct Detected {
    ids: Vec<u32>,
    corners: Vec<[[f64; 2]; 4]>,
    rejected: usize,
    rejected_sha256: String,
}

#[derive(Deserialize)]
struct MethodsGolden {
    clahe: Detected,
    normalize: Detected,
    iterative: IterativeGolden,
}

#[derive(Deserialize)]
struct IterativeGolden {
    thresholds: Vec<u8>,
    counts: Vec<usize>,
    sha256: Vec<String>,
    first: u8,
    middle: u8,
    at_first: Detected,
    at_middle: Detected,
}

/// Per marker: little-endian i32 id (when given) and the 8 float32 corner coordinates.
fn pack(ids: Option<&[u32]>, corners: &[[[f32; 2]; 4]]) -> Vec<u8> {
    let mut out = Vec::new();
    for (i, c) in corners.iter().enumerate() {
        if let Some(ids) = ids {
            out.extend_from_slice(&(ids[i] as i32).to_le_bytes());
        }
        for p in c {
            out.extend_from_slice(&p[0].to_le_bytes());
            out.extend_from_slice(&p[1].to_le_bytes());
        }
    }
    out
}

fn corners_of(d: &Detection) -> Vec<[[f32; 2]; 4]> {
    d.markers.iter().map(|m| m.corners).collect()
}

/// Compares one detection with OpenCV's; `tolerance` 0 means bit-identical corners. Returns the
/// largest corner difference.
fn compare(
    what: &str,
    got: &Detection,
    want: &Detected,
    tolerance: f64,
    rejected_exact: bool,
) -> f64 {
    let ids: Vec<u32> = got.markers.iter().map(|m| m.id).collect();
    assert_eq!(ids, want.ids, "{what}: ids");
    let mut worst = 0.0f64;
    for (k, (m, w)) in got.markers.iter().zip(&want.corners).enumerate() {
        for c in 0..4 {
            for a in 0..2 {
                let expected = w[c][a] as f32;
                let d = (m.corners[c][a] as f64 - expected as f64).abs();
                worst = worst.max(d);
                if tolerance == 0.0 {
                    assert!(
                        m.corners[c][a].to_bits() == expected.to_bits(),
                        "{what}: marker {k} (id {}) corner {c}: got {:?}, OpenCV {:?}",
                        m.id,
                        m.corners,
                        w
                    );
                } else {
                    assert!(
                        d <= tolerance,
                        "{what}: marker {k} (id {}) corner {c}: got {:?}, OpenCV {:?}",
                        m.id,
                        m.corners,
                        w
                    );
                }
            }
        }
    }
    assert_eq!(
        got.rejected.len(),
        want.rejected,
        "{what}: number of rejected candidates"
    );
    if rejected_exact {
        assert_eq!(
            common::sha256_hex(&pack(None, &got.rejected)),
            want.rejected_sha256,
            "{what}: rejected candidates' corners"
        );
    }
    worst
}

fn subpix(params: &BTreeMap<String, String>) -> bool {
    params.get("cornerRefinementMethod").map(String::as_str) == Some("1")
        || params.get("useAruco3Detection").map(String::as_str) == Some("true")
}

#[test]
fn detection_matches_opencv_on_every_fixture() {
    let fixtures = common::fixtures();
    let dir = common::root().join("tests/fixtures/golden/detect");
    let (mut sets, mut markers, mut errors, mut iterative_runs) = (0, 0, 0, 0);
    let mut worst_subpix = 0.0f64;
    for f in &fixtures {
        let path = dir.join(format!("{}.json", f.name));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let g: FixtureGolden =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let gray = common::opencv_gray(f);
        assert_eq!(
            (gray.width(), gray.height()),
            (g.width, g.height),
            "{}",
            f.name
        );
        let dict = PredefinedDictionary::from_name(&g.dictionary)
            .unwrap()
            .get();
        for (name, set) in &g.sets {
            let what = format!("{} [{name}]", f.name);
            let mut params = DetectorParameters::default();
            for (k, v) in &set.params {
                params.set(k, v).unwrap_or_else(|e| panic!("{what}: {e}"));
            }
            let result = Detector::new(dict, params).and_then(|d| d.detect(&gray));
            match (&set.result, result) {
                (ResultGolden::Ok(want), Ok(got)) => {
                    let tol = if subpix(&set.params) { 1e-3 } else { 0.0 };
                    let w = compare(&what, &got, want, tol, true);
                    if tol > 0.0 {
                        worst_subpix = worst_subpix.max(w);
                    }
                    markers += got.markers.len();
                }
                (ResultGolden::Err { .. }, Err(_)) => errors += 1,
                (ResultGolden::Ok(_), Err(e)) => {
                    panic!("{what}: seamark failed where OpenCV did not: {e}")
                }
                (ResultGolden::Err { error }, Ok(_)) => {
                    panic!("{what}: OpenCV failed ({error}), seamark did not")
                }
            }
            sets += 1;
        }
        // The paper's methods, with default parameters.
        let detector = |m: Method, s: Select| {
            Detector::new(dict, DetectorParameters::default())
                .unwrap()
                .with_method(m, s)
        };
        let clahe = detector(Method::Clahe, Select::First)
            .detect(&gray)
            .unwrap();
        compare(
            &format!("{} [method clahe]", f.name),
            &clahe,
            &g.methods.clahe,
            0.0,
            true,
        );
        let norm = detector(Method::Normalize, Select::First)
            .detect(&gray)
            .unwrap();
        compare(
            &format!("{} [method normalize]", f.name),
            &norm,
            &g.methods.normalize,
            0.0,
            true,
        );
        // The CLI's path: the image handed over (CLAHE drops it, normalisation works in place).
        for (m, name, golden) in [
            (Method::Clahe, "clahe", &g.methods.clahe),
            (Method::Normalize, "normalize", &g.methods.normalize),
        ] {
            let owned = detector(m, Select::First)
                .detect_owned(gray.clone())
                .unwrap();
            compare(
                &format!("{} [method {name}, detect_owned]", f.name),
                &owned,
                golden,
                0.0,
                true,
            );
        }
        let it = detector(Method::Iterative, Select::First)
            .detect_iterative(&gray)
            .unwrap();
        let ig = &g.methods.iterative;
        assert_eq!(it.thresholds, ig.thresholds, "{}", f.name);
        assert_eq!(
            it.counts, ig.counts,
            "{} [iterative]: markers per threshold",
            f.name
        );
        for (k, run) in it.runs.iter().enumerate() {
            let ids: Vec<u32> = run.markers.iter().map(|m| m.id).collect();
            assert_eq!(
                common::sha256_hex(&pack(Some(&ids), &corners_of(run))),
                ig.sha256[k],
                "{} [iterative t={}]: detections differ",
                f.name,
                ig.thresholds[k]
            );
        }
        assert_eq!(
            it.detection.threshold,
            Some(ig.first),
            "{} [iterative first]",
            f.name
        );
        compare(
            &format!("{} [iterative first]", f.name),
            &it.detection,
            &ig.at_first,
            0.0,
            true,
        );
        let mid = detector(Method::Iterative, Select::Middle)
            .detect(&gray)
            .unwrap();
        assert_eq!(
            mid.threshold,
            Some(ig.middle),
            "{} [iterative middle]",
            f.name
        );
        compare(
            &format!("{} [iterative middle]", f.name),
            &mid,
            &ig.at_middle,
            0.0,
            true,
        );
        iterative_runs += it.runs.len();
    }
    eprintln!(
        "detect parity: {} fixtures, {sets} parameter sets ({errors} OpenCV errors reproduced), {markers} markers, \
         {iterative_runs} iterative-threshold runs; worst SUBPIX corner difference {worst_subpix:e} px",
        fixtures.len()
    );
    assert!(
        fixtures.len() >= 83 && sets >= 83 * 14 && markers >= 3000 && iterative_runs >= 83 * 52,
        "golden too small"
    );
}
