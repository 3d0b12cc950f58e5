//! PNG read as `cv::imread(path, IMREAD_GRAYSCALE)` reads it: OpenCV's `PngDecoder::readData`
//! (imgcodecs/src/grfmt_png.cpp) asks libpng for `png_set_strip_16`, `png_set_strip_alpha`,
//! `png_set_palette_to_rgb`, `png_set_expand_gray_1_2_4_to_8` and
//! `png_set_rgb_to_gray(png_ptr, 1, 0.299, 0.587)`, so the gray value is libpng's
//! (`png_do_rgb_to_gray`, pngrtran.c), not `cvtColor`'s:
//!
//! * coefficients `rc = ⌊29900·32768 / 100000⌋ = 9797`, `gc = ⌊58700·32768 / 100000⌋ = 19234`,
//!   `bc = 32768 − rc − gc = 3737` (`png_set_rgb_to_gray_fixed`);
//! * 8-bit samples: `(rc·R + gc·G + bc·B) >> 15`, truncated, and `R` itself when `R = G = B`;
//! * 16-bit samples: `(rc·R + gc·G + bc·B + 2¹⁴) >> 15`, then the high byte (`png_set_strip_16`
//!   runs after the conversion);
//! * when the file declares a gamma (`gAMA`, or `sRGB`, which means 1/2.2) that is not within
//!   5 % of 1, libpng converts through linear light: each channel through `gamma_to_1`, the
//!   weighted sum rounded (`+ 2¹⁴`), back through `gamma_from_1` (`png_build_gamma_table`); with
//!   8-bit samples the tables are `⌊255·(v/255)^γ + ½⌋` (`png_gamma_8bit_correct`); 16-bit
//!   samples use libpng's 16-bit tables indexed by the top 11 bits (`gamma_shift = 5` when the
//!   output is stripped to 8 bits).
//!
//! Gray and gray + alpha files pass through (alpha dropped, 16-bit reduced to the high byte, 1-,
//! 2- and 4-bit values scaled to 0–255): libpng converts only colour.

use crate::Error;
use image::{DynamicImage, GrayImage};

const RC: u32 = 9797;
const GC: u32 = 19234;
const BC: u32 = 32768 - RC - GC;

/// libpng's fixed-point unit (1.0 = 100 000) and gamma threshold (`PNG_GAMMA_THRESHOLD_FIXED`).
const FP_1: i64 = 100_000;
const GAMMA_THRESHOLD: i64 = 5_000;

/// Decodes a PNG to libpng's gray.
pub fn decode(bytes: &[u8]) -> Result<GrayImage, Error> {
    let gamma = file_gamma(bytes);
    let img =
        crate::io::png_benign::load_png(bytes).map_err(|e| Error::Decode(format!("PNG: {e}")))?;
    // An 8-bit gray file is the result itself (no frame-sized copy).
    let img = match img {
        DynamicImage::ImageLuma8(g) => return Ok(g),
        other => other,
    };
    let (w, h) = (img.width(), img.height());
    let tables = gamma.filter(|&g| significant(g)).map(GammaTables::new);
    Ok(match &img {
        DynamicImage::ImageLuma8(g) => g.clone(),
        DynamicImage::ImageLumaA8(g) => {
            GrayImage::from_fn(w, h, |x, y| image::Luma([g.get_pixel(x, y)[0]]))
        }
        DynamicImage::ImageLuma16(g) => GrayImage::from_fn(w, h, |x, y| {
            image::Luma([(g.get_pixel(x, y)[0] >> 8) as u8])
        }),
        DynamicImage::ImageLumaA16(g) => GrayImage::from_fn(w, h, |x, y| {
            image::Luma([(g.get_pixel(x, y)[0] >> 8) as u8])
        }),
        DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_) => {
            let rgb = img.to_rgb8();
            GrayImage::from_fn(w, h, |x, y| {
                let p = rgb.get_pixel(x, y);
                image::Luma([gray8(p[0], p[1], p[2], tables.as_ref())])
            })
        }
        _ => {
            let rgb = img.to_rgb16();
            GrayImage::from_fn(w, h, |x, y| {
                let p = rgb.get_pixel(x, y);
                image::Luma([(gray16(p[0], p[1], p[2], tables.as_ref()) >> 8) as u8])
            })
        }
    })
}

/// `png_gamma_significant`.
fn significant(g: i64) -> bool {
    !(FP_1 - GAMMA_THRESHOLD..=FP_1 + GAMMA_THRESHOLD).contains(&g)
}

/// `png_reciprocal`: 1/g in libpng's fixed point, rounded; 0 (libpng's overflow value) when that
/// does not fit 32 bits (a file gamma below 5, and 1/0).
fn reciprocal(g: i64) -> i64 {
    let r = (1e10 / g as f64 + 0.5).floor();
    if (-2_147_483_648.0..=2_147_483_647.0).contains(&r) {
        r as i64
    } else {
        0
    }
}

