//! Otsu's automatic threshold.

use image::GrayImage;

/// Parameters of [`otsu`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OtsuParams {
    /// `false`: `THRESH_BINARY | THRESH_OTSU`; `true`: `THRESH_BINARY_INV | THRESH_OTSU`.
    pub inverse: bool,
}

/// The 256-bin histogram of an 8-bit image.
pub(crate) fn histogram(pixels: &[u8]) -> [u32; 256] {
    // Four partial histograms break the store-to-load dependency on runs of equal pixels.
    let mut h = [[0u32; 256]; 4];
    let mut chunks = pixels.chunks_exact(4);
    for c in &mut chunks {
        h[0][usize::from(c[0])] += 1;
        h[1][usize::from(c[1])] += 1;
        h[2][usize::from(c[2])] += 1;
        h[3][usize::from(c[3])] += 1;
    }
    for &v in chunks.remainder() {
        h[0][usize::from(v)] += 1;
    }
    let mut out = [0u32; 256];
    for (i, o) in out.iter_mut().enumerate() {
        *o = h[0][i] + h[1][i] + h[2][i] + h[3][i];
    }
    out
}

/// Otsu's level, exactly as `getThreshVal_Otsu` in OpenCV's imgproc/src/thresh.cpp computes it
/// in double precision: with `p_i = h[i] / N`, `mu = Σ i·p_i`, walking `i = 0..255`:
/// `q1 += p_i`, `mu1 = (mu1·q1_prev + i·p_i) / q1`, `mu2 = (mu − q1·mu1) / q2`, and the first `i`
/// with the largest `σ = q1·q2·(mu1 − mu2)²` wins; bins where `min(q1, q2) < FLT_EPSILON` or
/// `max(q1, q2) > 1 − FLT_EPSILON` are skipped (OpenCV's skip leaves `mu1` multiplied by `q1`,
/// which is reproduced). Constant and empty images give 0.
pub fn otsu_level(image: &GrayImage) -> u8 {
    let pixels = image.as_raw();
    if pixels.is_empty() {
        return 0;
    }
    let h = histogram(pixels);
    let scale = 1.0 / pixels.len() as f64;
    let mut mu = 0.0f64;
    for (i, &c) in h.iter().enumerate() {
        mu += i as f64 * f64::from(c);
    }
    mu *= scale;
    let eps = f64::from(f32::EPSILON);
    let (mut mu1, mut q1) = (0.0f64, 0.0f64);
    let (mut max_sigma, mut max_val) = (0.0f64, 0u8);
    for (i, &c) in h.iter().enumerate() {
        let p_i = f64::from(c) * scale;
        mu1 *= q1;
        q1 += p_i;
        let q2 = 1.0 - q1;
        if q1.min(q2) < eps || q1.max(q2) > 1.0 - eps {
            continue;
        }
        let fi = i as f64;
        mu1 = (mu1 + fi * p_i) / q1;
        let mu2 = (mu - q1 * mu1) / q2;
        let sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
        if sigma > max_sigma {
            max_sigma = sigma;
            max_val = i as u8;
        }
    }
    max_val
}

/// Binarises at Otsu's level as `cv::threshold(src, dst, 0, 255, THRESH_BINARY[_INV] |
/// THRESH_OTSU)`; returns the level (OpenCV's return value) and the image (`src > level` → 255,
/// or 0 when inverse).
pub fn otsu(image: &GrayImage, params: &OtsuParams) -> (u8, GrayImage) {
    let level = otsu_level(image);
    let out = super::threshold::threshold_at(image, i32::from(level), params.inverse);
    (level, out)
}
