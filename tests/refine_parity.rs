//! Corner refinement against OpenCV 4.14 (goldens from tools/oracle/seamark_oracle/refine.py):
//! `cv::cornerSubPix`, the ArUco window rule, `_refineCandidateLines` (CORNER_REFINE_CONTOUR), and
//! the detector's SUBPIX step end to end.

use crate::common;
use crate::refine_common;

use refine_common::{Images, Loader, chain_decode};
use seamark::refine::{
    SubpixParams, TermCriteria, aruco_subpix_window, corner_sub_pix, refine_candidate_lines,
    refine_marker_subpix,
};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct SubpixGolden {
    fixtures: BTreeMap<String, Loader>,
    cases: Vec<SubpixCase>,
}

#[derive(Deserialize)]
struct SubpixCase {
    image: String,
    initial: Vec<[f64; 2]>,
    runs: Vec<SubpixRun>,
}

#[derive(Deserialize)]
struct SubpixRun {
    win: [i32; 2],
    zero_zone: [i32; 2],
    criteria: (i32, i32, f64),
    refined: Vec<[f64; 2]>,
    #[serde(default)]
    aruco_marker_size: Option<i32>,
}

fn to_f32(p: &[[f64; 2]]) -> Vec<[f32; 2]> {
    p.iter().map(|q| [q[0] as f32, q[1] as f32]).collect()
}

/// Every golden cornerSubPix call, every corner: bit-identical float32 results.
#[test]
fn corner_sub_pix_matches_opencv() {
    let g: SubpixGolden = common::read_golden("refine_subpix.json");
    let mut images = Images::new(g.fixtures);
    let (mut corners, mut runs, mut exact, mut worst) = (0usize, 0usize, 0usize, 0f64);
    let mut windows = std::collections::BTreeSet::new();
    let mut first_bad = None;
    for case in &g.cases {
        let img = images.get(&case.image).clone();
        for run in &case.runs {
            let mut pts = to_f32(&case.initial);
            let crit = TermCriteria {
                kind: run.criteria.0,
                max_iter: run.criteria.1,
                epsilon: run.criteria.2,
            };
            corner_sub_pix(
                &img,
                &mut pts,
                (run.win[0], run.win[1]),
                (run.zero_zone[0], run.zero_zone[1]),
                crit,
            )
            .unwrap_or_else(|e| panic!("{}: {e}", case.image));
            runs += 1;
            windows.insert(run.win);
            for (k, (got, want)) in pts.iter().zip(to_f32(&run.refined)).enumerate() {
                corners += 1;
                let d = ((got[0] - want[0]).abs().max((got[1] - want[1]).abs())) as f64;
                worst = worst.max(d);
                if *got == want {
                    exact += 1;
                } else if first_bad.is_none() {
                    first_bad = Some(format!(
                        "{} win {:?} crit {:?} corner {k} from {:?}: got {got:?}, OpenCV {want:?}",
                        case.image, run.win, run.criteria, case.initial[k]
                    ));
                }
            }
        }
    }
    eprintln!(
        "cornerSubPix: {corners} corners in {runs} calls, windows {windows:?}: {exact} bit-identical, \
         worst difference {worst:e} px"
    );
    assert!(
        corners > 35_000 && runs > 900,
        "golden too small: {corners} corners"
    );
    assert!(
        worst <= 1e-3,
        "beyond the issue's 1e-3 px tolerance: {first_bad:?}"
    );
    assert_eq!(exact, corners, "not bit-identical: {first_bad:?}");
}

/// The detector's per-marker window (`relativeCornerRefinmentWinSize` · module size, capped).
#[test]
fn aruco_window_rule_matches_opencv() {
    let g: SubpixGolden = common::read_golden("refine_subpix.json");
    let mut n = 0;
    let mut sizes = std::collections::BTreeSet::new();
    for case in &g.cases {
        for run in &case.runs {
            let Some(ms) = run.aruco_marker_size else {
                continue;
            };
            let c = to_f32(&case.initial);
            let quad = [c[0], c[1], c[2], c[3]];
            let win = aruco_subpix_window(&quad, ms, &SubpixParams::default());
            assert_eq!(win, run.win[0], "{}: window for {quad:?}", case.image);
            sizes.insert(win);
            n += 1;
        }
    }
    eprintln!("ArUco window rule: {n} markers, windows {sizes:?}");
    assert!(
        n > 150 && sizes.len() >= 3,
        "{n} markers, windows {sizes:?}"
    );
}

