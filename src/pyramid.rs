//! Image scaling for the Aruco3 detection path: bilinear resize (`cv::resize` with
//! `INTER_LINEAR`), the Gaussian pyramid (`cv::pyrDown`, `cv::buildPyramid`), and the level
//! arithmetic of `ArucoDetector::detectMarkers` when `useAruco3Detection` is on.
//!
//! All of it is integer arithmetic on 8-bit images and reproduces OpenCV 4.14 bit for bit
//! (imgproc/src/resize.cpp, imgproc/src/pyramids.cpp, objdetect/src/aruco/aruco_detector.cpp).
//! The IPP HAL does not take part: it declines 8-bit linear resize (not exact) and IPP pyramid
//! building is disabled in OpenCV.

use crate::Error;
use crate::preprocess::{Border, border_interpolate};
use image::GrayImage;

/// Fixed-point bits of the interpolation coefficients (`INTER_RESIZE_COEF_BITS`).
const COEF_BITS: u32 = 11;
const COEF_SCALE: f32 = (1 << COEF_BITS) as f32;

/// `cvRound(double)`: round half to even.
fn cv_round_f64(v: f64) -> i64 {
    v.round_ties_even() as i64
}

/// `cvFloor(float)`.
fn cv_floor_f32(v: f32) -> i32 {
    v.floor() as i32
}

/// The horizontal linear-resize table: for each destination column the first source column and
/// the two fixed-point weights, and `max`, the first column whose right tap would leave the source
/// (`xmax` in OpenCV; from there on the edge pixel is taken with weight 2048).
struct Axis {
    ofs: Vec<usize>,
    w: Vec<[i32; 2]>,
    max: usize,
}

/// Builds the table as `cv::hal::resize` does for `INTER_LINEAR` on 8-bit data:
/// `f = (float)((d + 0.5)·scale − 0.5)`, `s = ⌊f⌋`, `f −= s`; outside the source the tap is clamped
/// to the edge with `f = 0`; weights `saturate_cast<short>((1−f)·2048)` and
/// `saturate_cast<short>(f·2048)`, each rounded half to even (they need not sum to 2048).
fn x_axis(src_len: usize, dst_len: usize, scale: f64) -> Axis {
    let mut ofs = Vec::with_capacity(dst_len);
    let mut w = Vec::with_capacity(dst_len);
    let mut max = dst_len;
    for d in 0..dst_len {
        let mut f = ((d as f64 + 0.5) * scale - 0.5) as f32;
        let mut s = cv_floor_f32(f) as i64;
        f -= s as f32;
        if s < 0 {
            f = 0.0;
            s = 0;
        }
        if s + 1 >= src_len as i64 {
            max = max.min(d);
            if s >= src_len as i64 - 1 {
                f = 0.0;
                s = src_len as i64 - 1;
            }
        }
        ofs.push(s as usize);
        w.push(coefficients(f));
    }
    Axis { ofs, w, max }
}

/// `saturate_cast<short>((1 − f)·2048)`, `saturate_cast<short>(f·2048)` (float, ties to even).
fn coefficients(f: f32) -> [i32; 2] {
    [
        (((1.0 - f) * COEF_SCALE).round_ties_even() as i32).clamp(-32768, 32767),
        ((f * COEF_SCALE).round_ties_even() as i32).clamp(-32768, 32767),
    ]
}

