//! Camera files: files written by cv2.FileStorage itself (tools/oracle, stage `pose`), hand-written
//! ROS camera_info examples, malformed files (tests/fixtures/cameras/malformed), and EXIF.

use seamark::Error;
use seamark::pose::camera_file::{ExifIntrinsics, intrinsics_from_exif, parse_camera_file};
use seamark::pose::{Camera, ImageSizeCheck, IntrinsicsSource};
use serde::Deserialize;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/cameras");

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{DIR}/{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn parse(rel: &str) -> Result<Camera, Error> {
    parse_camera_file(&read(rel), rel)
}

#[derive(Deserialize)]
struct Expected {
    file: String,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    dist: Vec<f64>,
    width: Option<u32>,
    height: Option<u32>,
}

#[test]
fn files_written_by_opencv_parse_exactly() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/golden/pose/camera_files.json"
    ))
    .unwrap();
    let expected: Vec<Expected> = serde_json::from_str(&text).unwrap();
    assert!(expected.len() >= 11);
    let mut counts = std::collections::BTreeSet::new();
    for e in &expected {
        let cam = parse(&e.file).unwrap_or_else(|err| panic!("{}: {err}", e.file));
        // cv2.FileStorage writes 17 significant digits: the doubles come back exactly.
        assert_eq!(
            (cam.fx(), cam.fy(), cam.cx(), cam.cy()),
            (e.fx, e.fy, e.cx, e.cy),
            "{}",
            e.file
        );
        assert_eq!(cam.distortion().coefficients(), &e.dist[..], "{}", e.file);
        counts.insert(e.dist.len());
        match (e.width, e.height) {
            (Some(w), Some(h)) => assert_eq!(cam.image_size(), Some((w, h)), "{}", e.file),
            _ => assert_eq!(cam.image_size(), None, "{}", e.file),
        }
        assert_eq!(cam.source(), &IntrinsicsSource::File(e.file.clone()));
    }
    assert_eq!(counts.into_iter().collect::<Vec<_>>(), vec![4, 5, 8]);
}

#[test]
fn ros_camera_info_files() {
    let c = parse("ros/camera_info_plumb_bob.yaml").unwrap();
    assert_eq!(
        (c.fx(), c.fy(), c.cx(), c.cy()),
        (912.4153, 910.9832, 641.2210, 362.0427)
    );
    assert_eq!(
        c.distortion().coefficients(),
        &[-0.0712, 0.1133, 0.0004, -0.0011, -0.0581]
    );
    assert_eq!(c.image_size(), Some((1280, 720)));

    let c = parse("ros/camera_info_rational.yaml").unwrap();
    assert_eq!(
        (c.fx(), c.fy(), c.cx(), c.cy()),
        (525.5, 526.25, 319.5, 239.5)
    );
    assert_eq!(
        c.distortion().coefficients(),
        &[2.1, -0.5, 0.001, -0.002, 0.03, 2.4, -0.1, 0.05]
    );
    assert_eq!(c.image_size(), Some((640, 480)));

    let c = parse("ros/camera_info_msg_ros1.yaml").unwrap();
    assert_eq!(
        (c.fx(), c.fy(), c.cx(), c.cy()),
        (1400.5, 1401.75, 960.25, 540.5)
    );
    assert_eq!(
        c.distortion().coefficients(),
        &[-0.041, 0.012, 0.0, 0.0, 0.0]
    );
    assert_eq!(c.image_size(), Some((1920, 1080)));

    let c = parse("ros/camera_info_msg_ros2.yaml").unwrap();
    assert_eq!(
        (c.fx(), c.fy(), c.cx(), c.cy()),
        (610.0, 611.0, 320.0, 240.0)
    );
    assert_eq!(
        c.distortion().coefficients(),
        &[0.1, -0.25, 0.001, 0.0005, 0.08]
    );
    assert_eq!(c.image_size(), Some((640, 480)));
}

