//! Adaptive mean threshold (`cv::adaptiveThreshold` with `ADAPTIVE_THRESH_MEAN_C`).

use super::Border;
use super::blur::{MAX_KERNEL_SIDE, box_filter_rows};
use crate::Error;
use image::GrayImage;

/// Parameters of [`adaptive_threshold`]. OpenCV has no defaults; these are the ArUco detector's
/// first scale (`adaptiveThreshWinSizeMin = 3`, `adaptiveThreshConstant = 7`). The detector calls
/// it with `inverse = true` (`THRESH_BINARY_INV`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveThresholdParams {
    /// Side of the square window the mean is taken over: odd and at least 3.
    pub block_size: u32,
    /// The constant `C` subtracted from the mean (finite, |C| < 2^31).
    pub c: f64,
    /// `false`: `THRESH_BINARY`; `true`: `THRESH_BINARY_INV`.
    pub inverse: bool,
}

impl Default for AdaptiveThresholdParams {
    fn default() -> Self {
        AdaptiveThresholdParams {
            block_size: 3,
            c: 7.0,
            inverse: false,
        }
    }
}

/// Adaptive threshold with maxval 255, exactly as `cv::adaptiveThreshold(src, dst, 255,
/// ADAPTIVE_THRESH_MEAN_C, type, block, C)` (imgproc/src/thresh.cpp):
///
/// * the mean `m` is OpenCV's rounded box filter over `block × block` with
///   `BORDER_REPLICATE | BORDER_ISOLATED` (so on a one-row or one-column image the window shrinks
///   to that row or column), rounded as in [`box_blur`](super::blur::box_blur);
/// * `THRESH_BINARY`: `dst = src − m > −ceil(C) ? 255 : 0`;
///   `THRESH_BINARY_INV`: `dst = src − m ≤ −floor(C) ? 255 : 0`.
pub fn adaptive_threshold(
    image: &GrayImage,
    params: &AdaptiveThresholdParams,
) -> Result<GrayImage, Error> {
    let b = params.block_size;
    if b < 3 || b % 2 == 0 || b > MAX_KERNEL_SIDE {
        return Err(Error::InvalidArgument(format!(
            "adaptive threshold block size {b} must be odd and in 3..={MAX_KERNEL_SIDE}"
        )));
    }
    let c = params.c;
    if !c.is_finite() || c.abs() >= 2_147_483_648.0 {
        return Err(Error::InvalidArgument(format!(
            "adaptive threshold constant C = {c} must be finite with |C| < 2^31"
        )));
    }
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Ok(image.clone());
    }
    let mut out = Vec::with_capacity(w * h);
    // |src − m| ≤ 255, so clamping the integer delta to ±512 changes no comparison.
    let idelta = if params.inverse { c.floor() } else { c.ceil() }.clamp(-512.0, 512.0) as i16;
    let kw = if w == 1 { 1 } else { b as usize };
    let kh = if h == 1 { 1 } else { b as usize };
    let src = image.as_raw();
    let flip = if params.inverse { 0xFF } else { 0 };
    box_filter_rows(image, kw, kh, Border::Replicate, &mut out, |y, row| {
        let s = &src[y * w..(y + 1) * w];
        // BINARY: v − m > −idelta  ⇔  v + idelta > m; BINARY_INV is its complement.
        for (o, &v) in row.iter_mut().zip(s) {
            let above = i16::from(v).wrapping_add(idelta) > i16::from(*o);
            *o = u8::from(above).wrapping_neg() ^ flip;
        }
    });
    Ok(super::image_from_vec(image.width(), image.height(), out))
}