#[derive(Deserialize)]
struct ContourGolden {
    fixtures: BTreeMap<String, Loader>,
    crosscheck: CrossCheck,
    images: Vec<ContourImage>,
}

#[derive(Deserialize)]
struct CrossCheck {
    markers: usize,
    matched: usize,
    emulation_equal: usize,
}

#[derive(Deserialize)]
struct ContourImage {
    image: String,
    cases: Vec<ContourCase>,
}

#[derive(Deserialize)]
struct ContourCase {
    start: [i32; 2],
    chain: String,
    corners: [[f64; 2]; 4],
    origin: String,
    #[serde(default)]
    refined: Option<[[f64; 2]; 4]>,
    #[serde(default)]
    error: Option<String>,
}

/// `_refineCandidateLines` on real candidate quads (contours of the detector's thresholded
/// images) and on the detector's own marker contours: corners bit-identical, and an error exactly
/// where OpenCV asserts.
#[test]
fn contour_refinement_bit_identical() {
    let g: ContourGolden = common::read_golden("refine_contour.json");
    let _ = g.fixtures;
    let (mut n, mut errors, mut markers, mut long_sides) = (0, 0, 0, 0);
    for img in &g.images {
        for case in &img.cases {
            let contour = chain_decode(case.start, &case.chain);
            let mut corners = case.corners.map(|p| [p[0] as f32, p[1] as f32]);
            let res = refine_candidate_lines(&contour, &mut corners);
            match (&case.refined, &case.error) {
                (Some(want), None) => {
                    res.unwrap_or_else(|e| panic!("{} {}: {e}", img.image, case.origin));
                    let want = want.map(|p| [p[0] as f32, p[1] as f32]);
                    assert_eq!(
                        corners,
                        want,
                        "{} {} contour of {} points from {:?}",
                        img.image,
                        case.origin,
                        contour.len(),
                        case.corners
                    );
                }
                (None, Some(e)) => {
                    assert!(
                        res.is_err(),
                        "{}: OpenCV fails ({e}), seamark did not",
                        img.image
                    );
                    errors += 1;
                }
                _ => panic!("malformed case"),
            }
            if contour.len() >= 400 {
                long_sides += 1;
            }
            if case.origin.starts_with("marker:") {
                markers += 1;
            }
            n += 1;
        }
    }
    eprintln!(
        "contour refinement: {n} quads ({markers} detector markers, {long_sides} with >= 400 \
         contour points, {errors} OpenCV errors) bit-identical"
    );
    assert!(
        n > 2_000 && markers > 200 && long_sides > 50,
        "{n}/{markers}/{long_sides}"
    );
    // The oracle's emulation reproduced OpenCV's CORNER_REFINE_CONTOUR output for every marker.
    let c = &g.crosscheck;
    assert!(c.markers > 200, "{} markers", c.markers);
    assert_eq!(c.matched, c.markers, "detector contours not all found");
    assert_eq!(
        c.emulation_equal, c.matched,
        "oracle emulation differs from OpenCV"
    );
}

#[derive(Deserialize)]
struct DetectGolden {
    fixtures: BTreeMap<String, Loader>,
    detections: Vec<Detection>,
}

#[derive(Deserialize)]
struct Detection {
    image: String,
    dictionary: String,
    none: Markers,
    subpix: Markers,
}

#[derive(Deserialize)]
struct Markers {
    ids: Vec<i32>,
    corners: Vec<[[f64; 2]; 4]>,
}

fn marker_size(dict: &str) -> i32 {
    let d: BTreeMap<String, serde_json::Value> = common::read_golden("dictionaries.json");
    d[dict]["marker_size"].as_i64().expect("marker_size") as i32
}