/// Each malformed file: the error names the file, the field, and what is wrong.
#[test]
fn malformed_files_say_what_is_wrong() {
    let cases: &[(&str, &[&str])] = &[
        (
            "malformed/missing_camera_matrix.yml",
            &[
                "field `camera_matrix`",
                "missing",
                "`distortion_coefficients`",
            ],
        ),
        (
            "malformed/missing_distortion.yml",
            &["field `distortion_coefficients`", "missing"],
        ),
        (
            "malformed/camera_matrix_3x4.yml",
            &["field `camera_matrix`", "expected a 3×3 matrix, found 3×4"],
        ),
        (
            "malformed/camera_matrix_8_values.yml",
            &[
                "field `camera_matrix.data`",
                "8 values but rows × cols = 3 × 3 = 9",
            ],
        ),
        (
            "malformed/text_in_number.yml",
            &["field `camera_matrix.data[4]`", "`8OO.` is not a number"],
        ),
        (
            "malformed/text_in_number.json",
            &[
                "field `camera_matrix.data[4]`",
                "\"eight hundred\" is a string, not a number",
            ],
        ),
        (
            "malformed/distortion_6_values.yml",
            &[
                "field `distortion_coefficients`",
                "6 distortion coefficients",
            ],
        ),
        (
            "malformed/distortion_2x4.yml",
            &[
                "field `distortion_coefficients`",
                "expected 1×N or N×1, found 2×4",
            ],
        ),
        ("malformed/skew.yml", &["field `camera_matrix`", "skew"]),
        (
            "malformed/width_without_height.yml",
            &["field `image_height`", "missing"],
        ),
        (
            "malformed/width_is_a_string.yml",
            &["field `image_width`", "\"640\" is a string, not a number"],
        ),
        (
            "malformed/bad_indentation.yml",
            &[
                "line 8",
                "unexpected indentation at `distortion_coefficients",
            ],
        ),
        ("malformed/truncated.json", &["invalid JSON", "line"]),
        (
            "malformed/ros_fisheye.yaml",
            &[
                "field `distortion_model`",
                "`equidistant` (fisheye) is not supported",
            ],
        ),
        (
            "malformed/ros_model_mismatch.yaml",
            &[
                "field `distortion_coefficients`",
                "5 coefficients do not fit distortion_model `rational_polynomial`",
            ],
        ),
        (
            "malformed/storage.xml",
            &["XML FileStorage files are not supported"],
        ),
    ];
    let dir_files = std::fs::read_dir(format!("{DIR}/malformed"))
        .unwrap()
        .count();
    assert_eq!(
        dir_files,
        cases.len() + 1,
        "every malformed file (and the README) is tested"
    );
    for (file, needles) in cases {
        let err = parse(file).expect_err(file);
        let Error::Format(msg) = &err else {
            panic!("{file}: not a format error: {err:?}")
        };
        assert!(
            msg.starts_with(&format!("{file}: ")),
            "{file}: message does not name the file: {msg}"
        );
        for n in *needles {
            assert!(msg.contains(n), "{file}: `{msg}` does not contain `{n}`");
        }
    }
}

#[test]
fn yaml_details() {
    // Comments, quoted keys, a flow mapping, and OpenCV's special numbers.
    let text = "%YAML:1.0\n---\n# a comment\n\"camera_matrix\": { rows: 3, cols: 3, dt: d, data: [ 1000., 0., 3.2e+02, # trailing\n  0., 1.0e3, 240., 0., 0., 1. ] }\ndistortion_coefficients: [ ]\n";
    let c = parse_camera_file(text, "inline").unwrap();
    assert_eq!(
        (c.fx(), c.fy(), c.cx(), c.cy()),
        (1000.0, 1000.0, 320.0, 240.0)
    );
    assert!(c.distortion().coefficients().is_empty());
    // An infinite focal length read as .Inf is rejected by the camera checks.
    let text = "camera_matrix: { rows: 3, cols: 3, data: [ .Inf, 0, 320, 0, 800, 240, 0, 0, 1 ] }\ndistortion_coefficients: [0, 0, 0, 0]\n";
    let err = parse_camera_file(text, "inf.yml").unwrap_err().to_string();
    assert!(err.contains("inf.yml: field `camera_matrix`"), "{err}");
    // Rust's float parser would accept these; YAML and OpenCV do not.
    for bad in ["inf", "nan", "infinity", "0x10"] {
        let text = format!(
            "camera_matrix: {{ rows: 3, cols: 3, data: [ {bad}, 0, 320, 0, 800, 240, 0, 0, 1 ] }}\ndistortion_coefficients: [0, 0, 0, 0]\n"
        );
        let err = parse_camera_file(&text, "x").unwrap_err().to_string();
        assert!(err.contains(&format!("`{bad}` is not a number")), "{err}");
    }
    // Empty and garbage input never panic.
    for text in [
        "",
        "\n\n",
        "---\n",
        "[1, 2",
        "key: [1, {a: }",
        ": :",
        "- - -",
        "{",
        "\u{feff}",
    ] {
        assert!(parse_camera_file(text, "junk").is_err(), "{text:?}");
    }
}

