//! The binary inputs of the `contours` oracle stage (tools/oracle/seamark_oracle/contours.py),
//! rebuilt without seamark's other stages, and the canonical contour serialisation.

use super::{Fixture, GrayGolden, random_images, read_gray_png, root, sha256_hex};
use image::{DynamicImage, GrayImage};
use seamark::Point;
use serde::Deserialize;
use std::collections::BTreeMap;

/// How the oracle built one binary input (the fields of its golden record that say so).
#[derive(Debug, Clone, Deserialize)]
pub struct InputSpec {
    pub source: String,
    #[serde(default)]
    pub fixture: Option<String>,
    #[serde(default)]
    pub index: Option<usize>,
    #[serde(default)]
    pub rule: Option<String>,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub rows: Option<Vec<String>>,
    #[serde(default)]
    pub file: Option<String>,
    pub width: u32,
    pub height: u32,
    pub image_sha256: String,
}

impl InputSpec {
    /// A short name for messages.
    pub fn label(&self) -> String {
        match self.source.as_str() {
            "fixture" => format!(
                "fixture {} ({})",
                self.fixture.as_deref().unwrap_or("?"),
                self.rule.as_deref().unwrap_or("?")
            ),
            "random" => format!(
                "random image {} ({})",
                self.index.unwrap_or(usize::MAX),
                self.rule.as_deref().unwrap_or("?")
            ),
            "tricky" => format!("tricky {}", self.name.as_deref().unwrap_or("?")),
            "png" => format!("binary PNG {}", self.name.as_deref().unwrap_or("?")),
            other => format!("{other} input"),
        }
    }
}

/// Rebuilds inputs; caches each fixture's gray image.
pub struct InputBuilder {
    fixtures: BTreeMap<String, Fixture>,
    fixups: BTreeMap<String, Vec<(usize, u8)>>,
    gray: BTreeMap<String, GrayGolden>,
    cache: BTreeMap<String, GrayImage>,
}

impl InputBuilder {
    /// `fixups`: golden/contours.json's `gray_fixups` (see [`opencv_gray`]).
    pub fn new(fixups: BTreeMap<String, Vec<(usize, u8)>>) -> Self {
        InputBuilder {
            fixups,
            fixtures: super::fixtures()
                .into_iter()
                .map(|f| (f.name.clone(), f))
                .collect(),
            gray: super::gray_goldens(),
            cache: BTreeMap::new(),
        }
    }

    /// The binary image of `spec`, checked against the oracle's hash (panics loudly if the
    /// input cannot be rebuilt exactly).
    pub fn build(&mut self, spec: &InputSpec) -> GrayImage {
        let img = match spec.source.as_str() {
            "fixture" => {
                let name = spec.fixture.as_deref().expect("fixture input without name");
                let gray = self.fixture_gray(name);
                apply_rule(&gray, spec.rule.as_deref().unwrap_or(""))
            }
            "random" => {
                let (img, _) = random_images::generate(spec.index.expect("random input index"));
                apply_rule(&img, spec.rule.as_deref().unwrap_or(""))
            }
            "tricky" => {
                let rows = spec.rows.as_ref().expect("tricky input without rows");
                from_rows(rows)
            }
            "png" => read_gray_png(&root().join(spec.file.as_deref().expect("png input file"))),
            other => panic!("unknown input source {other:?}: update tests/common/binary_inputs.rs"),
        };
        assert_eq!(
            (img.width(), img.height()),
            (spec.width, spec.height),
            "{}: size",
            spec.label()
        );
        assert_eq!(
            sha256_hex(img.as_raw()),
            spec.image_sha256,
            "{}: rebuilt binary image differs from the oracle's",
            spec.label()
        );
        img
    }

    /// OpenCV's gray image of a fixture (see tests/fixtures/README.md), verified by sha256.
    pub fn fixture_gray(&mut self, name: &str) -> GrayImage {
        if let Some(g) = self.cache.get(name) {
            return g.clone();
        }
        let f = self
            .fixtures
            .get(name)
            .unwrap_or_else(|| panic!("fixture {name} not in the manifest"));
        let golden = self
            .gray
            .get(name)
            .unwrap_or_else(|| panic!("fixture {name} has no gray golden"));
        let gray = opencv_gray(f, golden, self.fixups.get(name).map(Vec::as_slice));
        self.cache.insert(name.to_string(), gray.clone());
        gray
    }
}

