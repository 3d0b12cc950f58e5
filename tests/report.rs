//! `seamark report` (issue 13): golden tables on small hand-checked inputs (every counting rule),
//! clear errors for bad input, the figures parse as SVG, rig summaries, and the whole chain
//! `seamark simulate` → `detect` with several methods → `report` checked against the truth.

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

use crate::common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn seamark(args: &[&str], dir: &Path) -> Output {
    common::seamark_cli()
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seamark-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const C: &str = r#""corners":[[0,0],[9,0],[9,9],[0,9]]"#;

/// A record of `seamark detect` for a still: markers as (id, pose distance).
fn still(path: &str, method: &str, markers: &[(u32, Option<f64>)], ms: f64) -> String {
    let m: Vec<String> = markers
        .iter()
        .map(|(id, d)| match d {
            Some(d) => format!(r#"{{"id":{id},{C},"pose":{{"rvec":[0,0,0],"tvec":[0,0,{d}],"quaternion":[1,0,0,0],"distance":{d},"reprojection_error":0.1}}}}"#),
            None => format!(r#"{{"id":{id},{C}}}"#),
        })
        .collect();
    format!(
        r#"{{"path":"{path}","frame":null,"time_s":null,"width":64,"height":48,"method":"{method}","dictionary":"DICT_4X4_50","threshold":null,"markers":[{}],"elapsed_ms":{ms}}}"#,
        m.join(",")
    )
}

/// The hand-checked dataset: four stills through `none`, two through `clahe`, one failure.
fn day0() -> String {
    [
        still("d/a.png", "none", &[(1, Some(0.7)), (2, None)], 10.0),
        still("d/b.png", "none", &[(1, Some(1.2))], 20.0),
        still("d/c.png", "none", &[], 30.0),
        // The same marker twice in one frame counts once.
        still("d/d.png", "none", &[(1, None), (1, None)], 40.0),
        still("d/a.png", "clahe", &[(2, None)], 5.0),
        still("d/b.png", "clahe", &[(2, None), (3, None)], 7.0),
        r#"{"path":"d/x.png","frame":null,"time_s":null,"error":"cannot read: no such file"}"#
            .to_string(),
    ]
    .join("\n")
        + "\n"
}

const TRUTH: &str = r#"{"dictionary": "DICT_4X4_50", "images": [
  {"file": "a.png", "markers": [{"id": 1, "range_m": 0.5}, {"id": 2, "range_m": 2.5}]},
  {"file": "b.png", "markers": [{"id": 1, "range_m": 1.5}]},
  {"file": "c.png", "markers": [{"id": 1, "range_m": 1.2}, {"id": 3, "range_m": 3.5}]},
  {"file": "d.png", "markers": []}]}"#;

#[test]
fn all_frames_rule_with_an_empty_dataset() {
    let dir = scratch("all");
    std::fs::write(dir.join("day0.jsonl"), day0()).unwrap();
    std::fs::write(dir.join("empty.jsonl"), "").unwrap();
    let out = seamark(
        &[
            "report",
            "--out",
            "out",
            "--range-bins",
            "0,1,2,3",
            "day0.jsonl",
            "day20=empty.jsonl",
        ],
        &dir,
    );
    ok(&out);
    // none: 4 frames (a: 1, 2; b: 1; c: —; d: 1, 1); clahe: 2 frames (a: 2; b: 2, 3).
    assert_eq!(
        read(&dir.join("out/detections.csv")),
        "dataset,method,marker,frames,detected,percent\n\
         day0,none,1,4,3,75\n\
         day0,none,2,4,1,25\n\
         day0,none,3,4,0,0\n\
         day0,clahe,1,2,0,0\n\
         day0,clahe,2,2,2,100\n\
         day0,clahe,3,2,1,50\n\
         day20,,,0,0,\n"
    );
    // Without truth, ranges are the detections' pose distances (a: 0.7, b: 1.2).
    assert_eq!(
        read(&dir.join("out/range.csv")),
        "dataset,method,marker,range_min,range_max,frames,detected,percent\n\
         day0,none,1,0,1,1,1,100\n\
         day0,none,1,1,2,1,1,100\n"
    );
    // none: 10, 20, 30, 40 → mean 25, median 25, p90 the 4th value; clahe: 5, 7.
    assert_eq!(
        read(&dir.join("out/time.csv")),
        "dataset,method,frames,mean_ms,median_ms,p90_ms\n\
         day0,none,4,25,25,40\n\
         day0,clahe,2,6,6,7\n"
    );
    assert!(
        !dir.join("out/rig.csv").exists(),
        "no rig poses, no rig.csv"
    );
    let html = read(&dir.join("out/report.html"));
    assert!(html.contains("day20") && html.contains("holds no processed frame"));
    assert!(
        html.contains("cannot read: no such file"),
        "failures are listed"
    );
    // Self-contained: no script, nothing fetched.
    assert!(!html.contains("<script"));
    assert!(!html.contains("src=") && !html.contains("href=") && !html.contains("@import"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn listed_frames_rule() {
    let dir = scratch("frames");
    std::fs::write(dir.join("day0.jsonl"), day0()).unwrap();
    std::fs::write(
        dir.join("frames.txt"),
        "# frames with every marker in view\na.png\nd/b.png\n",
    )
    .unwrap();
    let out = seamark(
        &[
            "report",
            "--out",
            "out",
            "--frames",
            "frames.txt",
            "day0.jsonl",
        ],
        &dir,
    );
    ok(&out);
    assert_eq!(
        read(&dir.join("out/detections.csv")),
        "dataset,method,marker,frames,detected,percent\n\
         day0,none,1,2,2,100\n\
         day0,none,2,2,1,50\n\
         day0,none,3,2,0,0\n\
         day0,clahe,1,2,0,0\n\
         day0,clahe,2,2,2,100\n\
         day0,clahe,3,2,1,50\n"
    );
    assert_eq!(
        read(&dir.join("out/time.csv")),
        "dataset,method,frames,mean_ms,median_ms,p90_ms\n\
         day0,none,2,15,15,20\n\
         day0,clahe,2,6,6,7\n"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn truth_rule_counts_each_marker_where_it_is_present() {
    let dir = scratch("truth");
    std::fs::write(dir.join("day0.jsonl"), day0()).unwrap();
    std::fs::write(dir.join("truth.json"), TRUTH).unwrap();
    let out = seamark(
        &[
            "report",
            "--out",
            "out",
            "--truth",
            "truth.json",
            "--range-bins",
            "0,1,2,3",
            "day0.jsonl",
        ],
        &dir,
    );
    ok(&out);
    // none: marker 1 is in a, b, c and found in a, b; 2 is in a (found); 3 in c (missed);
    // d's two detections of 1 are not counted (1 is not in d). clahe saw a and b only.
    assert_eq!(
        read(&dir.join("out/detections.csv")),
        "dataset,method,marker,frames,detected,percent\n\
         day0,none,1,3,2,66.667\n\
         day0,none,2,1,1,100\n\
         day0,none,3,1,0,0\n\
         day0,clahe,1,2,0,0\n\
         day0,clahe,2,1,1,100\n\
         day0,clahe,3,0,0,\n"
    );
    // Ranges from the truth, bins [0,1) [1,2) [2,3] and an open bin above 3.
    assert_eq!(
        read(&dir.join("out/range.csv")),
        "dataset,method,marker,range_min,range_max,frames,detected,percent\n\
         day0,none,1,0,1,1,1,100\n\
         day0,none,1,1,2,2,1,50\n\
         day0,none,2,2,3,1,1,100\n\
         day0,none,3,3,,1,0,0\n\
         day0,clahe,1,0,1,1,0,0\n\
         day0,clahe,1,1,2,1,0,0\n\
         day0,clahe,2,2,3,1,1,100\n"
    );
    // The truth bound by name gives the same table.
    let named = seamark(
        &[
            "report",
            "--out",
            "out2",
            "--truth",
            "day0=truth.json",
            "--range-bins",
            "0,1,2,3",
            "day0.jsonl",
        ],
        &dir,
    );
    ok(&named);
    assert_eq!(
        read(&dir.join("out/detections.csv")),
        read(&dir.join("out2/detections.csv"))
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rig_poses_are_summarised_and_plotted() {
    let dir = scratch("rig");
    let rec = |frame: u64, rig: &str| {
        format!(
            r#"{{"path":"dive.y4m","frame":{frame},"time_s":null,"width":64,"height":48,"method":"none","dictionary":"DICT_4X4_50","threshold":null,"markers":[{{"id":4,{C}}}],"rig":{rig},"elapsed_ms":3}}"#
        )
    };
    let pose = |z: f64| {
        format!(
            r#"{{"rvec":[0,0,0],"tvec":[1,0,{z}],"quaternion":[1,0,0,0],"distance":{},"markers":[4],"reprojection_error":0.5}}"#,
            (1.0 + z * z).sqrt()
        )
    };
    let text = [
        rec(0, &pose(2.0)),
        rec(1, "null"),
        rec(2, &pose(4.0)),
        rec(3, &pose(3.0)),
    ]
    .join("\n");
    std::fs::write(dir.join("station.jsonl"), text).unwrap();
    ok(&seamark(&["report", "--out", "out", "station.jsonl"], &dir));
    let rig = read(&dir.join("out/rig.csv"));
    let mut lines = rig.lines();
    assert_eq!(
        lines.next().unwrap(),
        "dataset,method,frames,rig_frames,x_mean,y_mean,z_mean,x_std,y_std,z_std,distance_mean,distance_std,rotation_spread_deg,reprojection_error_mean"
    );
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&row[..7], ["station", "none", "4", "3", "1", "0", "3"]);
    // z: 2, 4, 3 → population σ = √(2/3).
    assert_eq!(row[9], "0.816497");
    assert_eq!(row[12], "0", "one rotation: no spread");
    assert_eq!(row[13], "0.5");
    assert!(lines.next().is_none());
    assert!(dir.join("out/figures/rig_station_none.svg").exists());
    assert!(read(&dir.join("out/report.html")).contains("Structure (rig) pose"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = scratch("bad");
    std::fs::write(dir.join("day0.jsonl"), day0()).unwrap();
    std::fs::write(dir.join("truth.json"), TRUTH).unwrap();
    let mixed = format!(
        "{}\n{}\n",
        still("a.png", "none", &[], 1.0),
        still("b.png", "none", &[], 1.0).replace("DICT_4X4_50", "DICT_5X5_100")
    );
    std::fs::write(dir.join("mixed.jsonl"), mixed).unwrap();
    std::fs::write(dir.join("summary.json"), r#"{"inputs": 3, "frames": 10}"#).unwrap();
    std::fs::write(
        dir.join("nomarkers.jsonl"),
        r#"{"path":"a.png","method":"none","elapsed_ms":1}"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("other.jsonl"),
        still("elsewhere/z.png", "none", &[], 1.0),
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["summary.json"],
            "summary.json: line 1: not a record of `seamark detect`",
        ),
        (
            vec!["nomarkers.jsonl"],
            "line 1: record without a `markers` list",
        ),
        (vec!["mixed.jsonl"], "mixed dictionaries"),
        (vec!["missing.jsonl"], "missing.jsonl"),
        (vec!["day0.jsonl", "x/day0.jsonl"], "x/day0.jsonl"),
        (
            vec!["day0.jsonl", "day0=other.jsonl"],
            "two inputs are named `day0`",
        ),
        (
            vec!["--truth", "truth.json", "other.jsonl"],
            "elsewhere/z.png is not in the truth",
        ),
        (
            vec!["--truth", "nope=truth.json", "day0.jsonl"],
            "no input is named `nope`",
        ),
        (vec!["--range-bins", "3,1", "day0.jsonl"], "--range-bins"),
        (vec!["--frames", "missing.txt", "day0.jsonl"], "missing.txt"),
    ];
    for (args, want) in cases {
        let mut full = vec!["report", "--out", "out"];
        full.extend(args.iter());
        let out = seamark(&full, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Every figure is a well-formed SVG document with its axis descriptions and a PNG of the
/// same size.
fn check_figures(dir: &Path) -> usize {
    let mut n = 0;
    for e in std::fs::read_dir(dir.join("figures")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("svg") {
            continue;
        }
        let text = read(&p);
        let doc = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("{}: not XML: {e}", p.display()));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg", "{}", p.display());
        assert_eq!(root.attribute("width"), Some("960"));
        let texts: Vec<String> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text().map(|t| t.trim().to_string()))
            .collect();
        assert!(texts.len() >= 5, "{}: {texts:?}", p.display());
        assert!(
            texts.iter().any(|t| t.contains("(%)")
                || t.contains("(ms)")
                || t.contains("(m)")
                || t.contains("(count)")),
            "{}: no axis with a unit: {texts:?}",
            p.display()
        );
        let png = image::open(p.with_extension("png")).unwrap();
        assert_eq!((png.width(), png.height()), (960, 540));
        n += 1;
    }
    n
}

#[test]
fn simulate_detect_report_end_to_end() {
    let dir = scratch("e2e");
    ok(&seamark(
        &[
            "simulate",
            "--seed",
            "5",
            "--count",
            "4",
            "--size",
            "320x240",
            "--samples",
            "1",
            "--days",
            "10",
            "sim",
        ],
        &dir,
    ));
    let mut jsonl = String::new();
    for method in ["none", "clahe", "underwater"] {
        let out = seamark(
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--method",
                method,
                "--inverted",
                "sim/images",
            ],
            &dir,
        );
        ok(&out);
        jsonl.push_str(&String::from_utf8(out.stdout).unwrap());
    }
    std::fs::write(dir.join("sim.jsonl"), &jsonl).unwrap();
    ok(&seamark(
        &[
            "report",
            "--truth",
            "sim/truth.json",
            "--out",
            "rep",
            "sim.jsonl",
        ],
        &dir,
    ));
    // The table, recomputed here from the truth and the records.
    let truth: Value = serde_json::from_str(&read(&dir.join("sim/truth.json"))).unwrap();
    let records: Vec<Value> = jsonl
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let csv = read(&dir.join("rep/detections.csv"));
    let mut rows = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], "sim");
        let (method, id): (&str, u64) = (f[1], f[2].parse().unwrap());
        let (mut frames, mut detected) = (0, 0);
        for img in truth["images"].as_array().unwrap() {
            let file = img["file"].as_str().unwrap();
            if !img["markers"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m["id"] == id)
            {
                continue;
            }
            frames += 1;
            let rec = records
                .iter()
                .find(|r| r["method"] == method && r["path"].as_str().unwrap().ends_with(file))
                .unwrap();
            if rec["markers"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m["id"] == id)
            {
                detected += 1;
            }
        }
        assert_eq!(
            (
                f[3].parse::<usize>().unwrap(),
                f[4].parse::<usize>().unwrap()
            ),
            (frames, detected),
            "{line}"
        );
        rows += 1;
    }
    assert!(rows >= 3, "{csv}");
    let time = read(&dir.join("rep/time.csv"));
    assert_eq!(time.lines().count(), 4, "{time}");
    assert!(check_figures(&dir.join("rep")) >= 7);
    let html = read(&dir.join("rep/report.html"));
    assert!(html.matches("<svg").count() >= 7);
    assert!(
        html.contains("sim/truth.json"),
        "the counting rule names the truth"
    );
    std::fs::remove_dir_all(&dir).ok();
}
