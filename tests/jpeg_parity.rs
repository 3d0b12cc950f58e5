//! seamark's image reads against OpenCV 4.14's, byte for byte (golden/jpeg.json and
//! golden/png_read.json, written by the oracle's `reads` stage):
//!
//! * every JPEG `cv2.imwrite` can write (qualities, sampling factors, progressive, optimised
//!   tables, restart intervals, luma/chroma quality, gray, sizes 1×1 … 1920×1080) and every
//!   fixture JPEG, through both reads: `imread(IMREAD_GRAYSCALE)` and
//!   `cvtColor(imread(IMREAD_COLOR), COLOR_BGR2GRAY)`, plus the BGR image of `IMREAD_COLOR`;
//! * JPEGs of other kinds: RGB, CMYK, YCCK, SOF1, truncated data decode as OpenCV's;
//!   arithmetic-coded, 12-bit and lossless files are refused with a clear error;
//! * PNGs of every colour type, bit depth and gamma chunk through both reads.

use crate::common;

use seamark::decode::{DecodeParams, Read, decode_with};
use seamark::io::jpeg;
use serde::Deserialize;

#[derive(Deserialize)]
struct Pixels {
    width: usize,
    height: usize,
    sha256: String,
    #[serde(default)]
    pixels: Option<String>,
}

#[derive(Deserialize)]
struct Case {
    file: String,
    #[serde(default)]
    name: Option<String>,
    gray: Option<Pixels>,
    color_gray: Option<Pixels>,
    bgr_sha256: Option<String>,
    #[serde(default)]
    orientation: Option<u16>,
    #[serde(default)]
    header: serde_json::Value,
    #[serde(default)]
    settings: serde_json::Value,
}

#[derive(Deserialize)]
struct JpegGolden {
    cases: Vec<Case>,
    fixtures: Vec<Case>,
    unsupported: Vec<Case>,
}

#[derive(Deserialize)]
struct PngGolden {
    cases: Vec<Case>,
}

fn read(case: &Case) -> Vec<u8> {
    std::fs::read(common::root().join(&case.file)).unwrap_or_else(|e| panic!("{}: {e}", case.file))
}

/// Where two images first differ, for the failure message.
fn first_difference(got: &[u8], want_hex: Option<&str>, width: usize) -> String {
    let Some(hex) = want_hex else {
        return "no pixels stored".into();
    };
    let want: Vec<u8> = (0..hex.len() / 2)
        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    match got.iter().zip(&want).position(|(a, b)| a != b) {
        Some(i) => format!(
            "first difference at ({}, {}): {} vs OpenCV's {}",
            i % width,
            i / width,
            got[i],
            want[i]
        ),
        None => "pixels equal, lengths differ".into(),
    }
}

/// Decodes `case` with `read` through seamark::decode (EXIF orientation applied, as imread
/// does) and checks it against the golden; returns a description of the mismatch.
fn check(case: &Case, read_mode: Read, want: &Pixels) -> Option<String> {
    let bytes = read(case);
    let params = DecodeParams {
        read: Some(read_mode),
        ..DecodeParams::default()
    };
    let d = match decode_with(&bytes, &params) {
        Ok(d) => d,
        Err(e) => return Some(format!("{} ({}): {e}", case.file, read_mode.name())),
    };
    let (w, h) = (d.image.width() as usize, d.image.height() as usize);
    if (w, h) != (want.width, want.height) {
        return Some(format!(
            "{} ({}): {w}x{h}, OpenCV {}x{}",
            case.file,
            read_mode.name(),
            want.width,
            want.height
        ));
    }
    (common::sha256_hex(d.image.as_raw()) != want.sha256).then(|| {
        format!(
            "{} ({}): {}",
            case.file,
            read_mode.name(),
            first_difference(d.image.as_raw(), want.pixels.as_deref(), w)
        )
    })
}

fn check_all(cases: &[Case]) -> (usize, Vec<String>) {
    let mut compared = 0;
    let mut bad = Vec::new();
    for case in cases {
        for (mode, want) in [
            (Read::Grayscale, &case.gray),
            (Read::Color, &case.color_gray),
        ] {
            if let Some(want) = want {
                compared += 1;
                bad.extend(check(case, mode, want));
            }
        }
    }
    (compared, bad)
}

