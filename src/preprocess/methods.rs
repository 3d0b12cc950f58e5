//! The seed paper's pre-processing pipelines for underwater 3D markers.
//!
//! * [`method_clahe`]: CLAHE (clip 2.0, 8×8) → invert → normalize 0..255 → blur 3×3;
//! * [`method_normalize`]: normalize 0..255 → invert;
//! * [`iterative_threshold`]: for `t = 0, 5, …, 255`, inverse threshold at `t`, then blur 3×3 —
//!   one binarised image per `t`, for the detector to choose from.
//!
//! Each pipeline equals the same chain of OpenCV calls byte for byte (the parity tests compare
//! them with OpenCV's `createCLAHE`, `bitwise_not`, `normalize`, `threshold` and `blur`).

use super::normalize::{apply_monotone_lut, apply_monotone_lut_in_place, min_max, normalize_lut};
use super::{BlurParams, ClaheParams, box_blur, clahe, threshold::threshold_at};
use crate::Error;
use image::GrayImage;

/// Parameters of [`method_clahe`] (the paper's values by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodClaheParams {
    /// The CLAHE step's parameters (default clip 2.0, 8×8 tiles).
    pub clahe: ClaheParams,
}

impl Default for MethodClaheParams {
    fn default() -> Self {
        MethodClaheParams {
            clahe: ClaheParams {
                clip_limit: 2.0,
                tiles_x: 8,
                tiles_y: 8,
            },
        }
    }
}

/// `blur(normalize(255 − clahe(src), 0, 255, NORM_MINMAX), 3×3)`. The inversion and the
/// normalisation are applied as one look-up table (the inverted image's extremes are
/// `255 − max` and `255 − min`), which gives the same bytes in one pass, in place on the CLAHE
/// image.
pub fn method_clahe(image: &GrayImage, params: &MethodClaheParams) -> Result<GrayImage, Error> {
    let c = clahe(image, &params.clahe)?;
    invert_normalize_blur(c)
}

/// [`method_clahe`] on an image the caller no longer needs: it is dropped as soon as CLAHE has
/// read it, so no more than two frame buffers are alive at a time.
pub fn method_clahe_owned(
    image: GrayImage,
    params: &MethodClaheParams,
) -> Result<GrayImage, Error> {
    let c = clahe(&image, &params.clahe)?;
    drop(image);
    invert_normalize_blur(c)
}

/// The part of the CLAHE method after CLAHE.
fn invert_normalize_blur(mut c: GrayImage) -> Result<GrayImage, Error> {
    let (smin, smax) = min_max(c.as_raw());
    let n = normalize_lut(255 - smax, 255 - smin, 0.0, 255.0);
    let mut lut = [0u8; 256];
    for (v, l) in lut.iter_mut().enumerate() {
        *l = n[255 - v];
    }
    apply_monotone_lut_in_place(&mut c, &lut, smin, smax);
    box_blur(&c, &BlurParams::default())
}

/// `255 − normalize(src, 0, 255, NORM_MINMAX)`, as one look-up table.
pub fn method_normalize(image: &GrayImage) -> GrayImage {
    let (smin, smax, lut) = normalize_invert_lut(image);
    apply_monotone_lut(image, &lut, smin, smax)
}

/// [`method_normalize`] in place.
pub fn method_normalize_in_place(image: &mut GrayImage) {
    let (smin, smax, lut) = normalize_invert_lut(image);
    apply_monotone_lut_in_place(image, &lut, smin, smax);
}

/// The image's extremes and the table of `255 − normalize(v)`.
fn normalize_invert_lut(image: &GrayImage) -> (u8, u8, [u8; 256]) {
    let (smin, smax) = min_max(image.as_raw());
    let mut lut = normalize_lut(smin, smax, 0.0, 255.0);
    for l in lut.iter_mut() {
        *l = 255 - *l;
    }
    (smin, smax, lut)
}

/// Parameters of [`iterative_threshold`] (the paper's sweep by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IterativeThresholdParams {
    /// First threshold.
    pub start: u8,
    /// Step between thresholds (≥ 1).
    pub step: u8,
    /// Last threshold included if reached (`start + k·step ≤ end`).
    pub end: u8,
    /// Blur kernel applied after each threshold (3×3).
    pub blur: BlurParams,
}

impl Default for IterativeThresholdParams {
    fn default() -> Self {
        IterativeThresholdParams {
            start: 0,
            step: 5,
            end: 255,
            blur: BlurParams::default(),
        }
    }
}

/// The iterative-threshold sweep as a lazy iterator of `(t, blur(threshold_inv(src, t)))`:
/// `cv::threshold(src, b, t, 255, THRESH_BINARY_INV)` then `cv::blur(b, b, Size(3, 3))` for
/// each `t`. Each image is computed when the iterator reaches it.
pub fn iterative_threshold<'a>(
    image: &'a GrayImage,
    params: &IterativeThresholdParams,
) -> Result<IterativeThreshold<'a>, Error> {
    if params.step == 0 {
        return Err(Error::InvalidArgument(
            "iterative threshold step must be at least 1".into(),
        ));
    }
    // Validates the kernel once, so that next() cannot fail.
    box_blur(&GrayImage::new(1, 1), &params.blur)?;
    Ok(IterativeThreshold {
        image,
        params: *params,
        next: (params.start <= params.end).then_some(params.start),
    })
}

