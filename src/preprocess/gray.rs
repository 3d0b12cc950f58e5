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
#[inline(always)]
pub fn gray_value(r: u8, g: u8, b: u8) -> u8 {
    ((u32::from(b) * BY + u32::from(g) * GY + u32::from(r) * RY + (1 << (SHIFT - 1))) >> SHIFT)
        as u8
}

fn from_interleaved(width: u32, height: u32, data: &[u8], channels: usize, rgb: bool) -> GrayImage {
    let out = crate::simd::widest(Weigh {
        data,
        channels,
        rgb,
    });
    super::image_from_vec(width, height, out)
}

/// [`weigh`] for the channel layout, dispatched to AVX2 where the CPU has it: the gather of
/// interleaved channels is about 2.5× faster with AVX2's wider shuffles (`crate::simd`).
struct Weigh<'a> {
    data: &'a [u8],
    channels: usize,
    rgb: bool,
}

impl crate::simd::Kernel for Weigh<'_> {
    type Output = Vec<u8>;
    #[inline(always)]
    fn run(self, _wide: bool) -> Vec<u8> {
        match (self.channels, self.rgb) {
            (3, true) => weigh::<3, 0, 2>(self.data),
            (3, false) => weigh::<3, 2, 0>(self.data),
            (4, true) => weigh::<4, 0, 2>(self.data),
            _ => weigh::<4, 2, 0>(self.data),
        }
    }
}

/// The weighted sum of each `N`-byte pixel (red at `R`, blue at `B`), with a stride known at
/// compile time and 16-bit arithmetic only, so that the loop vectorises.
///
/// With each weight split as `w = 128·h + l`, the sum `S = Σ v·w + 2¹⁴` is `128·A + C` with
/// `A = Σ v·h` and `C = Σ v·l + 2¹⁴`, and `S >> 15 = (A + (C >> 7)) >> 8` (nested floors of
/// integer divisions). `A ≤ 255·255`, `C ≤ 255·128 + 2¹⁴` and `A + (C >> 7) ≤ 65 408` all fit in
/// `u16`.
#[inline(always)]
fn weigh<const N: usize, const R: usize, const B: usize>(data: &[u8]) -> Vec<u8> {
    const H: [u16; 3] = [(RY >> 7) as u16, (GY >> 7) as u16, (BY >> 7) as u16];
    const L: [u16; 3] = [(RY & 127) as u16, (GY & 127) as u16, (BY & 127) as u16];
    let n = data.len() / N;
    let data = &data[..n * N];
    let mut out = vec![0u8; n];
    for (i, o) in out.iter_mut().enumerate() {
        let (r, g, b) = (
            u16::from(data[N * i + R]),
            u16::from(data[N * i + 1]),
            u16::from(data[N * i + B]),
        );
        let a = r * H[0] + g * H[1] + b * H[2];
        let c = r * L[0] + g * L[1] + b * L[2] + (1 << (SHIFT - 1));
        *o = ((a + (c >> 7)) >> 8) as u8;
    }
    out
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

    /// Both ways the kernel runs: compiled for the baseline, and dispatched (AVX2 on CPUs that
    /// have it, which is where the compiler's code differs).
    fn both(data: &[u8], channels: usize, rgb: bool) -> [Vec<u8>; 2] {
        let k = || Weigh {
            data,
            channels,
            rgb,
        };
        [crate::simd::baseline(k()), crate::simd::widest(k())]
    }

    /// The 16-bit split sum equals the 32-bit formula for every red and green value, for blue
    /// values spread over the range (the bound that makes the split exact does not depend on
    /// which channel is large), in both channel orders and with alpha, in the baseline and the
    /// dispatched code. 262 · 256 + 7 pixels: the vector loops' remainders are covered too.
    #[test]
    fn split_sum_equals_the_formula() {
        for b in (0..=255u8).step_by(17).chain([1, 127, 128, 254, 255]) {
            let mut rgb = Vec::with_capacity(256 * 256 * 3);
            let mut rgba = Vec::with_capacity(256 * 256 * 4);
            let mut expect = Vec::with_capacity(256 * 256);
            for r in (0..=255u8).chain(250..=255) {
                for g in 0..=255u8 {
                    rgb.extend([r, g, b]);
                    rgba.extend([r, g, b, 255 - r]);
                    expect.push(gray_value(r, g, b));
                }
            }
            for (r, g) in [
                (3, 200),
                (255, 255),
                (0, 0),
                (17, 99),
                (128, 127),
                (1, 254),
                (77, 7),
            ] {
                rgb.extend([r, g, b]);
                rgba.extend([r, g, b, r ^ g]);
                expect.push(gray_value(r, g, b));
            }
            let bgr: Vec<u8> = rgb
                .chunks_exact(3)
                .flat_map(|p| [p[2], p[1], p[0]])
                .collect();
            let bgra: Vec<u8> = rgba
                .chunks_exact(4)
                .flat_map(|p| [p[2], p[1], p[0], p[3]])
                .collect();
            for (data, channels, is_rgb) in [
                (&rgb, 3, true),
                (&bgr, 3, false),
                (&rgba, 4, true),
                (&bgra, 4, false),
            ] {
                for out in both(data, channels, is_rgb) {
                    assert_eq!(out, expect, "{channels} channels, rgb {is_rgb}, blue {b}");
                }
            }
        }
    }
}