/// [`check_all`], failing with every mismatch listed; returns the number of reads compared.
fn assert_all_identical(cases: &[Case]) -> usize {
    let (compared, bad) = check_all(cases);
    assert!(
        bad.is_empty(),
        "{} of {compared} reads differ from OpenCV's:\n{}",
        bad.len(),
        bad.join("\n")
    );
    compared
}

fn jpeg_golden() -> JpegGolden {
    common::read_golden("jpeg.json")
}

#[test]
fn every_imwrite_setting_decodes_byte_identical_both_ways() {
    let g = jpeg_golden();
    let compared = assert_all_identical(&g.cases);
    assert!(compared >= 800, "only {compared} reads compared");
}

#[test]
fn fixture_jpegs_decode_byte_identical_both_ways_with_exif_orientation() {
    let g = jpeg_golden();
    let compared = assert_all_identical(&g.fixtures);
    let rotated = g
        .fixtures
        .iter()
        .filter(|c| c.orientation.unwrap_or(1) != 1)
        .count();
    assert!(rotated >= 7, "EXIF orientations covered: {rotated}");
    assert!(compared >= 70, "only {compared} reads compared");
}

#[test]
fn imread_color_bgr_is_byte_identical() {
    let g = jpeg_golden();
    let mut bad = Vec::new();
    let mut n = 0;
    for case in &g.cases {
        let Some(want) = &case.bgr_sha256 else {
            continue;
        };
        let (_, _, bgr) = jpeg::decode_bgr(&read(case)).unwrap();
        n += 1;
        if &common::sha256_hex(&bgr) != want {
            bad.push(case.file.clone());
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {n} BGR images differ: {bad:?}",
        bad.len()
    );
    assert!(n >= 400);
}

/// The golden covers each setting `cv2.imwrite` offers, crossed as the oracle wrote them.
#[test]
fn the_cases_cover_every_sampling_factor_and_coding() {
    let g = jpeg_golden();
    let mut samplings = std::collections::BTreeSet::new();
    let (mut progressive, mut restart, mut gray, mut big, mut one) = (0, 0, 0, 0, 0);
    for case in &g.cases {
        let info = jpeg::info(&read(case)).unwrap();
        let f = &info.frame;
        if f.components.len() == 1 {
            gray += 1;
        } else {
            samplings.insert((f.components[0].h, f.components[0].v));
        }
        progressive += usize::from(f.process == jpeg::markers::Process::Progressive);
        restart += usize::from(info.restart_interval > 0);
        big += usize::from(f.width * f.height >= 1920 * 1080);
        one += usize::from(f.width == 1 || f.height == 1);
        // The header the oracle parsed agrees with ours.
        if let Some(p) = case.header.get("progressive").and_then(|v| v.as_bool()) {
            assert_eq!(
                p,
                f.process == jpeg::markers::Process::Progressive,
                "{}",
                case.file
            );
        }
    }
    let want: std::collections::BTreeSet<_> = [(1, 1), (2, 1), (2, 2), (1, 2), (4, 1)].into();
    assert_eq!(
        samplings, want,
        "luma sampling factors 4:4:4, 4:2:2, 4:2:0, 4:4:0, 4:1:1"
    );
    assert!(
        progressive >= 50 && restart >= 30 && gray >= 20,
        "{progressive} {restart} {gray}"
    );
    assert!(
        big >= 5 && one >= 5,
        "{big} 1080p, {one} one pixel wide or tall"
    );
    // Every option cv2.imwrite has for JPEG appears in some case.
    for option in [
        "IMWRITE_JPEG_QUALITY",
        "IMWRITE_JPEG_PROGRESSIVE",
        "IMWRITE_JPEG_OPTIMIZE",
        "IMWRITE_JPEG_RST_INTERVAL",
        "IMWRITE_JPEG_LUMA_QUALITY",
        "IMWRITE_JPEG_CHROMA_QUALITY",
        "IMWRITE_JPEG_SAMPLING_FACTOR",
    ] {
        let n = g
            .cases
            .iter()
            .filter(|c| c.settings.get(option).is_some())
            .count();
        assert!(n > 0, "no case written with {option}");
    }
}

#[test]
fn other_jpeg_kinds_decode_as_opencv_or_are_refused_clearly() {
    let g = jpeg_golden();
    let mut decoded = 0;
    for case in &g.unsupported {
        let name = case.name.clone().unwrap_or_default();
        let refused = name.starts_with("arith")
            || name.contains("12bit")
            || name.contains("lossless")
            || name.starts_with("truncated_header");
        let bytes = read(case);
        let result = jpeg::decode_gray(&bytes, Read::Grayscale);
        if refused {
            let err = result.expect_err(&name).to_string();
            let expected = if name.starts_with("arith") {
                "arithmetic"
            } else if name.contains("lossless") {
                "lossless"
            } else if name.contains("12bit") {
                "12-bit"
            } else {
                "ends"
            };
            assert!(err.contains(expected), "{name}: {err}");
            // Through seamark::decode too: an error, never a panic.
            assert!(decode_with(&bytes, &DecodeParams::default()).is_err());
        } else {
            for (mode, want) in [
                (Read::Grayscale, &case.gray),
                (Read::Color, &case.color_gray),
            ] {
                let want = want.as_ref().unwrap_or_else(|| panic!("{name}: no golden"));
                assert_eq!(check(case, mode, want), None);
                decoded += 1;
            }
        }
    }
    // RGB (Adobe transform 0, 'R','G','B' ids), CMYK and YCCK (Adobe), SOF1 8-bit, SOF0, data
    // cut short.
    assert!(decoded >= 14, "{decoded}");
}

#[test]
fn binary_pgm_and_ppm_reads_are_byte_identical_both_ways() {
    // Maximum values other than 255 and 65535 (OpenCV keeps the samples as stored), the byte
    // after the maximum value, trailing bytes: `io::pnm`.
    let g: PngGolden = common::read_golden("pnm_read.json");
    let compared = assert_all_identical(&g.cases);
    assert!(compared >= 28, "only {compared} reads compared");
}

#[test]
fn bmp_layouts_read_byte_identical_both_ways() {
    // 16-bit RGB555/565 (OpenCV shifts the stored bits up: `io::bmp16`), 32-bit with an alpha
    // mask (its gray read truncates), palettes.
    let g: PngGolden = common::read_golden("bmp_read.json");
    let compared = assert_all_identical(&g.cases);
    assert!(compared >= 20, "only {compared} reads compared");
}

#[test]
fn png_reads_are_byte_identical_both_ways() {
    let g: PngGolden = common::read_golden("png_read.json");
    let compared = assert_all_identical(&g.cases);
    assert!(compared >= 184, "only {compared} reads compared");
}

/// The other fixtures (PNG, BMP, TIFF, PNM) under `IMREAD_GRAYSCALE`: golden/gray.json records
/// OpenCV's digest of that read for every fixture.
#[test]
fn lossless_fixtures_match_imread_grayscale() {
    let grays = common::gray_goldens();
    let mut bad = Vec::new();
    let mut n = 0;
    for f in common::fixtures().iter().filter(|f| !f.is_jpeg()) {
        let bytes = std::fs::read(f.path()).unwrap();
        let params = DecodeParams {
            read: Some(Read::Grayscale),
            ..DecodeParams::default()
        };
        let d = decode_with(&bytes, &params).unwrap_or_else(|e| panic!("{}: {e}", f.name));
        n += 1;
        if common::sha256_hex(d.image.as_raw()) != grays[&f.name].imread_grayscale_sha256 {
            bad.push(format!(
                "{} ({:?}, {} channels, {} bit)",
                f.name, d.format, f.channels, f.bit_depth
            ));
        }
    }
    assert!(bad.is_empty(), "{} of {n} differ: {bad:?}", bad.len());
    assert_eq!(n, 48);
}
