//! Shared by tests/refine_parity.rs and tests/pyramid_parity.rs: the gray images the refine and
//! pyramid goldens were computed on, rebuilt without seamark's decoder and checked by SHA-256.
#![allow(dead_code)]

use crate::common;
use serde::Deserialize;
use std::collections::BTreeMap;

/// How the oracle says a fixture's OpenCV gray image can be rebuilt (golden `fixtures` map).
#[derive(Debug, Clone, Deserialize)]
pub struct Loader {
    pub loader: String,
    pub sha256: String,
}

fn high_byte(v: u16) -> u8 {
    (v >> 8) as u8
}

/// `(R·4899 + G·9617 + B·1868 + 8192) >> 14`, OpenCV's fixed-point BT.601 gray.
fn bt601(r: u8, g: u8, b: u8) -> u8 {
    ((r as u32 * 4899 + g as u32 * 9617 + b as u32 * 1868 + 8192) >> 14) as u8
}

/// Rebuilds fixture `name`'s gray image with the oracle's `loader` and checks its SHA-256; any
/// mismatch fails the test.
pub fn fixture_gray(name: &str, loader: &Loader) -> image::GrayImage {
    let fixtures = common::fixtures();
    let fixture = fixtures
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("fixture {name} not in the manifest"));
    let gray = common::gray_goldens();
    let g = &gray[name];
    let img = match loader.loader.as_str() {
        "png" => {
            let png = g.png.as_ref().expect("png loader without gray png");
            common::read_gray_png(&common::root().join(png))
        }
        "direct" | "bt601" => {
            let dynimg =
                image::open(fixture.path()).unwrap_or_else(|e| panic!("{}: {e}", fixture.file));
            let (w, h) = (dynimg.width(), dynimg.height());
            use image::DynamicImage as D;
            let px: Vec<u8> = match dynimg {
                D::ImageLuma8(i) => i.into_raw(),
                D::ImageLuma16(i) => i.into_raw().into_iter().map(high_byte).collect(),
                D::ImageLumaA8(i) => i.into_raw().chunks_exact(2).map(|p| p[0]).collect(),
                D::ImageRgb8(i) => i
                    .into_raw()
                    .chunks_exact(3)
                    .map(|p| bt601(p[0], p[1], p[2]))
                    .collect(),
                D::ImageRgba8(i) => i
                    .into_raw()
                    .chunks_exact(4)
                    .map(|p| bt601(p[0], p[1], p[2]))
                    .collect(),
                D::ImageRgb16(i) => i
                    .into_raw()
                    .chunks_exact(3)
                    .map(|p| bt601(high_byte(p[0]), high_byte(p[1]), high_byte(p[2])))
                    .collect(),
                D::ImageRgba16(i) => i
                    .into_raw()
                    .chunks_exact(4)
                    .map(|p| bt601(high_byte(p[0]), high_byte(p[1]), high_byte(p[2])))
                    .collect(),
                other => panic!(
                    "{}: unexpected colour type {:?}",
                    fixture.file,
                    other.color()
                ),
            };
            image::GrayImage::from_raw(w, h, px).expect("size")
        }
        other => panic!("unknown loader {other}"),
    };
    assert_eq!(
        common::sha256_hex(img.as_raw()),
        loader.sha256,
        "{name}: rebuilt gray image differs from OpenCV's"
    );
    assert_eq!(
        loader.sha256, g.sha256,
        "{name}: golden disagrees with gray.json"
    );
    img
}

/// The image a golden case names: a fixture or `random:<i>`.
pub struct Images {
    loaders: BTreeMap<String, Loader>,
    cache: BTreeMap<String, image::GrayImage>,
}

impl Images {
    pub fn new(loaders: BTreeMap<String, Loader>) -> Self {
        Images {
            loaders,
            cache: BTreeMap::new(),
        }
    }

    pub fn get(&mut self, name: &str) -> &image::GrayImage {
        if !self.cache.contains_key(name) {
            let img = if let Some(i) = name.strip_prefix("random:") {
                common::random_images::generate(i.parse().expect("random index")).0
            } else {
                let l = self
                    .loaders
                    .get(name)
                    .unwrap_or_else(|| panic!("{name}: no loader in golden"));
                fixture_gray(name, l)
            };
            self.cache.insert(name.to_string(), img);
        }
        &self.cache[name]
    }
}

/// Decodes the oracle's chain code (start point, '0'..'7' steps: E, NE, N, NW, W, SW, S, SE).
pub fn chain_decode(start: [i32; 2], chain: &str) -> Vec<[i32; 2]> {
    const DIRS: [[i32; 2]; 8] = [
        [1, 0],
        [1, -1],
        [0, -1],
        [-1, -1],
        [-1, 0],
        [-1, 1],
        [0, 1],
        [1, 1],
    ];
    let mut pts = vec![start];
    let mut p = start;
    for c in chain.bytes() {
        let d = DIRS[(c - b'0') as usize];
        p = [p[0] + d[0], p[1] + d[1]];
        pts.push(p);
    }
    pts
}

/// Decodes a golden image record's `pixels` hex, if present.
pub fn hex_pixels(hex: &str) -> Vec<u8> {
    (0..hex.len() / 2)
        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).expect("hex"))
        .collect()
}