/// OpenCV's gray image of a fixture without seamark's decoder: JPEGs from the oracle's lossless
/// `gray/*.png`; 8-bit gray files decoded with `image`; colour files decoded with `image` and
/// reduced with the integer BT.601 rule `(4899·R + 9617·G + 1868·B + 8192) >> 14` (16-bit samples
/// to their high byte, alpha dropped), then the pixels where OpenCV's IPP conversion rounds
/// differently are set from the oracle's `fixups` (index, value). Fails loudly if the result is
/// not OpenCV's (sha256 of golden/gray.json).
pub fn opencv_gray(f: &Fixture, golden: &GrayGolden, fixups: Option<&[(usize, u8)]>) -> GrayImage {
    let gray = if let Some(png) = &golden.png {
        read_gray_png(&root().join(png))
    } else {
        let img = image::open(f.path()).unwrap_or_else(|e| panic!("{}: {e}", f.file));
        match img {
            DynamicImage::ImageLuma8(g) => g,
            other => {
                let mut g = bt601(&other);
                let fixups = fixups
                    .unwrap_or_else(|| panic!("{}: colour fixture without gray fixups", f.name));
                let px: &mut [u8] = &mut g;
                for &(i, v) in fixups {
                    px[i] = v;
                }
                g
            }
        }
    };
    assert_eq!(
        sha256_hex(gray.as_raw()),
        golden.sha256,
        "{}: cannot reproduce OpenCV's gray image without seamark's decoder",
        f.name
    );
    gray
}

fn bt601(img: &DynamicImage) -> GrayImage {
    let (w, h) = (img.width(), img.height());
    let rgb: Vec<[u32; 3]> = match img {
        DynamicImage::ImageLuma16(g) => g.pixels().map(|p| [(p[0] >> 8) as u32; 3]).collect(),
        DynamicImage::ImageLumaA8(g) => g.pixels().map(|p| [p[0] as u32; 3]).collect(),
        DynamicImage::ImageLumaA16(g) => g.pixels().map(|p| [(p[0] >> 8) as u32; 3]).collect(),
        DynamicImage::ImageRgb16(c) => c
            .pixels()
            .map(|p| [(p[0] >> 8) as u32, (p[1] >> 8) as u32, (p[2] >> 8) as u32])
            .collect(),
        DynamicImage::ImageRgba16(c) => c
            .pixels()
            .map(|p| [(p[0] >> 8) as u32, (p[1] >> 8) as u32, (p[2] >> 8) as u32])
            .collect(),
        other => other
            .to_rgb8()
            .pixels()
            .map(|p| [p[0] as u32, p[1] as u32, p[2] as u32])
            .collect(),
    };
    let px: Vec<u8> = rgb
        .iter()
        .map(|&[r, g, b]| ((r * 4899 + g * 9617 + b * 1868 + 8192) >> 14) as u8)
        .collect();
    GrayImage::from_raw(w, h, px).expect("gray buffer size")
}

/// The oracle's binarisation rules: `nonzero` (the image as is) and `gtT` (`v > T` → 255).
pub fn apply_rule(img: &GrayImage, rule: &str) -> GrayImage {
    if rule == "nonzero" {
        return img.clone();
    }
    let t: u8 = rule
        .strip_prefix("gt")
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("unknown rule {rule:?}"));
    let mut out = img.clone();
    out.iter_mut()
        .for_each(|v| *v = if *v > t { 255 } else { 0 });
    out
}

/// Rows of `#` (255) and `.` (0).
pub fn from_rows(rows: &[String]) -> GrayImage {
    let h = rows.len() as u32;
    let w = rows.first().map_or(0, |r| r.len()) as u32;
    GrayImage::from_fn(w, h, |x, y| {
        image::Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' {
            255
        } else {
            0
        }])
    })
}

/// The oracle's canonical serialisation: per contour a u32 LE count, then i32 LE x, y.
pub fn serialise<'a, I: IntoIterator<Item = &'a [Point]>>(contours: I) -> Vec<u8> {
    let mut out = Vec::new();
    for c in contours {
        out.extend_from_slice(&(c.len() as u32).to_le_bytes());
        for p in c {
            out.extend_from_slice(&p.x.to_le_bytes());
            out.extend_from_slice(&p.y.to_le_bytes());
        }
    }
    out
}

/// A contour as the golden's text: `"x,y x,y ..."`.
pub fn points_text(c: &[Point]) -> String {
    c.iter()
        .map(|p| format!("{},{}", p.x, p.y))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Index of the first block (of `block_size` contours) whose hash prefix differs, if any.
pub fn first_bad_block(
    contours: &[&[Point]],
    block_size: usize,
    hashes: &[String],
) -> Option<usize> {
    if block_size == 0 {
        return None;
    }
    contours
        .chunks(block_size)
        .zip(hashes)
        .position(|(chunk, h)| {
            !sha256_hex(&serialise(chunk.iter().copied())).starts_with(h.as_str())
        })
}