/// One step of the sweep: `blur(threshold(src, t, 255, THRESH_BINARY_INV), Size(3, 3))`, the
/// same bytes as [`iterative_threshold`] yields for `t` (for callers that process thresholds
/// independently, e.g. in parallel).
pub fn inverse_threshold_blur(image: &GrayImage, t: u8) -> GrayImage {
    sweep_step(image, t, &BlurParams::default())
}

/// [`inverse_threshold_blur`] into `out` (`width × height` bytes after, whatever it held), to reuse
/// its allocation.
pub(crate) fn inverse_threshold_blur_into(image: &GrayImage, t: u8, out: &mut Vec<u8>) {
    if !inverse_threshold_blur3(image, t, out) {
        out.clear();
        out.extend_from_slice(inverse_threshold_blur(image, t).as_raw());
    }
}

fn sweep_step(image: &GrayImage, t: u8, b: &BlurParams) -> GrayImage {
    if (b.kernel_width, b.kernel_height) == (3, 3) {
        let mut out = Vec::new();
        if inverse_threshold_blur3(image, t, &mut out) {
            return super::image_from_vec(image.width(), image.height(), out);
        }
    }
    let binary = threshold_at(image, i32::from(t), true);
    box_blur(&binary, b).unwrap_or(binary)
}

/// Iterator returned by [`iterative_threshold`].
#[derive(Debug, Clone)]
pub struct IterativeThreshold<'a> {
    image: &'a GrayImage,
    params: IterativeThresholdParams,
    next: Option<u8>,
}

impl Iterator for IterativeThreshold<'_> {
    type Item = (u8, GrayImage);

    fn next(&mut self) -> Option<Self::Item> {
        let t = self.next?;
        self.next = t
            .checked_add(self.params.step)
            .filter(|&n| n <= self.params.end);
        Some((t, sweep_step(self.image, t, &self.params.blur)))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = match self.next {
            None => 0,
            Some(t) => usize::from((self.params.end - t) / self.params.step) + 1,
        };
        (n, Some(n))
    }
}

impl ExactSizeIterator for IterativeThreshold<'_> {}

/// `blur(threshold(src, t, 255, THRESH_BINARY_INV), 3×3)` in one pass. The thresholded image is
/// 0/255, so every 3×3 window sum is `255·k` with `k` the number of pixels `≤ t` in the window
/// (`BORDER_REFLECT_101`); counting in bytes and then applying the box filter's own division to
/// `255·k` gives exactly the bytes of the two-step computation. The bytes go to `out` (resized
/// to `width × height`, every byte written: a buffer of that size is not zeroed first); `false` if the 3×3 division has no 16-bit form (it has; checked by the unit test
/// below).
fn inverse_threshold_blur3(src: &GrayImage, t: u8, out: &mut Vec<u8>) -> bool {
    let Some(form) = count_to_pixel() else {
        return false;
    };
    crate::simd::widest(SweepStep { src, t, out, form });
    true
}

/// [`inverse_threshold_blur3`]'s loops, dispatched to AVX2 where the CPU has it (`crate::simd`).
struct SweepStep<'a> {
    src: &'a GrayImage,
    t: u8,
    out: &'a mut Vec<u8>,
    form: (u16, u16, u32),
}

impl crate::simd::Kernel for SweepStep<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, _wide: bool) {
        sweep_step_3x3(self.src, self.t, self.out, self.form)
    }
}

#[inline(always)]
fn sweep_step_3x3(src: &GrayImage, t: u8, out: &mut Vec<u8>, (a, b, shift): (u16, u16, u32)) {
    use super::{Border, border_interpolate};
    let (w, h) = (src.width() as usize, src.height() as usize);
    if w == 0 || h == 0 {
        out.clear();
        return;
    }
    let px = src.as_raw();
    let (xl, xr) = (
        border_interpolate(-1, w as i64, Border::Reflect101),
        border_interpolate(w as i64, w as i64, Border::Reflect101),
    );
    // Horizontal counts of one source row, through a padded 0/1 mask.
    let mut mask = vec![0u8; w + 2];
    let src_row = |y: usize| &px[y * w..(y + 1) * w];
    let row_of = |k: i64| border_interpolate(k, h as i64, Border::Reflect101);
    let mut ring = vec![0u8; 3 * w];
    let (r0, rest) = ring.split_at_mut(w);
    let (r1, r2) = rest.split_at_mut(w);
    let mut rows = [r0, r1, r2];
    row_counts(src_row(row_of(-1)), t, (xl, xr), &mut mask, rows[0]);
    row_counts(src_row(row_of(0)), t, (xl, xr), &mut mask, rows[1]);
    // Every byte is written below: a buffer of the right size from the sweep's previous
    // threshold is not zeroed again (2 MB a threshold at 1080p).
    out.resize(w * h, 0);
    for (y, line) in out.chunks_exact_mut(w).enumerate() {
        row_counts(
            src_row(row_of(y as i64 + 1)),
            t,
            (xl, xr),
            &mut mask,
            rows[2],
        );
        {
            let (r0, r1, r2) = (&rows[0][..w], &rows[1][..w], &rows[2][..w]);
            for (((o, &c0), &c1), &c2) in line.iter_mut().zip(r0).zip(r1).zip(r2) {
                let k = u16::from(c0 + c1 + c2);
                *o = (k.wrapping_mul(a).wrapping_add(b) >> shift) as u8;
            }
        }
        rows.rotate_left(1);
    }
}

