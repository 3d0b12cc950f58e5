//! Rig poses against OpenCV 4.14 (issue 13) on the goldens of tools/oracle (stage `rig`):
//! `Board.matchImagePoints` followed by `solvePnP(SOLVEPNP_ITERATIVE)` on grid boards rendered at
//! many poses, boxes with markers on two or three faces (non-planar), the real ChArUco photographs
//! among the fixtures (planar, explicit rig) and projected point sets with distortion, noise,
//! foreign and repeated detections.
//!
//! The rule of the issue: rotation matrix entries within 1e-5, translation within 1e-5 of |t|;
//! the used markers identical. Rendered cases also run seamark's own detector on the PNG first
//! (its detections must equal OpenCV's exactly), and through `seamark detect --rig`.

use crate::common;

use seamark::pose::{parse_rig_file, rig_pose};
use seamark::{Detector, DetectorParameters, PredefinedDictionary};
use serde::Deserialize;
use serde_json::Value;

use common::OracleCamera as Cam;

/// The camera as an OpenCV FileStorage YAML file.
#[cfg_attr(target_os = "wasi", allow(dead_code))] // only the CLI tests use it
fn camera_yaml(c: &Cam) -> String {
    let mut d = c.dist.clone();
    if d.is_empty() {
        d = vec![0.0; 5];
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "%YAML:1.0\n---\nimage_width: {}\nimage_height: {}\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: {}\n   dt: d\n   data: [ {} ]\n",
        c.width,
        c.height,
        list(&[c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0]),
        d.len(),
        list(&d)
    )
}

#[derive(Deserialize)]
struct Det {
    id: u32,
    corners: [[f32; 2]; 4],
}

#[derive(Deserialize)]
struct Sol {
    rvec: [f64; 3],
    tvec: [f64; 3],
    rotation: [[f64; 3]; 3],
    reprojection_error: f64,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    camera: Cam,
    dictionary: String,
    rig: Value,
    detections: Vec<Det>,
    matched: Vec<u32>,
    opencv: Option<Sol>,
    #[serde(default)]
    image: Option<String>,
}

#[derive(Deserialize)]
struct Golden {
    cases: Vec<Case>,
}

fn cases() -> Vec<Case> {
    let g: Golden = common::read_golden("rig/rig_poses.json");
    assert!(g.cases.len() >= 40, "only {} rig cases", g.cases.len());
    g.cases
}