#[test]
fn image_size_mismatch_is_reported() {
    let c = parse("ros/camera_info_plumb_bob.yaml").unwrap();
    assert_eq!(c.check_image_size(1280, 720), Ok(ImageSizeCheck::Matches));
    let err = c.check_image_size(640, 360).unwrap_err().to_string();
    assert!(err.contains("ros/camera_info_plumb_bob.yaml"), "{err}");
    assert!(
        err.contains("calibrated for 1280×720 images but the image is 640×360"),
        "{err}"
    );
    assert!(err.contains("scaled by 0.5"), "{err}");
    let err = c.check_image_size(1024, 768).unwrap_err().to_string();
    assert!(!err.contains("scaled"), "{err}");
    let no_size = parse("opencv/no_size.yml").unwrap();
    assert_eq!(
        no_size.check_image_size(640, 480),
        Ok(ImageSizeCheck::Unknown)
    );
    // Scaling by 0.5 maps pixel centres as cv::resize does.
    let s = c.scaled(0.5, 0.5).unwrap();
    assert_eq!(s.image_size(), Some((640, 360)));
    assert_eq!(s.cx(), 0.5 * (641.2210 + 0.5) - 0.5);
    assert_eq!(s.fx(), 0.5 * 912.4153);
}

// ---------------------------------------------------------------------------------------------
// EXIF

fn tiff_with(fields: &[exif::Field]) -> Vec<u8> {
    let mut w = exif::experimental::Writer::new();
    for f in fields {
        w.push_field(f);
    }
    let mut buf = std::io::Cursor::new(Vec::new());
    w.write(&mut buf, false).unwrap();
    buf.into_inner()
}

/// A minimal JPEG container (SOI, APP1 "Exif", EOI) around TIFF-structured EXIF data.
fn jpeg_with(tiff: &[u8]) -> Vec<u8> {
    let mut app1 = b"Exif\0\0".to_vec();
    app1.extend_from_slice(tiff);
    let len = (app1.len() + 2) as u16;
    let mut out = vec![0xFF, 0xD8, 0xFF, 0xE1];
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(&app1);
    out.extend_from_slice(&[0xFF, 0xD9]);
    out
}

fn field(tag: exif::Tag, value: exif::Value) -> exif::Field {
    exif::Field {
        tag,
        ifd_num: exif::In::PRIMARY,
        value,
    }
}

fn rational(num: u32, denom: u32) -> exif::Value {
    exif::Value::Rational(vec![exif::Rational { num, denom }])
}

#[test]
fn exif_35mm_equivalent_uses_the_diagonal() {
    let tiff = tiff_with(&[field(
        exif::Tag::FocalLengthIn35mmFilm,
        exif::Value::Short(vec![26]),
    )]);
    let ExifIntrinsics::Estimated(c) =
        intrinsics_from_exif(&jpeg_with(&tiff), 4032, 3024, "a.jpg").unwrap()
    else {
        panic!("no intrinsics")
    };
    let diag = (4032.0f64 * 4032.0 + 3024.0 * 3024.0).sqrt();
    let f = 26.0 * diag / (36.0f64.hypot(24.0));
    assert!(
        (c.fx() - f).abs() < 1e-9 && (c.fy() - f).abs() < 1e-9,
        "{}",
        c.fx()
    );
    assert_eq!((c.cx(), c.cy()), (2015.5, 1511.5));
    assert!(c.distortion().is_zero());
    assert!(
        matches!(c.source(), IntrinsicsSource::Exif(s) if s.contains("FocalLengthIn35mmFilm 26"))
    );
    // A 3:2 image: the same as matching the long side to 36 mm.
    let ExifIntrinsics::Estimated(c) = intrinsics_from_exif(&tiff, 6000, 4000, "b.tif").unwrap()
    else {
        panic!()
    };
    assert!((c.fx() - 26.0 * 6000.0 / 36.0).abs() < 1e-9, "{}", c.fx());
}

