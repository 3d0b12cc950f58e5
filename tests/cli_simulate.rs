//! `seamark simulate`: the files it writes, and its errors.

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

use crate::common;

use std::path::PathBuf;
use std::process::Output;

fn seamark(args: &[&str]) -> Output {
    common::run_seamark(args)
}

fn temp(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seamark-cli-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn writes_images_camera_and_truth() {
    let dir = temp("simulate");
    let out = dir.to_str().unwrap();
    let args = [
        "simulate",
        "--seed",
        "3",
        "--count",
        "3",
        "--size",
        "200x150",
        "--samples",
        "1",
        "--kinds",
        "3d",
        "--days",
        "20",
        out,
    ];
    let r = seamark(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["seed"], 3);
    let images = truth["images"].as_array().unwrap();
    assert_eq!(images.len(), 3);
    for im in images {
        assert_eq!(im["days"], 20.0);
        let file = dir.join(im["file"].as_str().unwrap());
        let img = image::open(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert_eq!((img.width(), img.height()), (200, 150));
        for m in im["markers"].as_array().unwrap() {
            assert_eq!(m["kind"], "3d");
            assert_eq!(m["dictionary"], "DICT_4X4_50");
        }
    }
    let cam = std::fs::read_to_string(dir.join("camera.yml")).unwrap();
    let cam = seamark::pose::parse_camera_file(&cam, "camera.yml").unwrap();
    assert_eq!(cam.image_size(), Some((200, 150)));
    assert_eq!(cam.fx(), truth["camera"]["fx"].as_f64().unwrap());

    // The same command again: refused (a set is there), then replaced with --overwrite, and
    // identical (deterministic per seed).
    let before = std::fs::read(dir.join("truth.json")).unwrap();
    let again = seamark(&args);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--overwrite"));
    let mut with = args.to_vec();
    with.insert(1, "--overwrite");
    assert!(seamark(&with).status.success());
    assert_eq!(std::fs::read(dir.join("truth.json")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_are_clear_errors() {
    let dir = temp("simulate-bad");
    let out = dir.to_str().unwrap();
    for (args, says) in [
        (vec!["--kinds", "cube"], "unknown marker kind"),
        (vec!["--size", "10x10"], "between 64x64"),
        (vec!["--size", "large"], "WIDTHxHEIGHT"),
        (vec!["--dict", "9x9_1"], "9x9_1"),
        (vec!["--days=-3"], "days"),
    ] {
        let mut a = vec!["simulate", "--seed", "1", "--count", "1"];
        a.extend(args.iter().copied());
        a.push(out);
        let r = seamark(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(!dir.join("truth.json").exists());
}

#[test]
fn writes_clips_that_the_y4m_reader_reads() {
    let dir = temp("simulate-clip");
    let out = dir.to_str().unwrap();
    let r = seamark(&[
        "simulate",
        "--seed",
        "8",
        "--count",
        "2",
        "--clip",
        "3",
        "--size",
        "160x120",
        "--samples",
        "1",
        "--kinds",
        "flat",
        out,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["clip_frames"], 3);
    for clip in truth["images"].as_array().unwrap() {
        let frames = clip["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 3);
        // The first view is sampled with every marker in view.
        assert!(!frames[0]["markers"].as_array().unwrap().is_empty());
        let file = std::fs::File::open(dir.join(clip["file"].as_str().unwrap())).unwrap();
        let mut reader = seamark::y4m::Y4mReader::new(std::io::BufReader::new(file)).unwrap();
        assert_eq!(
            reader.header().frame_rate.map(|r| (r.num, r.den)),
            Some((30, 1))
        );
        let mut n = 0;
        let mut previous: Option<Vec<u8>> = None;
        while let Some(frame) = reader.read_frame().unwrap() {
            let luma = frame.luma.into_raw();
            assert_eq!(luma.len(), 160 * 120);
            // The vehicle moves: no two frames are the same.
            assert_ne!(previous.as_ref(), Some(&luma));
            previous = Some(luma);
            n += 1;
        }
        assert_eq!(n, 3);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