/// `detectMarkers(CORNER_REFINE_SUBPIX)` = `detectMarkers(NONE)` followed by seamark's
/// [`refine_marker_subpix`] on each marker (default parameters).
#[test]
fn detector_subpix_step_matches_opencv() {
    let g: DetectGolden = common::read_golden("refine_detect.json");
    let mut images = Images::new(g.fixtures);
    let (mut markers, mut exact, mut worst) = (0, 0, 0f32);
    for det in &g.detections {
        assert_eq!(det.none.ids, det.subpix.ids, "{}: ids differ", det.image);
        let img = images.get(&det.image).clone();
        let ms = marker_size(&det.dictionary);
        for (c, want) in det.none.corners.iter().zip(&det.subpix.corners) {
            let mut q = c.map(|p| [p[0] as f32, p[1] as f32]);
            refine_marker_subpix(&img, &mut q, ms, &SubpixParams::default()).unwrap();
            let want = want.map(|p| [p[0] as f32, p[1] as f32]);
            for k in 0..4 {
                worst = worst
                    .max((q[k][0] - want[k][0]).abs())
                    .max((q[k][1] - want[k][1]).abs());
            }
            markers += 1;
            if q == want {
                exact += 1;
            }
        }
    }
    eprintln!("detector SUBPIX: {markers} markers, {exact} bit-identical, worst {worst:e} px");
    assert!(markers > 200, "{markers} markers");
    assert!(worst <= 1e-3, "worst {worst}");
    assert_eq!(exact, markers);
}

#[derive(Deserialize)]
struct Aruco3Golden {
    fixtures: BTreeMap<String, Loader>,
    detections: Vec<Aruco3Detection>,
}

#[derive(Deserialize)]
struct Aruco3Detection {
    image: String,
    #[serde(default)]
    aruco3_chain: Option<Aruco3Chain>,
}

#[derive(Deserialize)]
struct Aruco3Chain {
    ratio: f32,
    fxfy: f64,
    segmentation_size: [u32; 2],
    segmentation_sha256: String,
    num_levels: i32,
    closest_level: i32,
    markers_in_output: usize,
    reproduced: usize,
    markers: Vec<Aruco3Marker>,
}

#[derive(Deserialize)]
struct Aruco3Marker {
    id: i32,
    segmentation_corners: [[f64; 2]; 4],
    corners: [[f64; 2]; 4],
}

/// `detectMarkers` with `useAruco3Detection` (minMarkerLengthRatioOriginalImg 0.02): seamark's
/// scale plan, segmentation resize, pyramid and pyramid corner refinement turn the detector's
/// unrefined corners on the segmentation image into exactly OpenCV's output corners.
#[test]
fn aruco3_chain_matches_opencv() {
    use seamark::pyramid::{aruco3_plan, build_pyramid, resize_linear};
    use seamark::refine::refine_marker_subpix_pyramid;
    let g: Aruco3Golden = common::read_golden("refine_detect.json");
    let mut images = Images::new(g.fixtures);
    let (mut frames, mut markers, mut output) = (0, 0, 0);
    for det in &g.detections {
        let Some(chain) = &det.aruco3_chain else {
            continue;
        };
        let img = images.get(&det.image).clone();
        let plan = aruco3_plan(img.width(), img.height(), 32, chain.ratio).unwrap();
        assert_eq!(plan.fxfy, chain.fxfy as f32, "{}", det.image);
        assert_eq!(
            plan.segmentation_size,
            (chain.segmentation_size[0], chain.segmentation_size[1])
        );
        assert_eq!(plan.num_levels, chain.num_levels, "{}", det.image);
        assert_eq!(plan.closest_level, chain.closest_level, "{}", det.image);
        let (sw, sh) = plan.segmentation_size;
        let small = resize_linear(&img, sw, sh).unwrap();
        assert_eq!(
            common::sha256_hex(small.as_raw()),
            chain.segmentation_sha256
        );
        let pyramid = build_pyramid(&img, plan.num_levels.max(0) as usize).unwrap();
        let closest = plan.closest_level as usize;
        let scale_init = pyramid[closest].width() as f32 / sw as f32;
        for m in &chain.markers {
            let mut c: Vec<[f32; 2]> = m
                .segmentation_corners
                .iter()
                .map(|p| [p[0] as f32, p[1] as f32])
                .collect();
            refine_marker_subpix_pyramid(
                &pyramid,
                closest,
                scale_init,
                &mut c,
                &SubpixParams::default(),
            )
            .unwrap();
            let want: Vec<[f32; 2]> = m
                .corners
                .iter()
                .map(|p| [p[0] as f32, p[1] as f32])
                .collect();
            assert_eq!(c, want, "{} marker {}", det.image, m.id);
            markers += 1;
        }
        assert_eq!(chain.reproduced, chain.markers.len());
        output += chain.markers_in_output;
        frames += 1;
    }
    eprintln!("Aruco3 chain: {frames} frames, {markers} of {output} output markers bit-identical");
    assert!(frames > 30 && markers > 60, "{frames} {markers}");
    assert_eq!(
        markers, output,
        "some Aruco3 markers could not be reconstructed by the oracle"
    );
}
