//! `seamark generate marker`: the files it writes (the pixels of the library function, which
//! tests/generate_parity.rs checks against OpenCV), and its errors.

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

mod common;

use seamark::PredefinedDictionary;
use seamark::generate::marker_image;
use std::path::PathBuf;
use std::process::Output;

fn seamark(args: &[&str]) -> Output {
    common::seamark_cli()
        .args(args)
        .output()
        .expect("run seamark")
}

fn temp(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seamark-cli-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn png_pgm_and_svg_hold_the_marker() {
    let dir = temp("generate-marker");
    let dict = PredefinedDictionary::Dict5x5_100.get();
    let want = marker_image(dict, 42, 101, 2).unwrap();
    for (file, invert) in [
        ("m.png", false),
        ("m.pgm", false),
        ("i.png", true),
        ("i.pgm", true),
    ] {
        let path = dir.join(file);
        let mut args = vec![
            "generate",
            "marker",
            "--dict",
            "5x5_100",
            "--id",
            "42",
            "--size",
            "101",
            "--border-bits",
            "2",
            path.to_str().unwrap(),
        ];
        if invert {
            args.push("--invert");
        }
        let out = seamark(&args);
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&path).unwrap();
        let pixels = if file.ends_with(".pgm") {
            let header = b"P5\n101 101\n255\n";
            assert_eq!(&bytes[..header.len()], header, "{file}");
            bytes[header.len()..].to_vec()
        } else {
            let img = image::load_from_memory(&bytes).unwrap();
            assert_eq!(img.color(), image::ColorType::L8, "{file}");
            img.into_luma8().into_raw()
        };
        let expected: Vec<u8> = want
            .as_raw()
            .iter()
            .map(|&v| if invert { 255 - v } else { v })
            .collect();
        assert_eq!(pixels, expected, "{file}");
    }
    for (file, size_flag, size, attribute, ground) in [
        ("m.svg", "--mm", "100", "width=\"100mm\"", "#000000"),
        ("p.svg", "--size", "300", "width=\"300\"", "#000000"),
    ] {
        let path = dir.join(file);
        let out = seamark(&[
            "generate",
            "marker",
            "--dict",
            "DICT_5X5_100",
            "--id",
            "42",
            size_flag,
            size,
            path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains(attribute), "{file}: {svg}");
        assert!(svg.contains("viewBox=\"0 0 7 7\""), "{file}");
        assert!(svg.contains(&format!("fill=\"{ground}\"/>")), "{file}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_clear_errors_and_write_nothing() {
    let dir = temp("generate-errors");
    let cases: [(&[&str], &str, &str); 7] = [
        (&["--size", "100"], "m.jpg", "extension"),
        (&[], "m.png", "--size PX is required"),
        (&["--size", "5"], "m.png", "at least 6 pixels"),
        (&["--size", "100", "--border-bits", "0"], "m.png", "border"),
        (&["--size", "100", "--mm", "50"], "m.png", "--mm"),
        (&[], "m.svg", "needs --mm"),
        (&["--mm", "0"], "m.svg", "positive"),
    ];
    for (flags, file, needle) in cases {
        let path = dir.join(file);
        let mut args = vec!["generate", "marker", "--dict", "4x4_50", "--id", "3"];
        args.extend_from_slice(flags);
        args.push(path.to_str().unwrap());
        let out = seamark(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?} {file}: {err}");
        assert!(err.contains(needle), "{flags:?} {file}: {err}");
        assert!(!path.exists(), "{flags:?} {file}: a file was written");
    }
    for (dict, id, needle) in [("4x4_51", "3", "4x4_51"), ("4x4_50", "50", "not in")] {
        let path = dir.join("m.png");
        let out = seamark(&[
            "generate",
            "marker",
            "--dict",
            dict,
            "--id",
            id,
            "--size",
            "100",
            path.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{dict} {id}: {err}");
        assert!(err.contains(needle), "{dict} {id}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