/// The issue's measure: (max rotation entry difference, max translation difference / |t|).
fn differences(rotation: &[[f64; 3]; 3], tvec: &[f64; 3], want: &Sol) -> (f64, f64) {
    let dr = rotation
        .iter()
        .flatten()
        .zip(want.rotation.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let norm = want.tvec.iter().map(|v| v * v).sum::<f64>().sqrt();
    let dt = (0..3)
        .map(|k| (tvec[k] - want.tvec[k]).abs())
        .fold(0.0, f64::max)
        / norm;
    (dr, dt)
}

#[test]
fn rig_poses_match_opencv() {
    let mut worst = (0.0f64, 0.0f64, String::new());
    let mut kinds = [0usize; 3];
    for case in cases() {
        let rig = parse_rig_file(&case.rig.to_string(), &case.name).unwrap();
        let seen: Vec<(u32, [[f32; 2]; 4])> =
            case.detections.iter().map(|d| (d.id, d.corners)).collect();
        let got = rig_pose(&case.camera.camera(), &rig, &seen).unwrap();
        match (&got, &case.opencv) {
            (None, None) => continue,
            (Some(g), Some(want)) => {
                assert_eq!(g.markers, case.matched, "{}: markers used", case.name);
                let (dr, dt) = differences(&g.pose().rotation, &g.pose().tvec, want);
                assert!(
                    dr <= 1e-5 && dt <= 1e-5,
                    "{}: rotation differs by {dr:e}, translation by {dt:e} of |t| (ours {:?} {:?}, OpenCV {:?} {:?})",
                    case.name,
                    g.pose().rvec,
                    g.pose().tvec,
                    want.rvec,
                    want.tvec
                );
                let de = (g.solution.reprojection_error - want.reprojection_error).abs();
                assert!(
                    de <= 1e-5 * want.reprojection_error.max(1.0),
                    "{}: reprojection error {} vs OpenCV's {}",
                    case.name,
                    g.solution.reprojection_error,
                    want.reprojection_error
                );
                if dr.max(dt) > worst.0.max(worst.1) {
                    worst = (dr, dt, case.name.clone());
                }
                let non_planar = rig
                    .markers()
                    .iter()
                    .flat_map(|m| m.corners)
                    .any(|p| p[2] != 0.0);
                kinds[usize::from(non_planar)] += 1;
                if case.name.starts_with("real/") {
                    kinds[2] += 1;
                }
            }
            _ => panic!(
                "{}: ours {:?}, OpenCV {}",
                case.name,
                got.map(|g| g.markers),
                if case.opencv.is_some() {
                    "a pose"
                } else {
                    "none"
                }
            ),
        }
    }
    assert!(
        kinds[0] >= 20 && kinds[1] >= 10 && kinds[2] >= 4,
        "planar / non-planar / real cases: {kinds:?}"
    );
    eprintln!(
        "rig poses: worst rotation {:e}, translation {:e} of |t| ({})",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn seamark_detects_the_rendered_rigs_as_opencv_does() {
    let mut rendered = 0;
    for case in cases().iter().filter(|c| c.name.starts_with("render/")) {
        let path = common::root()
            .join("tests/fixtures")
            .join(case.image.as_ref().unwrap());
        let gray = seamark::decode::decode(&std::fs::read(&path).unwrap())
            .unwrap()
            .image;
        let dict = PredefinedDictionary::from_name(&case.dictionary).unwrap();
        let detector = Detector::new(dict.get(), DetectorParameters::default()).unwrap();
        let found = detector.detect(&gray).unwrap();
        let ours: Vec<(u32, [[f32; 2]; 4])> =
            found.markers.iter().map(|m| (m.id, m.corners)).collect();
        let theirs: Vec<(u32, [[f32; 2]; 4])> =
            case.detections.iter().map(|d| (d.id, d.corners)).collect();
        assert_eq!(ours, theirs, "{}: detections", case.name);
        rendered += 1;
    }
    assert!(rendered >= 16, "{rendered} rendered rigs");
}

// Runs the `seamark` binary: not on WASI, which has no processes.
#[cfg(not(target_os = "wasi"))]
#[test]
fn detect_rig_writes_opencvs_pose_into_each_record() {
    let dir = std::env::temp_dir().join(format!("seamark-rig-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut checked = 0;
    for case in cases()
        .iter()
        .filter(|c| c.name.starts_with("render/"))
        .step_by(3)
    {
        let cam = dir.join("cam.yml");
        std::fs::write(&cam, camera_yaml(&case.camera)).unwrap();
        let rig = dir.join("rig.json");
        std::fs::write(&rig, case.rig.to_string()).unwrap();
        let image = common::root()
            .join("tests/fixtures")
            .join(case.image.as_ref().unwrap());
        let out = common::seamark_cli()
            .args(["detect", "--dict", &case.dictionary, "--camera"])
            .arg(&cam)
            .arg("--rig")
            .arg(&rig)
            .arg(&image)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            case.name,
            String::from_utf8_lossy(&out.stderr)
        );
        let record: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(record["dictionary"], case.dictionary);
        let r = &record["rig"];
        let ids: Vec<u32> = serde_json::from_value(r["markers"].clone()).unwrap();
        assert_eq!(ids, case.matched, "{}", case.name);
        let rvec: [f64; 3] = serde_json::from_value(r["rvec"].clone()).unwrap();
        let tvec: [f64; 3] = serde_json::from_value(r["tvec"].clone()).unwrap();
        let rotation = seamark::pose::rotation::rodrigues_to_matrix(rvec);
        let (dr, dt) = differences(&rotation, &tvec, case.opencv.as_ref().unwrap());
        assert!(dr <= 1e-5 && dt <= 1e-5, "{}: {dr:e} {dt:e}", case.name);
        let distance = r["distance"].as_f64().unwrap();
        assert!((distance - tvec.iter().map(|v| v * v).sum::<f64>().sqrt()).abs() < 1e-12);
        // No marker length: no per-marker poses, only the rig's.
        assert!(record["markers"][0].get("pose").is_none());
        checked += 1;
    }
    assert!(checked >= 5);
    std::fs::remove_dir_all(&dir).ok();
}

// Runs the `seamark` binary: not on WASI, which has no processes.
#[cfg(not(target_os = "wasi"))]
#[test]
fn detect_rig_rejects_bad_rigs_and_reports_null_without_rig_markers() {
    let dir = std::env::temp_dir().join(format!("seamark-rig-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let case = cases()
        .into_iter()
        .find(|c| c.name == "render/grid_00")
        .unwrap();
    let cam = dir.join("cam.yml");
    std::fs::write(&cam, camera_yaml(&case.camera)).unwrap();
    let image = common::root()
        .join("tests/fixtures")
        .join(case.image.as_ref().unwrap());
    let run = |rig_text: &str, extra: &[&str]| {
        let rig = dir.join("rig.json");
        std::fs::write(&rig, rig_text).unwrap();
        common::seamark_cli()
            .args(["detect", "--dict", &case.dictionary, "--camera"])
            .arg(&cam)
            .arg("--rig")
            .arg(&rig)
            .args(extra)
            .arg(&image)
            .output()
            .unwrap()
    };
    let bad = [
        (r#"{"grid": {"markers_x": 2}}"#, "grid.markers_y"),
        (
            r#"{"markers": [{"id": 1, "corners": [[0, 0, 0]]}]}"#,
            "expected 4 corners",
        ),
        (
            r#"{"grid": {"markers_x": 2, "markers_y": 2, "marker_length": 0.04, "separation": 0.01, "first_id": 5000}}"#,
            "is not in",
        ),
        (
            r#"{"dictionary": "DICT_7X7_1000", "grid": {"markers_x": 1, "markers_y": 1, "marker_length": 0.04, "separation": 0.01}}"#,
            "but --dict is",
        ),
        ("not: [a rig", "rig.json"),
    ];
    for (text, want) in bad {
        let out = run(text, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(want), "{text}: {err}");
        assert!(out.stdout.is_empty());
    }
    let csv = run(&case.rig.to_string(), &["--format", "csv"]);
    assert_eq!(csv.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&csv.stderr).contains("--format jsonl"));
    // A rig whose markers are not in the image: the record says null, markers are still listed.
    let elsewhere = run(
        r#"{"markers": [{"id": 49, "corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]}]}"#,
        &[],
    );
    assert!(elsewhere.status.success());
    let record: Value = serde_json::from_slice(&elsewhere.stdout).unwrap();
    assert!(record["rig"].is_null(), "{record}");
    assert!(!record["markers"].as_array().unwrap().is_empty());
    std::fs::remove_dir_all(&dir).ok();
}
