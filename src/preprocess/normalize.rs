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
/// images bit for bit (see `normalize_lut` for the exact arithmetic). A constant image becomes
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
    Ok(apply_monotone_lut(image, &lut, smin, smax))
}

/// A 16-bit form of the table on `smin..=smax`: with `d = v − smin`,
/// `lut[v] == (d·ah + ((d·al) >> 16) + bh) >> t` (all products and sums in 16-bit lanes: `pmullw`,
/// `pmulhuw`), i.e. an affine map with a 16+t-bit slope `ah·2^16 + al`. Found by search around the
/// table's slope and then checked against the table for every value in the range; `None` when
/// there is none (exact ties or saturation can prevent it).
pub(crate) fn affine_form(lut: &[u8; 256], smin: u8, smax: u8) -> Option<AffineForm> {
    let span = i64::from(smax - smin);
    let want = |d: i64| i64::from(lut[(i64::from(smin) + d) as usize]);
    let slope = if span == 0 {
        0.0
    } else {
        (want(span) - want(0)) as f64 / span as f64
    };
    for t in (0..=8u32).rev() {
        let centre = (slope * (1u64 << (16 + t)) as f64).round() as i64;
        for a in (centre - 4).max(0)..=centre + 4 {
            let (ah, al) = (a >> 16, a & 0xFFFF);
            if ah * span > 65535 {
                continue;
            }
            let g = |d: i64| d * ah + ((d * al) >> 16);
            let lo = (0..=span).map(|d| (want(d) << t) - g(d)).max()?;
            let hi = (0..=span).map(|d| ((want(d) + 1) << t) - 1 - g(d)).min()?;
            if lo >= 0 && lo <= hi && g(span) + lo <= 65535 {
                return Some(AffineForm {
                    ah: ah as u16,
                    al: al as u16,
                    bh: lo as u16,
                    t,
                });
            }
        }
    }
    None
}

/// See [`affine_form`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct AffineForm {
    ah: u16,
    al: u16,
    bh: u16,
    t: u32,
}

impl AffineForm {
    #[inline(always)]
    fn apply(self, d: u16) -> u8 {
        let hi = ((u32::from(d) * u32::from(self.al)) >> 16) as u16;
        (d.wrapping_mul(self.ah)
            .wrapping_add(hi)
            .wrapping_add(self.bh)
            >> self.t) as u8
    }
}

/// Applies a table known to be used only on values in `smin..=smax`: through an exact 16-bit
/// affine form when there is one (vectorises), through the table otherwise.
pub(crate) fn apply_monotone_lut(
    image: &GrayImage,
    lut: &[u8; 256],
    smin: u8,
    smax: u8,
) -> GrayImage {
    // A copy then the in-place pass: one place chooses the table's form (a frame copy is small
    // beside the detection that follows).
    let mut out = image.clone();
    apply_monotone_lut_in_place(&mut out, lut, smin, smax);
    out
}

/// [`apply_monotone_lut`] on pixels in place (the same bytes, no second frame buffer).
pub(crate) fn apply_monotone_lut_in_place(pixels: &mut [u8], lut: &[u8; 256], smin: u8, smax: u8) {
    if let Some(f) = affine_form(lut, smin, smax) {
        for v in pixels.iter_mut() {
            *v = f.apply(u16::from(v.wrapping_sub(smin)));
        }
        return;
    }
    // A decreasing table (normalise then invert): the form of its complement, complemented.
    let mut complement = *lut;
    for c in complement.iter_mut() {
        *c = 255 - *c;
    }
    if let Some(f) = affine_form(&complement, smin, smax) {
        for v in pixels.iter_mut() {
            *v = 255 - f.apply(u16::from(v.wrapping_sub(smin)));
        }
        return;
    }
    for v in pixels.iter_mut() {
        *v = lut[usize::from(*v)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_form_reproduces_the_table_when_found() {
        let mut found = 0;
        for smin in (0..=255u8).step_by(7) {
            for smax in (smin..=255u8).step_by(5) {
                for (alpha, beta) in [(0.0, 255.0), (10.0, 200.0), (0.0, 1.0), (255.0, 0.0)] {
                    let lut = normalize_lut(smin, smax, alpha, beta);
                    if let Some(f) = affine_form(&lut, smin, smax) {
                        found += 1;
                        for v in smin..=smax {
                            assert_eq!(f.apply(u16::from(v - smin)), lut[usize::from(v)]);
                        }
                    }
                }
            }
        }
        eprintln!("affine forms found: {found}");
        assert!(found > 1000, "{found}");
    }
}