/// Resizes an 8-bit gray image with bilinear interpolation, bit-identical to
/// `cv::resize(src, dst, Size(new_w, new_h), 0, 0, INTER_LINEAR)` in OpenCV 4.14.
///
/// Pixel centres are aligned (`x_src = (x_dst + 0.5)·w/new_w − 0.5`), coefficients are 11-bit
/// fixed point (see `x_axis` for their exact rounding), the horizontal pass keeps
/// `S[x]·α₀ + S[x+1]·α₁` in 32 bits (edge columns: `S[edge]·2048`), and the vertical pass is
/// OpenCV's `((β₀·(R₀>>4))>>16) + ((β₁·(R₁>>4))>>16) + 2) >> 2`, rows clamped to the image.
/// As in OpenCV, an exact halving in both directions is done by 2×2 averaging
/// (`(a+b+c+d+2)>>2`, OpenCV's `INTER_AREA` fast path), and the same size is a copy.
///
/// Errors: an empty source or a zero target size.
pub fn resize_linear(image: &GrayImage, new_w: u32, new_h: u32) -> Result<GrayImage, Error> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Err(Error::InvalidArgument(
            "resize: the source image is empty".into(),
        ));
    }
    if new_w == 0 || new_h == 0 {
        return Err(Error::InvalidArgument(format!(
            "resize: target size {new_w}x{new_h} is empty"
        )));
    }
    let (dw, dh) = (new_w as usize, new_h as usize);
    if (dw, dh) == (w, h) {
        return Ok(image.clone());
    }
    let inv_x = dw as f64 / w as f64;
    let inv_y = dh as f64 / h as f64;
    let (scale_x, scale_y) = (1.0 / inv_x, 1.0 / inv_y);
    let (iscale_x, iscale_y) = (cv_round_f64(scale_x), cv_round_f64(scale_y));
    let area_fast = (scale_x - iscale_x as f64).abs() < f64::EPSILON
        && (scale_y - iscale_y as f64).abs() < f64::EPSILON;
    let src = image.as_raw();
    let mut out = vec![0u8; dw * dh];
    if area_fast && iscale_x == 2 && iscale_y == 2 {
        for (dy, orow) in out.chunks_exact_mut(dw).enumerate() {
            let r0 = &src[2 * dy * w..(2 * dy + 1) * w];
            let r1 = &src[(2 * dy + 1) * w..(2 * dy + 2) * w];
            for (dx, o) in orow.iter_mut().enumerate() {
                let s = r0[2 * dx] as u32
                    + r0[2 * dx + 1] as u32
                    + r1[2 * dx] as u32
                    + r1[2 * dx + 1] as u32;
                *o = ((s + 2) >> 2) as u8;
            }
        }
        return Ok(GrayImage::from_raw(new_w, new_h, out).expect("buffer size"));
    }

    let xs = x_axis(w, dw, scale_x);
    // Vertical table: OpenCV keeps the unclamped start row and fraction.
    let mut yofs = Vec::with_capacity(dh);
    let mut ybeta = Vec::with_capacity(dh);
    for dy in 0..dh {
        let mut f = ((dy as f64 + 0.5) * scale_y - 0.5) as f32;
        let s = cv_floor_f32(f);
        f -= s as f32;
        yofs.push(s as i64);
        ybeta.push(coefficients(f));
    }

    let max = xs.max;
    let table: Vec<(u32, i16, i16)> = (0..max)
        .map(|d| (xs.ofs[d] as u32, xs.w[d][0] as i16, xs.w[d][1] as i16))
        .collect();
    let edge: Vec<usize> = xs.ofs[max..].to_vec();
    // Horizontal pass, stored as `sum >> 4` in i16: the vertical pass only uses that, and
    // `255·2049 >> 4 = 32655` fits (weights may sum to 2049 after rounding).
    let hpass = |row: &[u8], buf: &mut [i16]| {
        let (inner, outer) = buf.split_at_mut(max);
        for (b, &(sx, a0, a1)) in inner.iter_mut().zip(&table) {
            let pair = &row[sx as usize..sx as usize + 2];
            *b = ((pair[0] as i32 * a0 as i32 + pair[1] as i32 * a1 as i32) >> 4) as i16;
        }
        for (b, &sx) in outer.iter_mut().zip(&edge) {
            *b = ((row[sx] as i32 * (1 << COEF_BITS)) >> 4) as i16;
        }
    };
    // Both rows at once: one pass over the table.
    let hpass2 = |ra: &[u8], rb: &[u8], ba: &mut [i16], bb: &mut [i16]| {
        let (ia, oa) = ba.split_at_mut(max);
        let (ib, ob) = bb.split_at_mut(max);
        for ((x, y), &(sx, a0, a1)) in ia.iter_mut().zip(ib.iter_mut()).zip(&table) {
            let (a0, a1) = (a0 as i32, a1 as i32);
            let p = &ra[sx as usize..sx as usize + 2];
            let q = &rb[sx as usize..sx as usize + 2];
            *x = ((p[0] as i32 * a0 + p[1] as i32 * a1) >> 4) as i16;
            *y = ((q[0] as i32 * a0 + q[1] as i32 * a1) >> 4) as i16;
        }
        for ((x, y), &sx) in oa.iter_mut().zip(ob.iter_mut()).zip(&edge) {
            *x = ((ra[sx] as i32 * (1 << COEF_BITS)) >> 4) as i16;
            *y = ((rb[sx] as i32 * (1 << COEF_BITS)) >> 4) as i16;
        }
    };
    let mut buf0 = vec![0i16; dw];
    let mut buf1 = vec![0i16; dw];
    let mut cached: [Option<usize>; 2] = [None, None];
    for (dy, orow) in out.chunks_exact_mut(dw).enumerate() {
        let sy0 = (yofs[dy]).clamp(0, h as i64 - 1) as usize;
        let sy1 = (yofs[dy] + 1).clamp(0, h as i64 - 1) as usize;
        // Reuse horizontally filtered rows (pure caching: results do not depend on it).
        if cached[0] != Some(sy0) && cached[1] != Some(sy0) && cached[1] != Some(sy1) {
            hpass2(
                &src[sy0 * w..(sy0 + 1) * w],
                &src[sy1 * w..(sy1 + 1) * w],
                &mut buf0,
                &mut buf1,
            );
            cached = [Some(sy0), Some(sy1)];
        }
        if cached[0] != Some(sy0) {
            if cached[1] == Some(sy0) {
                std::mem::swap(&mut buf0, &mut buf1);
                cached.swap(0, 1);
            } else {
                hpass(&src[sy0 * w..(sy0 + 1) * w], &mut buf0);
                cached[0] = Some(sy0);
            }
        }
        if cached[1] != Some(sy1) {
            hpass(&src[sy1 * w..(sy1 + 1) * w], &mut buf1);
            cached[1] = Some(sy1);
        }
        let (b0, b1) = (ybeta[dy][0] as i16, ybeta[dy][1] as i16);
        // ((β₀·r₀) >> 16) is the high half of a 16×16-bit product (OpenCV's v_mul_hi).
        // All values are non-negative (weights and pixels are), so the signed high half equals
        // the unsigned one. Both terms are at most 1020, the result at most 255.
        let (b0, b1) = (b0 as u16 as u32, b1 as u16 as u32);
        let n = orow.len();
        let (r0, r1) = (&buf0[..n], &buf1[..n]);
        for x in 0..n {
            let h0 = ((r0[x] as u16 as u32 * b0) >> 16) as u16;
            let h1 = ((r1[x] as u16 as u32 * b1) >> 16) as u16;
            orow[x] = ((h0 + h1 + 2) >> 2).min(255) as u8;
        }
    }
    Ok(GrayImage::from_raw(new_w, new_h, out).expect("buffer size"))
}

