//! `seamark detect` end to end: the binary against OpenCV's goldens, its flags, its errors, and
//! the batch behaviour of issue 6 (directories with bad files, y4m streams, CSV, annotation,
//! summaries, --jobs).

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

use crate::common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

fn seamark(args: &[&str]) -> Output {
    common::seamark_cli()
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("run seamark")
}

fn records(out: &Output) -> Vec<Value> {
    String::from_utf8(out.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad JSON line {l}: {e}")))
        .collect()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A fresh empty directory under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    common::empty_temp_dir(name)
}

fn golden(fixture: &str) -> Value {
    let p = common::root().join(format!("tests/fixtures/golden/detect/{fixture}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The record's markers equal OpenCV's (ids in order, corners as float32).
fn assert_markers(record: &Value, want: &Value, what: &str) {
    let got = record["markers"].as_array().unwrap();
    let ids: Vec<u64> = got.iter().map(|m| m["id"].as_u64().unwrap()).collect();
    let want_ids: Vec<u64> = want["ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(ids, want_ids, "{what}: ids");
    for (m, w) in got.iter().zip(want["corners"].as_array().unwrap()) {
        for c in 0..4 {
            for a in 0..2 {
                let g = m["corners"][c][a].as_f64().unwrap() as f32;
                let e = w[c][a].as_f64().unwrap() as f32;
                assert_eq!(g.to_bits(), e.to_bits(), "{what}: corner {c}");
            }
        }
    }
}

const PNG_FIXTURES: [(&str, &str); 3] = [
    (
        "tests/fixtures/images/synthetic/air_1080p_10.png",
        "air_1080p_10",
    ),
    ("tests/fixtures/images/synthetic/uw_blur.png", "uw_blur"),
    (
        "tests/fixtures/images/synthetic/mixed_normal_inverted.png",
        "mixed_normal_inverted",
    ),
];

#[test]
fn detect_flags_give_opencvs_results() {
    for (path, name) in PNG_FIXTURES {
        let g = golden(name);
        let dict = g["dictionary"].as_str().unwrap();
        let cases: [(&[&str], &str); 6] = [
            (&[], "default"),
            (&["--inverted"], "inverted"),
            (&["--refine", "contour"], "contour"),
            (&["--inverted", "--refine", "subpix"], "inverted_subpix"),
            (
                &[
                    "--aruco3",
                    "--param",
                    "minMarkerLengthRatioOriginalImg=0.02",
                ],
                "aruco3_ratio002",
            ),
            // --params then --param: OpenCV's file lacks validBitIdThreshold, which the set has.
            (
                &[
                    "--params",
                    "tests/fixtures/params/bits_misc.yml",
                    "--param",
                    "validBitIdThreshold=0.4",
                ],
                "bits_misc",
            ),
        ];
        for (flags, set) in cases {
            let mut args = vec!["detect", "--dict", dict];
            args.extend_from_slice(flags);
            args.push(path);
            let out = seamark(&args);
            assert!(out.status.success(), "{name} {flags:?}: {}", stderr(&out));
            let r = records(&out);
            assert_eq!(r.len(), 1);
            assert_eq!(
                (r[0]["width"].as_u64(), r[0]["height"].as_u64()),
                (g["width"].as_u64(), g["height"].as_u64())
            );
            assert_eq!(r[0]["method"], "none");
            assert!(r[0]["threshold"].is_null());
            assert_markers(&r[0], &g["sets"][set], &format!("{name} {flags:?}"));
        }
        // The paper's methods.
        for (method, key) in [("clahe", "clahe"), ("normalize", "normalize")] {
            let out = seamark(&["detect", "--dict", dict, "--method", method, path]);
            let r = records(&out);
            assert_eq!(r[0]["method"], method);
            assert_markers(
                &r[0],
                &g["methods"][key],
                &format!("{name} --method {method}"),
            );
        }
        let it = &g["methods"]["iterative"];
        for (select, t, key) in [
            ("first", &it["first"], "at_first"),
            ("middle", &it["middle"], "at_middle"),
        ] {
            let out = seamark(&[
                "detect",
                "--dict",
                dict,
                "--method",
                "iterative",
                "--select",
                select,
                path,
            ]);
            let r = records(&out);
            assert_eq!(r[0]["method"], "iterative");
            assert_eq!(&r[0]["threshold"], t, "{name} --select {select}");
            assert_markers(
                &r[0],
                &it[key],
                &format!("{name} --method iterative --select {select}"),
            );
        }
    }
}

#[test]
fn bad_arguments_are_clear_errors_with_status_2() {
    let img = PNG_FIXTURES[1].0;
    let cases: [(&[&str], &str); 9] = [
        (&["detect", "--dict", "8x8_50", img], "aruco_mip_36h12"),
        (
            &["detect", "--dict", "4x4_50", "no/such/file.png"],
            "no/such/file.png",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--param",
                "adaptiveThreshWinSizeMn=3",
                img,
            ],
            "adaptiveThreshWinSizeMn",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--param",
                "adaptiveThreshWinSizeMin=x",
                img,
            ],
            "adaptiveThreshWinSizeMin",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--param",
                "adaptiveThreshWinSizeMin=2",
                img,
            ],
            "at least 3",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--params",
                "tests/fixtures/cameras/malformed/missing_camera_matrix.yml",
                img,
            ],
            "missing_camera_matrix.yml",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--camera",
                "tests/fixtures/cameras/opencv/fixture_1920x1080.yml",
                img,
            ],
            "--marker-length",
        ),
        (
            &[
                "detect",
                "--dict",
                "4x4_50",
                "--camera",
                "tests/fixtures/cameras/malformed/camera_matrix_3x4.yml",
                "--marker-length",
                "0.1",
                img,
            ],
            "camera_matrix_3x4.yml",
        ),
        (
            &["detect", "--dict", "4x4_50", "--method", "sharpen", img],
            "sharpen",
        ),
    ];
    for (args, needle) in cases {
        let out = seamark(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            out.stdout.is_empty(),
            "{args:?}: no record before the run starts"
        );
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn directory_with_good_and_bad_files() {
    let dir = temp_dir("mixed");
    let good = ["uw_blur.png", "air_small_odd.png"];
    for g in good {
        std::fs::copy(
            common::root()
                .join("tests/fixtures/images/synthetic")
                .join(g),
            dir.join(g),
        )
        .unwrap();
    }
    let png = std::fs::read(dir.join("uw_blur.png")).unwrap();
    std::fs::write(dir.join("b_truncated.png"), &png[..png.len() / 3]).unwrap();
    std::fs::write(dir.join("c_not_an_image.jpg"), b"this is not a JPEG").unwrap();
    std::fs::write(dir.join("d_empty.tif"), b"").unwrap();
    std::fs::write(dir.join("e_bad_header.y4m"), b"YUV4MPEG2 W0 H10\nFRAME\n").unwrap();
    std::fs::write(dir.join("notes.txt"), b"ignored: not an image extension").unwrap();
    let out = seamark(&["detect", "--dict", "4x4_50", "-q", dir.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a failed input makes the status 2"
    );
    let r = records(&out);
    let paths: Vec<String> = r
        .iter()
        .map(|v| {
            v["path"]
                .as_str()
                .unwrap()
                .rsplit('/')
                .next()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(
        paths,
        [
            "air_small_odd.png",
            "b_truncated.png",
            "c_not_an_image.jpg",
            "d_empty.tif",
            "e_bad_header.y4m",
            "uw_blur.png"
        ],
        "sorted order, the .txt skipped"
    );
    for v in &r[1..5] {
        assert!(v["error"].as_str().is_some_and(|e| !e.is_empty()), "{v}");
        let p = v["path"].as_str().unwrap();
        assert!(
            stderr(&out).contains(p),
            "stderr names {p}: {}",
            stderr(&out)
        );
    }
    for (v, name) in [(&r[0], "air_small_odd"), (&r[5], "uw_blur")] {
        assert!(v.get("error").is_none_or(Value::is_null), "{v}");
        assert_markers(v, &golden(name)["sets"]["default"], name);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Y planes of samples/clip.y4m as gray PNG stills.
fn clip_frames_as_stills(dir: &Path) -> usize {
    let file = std::fs::File::open(common::root().join("samples/clip.y4m")).unwrap();
    let mut reader = seamark::y4m::Y4mReader::new(std::io::BufReader::new(file)).unwrap();
    let mut n = 0;
    while let Some(frame) = reader.read_frame().unwrap() {
        frame
            .luma
            .save(dir.join(format!("frame_{:03}.png", frame.index)))
            .unwrap();
        n += 1;
    }
    n
}

#[test]
fn y4m_frames_give_the_same_markers_as_stills() {
    let dir = temp_dir("stills");
    let n = clip_frames_as_stills(&dir);
    assert_eq!(n, 16);
    let video = records(&seamark(&iterative_args(&["samples/clip.y4m"])));
    let stills = records(&seamark(&iterative_args(&[dir.to_str().unwrap()])));
    assert_eq!(video.len(), 16);
    assert_eq!(stills.len(), 16);
    let mut total = 0;
    for (k, (v, s)) in video.iter().zip(&stills).enumerate() {
        assert_eq!(v["frame"].as_u64(), Some(k as u64));
        assert!(
            (v["time_s"].as_f64().unwrap() - k as f64 / 15.0).abs() < 1e-9,
            "F15:1"
        );
        assert_eq!(v["markers"], s["markers"], "frame {k}");
        assert_eq!(v["threshold"], s["threshold"], "frame {k}");
        total += v["markers"].as_array().unwrap().len();
    }
    assert!(
        total >= 24,
        "the clip's two markers are found in most frames ({total})"
    );
    // The same stream from standard input, every 4th frame.
    let clip = std::fs::read(common::root().join("samples/clip.y4m")).unwrap();
    let mut child = common::seamark_cli()
        .args(iterative_args(&["--every", "4", "-"]))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(&clip).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let piped = records(&out);
    assert_eq!(
        piped
            .iter()
            .map(|v| v["frame"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        [0, 4, 8, 12]
    );
    for v in &piped {
        let k = v["frame"].as_u64().unwrap() as usize;
        assert_eq!(v["path"], "-");
        assert_eq!(v["markers"], video[k]["markers"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn without_elapsed(out: &Output) -> Vec<Value> {
    records(out)
        .into_iter()
        .map(|mut v| {
            v.as_object_mut().unwrap().remove("elapsed_ms");
            v
        })
        .collect()
}

#[test]
fn csv_annotations_summary_and_jobs() {
    let dir = temp_dir("outputs");
    let ann = dir.join("annotated");
    let summary = dir.join("summary.json");
    let jsonl = detect_iterative(&[
        "--annotate",
        ann.to_str().unwrap(),
        "--summary-json",
        summary.to_str().unwrap(),
        "samples/",
    ]);
    assert!(jsonl.status.success(), "{}", stderr(&jsonl));
    let r = records(&jsonl);
    assert_eq!(r.len(), 4 + 16);
    let markers: usize = r
        .iter()
        .map(|v| v["markers"].as_array().unwrap().len())
        .sum();
    // CSV: a header, then one row per marker.
    let csv = seamark(&iterative_args(&["--format", "csv", "samples/"]));
    let text = String::from_utf8(csv.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("path,frame,time_s,method,threshold,id,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len() - 1, markers);
    // Annotated images: one per still, one per frame, same size as the input.
    let mut names: Vec<String> = std::fs::read_dir(&ann)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names.len(), 20, "{names:?}");
    assert!(
        names
            .iter()
            .all(|n| n.ends_with(".png") && !n.starts_with('.')),
        "{names:?}"
    );
    let first = image::open(ann.join(&names[0])).unwrap();
    assert_eq!((first.width(), first.height()), (320, 240));
    // The summary: per id, the items it was detected in and their share of processed items.
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(
        (
            s["inputs"].as_u64(),
            s["items"].as_u64(),
            s["failures"].as_u64()
        ),
        (Some(5), Some(20), Some(0))
    );
    assert_eq!(
        (
            s["images"].as_u64(),
            s["video_frames"].as_u64(),
            s["processed"].as_u64()
        ),
        (Some(4), Some(16), Some(20))
    );
    let per_id = s["markers"].as_array().unwrap();
    for entry in per_id {
        let id = entry["id"].as_u64().unwrap();
        let n = r
            .iter()
            .filter(|v| {
                v["markers"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|m| m["id"].as_u64() == Some(id))
            })
            .count();
        assert_eq!(entry["detected"].as_u64(), Some(n as u64), "id {id}");
        assert!(
            (entry["percent"].as_f64().unwrap() - 100.0 * n as f64 / 20.0).abs() < 1e-9,
            "id {id}"
        );
    }
    let ids: std::collections::BTreeSet<u64> = r
        .iter()
        .flat_map(|v| {
            v["markers"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| m["id"].as_u64().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(per_id.len(), ids.len());
    // --jobs 1 and 2 give the same records in the same order.
    let one = seamark(&iterative_args(&["--jobs", "1", "samples/"]));
    assert_eq!(without_elapsed(&one), without_elapsed(&jsonl));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn poses_with_a_camera_file_and_from_exif() {
    let cam = "tests/fixtures/cameras/opencv/fixture_1920x1080.yml";
    let out = seamark(&[
        "detect",
        "--dict",
        "6x6_250",
        "--camera",
        cam,
        "--marker-length",
        "0.1",
        PNG_FIXTURES[0].0,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = &records(&out)[0];
    let poses: Vec<&Value> = r["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| &m["pose"])
        .collect();
    assert_eq!(poses.len(), 9);
    // OpenCV's poses of the same detections (golden/pose/detections.json).
    let detections: Vec<Value> = serde_json::from_str(
        &std::fs::read_to_string(common::root().join("tests/fixtures/golden/pose/detections.json"))
            .unwrap(),
    )
    .unwrap();
    for (m, pose) in r["markers"].as_array().unwrap().iter().zip(&poses) {
        let name = format!("air_1080p_10/default/{}", m["id"]);
        let want = detections
            .iter()
            .find(|d| d["name"] == name)
            .unwrap_or_else(|| panic!("{name}"));
        for (k, best) in [(0, &pose["tvec"]), (1, &pose["alternative"]["tvec"])] {
            for a in 0..3 {
                let e = want["ippe_square"][k]["tvec"][a].as_f64().unwrap();
                assert!(
                    (best[a].as_f64().unwrap() - e).abs() <= 1e-6 * e.abs().max(1e-3),
                    "{name} solution {k}"
                );
            }
        }
        let q = pose["quaternion"].as_array().unwrap();
        let norm: f64 = q.iter().map(|v| v.as_f64().unwrap().powi(2)).sum();
        assert!((norm - 1.0).abs() < 1e-9);
        let t: Vec<f64> = pose["tvec"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(
            (pose["distance"].as_f64().unwrap() - (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt())
                .abs()
                < 1e-12
        );
        let ambiguity = pose["ambiguity"].as_f64().unwrap();
        let ratio = pose["reprojection_error"].as_f64().unwrap()
            / pose["alternative"]["reprojection_error"].as_f64().unwrap();
        assert!((ambiguity - ratio).abs() < 1e-9 * ratio.max(1.0));
    }
    // --pose iterative reports SOLVEPNP_ITERATIVE, with no alternative.
    let out = seamark(&[
        "detect",
        "--dict",
        "6x6_250",
        "--camera",
        cam,
        "--marker-length",
        "0.1",
        "--pose",
        "iterative",
        PNG_FIXTURES[0].0,
    ]);
    let r = &records(&out)[0];
    let m0 = &r["markers"][0];
    assert!(m0["pose"]["alternative"].is_null() || m0["pose"].get("alternative").is_none());
    // A camera for another image size is reported and not used.
    let out = seamark(&[
        "detect",
        "--dict",
        "4x4_50",
        "--camera",
        cam,
        "--marker-length",
        "0.1",
        PNG_FIXTURES[1].0,
    ]);
    let r = &records(&out)[0];
    assert!(
        r["markers"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| m.get("pose").is_none_or(Value::is_null))
    );
    assert!(
        r.to_string().contains("1920") && r.to_string().contains("pose skipped"),
        "{r}"
    );
    // No camera file: EXIF intrinsics, said so in the record; none without EXIF.
    let out = seamark(&[
        "detect",
        "--dict",
        "4x4_50",
        "--marker-length",
        "0.1",
        "tests/fixtures/images/exif/exif_camera.jpg",
        PNG_FIXTURES[1].0,
    ]);
    let r = records(&out);
    assert!(
        r[0]["intrinsics"].as_str().unwrap().starts_with("exif:"),
        "{}",
        r[0]
    );
    assert!(r[0]["markers"][0]["pose"]["tvec"].is_array());
    assert!(r[1].to_string().contains("pose skipped"), "{}", r[1]);
}

#[test]
fn underwater_method_on_the_samples_matches_their_truth() {
    let out = seamark(&[
        "detect",
        "--method",
        "underwater",
        "--dict",
        "4x4_50",
        "samples/",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let truth: Value = serde_json::from_str(
        &std::fs::read_to_string(common::root().join("samples/truth.json")).unwrap(),
    )
    .unwrap();
    let recs = records(&out);
    let mut matched = 0;
    let mut total = 0;
    for r in recs.iter().filter(|r| r.get("markers").is_some()) {
        assert_eq!(r["method"], "underwater");
        assert!(r["threshold"].is_null());
        let name = r["path"].as_str().unwrap().trim_start_matches("samples/");
        let entry = &truth["images"][name];
        // Stills: a list of markers; clips: one list per frame.
        let want = match r.get("frame").and_then(Value::as_u64) {
            Some(f) => &entry[f as usize],
            None => entry,
        };
        let want = want
            .as_array()
            .unwrap_or_else(|| panic!("no truth for {name}"));
        total += want.len();
        for m in r["markers"].as_array().unwrap() {
            let c: Vec<[f64; 2]> = serde_json::from_value(m["corners"].clone()).unwrap();
            let hit = want.iter().any(|t| {
                let tc: Vec<[f64; 2]> = serde_json::from_value(t["corners"].clone()).unwrap();
                t["id"] == m["id"]
                    && (0..4).any(|s| {
                        (0..4)
                            .map(|i| {
                                let (a, b) = (c[i], tc[(i + s) % 4]);
                                (a[0] - b[0]).hypot(a[1] - b[1])
                            })
                            .sum::<f64>()
                            / 4.0
                            <= 1.0
                    })
            });
            assert!(hit, "{name}: {m} is not in the truth (within 1 px)");
            matched += 1;
        }
    }
    // The samples are the README's demonstration: the method finds most of their markers.
    assert!(matched * 10 >= total * 8, "{matched} of {total} markers");
}

/// `detect --read color` detects on `cvtColor(imread(IMREAD_COLOR), COLOR_BGR2GRAY)` of a JPEG:
/// the markers equal the library's on that read (and the default read is `grayscale`).
#[test]
fn read_flag_chooses_the_opencv_read_of_the_file() {
    use seamark::decode::{DecodeParams, Read, decode_with};
    let fixtures = common::fixtures();
    // A real colour photograph of markers, whose two reads differ.
    let f = fixtures
        .iter()
        .find(|f| f.name == "real_opencv_contrib_singlemarkersoriginal")
        .expect("fixture");
    let dict = f.dictionary.clone().unwrap();
    let bytes = std::fs::read(f.path()).unwrap();
    let read_as = |read| {
        let params = DecodeParams {
            read: Some(read),
            ..DecodeParams::default()
        };
        decode_with(&bytes, &params).unwrap().image
    };
    assert_ne!(
        read_as(Read::Color),
        read_as(Read::Grayscale),
        "{}: the reads differ",
        f.name
    );
    let path = f.path();
    let path = path.to_str().unwrap();
    for (flag, read) in [
        (Some("color"), Read::Color),
        (Some("grayscale"), Read::Grayscale),
        (None, Read::Grayscale),
    ] {
        let mut args = vec!["detect", "--dict", dict.as_str()];
        if let Some(flag) = flag {
            args.extend(["--read", flag]);
        }
        args.push(path);
        let out = seamark(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let recs = records(&out);
        let gray = read_as(read);
        let dictionary = seamark::PredefinedDictionary::from_name(&dict)
            .unwrap()
            .get();
        let detector =
            seamark::Detector::new(dictionary, seamark::DetectorParameters::default()).unwrap();
        let want = detector.detect(&gray).unwrap();
        assert!(!want.markers.is_empty(), "{}: markers found", f.name);
        let got = recs[0]["markers"].as_array().unwrap();
        assert_eq!(got.len(), want.markers.len(), "{} {flag:?}", f.name);
        for (g, w) in got.iter().zip(&want.markers) {
            assert_eq!(
                g["id"].as_u64(),
                Some(u64::from(w.id)),
                "{} {flag:?}",
                f.name
            );
            let corners: Vec<f64> = g["corners"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|c| c.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
                .collect();
            let expected: Vec<f64> = w
                .corners
                .iter()
                .flat_map(|c| [f64::from(c[0]), f64::from(c[1])])
                .collect();
            assert_eq!(corners, expected, "{} {flag:?}", f.name);
        }
    }
}

/// The header line and the frames (`FRAME` line and planes) of samples/clip.y4m (4:2:0).
fn clip_parts() -> (Vec<u8>, Vec<Vec<u8>>) {
    let clip = std::fs::read(common::root().join("samples/clip.y4m")).unwrap();
    let header_end = clip.iter().position(|&b| b == b'\n').unwrap() + 1;
    let frame_len = "FRAME\n".len() + 320 * 240 * 3 / 2;
    let frames: Vec<Vec<u8>> = clip[header_end..]
        .chunks(frame_len)
        .map(<[u8]>::to_vec)
        .collect();
    assert!(
        frames
            .iter()
            .all(|f| f.len() == frame_len && f.starts_with(b"FRAME\n"))
    );
    (clip[..header_end].to_vec(), frames)
}

#[test]
fn each_frames_record_is_on_stdout_before_the_next_frame_arrives() {
    // A camera slower than detection: frame k's record must be readable before frame k+1 is
    // written (records are flushed one by one), and --realtime drops nothing then.
    use std::io::{BufRead, BufReader, Write};
    let (header, frames) = clip_parts();
    let dir = temp_dir("live");
    for realtime in [false, true] {
        let summary = dir.join(format!("summary-{realtime}.json"));
        let mut cmd = common::seamark_cli();
        cmd.args(["detect", "--dict", "4x4_50", "-q", "--summary-json"])
            .arg(&summary);
        if realtime {
            cmd.arg("--realtime");
        }
        let mut child = cmd
            .arg("-")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let (tx, rx) = std::sync::mpsc::channel();
        let lines = std::thread::spawn(move || {
            for line in stdout.lines() {
                let _ = tx.send(line.unwrap());
            }
        });
        stdin.write_all(&header).unwrap();
        for (k, frame) in frames.iter().take(5).enumerate() {
            stdin.write_all(frame).unwrap();
            stdin.flush().unwrap();
            // Generous: emulated targets are slow; the point is that it comes before frame k+1.
            let line = rx
                .recv_timeout(std::time::Duration::from_secs(300))
                .unwrap_or_else(|_| panic!("no record for frame {k} (realtime {realtime})"));
            let v: Value = serde_json::from_str(&line).unwrap();
            assert_eq!(v["frame"], k as u64, "realtime {realtime}: {line}");
            assert!(v["markers"].is_array(), "{line}");
        }
        drop(stdin);
        assert!(child.wait().unwrap().success());
        lines.join().unwrap();
        let s: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        assert_eq!(
            (s["video_frames"].as_u64(), s["dropped"].as_u64()),
            (Some(5), Some(0))
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn realtime_keeps_up_with_a_fast_stream_and_a_closed_stdout_ends_cleanly() {
    use std::io::{BufRead, BufReader, Read, Write};
    let (header, frames) = clip_parts();
    // The whole clip at pipe speed, eight times over (160 frames) with one worker: detection
    // falls behind, so frames are dropped, yet every record is in order and the last frame is
    // processed.
    let mut stream = header.clone();
    for _ in 0..8 {
        for f in &frames {
            stream.extend_from_slice(f);
        }
    }
    let n = 8 * frames.len() as u64;
    let dir = temp_dir("realtime");
    let summary = dir.join("summary.json");
    let mut child = common::seamark_cli()
        .args(["detect", "--dict", "4x4_50", "-q", "-j", "1", "--realtime"])
        .arg("--summary-json")
        .arg(&summary)
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let bytes = stream.clone();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes));
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    assert!(child.wait().unwrap().success());
    writer.join().unwrap().unwrap();
    let frames_seen: Vec<u64> = out
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["frame"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(
        frames_seen.windows(2).all(|f| f[0] < f[1]),
        "{frames_seen:?}"
    );
    assert_eq!(
        frames_seen.last(),
        Some(&(n - 1)),
        "the newest frame is processed"
    );
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let dropped = s["dropped"].as_u64().unwrap();
    assert_eq!(frames_seen.len() as u64 + dropped, n, "{s}");

    // A reader that goes away after one record (`| head -1`): the run ends at once, status 0,
    // nothing on stderr.
    let mut child = common::seamark_cli()
        .args(["detect", "--dict", "4x4_50", "-q", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        // Fails with a broken pipe once seamark has stopped: that is expected.
        let _ = stdin.write_all(&stream);
    });
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("\"frame\":0"), "{first}");
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stderr(&out), "");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn max_pixels_refuses_bombs_and_big_frames_before_decoding() {
    let dir = temp_dir("max-pixels");
    // A 1×1 PGM whose header claims 50000×50000: an error record, the other file goes on.
    std::fs::write(dir.join("a_bomb.pgm"), b"P5\n50000 50000\n255\n\0").unwrap();
    std::fs::copy(
        common::root().join("tests/fixtures/images/formats/fmt_pgm.pgm"),
        dir.join("b_good.pgm"),
    )
    .unwrap();
    let out = seamark(&["detect", "--dict", "4x4_50", "-q", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let recs = records(&out);
    assert_eq!(recs.len(), 2);
    let e = recs[0]["error"].as_str().unwrap();
    assert!(
        e.contains("50000x50000 is 2500000000 pixels, over the limit of 134217728 pixels"),
        "{e}"
    );
    assert!(recs[1]["markers"].is_array());
    // A lower limit refuses the clip's 320×240 frames from the stream header.
    let out = seamark(&[
        "detect",
        "--dict",
        "4x4_50",
        "-q",
        "--max-pixels",
        "70000",
        "samples/clip.y4m",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let recs = records(&out);
    assert_eq!(recs.len(), 1, "{recs:?}");
    assert!(
        recs[0]["error"]
            .as_str()
            .unwrap()
            .contains("(76800 pixels) exceeds the limit of 70000"),
        "{:?}",
        recs[0]
    );
    let out = seamark(&[
        "detect",
        "--dict",
        "4x4_50",
        "-q",
        "--max-pixels",
        "76800",
        "samples/clip.y4m",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // A camera file larger than the text limit is refused unread (a sparse 17 MiB file).
    let big = dir.join("huge.yml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let out = seamark(&[
        "detect",
        "--dict",
        "4x4_50",
        "-q",
        "--camera",
        big.to_str().unwrap(),
        "--marker-length",
        "0.1",
        "samples/clip.y4m",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out)
            .contains("the file is too large (17825792 bytes, the limit is 16777216 bytes)"),
        "{}",
        stderr(&out)
    );
    // preprocess has the same limit.
    let out = seamark(&[
        "preprocess",
        "invert",
        "--max-pixels",
        "10",
        dir.join("b_good.pgm").to_str().unwrap(),
        dir.join("out.png").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("over the limit of 10 pixels"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `detect --dict 4x4_50 --method iterative -q`, then `args`: the samples' sweep most tests here
/// run.
fn iterative_args<'a>(args: &[&'a str]) -> Vec<&'a str> {
    let mut all = vec!["detect", "--dict", "4x4_50", "--method", "iterative", "-q"];
    all.extend_from_slice(args);
    all
}

/// `seamark detect --dict 4x4_50 --method iterative -q --jobs 2`, then `args`.
fn detect_iterative(args: &[&str]) -> Output {
    seamark(&iterative_args(&[&["--jobs", "2"], args].concat()))
}

#[test]
fn shards_of_the_samples_add_up_to_one_run() {
    let one = detect_iterative(&["samples/"]);
    assert!(one.status.success(), "{}", stderr(&one));
    let want = without_elapsed(&one);
    assert_eq!(want.len(), 16 + 4);
    let markers: usize = want
        .iter()
        .map(|v| v["markers"].as_array().unwrap().len())
        .sum();
    assert!(markers >= 24, "the samples hold markers ({markers})");
    let dir = temp_dir("shards");
    for n in 1..=3u64 {
        let mut got = Vec::new();
        let mut clip_shards = 0;
        for i in 0..n {
            let summary = dir.join(format!("summary_{i}_of_{n}.json"));
            let out = detect_iterative(&[
                "--shard",
                &format!("{i}/{n}"),
                "--summary-json",
                summary.to_str().unwrap(),
                "samples/",
            ]);
            assert!(out.status.success(), "{i}/{n}: {}", stderr(&out));
            let records = without_elapsed(&out);
            assert!(!records.is_empty(), "shard {i}/{n} has work");
            if records.iter().any(|r| r["path"] == "samples/clip.y4m") {
                clip_shards += 1;
            }
            let s: Value =
                serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
            assert_eq!(s["shard"], serde_json::json!({"index": i, "count": n}));
            assert_eq!(s["frames"], Value::Null);
            assert_eq!(s["items"], records.len());
            got.extend(records);
        }
        // The shards' records in shard order are one run's, in its order; sorted by (path,
        // frame) as one run sorts its inputs, they are the same too.
        assert_eq!(got, want, "{n} shards");
        let key = |v: &Value| (v["path"].as_str().unwrap().to_string(), v["frame"].as_u64());
        let mut sorted = got.clone();
        sorted.sort_by_key(key);
        assert_eq!(sorted, want, "{n} shards");
        // The clip (16 of the 20 items) is split by frame ranges between the shards.
        assert_eq!(clip_shards, n, "{n} shards");
    }
    // Shard 0 of 2 takes frames 0 to 9 of the clip, and says so.
    let summary = dir.join("s.json");
    let out = detect_iterative(&[
        "--shard",
        "0/2",
        "--summary",
        "--summary-json",
        summary.to_str().unwrap(),
        "samples/",
    ]);
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(
        s["videos"],
        serde_json::json!([{"path": "samples/clip.y4m", "start": 0, "end": 10}])
    );
    assert!(
        stderr(&out).contains("shard         0/2"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frames_select_a_range_and_ranges_of_a_job_array_reunite() {
    let whole = without_elapsed(&detect_iterative(&["samples/clip.y4m"]));
    assert_eq!(whole.len(), 16);
    let frames = |records: &[Value]| -> Vec<u64> {
        records
            .iter()
            .map(|v| v["frame"].as_u64().unwrap())
            .collect()
    };
    for (range, want) in [
        ("3..7", (3..7).collect::<Vec<u64>>()),
        ("..4", (0..4).collect()),
        ("13..", (13..16).collect()),
        ("5..5", vec![]),
        ("0..100", (0..16).collect()),
    ] {
        let out = detect_iterative(&["--frames", range, "samples/clip.y4m"]);
        assert!(out.status.success(), "{range}: {}", stderr(&out));
        let got = without_elapsed(&out);
        assert_eq!(frames(&got), want, "{range}");
        for v in &got {
            let k = v["frame"].as_u64().unwrap();
            assert_eq!(*v, whole[k as usize], "{range}: frame {k}");
            assert!((v["time_s"].as_f64().unwrap() - k as f64 / 15.0).abs() < 1e-9);
        }
    }
    // --every counts from frame 0, within the range.
    let out = detect_iterative(&["--frames", "3..", "--every", "4", "samples/clip.y4m"]);
    assert_eq!(frames(&without_elapsed(&out)), [4, 8, 12]);
    // A job array that splits the clip by hand: the ranges' records are the clip's.
    let mut reunited = Vec::new();
    for range in ["0..5", "5..11", "11.."] {
        reunited.extend(without_elapsed(&detect_iterative(&[
            "--frames",
            range,
            "samples/clip.y4m",
        ])));
    }
    assert_eq!(reunited, whole);
    // Standard input, read through to the range.
    let clip = std::fs::read(common::root().join("samples/clip.y4m")).unwrap();
    let mut child = common::seamark_cli()
        .args(iterative_args(&["--frames", "10..12", "-"]))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    // The run stops reading after frame 11: a closed pipe is not an error here.
    let _ = child.stdin.take().unwrap().write_all(&clip);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let piped = without_elapsed(&out);
    assert_eq!(frames(&piped), [10, 11]);
    for v in &piped {
        assert_eq!(v["path"], "-");
        assert_eq!(
            v["markers"],
            whole[v["frame"].as_u64().unwrap() as usize]["markers"]
        );
    }
    // Still images are not affected by --frames; a range past the clip's end is a note.
    let out = detect_iterative(&["--frames", "20..", "samples/"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let got = without_elapsed(&out);
    assert_eq!(got.len(), 4);
    assert!(got.iter().all(|v| v["frame"].is_null()));
    assert!(
        stderr(&out).contains("samples/clip.y4m: no frame in 20..: the stream has 16 frames"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn shard_and_frames_errors_are_clear() {
    let cases: [(&[&str], &str); 11] = [
        (
            &["--shard", "3/3"],
            "shard index 3 is out of range for 3 shards",
        ),
        (&["--shard", "0/0"], "the shard count N must be at least 1"),
        (&["--shard", "two/4"], "`two` is not a whole number"),
        (&["--shard", "1"], "expected I/N"),
        (&["--shard", "/4"], "is the variable set"),
        (&["--shard", "1/-2"], "`-2` is not a whole number"),
        (&["--frames", "9..3"], "the start 9 is after the end 3"),
        (&["--frames", "5"], "expected A..B"),
        (&["--frames", "1..x"], "`x` is not a frame number"),
        (&["--shard", "0/2", "-"], "`-` (standard input) is not one"),
        (
            &["--shard", "0/2", "--realtime"],
            "--shard cannot be used with --realtime",
        ),
    ];
    for (args, needle) in cases {
        let mut all = vec!["detect", "--dict", "4x4_50", "-q"];
        all.extend_from_slice(args);
        all.push("samples/clip.y4m");
        let out = seamark(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let err = stderr(&out);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