#[test]
fn exif_focal_plane_resolution() {
    // 35 mm lens, 5184 px over 22.3 mm: FocalPlaneXResolution = 5184 / (22.3 / 25.4) px/inch.
    let xres = rational(5184 * 254, 223);
    let tiff = tiff_with(&[
        field(exif::Tag::FocalLength, rational(35, 1)),
        field(exif::Tag::FocalPlaneXResolution, xres.clone()),
        field(exif::Tag::FocalPlaneYResolution, xres),
        field(
            exif::Tag::FocalPlaneResolutionUnit,
            exif::Value::Short(vec![2]),
        ),
        field(exif::Tag::PixelXDimension, exif::Value::Long(vec![5184])),
        field(exif::Tag::PixelYDimension, exif::Value::Long(vec![3456])),
        field(
            exif::Tag::FocalLengthIn35mmFilm,
            exif::Value::Short(vec![56]),
        ),
    ]);
    let expect = 35.0 * 5184.0 / 22.3;
    let ExifIntrinsics::Estimated(c) =
        intrinsics_from_exif(&jpeg_with(&tiff), 5184, 3456, "c.jpg").unwrap()
    else {
        panic!()
    };
    assert!(
        (c.fx() - expect).abs() < 1e-6 && (c.fy() - expect).abs() < 1e-6,
        "{} {expect}",
        c.fx()
    );
    assert!(matches!(c.source(), IntrinsicsSource::Exif(s) if s.contains("FocalPlaneXResolution")));
    // The same file resized to half: the focal length in pixels halves.
    let ExifIntrinsics::Estimated(c) = intrinsics_from_exif(&tiff, 2592, 1728, "c.jpg").unwrap()
    else {
        panic!()
    };
    assert!((c.fx() - expect / 2.0).abs() < 1e-6, "{}", c.fx());
    // Centimetre unit.
    let tiff = tiff_with(&[
        field(exif::Tag::FocalLength, rational(10, 1)),
        field(exif::Tag::FocalPlaneXResolution, rational(1000, 1)),
        field(
            exif::Tag::FocalPlaneResolutionUnit,
            exif::Value::Short(vec![3]),
        ),
    ]);
    let ExifIntrinsics::Estimated(c) = intrinsics_from_exif(&tiff, 800, 600, "d.tif").unwrap()
    else {
        panic!()
    };
    assert!(
        (c.fx() - 1000.0).abs() < 1e-9 && (c.fy() - 1000.0).abs() < 1e-9,
        "{}",
        c.fx()
    );
}

#[test]
fn no_exif_means_no_intrinsics() {
    // EXIF without focal information.
    let tiff = tiff_with(&[field(
        exif::Tag::Make,
        exif::Value::Ascii(vec![b"Acme".to_vec()]),
    )]);
    let r = intrinsics_from_exif(&jpeg_with(&tiff), 640, 480, "e.jpg").unwrap();
    let ExifIntrinsics::Unavailable(msg) = r else {
        panic!("{r:?}")
    };
    assert!(
        msg.contains("e.jpg") && msg.contains("FocalLengthIn35mmFilm"),
        "{msg}"
    );
    // No EXIF at all, and bytes that are no image.
    let png_sig = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    for bytes in [
        &png_sig[..],
        b"not an image",
        &[][..],
        &[0xFF, 0xD8, 0xFF][..],
    ] {
        let r = intrinsics_from_exif(bytes, 640, 480, "f.png").unwrap();
        assert!(
            matches!(&r, ExifIntrinsics::Unavailable(m) if m.contains("no EXIF")),
            "{r:?}"
        );
    }
    assert!(intrinsics_from_exif(b"", 0, 480, "g").is_err());
}