/// `borderInterpolate(p, len, BORDER_REFLECT_101)`: `gfedcb|abcdefgh|gfedcba`.
fn reflect_101(p: i64, len: i64) -> usize {
    border_interpolate(p, len, Border::Reflect101)
}

/// Blurs with the 5×5 kernel `[1 4 6 4 1]ᵀ[1 4 6 4 1]/256` and drops every other row and column,
/// bit-identical to `cv::pyrDown(src, dst)` with the default size `((w+1)/2, (h+1)/2)` and border
/// (`BORDER_REFLECT_101`): destination pixel `(x, y)` is
/// `(Σ kᵢkⱼ·src[reflect(2y+i−2)][reflect(2x+j−2)] + 128) >> 8`.
///
/// Errors: an empty image.
pub fn pyr_down(image: &GrayImage) -> Result<GrayImage, Error> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Err(Error::InvalidArgument("pyrDown: the image is empty".into()));
    }
    let (dw, dh) = (w.div_ceil(2), h.div_ceil(2));
    let src = image.as_raw();
    let row = |y: i64| {
        let ry = reflect_101(y, h as i64);
        &src[ry * w..(ry + 1) * w]
    };
    // The filter is separable and all sums are exact integers, so filtering the five source rows
    // vertically first (contiguous, vectorisable) gives OpenCV's horizontal-then-vertical result.
    // Vertical sums are at most 16·255 = 4080, full sums at most 65280 + 128: u16 suffices.
    // The vertical result is extended by reflection (`ext[i] = v[reflect(i − 2)]`, 2·dw + 4
    // values) and split into even and odd samples, so destination x is
    // `e[x] + 4·o[x] + 6·e[x+1] + 4·o[x+1] + e[x+2]` on contiguous slices.
    let ext_len = 2 * dw + 4;
    let mut ext = vec![0u16; ext_len];
    let mut even = vec![0u16; dw + 2];
    let mut odd = vec![0u16; dw + 2];
    let mut out = vec![0u8; dw * dh];
    let inner = w.min(ext_len - 2);
    for (y, orow) in out.chunks_exact_mut(dw).enumerate() {
        let y2 = 2 * y as i64;
        let (r0, r1, r2, r3, r4) = (row(y2 - 2), row(y2 - 1), row(y2), row(y2 + 1), row(y2 + 2));
        let v = &mut ext[2..2 + inner];
        for (i, o) in v.iter_mut().enumerate() {
            *o = r2[i] as u16 * 6 + (r1[i] as u16 + r3[i] as u16) * 4 + r0[i] as u16 + r4[i] as u16;
        }
        for i in (0..2).chain(2 + inner..ext_len) {
            ext[i] = ext[2 + reflect_101(i as i64 - 2, w as i64)];
        }
        for ((pair, e), o) in ext.chunks_exact(2).zip(even.iter_mut()).zip(odd.iter_mut()) {
            *e = pair[0];
            *o = pair[1];
        }
        let (e0, e1, e2) = (&even[..dw], &even[1..dw + 1], &even[2..dw + 2]);
        let (o0, o1) = (&odd[..dw], &odd[1..dw + 1]);
        let orow = &mut orow[..dw];
        for x in 0..dw {
            let t = e0[x] + 4 * (o0[x] + o1[x]) + 6 * e1[x] + e2[x];
            orow[x] = ((t + 128) >> 8) as u8;
        }
    }
    Ok(GrayImage::from_raw(dw as u32, dh as u32, out).expect("buffer size"))
}

