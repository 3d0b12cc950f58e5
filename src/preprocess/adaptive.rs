//! Adaptive mean threshold (`cv::adaptiveThreshold` with `ADAPTIVE_THRESH_MEAN_C`).

use super::adaptive_fast::{self, AdaptiveScratch};
use super::blur::{MAX_KERNEL_SIDE, box_filter_rows};
use super::{Border, GrayView};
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
    let w = image.width() as usize;
    let mut out = vec![0u8; w * image.height() as usize];
    adaptive_threshold_into(
        GrayView::of(image),
        params,
        &mut out,
        w,
        &mut AdaptiveScratch::default(),
        None,
    )?;
    Ok(super::image_from_vec(image.width(), image.height(), out))
}

/// [`adaptive_threshold`] writing row `y` of the result to `out[y·stride ..][..width]` (e.g.
/// straight into a contour finder's padded label buffer), with reusable working memory;
/// `source` names the image for the calls that share its row classes (see
/// `adaptive_fast::adaptive_threshold_fast`: one name must always stand for the same pixels).
/// Errors as [`adaptive_threshold`], and `InvalidArgument` when `out` cannot hold the rows.
pub(crate) fn adaptive_threshold_into(
    image: GrayView<'_>,
    params: &AdaptiveThresholdParams,
    out: &mut [u8],
    stride: usize,
    scratch: &mut AdaptiveScratch,
    source: Option<u64>,
) -> Result<(), Error> {
    let b = params.block_size;
    if b < 3 || b.is_multiple_of(2) || b > MAX_KERNEL_SIDE {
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
    let (w, h) = (image.width(), image.height());
    if w == 0 || h == 0 {
        return Ok(());
    }
    if stride < w || out.len() < (h - 1) * stride + w {
        return Err(Error::InvalidArgument(format!(
            "adaptive threshold output of {} bytes with stride {stride} cannot hold {w}x{h}",
            out.len()
        )));
    }
    // |src − m| ≤ 255, so clamping the integer delta to ±512 changes no comparison.
    let idelta = if params.inverse { c.floor() } else { c.ceil() }.clamp(-512.0, 512.0) as i16;
    let kw = if w == 1 { 1 } else { b as usize };
    let kh = if h == 1 { 1 } else { b as usize };
    let inverse = params.inverse;
    if adaptive_fast::adaptive_threshold_fast(
        image,
        (kw, kh),
        idelta,
        inverse,
        out,
        stride,
        scratch,
        source,
    ) {
        return Ok(());
    }
    let dense = adaptive_dense(&image.to_image(), kw, kh, idelta, inverse);
    for (dst, row) in out.chunks_mut(stride).zip(dense.as_raw().chunks_exact(w)) {
        dst[..w].copy_from_slice(row);
    }
    Ok(())
}

/// The general path: OpenCV's box filter row by row, then the comparison.
fn adaptive_dense(
    image: &GrayImage,
    kw: usize,
    kh: usize,
    idelta: i16,
    inverse: bool,
) -> GrayImage {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let src = image.as_raw();
    let mut out = Vec::with_capacity(w * h);
    let flip = if inverse { 0xFF } else { 0 };
    box_filter_rows(image, kw, kh, Border::Replicate, &mut out, |y, row| {
        let s = &src[y * w..(y + 1) * w];
        // BINARY: v − m > −idelta  ⇔  v + idelta > m; BINARY_INV is its complement.
        for (o, &v) in row.iter_mut().zip(s) {
            let above = i16::from(v).wrapping_add(idelta) > i16::from(*o);
            *o = u8::from(above).wrapping_neg() ^ flip;
        }
    });
    super::image_from_vec(image.width(), image.height(), out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn splitmix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Random images of four kinds: noise; large constant rectangles over a constant background
    /// (with a few noisy pixels); the iterative method's blurred binary images (ten values);
    /// one constant value.
    fn image(seed: u64, w: u32, h: u32) -> GrayImage {
        let mut s = seed;
        let kind = splitmix(&mut s) % 4;
        let mut g = GrayImage::from_pixel(w, h, image::Luma([(splitmix(&mut s) % 256) as u8]));
        match kind {
            0 => g.pixels_mut().for_each(|p| p[0] = splitmix(&mut s) as u8),
            1 | 2 => {
                for _ in 0..1 + splitmix(&mut s) % 6 {
                    let (x0, y0) = (splitmix(&mut s) % w as u64, splitmix(&mut s) % h as u64);
                    let (rw, rh) = (
                        1 + splitmix(&mut s) % w as u64,
                        1 + splitmix(&mut s) % h as u64,
                    );
                    let v = if kind == 2 {
                        ((splitmix(&mut s) % 10) * 255 / 9) as u8
                    } else {
                        splitmix(&mut s) as u8
                    };
                    for y in y0..(y0 + rh).min(h as u64) {
                        for x in x0..(x0 + rw).min(w as u64) {
                            g.put_pixel(x as u32, y as u32, image::Luma([v]));
                        }
                    }
                }
                for _ in 0..splitmix(&mut s) % 4 {
                    let (x, y) = (splitmix(&mut s) % w as u64, splitmix(&mut s) % h as u64);
                    g.put_pixel(x as u32, y as u32, image::Luma([splitmix(&mut s) as u8]));
                }
            }
            _ => {}
        }
        g
    }

    /// The fast path (column sums, constant-window skipping) gives the general box filter's
    /// bytes: random sizes (thin, narrower than a chunk, several chunks), window sizes whose
    /// means take each of the box filter's division rules, several constants, both types.
    #[test]
    fn fast_path_equals_dense_path() {
        let sizes = [
            (1, 1),
            (1, 7),
            (9, 1),
            (2, 2),
            (5, 3),
            (15, 15),
            (16, 9),
            (17, 4),
            (33, 20),
            (64, 31),
            (150, 60),
            (97, 97),
            (300, 120),
            (2001, 1),
            (1, 700),
        ];
        let blocks = [
            3u32, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31, 33, 51, 63, 101, 301, 1001,
        ];
        let cs: [f64; 8] = [-300.0, -3.5, 0.0, 0.5, 1.0, 7.0, 7.5, 300.0];
        let mut fast = 0usize;
        let mut seed = 0u64;
        // One scratch for every case: reuse across sizes must not change a byte.
        let mut scratch = AdaptiveScratch::default();
        for &(w, h) in &sizes {
            for &b in &blocks {
                for rep in 0..3 {
                    seed += 1;
                    let g = image(seed, w, h);
                    let c = cs[(seed as usize + rep) % cs.len()];
                    for inverse in [false, true] {
                        let (kw, kh) = (
                            if w == 1 { 1 } else { b as usize },
                            if h == 1 { 1 } else { b as usize },
                        );
                        let idelta = if inverse { c.floor() } else { c.ceil() } as i16;
                        let want = adaptive_dense(&g, kw, kh, idelta, inverse);
                        let mut got = vec![0u8; (w * h) as usize];
                        if adaptive_fast::adaptive_threshold_fast(
                            GrayView::of(&g),
                            (kw, kh),
                            idelta,
                            inverse,
                            &mut got,
                            w as usize,
                            &mut scratch,
                            None,
                        ) {
                            fast += 1;
                            assert_eq!(
                                got,
                                want.as_raw().as_slice(),
                                "{w}x{h} block {b} C {c} inverse {inverse} seed {seed}"
                            );
                        }
                        let p = AdaptiveThresholdParams {
                            block_size: b,
                            c,
                            inverse,
                        };
                        assert_eq!(adaptive_threshold(&g, &p).unwrap(), want);
                    }
                }
            }
        }
        // Nearly every case takes the fast path (1×1 images and a few huge windows do not).
        assert!(
            fast > sizes.len() * blocks.len() * 4,
            "fast path taken {fast} times"
        );
    }

    /// The detector's windows on a 1080p-wide image take the fast path.
    #[test]
    fn detector_windows_take_the_fast_path() {
        for b in [3usize, 13, 23, 33, 53] {
            assert!(adaptive_fast::is_supported(1920, 1080, b, b), "block {b}");
        }
    }

    /// Row classes shared between calls on one named source (the detector's three window
    /// sizes) change no byte: images of constant rectangles and noise, alternated, named and
    /// unnamed, each call against the general path. And the sharing is real: an image named as
    /// the one before it is thresholded with that image's classes.
    #[test]
    fn named_sources_share_row_classes_and_change_no_byte() {
        let (w, h) = (150u32, 60u32);
        let images: Vec<GrayImage> = (0..6).map(|k| image(900 + k, w, h)).collect();
        let mut scratch = AdaptiveScratch::default();
        let threshold =
            |g: &GrayImage, b: u32, name: Option<u64>, scratch: &mut AdaptiveScratch| {
                let p = AdaptiveThresholdParams {
                    block_size: b,
                    c: 7.0,
                    inverse: true,
                };
                let mut out = vec![0u8; (w * h) as usize];
                adaptive_threshold_into(GrayView::of(g), &p, &mut out, w as usize, scratch, name)
                    .unwrap();
                out
            };
        let dense = |g: &GrayImage, b: usize| adaptive_dense(g, b, b, 7, true).into_raw();
        let mut calls = 0;
        for round in 0..3u64 {
            for (k, g) in images.iter().enumerate() {
                for (j, b) in [3u32, 13, 23].into_iter().enumerate() {
                    // Named in most calls; unnamed sometimes (classified afresh).
                    let name = (!(k + j + round as usize).is_multiple_of(4)).then_some(k as u64);
                    let got = threshold(g, b, name, &mut scratch);
                    assert!(
                        got == dense(g, b as usize),
                        "image {k} block {b} name {name:?}"
                    );
                    calls += 1;
                }
            }
        }
        assert_eq!(calls, 54);
        // A constant image's classes used for a noisy one: every window reads as constant.
        let flat = GrayImage::from_pixel(w, h, image::Luma([100]));
        let noisy = GrayImage::from_fn(w, h, |x, y| {
            image::Luma([((x * 37 + y * 91 + x * y) % 251) as u8])
        });
        threshold(&flat, 3, Some(77), &mut scratch);
        let misnamed = threshold(&noisy, 13, Some(77), &mut scratch);
        assert!(misnamed != dense(&noisy, 13), "the classes were not shared");
        let renamed = threshold(&noisy, 13, Some(78), &mut scratch);
        assert!(renamed == dense(&noisy, 13));
    }

    /// Writing with a row stride (into a padded buffer) gives the same rows and leaves the
    /// padding alone; an output too short is an error.
    #[test]
    fn strided_output() {
        let mut scratch = AdaptiveScratch::default();
        for (seed, (w, h)) in [(1, 1), (40, 30), (150, 60), (1, 9), (9, 1)]
            .into_iter()
            .enumerate()
        {
            let g = image(100 + seed as u64, w, h);
            for b in [3u32, 13, 23, 101, 301] {
                let p = AdaptiveThresholdParams {
                    block_size: b,
                    c: 7.0,
                    inverse: true,
                };
                let want = adaptive_threshold(&g, &p).unwrap();
                let (w, h) = (w as usize, h as usize);
                let stride = w + 2;
                let mut out = vec![77u8; stride * (h + 2)];
                adaptive_threshold_into(
                    GrayView::of(&g),
                    &p,
                    &mut out[stride + 1..],
                    stride,
                    &mut scratch,
                    None,
                )
                .unwrap();
                for y in 0..h + 2 {
                    for x in 0..stride {
                        let v = out[y * stride + x];
                        if (1..=h).contains(&y) && (1..=w).contains(&x) {
                            assert_eq!(v, want.as_raw()[(y - 1) * w + x - 1], "{w}x{h} b {b}");
                        } else {
                            assert_eq!(v, 77, "padding written at {x},{y}");
                        }
                    }
                }
                let short = &mut out[..(h - 1) * stride + w - 1];
                assert!(
                    adaptive_threshold_into(
                        GrayView::of(&g),
                        &p,
                        short,
                        stride,
                        &mut scratch,
                        None
                    )
                    .is_err()
                );
            }
        }
    }
}
