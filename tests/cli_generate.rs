//! `seamark generate marker`: the files it writes (the pixels of the library function, which
//! tests/generate_parity.rs checks against OpenCV), and its errors.

// These tests run the `seamark` binary as a child process: WASI has no processes, so they are
// left out of the wasm32-wasip1 suite (README, "Targets and their tests").
#![cfg(not(target_os = "wasi"))]

use crate::common;

use seamark::PredefinedDictionary;
use seamark::generate::marker_image;
use std::path::{Path, PathBuf};
use std::process::Output;

fn seamark(args: &[&str]) -> Output {
    common::run_seamark(args)
}

fn temp(test: &str) -> PathBuf {
    common::empty_temp_dir(test)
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

const BOARD: [&str; 12] = [
    "generate",
    "board",
    "--dict",
    "4x4_50",
    "--markers-x",
    "5",
    "--markers-y",
    "7",
    "--marker-length",
    "0.04",
    "--separation",
    "0.01",
];

/// `seamark detect --camera CAM --rig RIG IMAGE`'s record, CAM a camera of focal length `f` px
/// (principal point 39.5, 39.5: the centre of a 40-pixel margin's first pixel, so that a board
/// image at `f` pixels per metre is seen from 1 m, its origin on the axis) and no distortion.
fn detect_with_rig(
    dir: &std::path::Path,
    image: &std::path::Path,
    rig: &std::path::Path,
    (w, h): (u32, u32),
    f: f64,
) -> serde_json::Value {
    let cam = dir.join("cam.yml");
    std::fs::write(
        &cam,
        format!(
            "%YAML:1.0\n---\nimage_width: {w}\nimage_height: {h}\ncamera_matrix: !!opencv-matrix\n   \
             rows: 3\n   cols: 3\n   dt: d\n   data: [ {f:?}, 0., 39.5, 0., {f:?}, 39.5, 0., 0., 1. ]\n\
             distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   \
             data: [ 0., 0., 0., 0., 0. ]\n"
        ),
    )
    .unwrap();
    let out = common::seamark_cli()
        .args(["detect", "--dict", "4x4_50", "--camera"])
        .arg(&cam)
        .arg("--rig")
        .arg(rig)
        .arg(image)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs `generate board` with `geometry`, then `ids`, then a PNG at `px_per_metre` with a 40 px
/// margin and its rig file, and checks that it succeeds and names `reported` on stderr.
fn generate_board_png_and_rig(
    geometry: &[&str],
    ids: [&str; 2],
    px_per_metre: &str,
    png: &Path,
    rig: &Path,
    reported: &str,
) {
    let mut args = geometry.to_vec();
    args.extend(ids);
    args.extend([
        "--px-per-metre",
        px_per_metre,
        "--margin-px",
        "40",
        png.to_str().unwrap(),
        "--rig",
        rig.to_str().unwrap(),
    ]);
    let out = seamark(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains(reported), "{err}");
}

/// `generate board` writes the library's image (OpenCV's, by tests/generate_parity.rs) with its
/// resolution recorded, and a rig file with which `detect --rig` finds the board where it is: a
/// camera looking straight at the image from 1 m with f = 4000 px sees it as 4000 px per metre.
#[test]
fn board_png_and_rig_give_the_boards_pose() {
    use seamark::generate::{GridBoard, board_image, board_size_at_scale};
    let dir = temp("generate-board");
    let (png, rig) = (dir.join("board.png"), dir.join("rig.json"));
    generate_board_png_and_rig(
        &BOARD,
        ["--first-id", "5"],
        "4000",
        &png,
        &rig,
        "ids 5 to 39",
    );
    let dict = PredefinedDictionary::Dict4x4_50.get();
    let board = GridBoard {
        markers_x: 5,
        markers_y: 7,
        marker_length: 0.04,
        separation: 0.01,
        first_id: 5,
    };
    let (w, h) = board_size_at_scale(dict, &board, 4000.0, 40, 1).unwrap();
    let want = board_image(dict, &board, w, h, 40, 1).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    let got = image::load_from_memory(&bytes).unwrap().to_luma8();
    assert_eq!(got, want);
    // pHYs: 4000 pixels per metre in both directions (unit 1 = metre).
    let at = bytes
        .windows(4)
        .position(|c| c == b"pHYs")
        .expect("pHYs chunk");
    assert_eq!(&bytes[at + 4..at + 13], &[0, 0, 15, 160, 0, 0, 15, 160, 1]);

    let record = detect_with_rig(&dir, &png, &rig, (w, h), 4000.0);
    let used = record["rig"]["markers"].as_array().unwrap().len();
    assert_eq!(used, 35, "{record}");
    let tvec: [f64; 3] = serde_json::from_value(record["rig"]["tvec"].clone()).unwrap();
    let rvec: [f64; 3] = serde_json::from_value(record["rig"]["rvec"].clone()).unwrap();
    // The board's origin (its first marker's top-left corner) 1 m in front of the camera centre,
    // unrotated; a pixel of corner error is 0.25 mm at this scale.
    assert!(
        tvec[0].abs() < 1e-3 && tvec[1].abs() < 1e-3 && (tvec[2] - 1.0).abs() < 5e-3,
        "{tvec:?}"
    );
    assert!(
        rvec.iter().map(|v| v * v).sum::<f64>().sqrt() < 0.01,
        "{rvec:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `generate board --ids`: the library's image of those ids (OpenCV's, by
/// tests/generate_parity.rs's board_ids golden), an SVG and a rig file listing them, with which
/// `detect --rig` uses every marker of the board; and what a list cannot be.
#[test]
fn board_of_listed_ids_and_its_rig() {
    use seamark::generate::{GridBoard, board_image_with_ids, board_size_at_scale};
    let dir = temp("generate-board-ids");
    let (png, svg, rig) = (
        dir.join("dock.png"),
        dir.join("dock.svg"),
        dir.join("dock.json"),
    );
    let geometry = [
        "generate",
        "board",
        "--dict",
        "4x4_50",
        "--markers-x",
        "3",
        "--markers-y",
        "2",
        "--marker-length",
        "0.1",
        "--separation",
        "0.02",
    ];
    let ids = [40u32, 41, 42, 7, 3, 12];
    generate_board_png_and_rig(
        &geometry,
        ["--ids", "40-42,7,3,12"],
        "2000",
        &png,
        &rig,
        "ids 40, 41, 42, 7, 3, 12",
    );
    let dict = PredefinedDictionary::Dict4x4_50.get();
    let board = GridBoard {
        markers_x: 3,
        markers_y: 2,
        marker_length: 0.1,
        separation: 0.02,
        first_id: 0,
    };
    let (w, h) = board_size_at_scale(dict, &board, 2000.0, 40, 1).unwrap();
    let want = board_image_with_ids(dict, &board, &ids, w, h, 40, 1).unwrap();
    let got = image::open(&png).unwrap().to_luma8();
    assert_eq!(got, want);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rig).unwrap()).unwrap();
    assert_eq!(json["grid"]["ids"], serde_json::json!(ids), "{json}");
    assert!(json["grid"].get("first_id").is_none(), "{json}");

    let mut args = geometry.to_vec();
    args.extend(["--ids", "40-42,7,3,12", svg.to_str().unwrap()]);
    let out = seamark(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    let titles: Vec<&str> = text
        .split("<g><title>")
        .skip(1)
        .map(|t| t.split('<').next().unwrap())
        .collect();
    assert_eq!(titles, ["id 40", "id 41", "id 42", "id 7", "id 3", "id 12"]);

    // The camera straight at the image from 1 m with f = 2000 px sees it at 2000 px per metre.
    let record = detect_with_rig(&dir, &png, &rig, (w, h), 2000.0);
    let mut used: Vec<u64> = record["rig"]["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    used.sort_unstable();
    assert_eq!(used, [3, 7, 12, 40, 41, 42], "{record}");
    let tvec: [f64; 3] = serde_json::from_value(record["rig"]["tvec"].clone()).unwrap();
    assert!(
        tvec[0].abs() < 2e-3 && tvec[1].abs() < 2e-3 && (tvec[2] - 1.0).abs() < 1e-2,
        "{tvec:?}"
    );

    let cases: [(&[&str], &str); 5] = [
        (
            &["--ids", "40-42,7,3"],
            "5 ids for a 3×2 board of 6 markers",
        ),
        (&["--ids", "1-5,3"], "id 3 appears twice"),
        (&["--ids", "1-5,50"], "marker id 50 is not in DICT_4X4_50"),
        (&["--ids", "1-5,x"], "expected e.g. 0-11,20"),
        (&["--ids", "1-6", "--first-id", "3"], "cannot be used with"),
    ];
    for (flags, needle) in cases {
        let (path, rig) = (dir.join("bad.png"), dir.join("bad.json"));
        let mut args = geometry.to_vec();
        args.extend_from_slice(flags);
        args.extend([path.to_str().unwrap(), "--rig", rig.to_str().unwrap()]);
        let out = seamark(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(needle), "{flags:?}: {err}");
        assert!(
            !path.exists() && !rig.exists(),
            "{flags:?}: a file was written"
        );
    }
    // Repeated ids without a rig: drawn, as OpenCV draws them.
    let path = dir.join("repeated.png");
    let mut args = geometry.to_vec();
    args.extend(["--ids", "1-5,3", path.to_str().unwrap()]);
    let out = seamark(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn board_svg_is_true_size_and_bad_boards_write_nothing() {
    let dir = temp("generate-board-errors");
    let svg = dir.join("board.svg");
    let mut args = BOARD.to_vec();
    args.push(svg.to_str().unwrap());
    let out = seamark(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("width=\"240mm\" height=\"340mm\""),
        "{text:.400}"
    );
    assert_eq!(text.matches("<g>").count(), 35);

    // A --size taller than the board is drawn (OpenCV does) with a warning.
    let png = dir.join("tall.png");
    let mut args = BOARD.to_vec();
    args.extend(["--size", "600x1000", png.to_str().unwrap()]);
    let out = seamark(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && err.contains("warning") && err.contains("850"),
        "{err}"
    );
    assert!(png.exists());

    let cases: [(&[&str], &str, &str); 7] = [
        (&["--size", "600x800"], "b.png", "height of at least"),
        (&["--size", "600by800"], "b.png", "WIDTHxHEIGHT"),
        (&["--first-id", "20"], "b.png", "ids up to 54"),
        (
            &["--px-per-metre", "100"],
            "b.png",
            "fewer than their 6 cells",
        ),
        (&["--px-per-metre=-1"], "b.png", "positive"),
        (&["--size", "600x850"], "b.svg", "true size"),
        (&[], "b.pgm", ".png or .svg"),
    ];
    for (flags, file, needle) in cases {
        let path = dir.join(file);
        let rig = dir.join(format!("{file}.rig.json"));
        let mut args = BOARD.to_vec();
        args.extend_from_slice(flags);
        args.extend([path.to_str().unwrap(), "--rig", rig.to_str().unwrap()]);
        let out = seamark(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?} {file}: {err}");
        assert!(err.contains(needle), "{flags:?} {file}: {err}");
        assert!(
            !path.exists() && !rig.exists(),
            "{flags:?} {file}: a file was written"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sheet_writes_a_pdf_of_all_pages_or_one_svg_per_page() {
    let dir = temp("generate-sheet");
    let pdf = dir.join("m.pdf");
    let args = [
        "generate",
        "sheet",
        "--dict",
        "4x4_50",
        "--ids",
        "0-11,20",
        "--marker-mm",
        "50",
    ];
    let out = seamark(&[&args[..], &[pdf.to_str().unwrap()]].concat());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("13 markers") && err.contains("3 pages"),
        "{err}"
    );
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(bytes.starts_with(b"%PDF-"));
    assert!(String::from_utf8_lossy(&bytes).contains("/Count 3"));

    let svg = dir.join("m.svg");
    let out = seamark(&[&args[..], &["--paper", "letter", svg.to_str().unwrap()]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!svg.exists());
    for page in 1..=3 {
        let text = std::fs::read_to_string(dir.join(format!("m-{page}.svg"))).unwrap();
        assert!(text.contains("width=\"215.9mm\" height=\"279.4mm\""));
        assert!(text.contains(&format!("Page {page} of 3.")));
    }
    assert!(!dir.join("m-4.svg").exists());

    let one = dir.join("one.svg");
    let out = seamark(&[
        "generate",
        "sheet",
        "--dict",
        "6x6_250",
        "--ids",
        "7",
        "--marker-mm",
        "100",
        "--invert",
        one.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        std::fs::read_to_string(&one)
            .unwrap()
            .contains("DICT_6X6_250 id 7 (inverted)")
    );

    let cases: [(&[&str], &str, &str); 6] = [
        (
            &["--ids", "0-3", "--marker-mm", "50"],
            "s.png",
            ".pdf or .svg",
        ),
        (
            &["--ids", "49-50", "--marker-mm", "50"],
            "s.pdf",
            "not in DICT_4X4_50",
        ),
        (
            &["--ids", "3-1", "--marker-mm", "50"],
            "s.pdf",
            "runs backwards",
        ),
        (&["--ids", "0", "--marker-mm", "500"], "s.pdf", "at most"),
        (
            &["--ids", "0", "--marker-mm", "50", "--paper", "a5"],
            "s.pdf",
            "a4, a3 or letter",
        ),
        (&["--ids", "0", "--marker-mm", "0"], "s.svg", "positive"),
    ];
    for (flags, file, needle) in cases {
        let path = dir.join(file);
        let mut a = vec!["generate", "sheet", "--dict", "4x4_50"];
        a.extend_from_slice(flags);
        a.push(path.to_str().unwrap());
        let out = seamark(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(needle), "{flags:?}: {err}");
        assert!(!path.exists(), "{flags:?}: a file was written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn enclosure_writes_stl_3mf_and_a_preview_or_nothing() {
    use seamark::generate::mesh::{check_solid, parse_stl_binary};
    use std::io::Read as _;
    let dir = temp("generate-enclosure");
    let (stl, ascii, mf, png) = (
        dir.join("m.stl"),
        dir.join("a.stl"),
        dir.join("m.3mf"),
        dir.join("m.png"),
    );
    let base = ["generate", "enclosure", "--dict", "4x4_50", "--id", "3"];
    let out = seamark(&[&base[..], &["--shape", "circle", stl.to_str().unwrap()]].concat());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("x 104.00 mm") && err.contains("bridged"),
        "{err}"
    );
    let faces = parse_stl_binary(&std::fs::read(&stl).unwrap()).expect("binary STL");
    let stats = check_solid(faces.iter().copied()).unwrap();
    assert!((stats.bbox[1][2] - 104.0).abs() < 0.01);

    let out = seamark(
        &[
            &base[..],
            &["--shape", "circle", "--ascii", ascii.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(out.status.success());
    let text = std::fs::read_to_string(&ascii).unwrap();
    assert_eq!(text.matches("facet normal").count(), faces.len());
    assert_eq!(
        text.matches("\nsolid ").count() + 1,
        2,
        "two solids: plate and enclosure"
    );

    let out = seamark(
        &[
            &base[..],
            &[
                "--pattern",
                "triangles",
                "--preview",
                png.to_str().unwrap(),
                mf.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&mf).unwrap()).unwrap();
    let mut model = String::new();
    zip.by_name("3D/3dmodel.model")
        .unwrap()
        .read_to_string(&mut model)
        .unwrap();
    assert!(zip.by_name("[Content_Types].xml").is_ok() && zip.by_name("_rels/.rels").is_ok());
    assert!(model.contains("unit=\"millimeter\""));
    assert_eq!(model.matches("<object ").count(), 2);
    assert!(model.contains("plate\"") && model.contains("enclosure\""));
    let preview = image::open(&png).unwrap().to_luma8();
    assert!(preview.width() > 300 && preview.pixels().any(|p| p[0] < 100));

    let cases: [(&[&str], &str, &str); 6] = [
        (&[], "m.obj", ".stl or .3mf"),
        (&["--shape", "oval"], "m.stl", "square, circle or hexagon"),
        (&["--pattern", "dots"], "m.stl", "none or triangles"),
        (&["--ascii"], "m.3mf", "--ascii is for STL"),
        (&["--pattern-side-mm", "20"], "m2.stl", "ribs"),
        (
            &["--depth-mm", "5", "--pattern", "triangles"],
            "m3.stl",
            "depth",
        ),
    ];
    for (flags, file, needle) in cases {
        let path = dir.join(file);
        let _ = std::fs::remove_file(&path);
        let out = seamark(&[&base[..], flags, &[path.to_str().unwrap()]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(needle), "{flags:?}: {err}");
        assert!(!path.exists(), "{flags:?}: a file was written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