/// `cv::buildPyramid(src, dst, max_level)`: level 0 is the image, level `i` is
/// [`pyr_down`] of level `i − 1`; `max_level + 1` images.
///
/// Errors: an empty image, or more than 64 levels (every level past the 32nd of any image is
/// 1×1).
pub fn build_pyramid(image: &GrayImage, max_level: usize) -> Result<Vec<GrayImage>, Error> {
    if image.width() == 0 || image.height() == 0 {
        return Err(Error::InvalidArgument(
            "buildPyramid: the image is empty".into(),
        ));
    }
    if max_level > 64 {
        return Err(Error::InvalidArgument(format!(
            "buildPyramid: {max_level} levels requested, at most 64 are supported"
        )));
    }
    let mut levels = Vec::with_capacity(max_level + 1);
    levels.push(image.clone());
    for i in 0..max_level {
        let next = pyr_down(&levels[i])?;
        levels.push(next);
    }
    Ok(levels)
}

/// The scale plan of `detectMarkers` with `useAruco3Detection` (objdetect aruco_detector.cpp,
/// equations (1) and (2) of Romero-Ramirez et al. 2018), all in float32 as OpenCV computes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aruco3Plan {
    /// `fxfy = minSide / (minSide + max(w, h)·minMarkerLengthRatioOriginalImg)`.
    pub fxfy: f32,
    /// Size of the segmentation image: `(cvRound(fxfy·w), cvRound(fxfy·h))`; the original size
    /// when `fxfy == 1`.
    pub segmentation_size: (u32, u32),
    /// Pyramid depth `(int)(log2(w·h / minSide²) / 2)` (may be negative for images smaller than
    /// the canonical marker, as OpenCV computes it).
    pub num_levels: i32,
    /// Pyramid level closest to the segmentation image:
    /// `cvRound(log2(w·h / (w·h·fxfy²)) / 2)`, the start of the corner upsampling.
    pub closest_level: i32,
}

