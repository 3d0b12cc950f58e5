//! Fixed-level threshold.

use crate::Error;
use image::GrayImage;

/// Parameters of [`threshold`]. OpenCV's `cv::threshold` has no defaults; the default here is the
/// middle of the range, non-inverted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdParams {
    /// The threshold `T`. OpenCV uses `floor(T)` on 8-bit images; must be finite and within the
    /// range of a 32-bit integer.
    pub thresh: f64,
    /// `false`: `THRESH_BINARY` (`v > T` → 255, else 0); `true`: `THRESH_BINARY_INV`
    /// (`v > T` → 0, else 255).
    pub inverse: bool,
}

impl Default for ThresholdParams {
    fn default() -> Self {
        ThresholdParams {
            thresh: 127.0,
            inverse: false,
        }
    }
}

/// `floor(t)` as `cvFloor` computes it, after checking that it is representable.
pub(crate) fn integer_threshold(t: f64) -> Result<i32, Error> {
    if !(-2_147_483_648.0..2_147_483_648.0).contains(&t) {
        return Err(Error::InvalidArgument(format!(
            "threshold {t} must be a finite number in [-2147483648, 2147483648)"
        )));
    }
    Ok(t.floor() as i32)
}

/// Binarises at a fixed level with maxval 255, as `cv::threshold(src, dst, T, 255,
/// THRESH_BINARY[_INV])` on an 8-bit image (imgproc/src/thresh.cpp): with `t = floor(T)`,
/// `dst = src > t ? 255 : 0` (inverse: `src > t ? 0 : 255`). For `t < 0` every pixel is above,
/// for `t ≥ 255` none is.
pub fn threshold(image: &GrayImage, params: &ThresholdParams) -> Result<GrayImage, Error> {
    let t = integer_threshold(params.thresh)?;
    Ok(threshold_at(image, t, params.inverse))
}

/// [`threshold`] at an integer level (no parameter check needed).
pub(crate) fn threshold_at(image: &GrayImage, t: i32, inverse: bool) -> GrayImage {
    let (above, below) = if inverse { (0u8, 255u8) } else { (255u8, 0u8) };
    if t < 0 {
        return super::map_pixels(image, |_| above);
    }
    if t >= 255 {
        return super::map_pixels(image, |_| below);
    }
    let t = t as u8;
    // mask = 0xFF where v > t; xor with 0xFF for the inverse (a select that vectorises).
    let flip = if inverse { 0xFF } else { 0 };
    super::map_pixels(image, |v| u8::from(v > t).wrapping_neg() ^ flip)
}
