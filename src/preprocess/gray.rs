//! Colour to gray with OpenCV's fixed-point BT.601 weights.
//!
//! OpenCV's `COLOR_BGR2GRAY` on 8-bit images (imgproc/src/color_rgb.simd.hpp, `RGB2Gray<uchar>`)
//! computes `Y = (3735·B + 19235·G + 9798·R + 2^14) >> 15` — the weights 0.114, 0.587, 0.299
//! scaled by 2^15 and rounded. `image`'s `to_luma8` uses other (Rec. 709) weights, so it is not
//! used here.

use image::{DynamicImage, GrayImage, RgbImage};

const RY: u32 = 9798;
const GY: u32 = 19235;
const BY: u32 = 3735;
const SHIFT: u32 = 15;

/// OpenCV's gray value of one pixel.
#[inline]
pub fn gray_value(r: u8, g: u8, b: u8) -> u8 {
    ((u32::from(b) * BY + u32::from(g) * GY + u32::from(r) * RY + (1 << (SHIFT - 1))) >> SHIFT)
        as u8
}

fn from_interleaved(width: u32, height: u32, data: &[u8], channels: usize, rgb: bool) -> GrayImage {
    let (ri, bi) = if rgb { (0, 2) } else { (2, 0) };
    let n = data.len() / channels;
    let mut out = vec![0u8; n];
    // Weights as 16-bit values and products summed in 32 bits: the shape of `pmaddwd`.
    let (wr, wg, wb) = (RY as i32, GY as i32, BY as i32);
    for (o, p) in out.iter_mut().zip(data.chunks_exact(channels)) {
        let y = i32::from(p[bi] as i16) * wb
            + i32::from(p[1] as i16) * wg
            + i32::from(p[ri] as i16) * wr
            + (1 << (SHIFT - 1));
        *o = (y >> SHIFT) as u8;
    }
    super::image_from_vec(width, height, out)
}

/// `cv::cvtColor(src, dst, COLOR_RGB2GRAY)` of an RGB image.
pub fn rgb_to_gray(image: &RgbImage) -> GrayImage {
    from_interleaved(image.width(), image.height(), image.as_raw(), 3, true)
}

/// `cv::cvtColor(src, dst, COLOR_BGR2GRAY)` of row-major interleaved BGR bytes (OpenCV's own
/// channel order), `width × height × 3` bytes. `None` if the length does not match.
pub fn bgr_to_gray(width: u32, height: u32, bgr: &[u8]) -> Option<GrayImage> {
    let n = (width as usize)
        .checked_mul(height as usize)?
        .checked_mul(3)?;
    if bgr.len() != n {
        return None;
    }
    Some(from_interleaved(width, height, bgr, 3, false))
}

/// The 8-bit gray image OpenCV works on for a decoded image, i.e.
/// `cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`: gray stays gray (a gray pixel `v`
/// becomes `v` again through BGR), colour uses the weights above, 16-bit samples are reduced to
/// their high byte first (`imread` without `IMREAD_ANYDEPTH`), float samples are scaled by 255
/// and rounded, alpha is dropped.
pub fn to_gray(image: &DynamicImage) -> GrayImage {
    let (w, h) = (image.width(), image.height());
    match image {
        DynamicImage::ImageLuma8(g) => g.clone(),
        DynamicImage::ImageLumaA8(g) => {
            super::image_from_vec(w, h, g.as_raw().chunks_exact(2).map(|p| p[0]).collect())
        }
        DynamicImage::ImageRgb8(c) => rgb_to_gray(c),
        DynamicImage::ImageRgba8(c) => from_interleaved(w, h, c.as_raw(), 4, true),
        DynamicImage::ImageLuma16(g) => {
            super::image_from_vec(w, h, g.as_raw().iter().map(|&v| (v >> 8) as u8).collect())
        }
        DynamicImage::ImageLumaA16(g) => super::image_from_vec(
            w,
            h,
            g.as_raw()
                .chunks_exact(2)
                .map(|p| (p[0] >> 8) as u8)
                .collect(),
        ),
        DynamicImage::ImageRgb16(c) => high_bytes_to_gray(w, h, c.as_raw(), 3),
        DynamicImage::ImageRgba16(c) => high_bytes_to_gray(w, h, c.as_raw(), 4),
        other => rgb_to_gray(&other.to_rgb8()),
    }
}

fn high_bytes_to_gray(w: u32, h: u32, data: &[u16], channels: usize) -> GrayImage {
    let out: Vec<u8> = data
        .chunks_exact(channels)
        .map(|p| gray_value((p[0] >> 8) as u8, (p[1] >> 8) as u8, (p[2] >> 8) as u8))
        .collect();
    super::image_from_vec(w, h, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gray_pixels_stay_gray() {
        for v in 0..=255u8 {
            assert_eq!(gray_value(v, v, v), v);
        }
    }

    #[test]
    fn weights_are_opencvs() {
        assert_eq!(RY + GY + BY, 1 << SHIFT);
        assert_eq!(gray_value(255, 0, 0), 76);
        assert_eq!(gray_value(0, 255, 0), 150);
        assert_eq!(gray_value(0, 0, 255), 29);
    }
}