/// The file gamma libpng (under OpenCV 4.14) sees, from the chunks before `PLTE` and the first
/// `IDAT` (later ones are out of place and ignored):
///
/// * a valid `sRGB` (one byte, rendering intent 0–3) means 45 455 (1/2.2), whatever `gAMA` says
///   and wherever it stands; an invalid one is ignored and does not hide a later valid one;
/// * otherwise the first `gAMA` of four bytes whose value fits 31 bits; later ones are
///   duplicates and ignored, even when the first is 0, which then means no gamma (a value of
///   2³¹ or more is an invalid chunk, ignored as if absent).
///
/// Found with the oracle's reads of such files (`png_read/rgb8_gama*`, `rgb8_srgb*` fixtures);
/// the range 16–625 000 000 of older libpng's `png_colorspace_set_gamma` does not apply.
fn file_gamma(bytes: &[u8]) -> Option<i64> {
    let mut pos = 8;
    let (mut gama, mut srgb) = (None, false);
    while let Some(head) = bytes.get(pos..pos + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let kind = &head[4..8];
        let body = bytes.get(pos + 8..pos + 8 + len)?;
        match kind {
            b"PLTE" | b"IDAT" | b"IEND" => break,
            b"gAMA" if len == 4 && gama.is_none() => {
                let g = u32::from_be_bytes([body[0], body[1], body[2], body[3]]);
                if g <= i32::MAX as u32 {
                    gama = Some(i64::from(g));
                }
            }
            b"sRGB" if len == 1 && body[0] < 4 => srgb = true,
            _ => {}
        }
        pos += 12 + len;
    }
    if srgb {
        Some(45_455)
    } else {
        gama.filter(|&g| g > 0)
    }
}

/// The tables `png_build_gamma_table` makes for `rgb_to_gray` with the screen gamma defaulted to
/// the reciprocal of the file gamma.
struct GammaTables {
    /// Exponents of `gamma_to_1` and `gamma_from_1` (libpng fixed point).
    to_1: i64,
    from_1: i64,
    to_1_8: [u8; 256],
    from_1_8: [u8; 256],
}

impl GammaTables {
    fn new(file: i64) -> Self {
        let screen = reciprocal(file);
        let to_1 = reciprocal(file);
        let from_1 = reciprocal(screen);
        GammaTables {
            to_1,
            from_1,
            to_1_8: table8(to_1),
            from_1_8: table8(from_1),
        }
    }
}

/// `png_build_8bit_table`: `png_gamma_8bit_correct` of every value, or the identity when the
/// exponent is insignificant.
fn table8(g: i64) -> [u8; 256] {
    std::array::from_fn(|i| {
        if !significant(g) || i == 0 || i == 255 {
            i as u8
        } else {
            (255.0 * (i as f64 / 255.0).powf(g as f64 * 0.00001) + 0.5).floor() as u8
        }
    })
}

fn gray8(r: u8, g: u8, b: u8, tables: Option<&GammaTables>) -> u8 {
    if r == g && r == b {
        // The gamma path looks the value up in `gamma_table`, whose exponent
        // (file · screen = 1) is insignificant: the identity.
        return r;
    }
    match tables {
        None => ((RC * u32::from(r) + GC * u32::from(g) + BC * u32::from(b)) >> 15) as u8,
        Some(t) => {
            let lin = |v: u8| u32::from(t.to_1_8[usize::from(v)]);
            let sum = (RC * lin(r) + GC * lin(g) + BC * lin(b) + 16384) >> 15;
            t.from_1_8[sum as usize]
        }
    }
}

/// 16-bit gamma tables use the top `16 − SHIFT` bits (`PNG_MAX_GAMMA_8 = 11` with the output
/// stripped to 8 bits).
const SHIFT: u32 = 5;

/// `png_build_16bit_table` entry for the `16 − SHIFT`-bit index `ig`.
fn table16(ig: u32, g: i64) -> u16 {
    let max = (1u32 << (16 - SHIFT)) - 1;
    if significant(g) {
        (65535.0 * (f64::from(ig) / f64::from(max)).powf(g as f64 * 0.00001) + 0.5).floor() as u16
    } else {
        ((ig * 65535 + (1 << (15 - SHIFT))) / max) as u16
    }
}

/// `png_build_16to8_table` entry for the `16 − SHIFT`-bit index `ig` with an exponent of 1
/// (file · screen gamma): the 16-bit value `257·i` of the 8-bit output `i` whose boundary
/// `⌊(257·i + 128)·max / 65535 + ½⌋ + 1` lies above `ig`.
fn table16_to8(ig: u32) -> u16 {
    let max = (1u32 << (16 - SHIFT)) - 1;
    for i in 0..255u32 {
        let out = i * 257;
        let bound = ((out + 128) * max + 32768) / 65535 + 1;
        if ig < bound {
            return out as u16;
        }
    }
    65535
}

fn gray16(r: u16, g: u16, b: u16, tables: Option<&GammaTables>) -> u16 {
    match tables {
        None => ((RC * u32::from(r) + GC * u32::from(g) + BC * u32::from(b) + 16384) >> 15) as u16,
        Some(t) => {
            if r == g && r == b {
                return table16_to8(u32::from(r) >> SHIFT);
            }
            let lin = |v: u16| u32::from(table16(u32::from(v) >> SHIFT, t.to_1));
            let sum = (RC * lin(r) + GC * lin(g) + BC * lin(b) + 16384) >> 15;
            table16(sum >> SHIFT, t.from_1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_are_libpngs() {
        assert_eq!((RC, GC, BC), (9797, 19234, 3737));
        // 1e10 / 45455 = 219 997.8 and back: 1e10 / 219 998 = 45 454.95.
        assert_eq!(reciprocal(45_455), 219_998);
        assert_eq!(reciprocal(219_998), 45_455);
        assert!(!significant(100_000) && !significant(104_999) && significant(45_455));
    }

    #[test]
    fn eight_bit_conversion_truncates() {
        // (9797·255) >> 15 = 76; gray stays gray.
        assert_eq!(gray8(255, 0, 0, None), 76);
        assert_eq!(gray8(0, 255, 0, None), 149);
        assert_eq!(gray8(0, 0, 255, None), 29);
        assert_eq!(gray8(200, 200, 200, None), 200);
    }
}