/// Horizontal 3-pixel counts of `v ≤ t` along `row` (border columns `edges`), through the padded
/// 0/1 `mask` (`row.len() + 2` bytes). A function rather than a closure so that it is inlined
/// into the AVX2 copy of the sweep step (a closure is a function of its own).
#[inline(always)]
fn row_counts(row: &[u8], t: u8, (xl, xr): (usize, usize), mask: &mut [u8], out: &mut [u8]) {
    let w = row.len();
    for (o, &v) in mask[1..=w].iter_mut().zip(row) {
        *o = u8::from(v <= t);
    }
    mask[0] = mask[1 + xl];
    mask[w + 1] = mask[1 + xr];
    for (o, win) in out.iter_mut().zip(mask.windows(3)) {
        *o = win[0] + win[1] + win[2];
    }
}

/// The 3×3 box filter's output for a window of `k` white (255) pixels, `k = 0..=9`, written as
/// `(k·a + b) >> shift` in 16-bit arithmetic: found once by search and checked against the box
/// filter's own division for all ten values (so the fused sweep is exact by construction).
fn count_to_pixel() -> Option<(u16, u16, u32)> {
    use super::blur::{fixed_point, mulhi_multiplier};
    use std::sync::OnceLock;
    static FORM: OnceLock<Option<(u16, u16, u32)>> = OnceLock::new();
    *FORM.get_or_init(|| {
        let (m, k) = mulhi_multiplier(9)?;
        let dd = fixed_point(9).0 as u64;
        let want: Vec<i64> = (0..=9u64)
            .map(|c| ((((255 * c + dd) * u64::from(m)) >> 16) >> k) as i64)
            .collect();
        for shift in 4..=12u32 {
            for a in 0..=(65535 / 9) as i64 {
                let lo = (0..=9).map(|c| (want[c as usize] << shift) - c * a).max()?;
                let hi = (0..=9)
                    .map(|c| ((want[c as usize] + 1) << shift) - 1 - c * a)
                    .min()?;
                if lo >= 0 && lo <= hi && 9 * a + lo <= 65535 {
                    return Some((a as u16, lo as u16, shift));
                }
            }
        }
        None
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_form_exists_and_is_exact() {
        let (a, b, shift) = count_to_pixel().expect("a 16-bit form of the 3×3 division");
        // k white pixels in a 3×3 image: the centre's window is the whole image.
        for k in 0..=9u32 {
            let g = GrayImage::from_fn(3, 3, |x, y| {
                image::Luma([if y * 3 + x < k { 255 } else { 0 }])
            });
            let centre = box_blur(&g, &BlurParams::default())
                .unwrap()
                .get_pixel(1, 1)[0];
            assert_eq!(((k as u16 * a + b) >> shift) as u8, centre, "k = {k}");
        }
    }

    #[test]
    fn fused_sweep_step_equals_threshold_then_blur() {
        for (w, h) in [(1, 1), (1, 5), (5, 1), (2, 2), (3, 7), (17, 9), (40, 3)] {
            let g = GrayImage::from_fn(w, h, |x, y| image::Luma([((x * 37 + y * 91) % 256) as u8]));
            for t in [0u8, 5, 100, 200, 254, 255] {
                let two_step = box_blur(
                    &threshold_at(&g, i32::from(t), true),
                    &BlurParams::default(),
                )
                .unwrap();
                let mut fused = vec![1, 2, 3];
                assert!(inverse_threshold_blur3(&g, t, &mut fused));
                assert_eq!(fused, two_step.as_raw().as_slice(), "{w}x{h} t={t}");
                // The baseline copy too (the call above takes the AVX2 one on AVX2 CPUs).
                let mut base = Vec::new();
                let form = count_to_pixel().expect("a 16-bit form");
                crate::simd::baseline(SweepStep {
                    src: &g,
                    t,
                    out: &mut base,
                    form,
                });
                assert_eq!(base, fused, "baseline {w}x{h} t={t}");
                let mut into = vec![9; 5];
                inverse_threshold_blur_into(&g, t, &mut into);
                assert_eq!(into, fused, "{w}x{h} t={t}");
                // A buffer of the same size, or longer, from an earlier threshold: every byte
                // is overwritten (the sweep reuses its buffer without zeroing it).
                for extra in [0, 7] {
                    let mut reused = vec![0xAB; (w * h) as usize + extra];
                    inverse_threshold_blur_into(&g, t, &mut reused);
                    assert_eq!(reused, fused, "reused {w}x{h} t={t} +{extra}");
                }
            }
        }
    }
}
