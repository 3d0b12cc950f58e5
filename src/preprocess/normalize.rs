//! Min/max normalisation.

use crate::Error;
use image::GrayImage;

/// Parameters of [`min_max_normalize`]: the output range. `cv::normalize`'s own defaults
/// (`alpha = 1, beta = 0`) are meant for `NORM_L2`; for `NORM_MINMAX` the useful default, and the
/// one the seed paper uses, is 0..255.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalizeParams {
    /// One end of the output range (OpenCV's `alpha`).
    pub alpha: f64,
    /// The other end (OpenCV's `beta`); the range is `[min(alpha, beta), max(alpha, beta)]`.
    pub beta: f64,
}

impl Default for NormalizeParams {
    fn default() -> Self {
        NormalizeParams {
            alpha: 0.0,
            beta: 255.0,
        }
    }
}

/// Smallest and largest pixel (`(0, 0)` for an empty image).
pub(crate) fn min_max(pixels: &[u8]) -> (u8, u8) {
    if pixels.is_empty() {
        return (0, 0);
    }
    // Lane-wise partial minima/maxima vectorise; the final fold is over 32 lanes.
    let mut lo = [255u8; 32];
    let mut hi = [0u8; 32];
    let mut chunks = pixels.chunks_exact(32);
    for c in &mut chunks {
        for k in 0..32 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let mut mn = lo.iter().copied().min().unwrap_or(255);
    let mut mx = hi.iter().copied().max().unwrap_or(0);
    for &v in chunks.remainder() {
        mn = mn.min(v);
        mx = mx.max(v);
    }
    (mn, mx)
}

/// The look-up table `cv::normalize(src, dst, alpha, beta, NORM_MINMAX)` applies to an 8-bit image
/// whose extremes are `smin`, `smax` (core/src/norm.dispatch.cpp, then `convertTo`,
/// core/src/convert_scale.simd.hpp): in double, `scale = (dmax − dmin) · (1 / (smax − smin))`
/// (0 for a constant image) and `shift = dmin − smin · scale`; both are cast to float and each
/// pixel becomes `saturate(round_half_even(fma(v, scale, shift)))` — OpenCV's AVX2 code uses a
/// fused multiply-add here, on the vector and on the scalar path alike (measured).
pub(crate) fn normalize_lut(smin: u8, smax: u8, alpha: f64, beta: f64) -> [u8; 256] {
    let (dmin, dmax) = (alpha.min(beta), alpha.max(beta));
    let span = f64::from(smax) - f64::from(smin);
    let scale = (dmax - dmin) * if span > f64::EPSILON { 1.0 / span } else { 0.0 };
    let shift = dmin - f64::from(smin) * scale;
    let (a, b) = (scale as f32, shift as f32);
    let mut lut = [0u8; 256];
    for (v, out) in lut.iter_mut().enumerate() {
        *out = super::saturate_u8_f32((v as f32).mul_add(a, b));
    }
    lut
}

/// Stretches the image linearly so that its minimum maps to `min(alpha, beta)` and its maximum
/// to `max(alpha, beta)`; matches `cv::normalize(src, dst, alpha, beta, NORM_MINMAX)` on 8-bit
/// images bit for bit (see [`normalize_lut`] for the exact arithmetic). A constant image becomes
/// `round(min(alpha, beta))` everywhere (saturated to 0..255). `alpha` and `beta` must be finite.
pub fn min_max_normalize(image: &GrayImage, params: &NormalizeParams) -> Result<GrayImage, Error> {
    if !params.alpha.is_finite() || !params.beta.is_finite() {
        return Err(Error::InvalidArgument(format!(
            "normalize range [{}, {}] must be finite",
            params.alpha, params.beta
        )));
    }
    let (smin, smax) = min_max(image.as_raw());
    let lut = normalize_lut(smin, smax, params.alpha, params.beta);
    Ok(super::apply_lut(image, &lut))
}
