//! The `seamark preprocess` command: every operation writes the PNG the library computes, bad
//! parameters exit with status 2 and a message, nothing is left behind on failure.

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

use crate::common;

use image::GrayImage;
use seamark::preprocess as pp;
use std::path::{Path, PathBuf};
use std::process::Output;

fn seamark(args: &[&str]) -> Output {
    common::run_seamark(args)
}

fn fixture(name: &str) -> PathBuf {
    let f = common::fixtures()
        .into_iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("no fixture {name}"));
    f.path()
}

fn scratch_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seamark-cli-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_png(path: &Path) -> GrayImage {
    match image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
        image::DynamicImage::ImageLuma8(g) => g,
        other => panic!("{}: not 8-bit gray: {:?}", path.display(), other.color()),
    }
}

fn decoded(path: &Path) -> GrayImage {
    seamark::decode::decode(&std::fs::read(path).unwrap())
        .unwrap()
        .image
}

#[test]
fn every_operation_writes_the_library_result() {
    let dir = scratch_dir("ops");
    // A colour PNG and a rotated JPEG (EXIF orientation 6): decoding is part of the command.
    for input in [
        fixture("real_dt_apriltags_test_image"),
        fixture("exif_orientation_6"),
    ] {
        let g = decoded(&input);
        let cases: Vec<(Vec<&str>, GrayImage)> = vec![
            (vec!["gray"], g.clone()),
            (
                vec!["clahe"],
                pp::clahe(&g, &pp::ClaheParams::default()).unwrap(),
            ),
            (
                vec!["clahe", "--clip-limit", "2.5", "--tiles", "4x6"],
                pp::clahe(
                    &g,
                    &pp::ClaheParams {
                        clip_limit: 2.5,
                        tiles_x: 4,
                        tiles_y: 6,
                    },
                )
                .unwrap(),
            ),
            (
                vec!["normalize"],
                pp::min_max_normalize(&g, &pp::NormalizeParams::default()).unwrap(),
            ),
            (
                vec!["normalize", "--alpha", "-20", "--beta", "100"],
                pp::min_max_normalize(
                    &g,
                    &pp::NormalizeParams {
                        alpha: -20.0,
                        beta: 100.0,
                    },
                )
                .unwrap(),
            ),
            (vec!["invert"], pp::invert(&g)),
            (
                vec!["blur"],
                pp::box_blur(&g, &pp::BlurParams::square(3)).unwrap(),
            ),
            (
                vec!["blur", "--ksize", "7"],
                pp::box_blur(&g, &pp::BlurParams::square(7)).unwrap(),
            ),
            (
                vec!["blur", "--ksize", "3x5"],
                pp::box_blur(
                    &g,
                    &pp::BlurParams {
                        kernel_width: 3,
                        kernel_height: 5,
                    },
                )
                .unwrap(),
            ),
            (
                vec!["threshold", "--value", "100"],
                pp::threshold(
                    &g,
                    &pp::ThresholdParams {
                        thresh: 100.0,
                        inverse: false,
                    },
                )
                .unwrap(),
            ),
            (
                vec!["threshold", "--value", "100", "--inverse"],
                pp::threshold(
                    &g,
                    &pp::ThresholdParams {
                        thresh: 100.0,
                        inverse: true,
                    },
                )
                .unwrap(),
            ),
            (
                vec!["otsu"],
                pp::otsu(&g, &pp::OtsuParams { inverse: false }).1,
            ),
            (
                vec!["otsu", "--inverse"],
                pp::otsu(&g, &pp::OtsuParams { inverse: true }).1,
            ),
            (
                vec![
                    "adaptive-threshold",
                    "--block",
                    "23",
                    "--c",
                    "-3",
                    "--inverse",
                ],
                pp::adaptive_threshold(
                    &g,
                    &pp::AdaptiveThresholdParams {
                        block_size: 23,
                        c: -3.0,
                        inverse: true,
                    },
                )
                .unwrap(),
            ),
            (
                vec!["adaptive-threshold"],
                pp::adaptive_threshold(&g, &pp::AdaptiveThresholdParams::default()).unwrap(),
            ),
            (
                vec!["method-clahe"],
                pp::method_clahe(&g, &pp::MethodClaheParams::default()).unwrap(),
            ),
            (
                vec!["method-clahe", "--clip-limit", "40", "--tiles", "16x16"],
                pp::method_clahe(
                    &g,
                    &pp::MethodClaheParams {
                        clahe: pp::ClaheParams {
                            clip_limit: 40.0,
                            tiles_x: 16,
                            tiles_y: 16,
                        },
                    },
                )
                .unwrap(),
            ),
            (vec!["method-normalize"], pp::method_normalize(&g)),
        ];
        for (i, (args, want)) in cases.iter().enumerate() {
            let out = dir.join(format!("out{i}.png"));
            let mut full = vec!["preprocess"];
            full.extend(args.iter().copied());
            full.push(input.to_str().unwrap());
            full.push(out.to_str().unwrap());
            let r = seamark(&full);
            assert!(
                r.status.success(),
                "{full:?}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
            let got = read_png(&out);
            assert_eq!(&got, want, "{full:?}: PNG differs from the library result");
            if args[0] == "otsu" {
                let level = pp::otsu_level(&g);
                assert_eq!(
                    String::from_utf8_lossy(&r.stdout).trim(),
                    format!("otsu level {level}")
                );
            }
        }
    }
    // Only the outputs remain: no temporary files.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| n.starts_with("out") && n.ends_with(".png")),
        "{names:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_parameters_exit_2_with_a_message() {
    let dir = scratch_dir("bad");
    let input = fixture("deg_2x3");
    let inp = input.to_str().unwrap();
    let out = dir.join("never.png");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["preprocess", "frobnicate", inp, o], "frobnicate"),
        (
            vec!["preprocess", "adaptive-threshold", "--block", "4", inp, o],
            "block size 4",
        ),
        (
            vec!["preprocess", "adaptive-threshold", "--block", "1", inp, o],
            "block size 1",
        ),
        (
            vec!["preprocess", "clahe", "--clip-limit", "-1", inp, o],
            "clip limit -1",
        ),
        (
            vec!["preprocess", "clahe", "--clip-limit", "nan", inp, o],
            "clip limit NaN",
        ),
        (
            vec!["preprocess", "clahe", "--tiles", "8", inp, o],
            "COLSxROWS",
        ),
        (
            vec!["preprocess", "clahe", "--tiles", "0x8", inp, o],
            "positive integer",
        ),
        (
            vec!["preprocess", "method-clahe", "--tiles", "axb", inp, o],
            "positive integer",
        ),
        (
            vec!["preprocess", "blur", "--ksize", "3y", inp, o],
            "N or WxH",
        ),
        (
            vec!["preprocess", "blur", "--ksize", "0", inp, o],
            "positive integer",
        ),
        (vec!["preprocess", "threshold", inp, o], "--value"),
        (
            vec!["preprocess", "threshold", "--value", "inf", inp, o],
            "threshold inf",
        ),
        (
            vec!["preprocess", "normalize", "--alpha", "nan", inp, o],
            "finite",
        ),
        (
            vec!["preprocess", "invert", "--value", "3", inp, o],
            "--value",
        ),
        (vec!["preprocess", "invert", inp], "OUTPUT"),
        (
            vec!["preprocess", "invert", "/nonexistent/seamark.png", o],
            "cannot read",
        ),
        (
            vec!["preprocess", "invert", env!("CARGO_MANIFEST_DIR"), o],
            "cannot read",
        ),
    ];
    for (args, needle) in cases {
        let r = seamark(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: message {err:?} lacks {needle:?}"
        );
        assert!(!out.exists(), "{args:?} wrote an output");
    }
    // Not an image.
    let junk = dir.join("junk.png");
    std::fs::write(&junk, b"not a png at all").unwrap();
    let r = seamark(&["preprocess", "gray", junk.to_str().unwrap(), o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cannot decode"));
    assert!(!out.exists());
    // An unwritable output leaves no temporary file behind.
    let r = seamark(&["preprocess", "invert", inp, "/nonexistent-dir/x.png"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cannot write"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_describes_every_operation() {
    let r = seamark(&["preprocess", "--help"]);
    assert!(r.status.success());
    let text = String::from_utf8_lossy(&r.stdout);
    for op in [
        "gray",
        "clahe",
        "normalize",
        "invert",
        "blur",
        "threshold",
        "otsu",
        "adaptive-threshold",
        "method-clahe",
        "method-normalize",
    ] {
        assert!(text.contains(op), "help lacks {op}");
    }
    let r = seamark(&["preprocess", "adaptive-threshold", "--help"]);
    let text = String::from_utf8_lossy(&r.stdout);
    for opt in ["--block", "--c", "--inverse", "odd"] {
        assert!(text.contains(opt), "adaptive-threshold help lacks {opt}");
    }
}

/// `--read` chooses which of OpenCV's reads the input goes through: `preprocess gray` writes
/// exactly OpenCV's image for each (golden/jpeg.json, golden/png_read.json), and without the
/// flag JPEG is read as `grayscale`, PNG as `color`.
#[test]
fn read_flag_reproduces_each_opencv_read() {
    let dir = scratch_dir("read");
    let sha = |p: &Path| common::sha256_hex(read_png(p).as_raw());
    let golden = |file: &str, read: &str| -> String {
        let name = if file.ends_with(".png") {
            "png_read.json"
        } else {
            "jpeg.json"
        };
        let g: serde_json::Value = common::read_golden(name);
        let case = g["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["file"] == file)
            .unwrap_or_else(|| panic!("{file} not in {name}"));
        case[read]["sha256"].as_str().unwrap().to_string()
    };
    let jpeg = "tests/fixtures/images/jpeg/cross_33x31_saturated_q100_s422_prog.jpg";
    let png = "tests/fixtures/images/png_read/rgb8_levels_18x12.png";
    for (file, default) in [(jpeg, "gray"), (png, "color_gray")] {
        let input = common::root().join(file);
        let input = input.to_str().unwrap();
        for (flag, key) in [
            (Some("grayscale"), "gray"),
            (Some("color"), "color_gray"),
            (None, default),
        ] {
            let out = dir.join(format!("{key}-{}.png", flag.unwrap_or("default")));
            let mut args = vec!["preprocess", "gray"];
            if let Some(f) = flag {
                args.extend(["--read", f]);
            }
            args.extend([input, out.to_str().unwrap()]);
            let o = seamark(&args);
            assert!(
                o.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert_eq!(sha(&out), golden(file, key), "{file} --read {flag:?}");
        }
        // The two reads of these colour files differ, so the flag matters.
        assert_ne!(golden(file, "gray"), golden(file, "color_gray"), "{file}");
    }
    let o = seamark(&["preprocess", "gray", "--read", "bgr", jpeg, "x.png"]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