/// Computes [`Aruco3Plan`] for a `w × h` image.
///
/// Errors: an empty image, `min_side_length_canonical_img ≤ 0`, or a negative / non-finite ratio
/// (OpenCV asserts or divides by zero there).
pub fn aruco3_plan(
    w: u32,
    h: u32,
    min_side_length_canonical_img: i32,
    min_marker_length_ratio_original_img: f32,
) -> Result<Aruco3Plan, Error> {
    if w == 0 || h == 0 {
        return Err(Error::InvalidArgument("Aruco3: the image is empty".into()));
    }
    if min_side_length_canonical_img <= 0 {
        return Err(Error::InvalidArgument(format!(
            "Aruco3: minSideLengthCanonicalImg must be positive, got {min_side_length_canonical_img}"
        )));
    }
    let ratio = min_marker_length_ratio_original_img;
    if !ratio.is_finite() || ratio < 0.0 {
        return Err(Error::InvalidArgument(format!(
            "Aruco3: minMarkerLengthRatioOriginalImg must be finite and >= 0, got {ratio}"
        )));
    }
    let side = min_side_length_canonical_img as f32;
    let fxfy = side / (side + w.max(h) as f32 * ratio);
    let segmentation_size = if fxfy != 1.0 {
        (
            (fxfy * w as f32).round_ties_even() as u32,
            (fxfy * h as f32).round_ties_even() as u32,
        )
    } else {
        (w, h)
    };
    let img_area = (w as u64 * h as u64) as f32;
    let min_area =
        min_side_length_canonical_img.saturating_mul(min_side_length_canonical_img) as f32;
    let num_levels = ((img_area / min_area).log2() / 2.0) as i32;
    let scale_img_area = img_area * fxfy * fxfy;
    let closest_level = ((img_area / scale_img_area).log2() / 2.0).round_ties_even() as i32;
    Ok(Aruco3Plan {
        fxfy,
        segmentation_size,
        num_levels,
        closest_level,
    })
}

/// The pyramid level on which a candidate is decoded (`_findOptPyrImageForCanonicalImg`): the
/// level whose scaled perimeter `perimeter · (level_width / scaled_width)` exceeds
/// `min_perimeter` by the least positive margin (float32), level 0 when none does.
/// `level_widths` are the pyramid levels' widths, `scaled_width` the segmentation image's.
pub fn optimal_pyramid_level(
    level_widths: &[u32],
    scaled_width: u32,
    perimeter: i32,
    min_perimeter: i32,
) -> usize {
    let mut best = 0;
    let mut dist = f32::MAX;
    for (i, &lw) in level_widths.iter().enumerate() {
        let scale = lw as f32 / scaled_width as f32;
        let scaled = perimeter as f32 * scale;
        let d = scaled - min_perimeter as f32;
        if d < dist && d > 0.0 {
            dist = d;
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_101_matches_opencv_table() {
        // borderInterpolate(-2..7, 5, BORDER_REFLECT_101)
        let got: Vec<usize> = (-2..8).map(|p| reflect_101(p, 5)).collect();
        assert_eq!(got, vec![2, 1, 0, 1, 2, 3, 4, 3, 2, 1]);
        assert_eq!(reflect_101(-2, 2), 0);
        assert_eq!(reflect_101(3, 2), 1);
        assert_eq!(reflect_101(-7, 1), 0);
    }

    #[test]
    fn optimal_level_is_smallest_positive_margin() {
        // perimeters scaled to 879.7, 439.9, 219.9, 109.9 against 128: level 2 is closest above
        assert_eq!(
            optimal_pyramid_level(&[1920, 960, 480, 240], 873, 400, 128),
            2
        );
        // nothing above the minimum: level 0
        assert_eq!(optimal_pyramid_level(&[100, 50], 100, 64, 128), 0);
        assert_eq!(optimal_pyramid_level(&[], 100, 64, 128), 0);
    }

    #[test]
    fn aruco3_plan_1080p() {
        let p = aruco3_plan(1920, 1080, 32, 0.02).unwrap();
        assert_eq!(p.fxfy, 32.0f32 / (32.0 + 1920.0 * 0.02f32));
        assert_eq!(p.segmentation_size, (873, 491));
        assert_eq!(p.num_levels, 5);
        assert_eq!(p.closest_level, 1);
    }
}
