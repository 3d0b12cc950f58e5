//! Corner refinement: sub-pixel corner search (`cv::cornerSubPix`), the ArUco detector's contour
//! line fit (`CORNER_REFINE_CONTOUR`), and the window rules the detector uses around them.
//!
//! Everything here reproduces OpenCV 4.14's arithmetic operation by operation (float vs double,
//! evaluation order, the IPP bilinear sampler that `cv::getRectSubPix` dispatches to in the
//! IPP-enabled builds, the OpenBLAS `sgemm` that `cv::gemm` hands sums of 100 or more rows to).
//! The sources of truth are `imgproc/src/cornersubpix.cpp`, `imgproc/src/samplers.cpp`,
//! `objdetect/src/aruco/aruco_detector.cpp`, `core/src/lapack.cpp`, `core/src/matmul.simd.hpp`,
//! `core/src/matrix_decomp.cpp` and `core/include/opencv2/core/operations.hpp`.

use crate::Error;
use image::GrayImage;

/// A contour point in pixel coordinates (`cv::Point`).
pub type ContourPoint = [i32; 2];

/// Termination criteria of an iterative search (`cv::TermCriteria`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermCriteria {
    /// Bit set of [`TermCriteria::MAX_ITER`] and [`TermCriteria::EPS`] (OpenCV's `type`).
    pub kind: i32,
    /// Maximum number of iterations (`maxCount`), used when `kind` has `MAX_ITER`.
    pub max_iter: i32,
    /// Required movement of the last step in pixels, used when `kind` has `EPS`.
    pub epsilon: f64,
}

impl TermCriteria {
    /// `cv::TermCriteria::COUNT` / `MAX_ITER`.
    pub const MAX_ITER: i32 = 1;
    /// `cv::TermCriteria::EPS`.
    pub const EPS: i32 = 2;

    /// `TermCriteria(MAX_ITER | EPS, max_iter, epsilon)`, what the ArUco detector passes.
    pub fn new(max_iter: i32, epsilon: f64) -> Self {
        TermCriteria {
            kind: Self::MAX_ITER | Self::EPS,
            max_iter,
            epsilon,
        }
    }
}

impl Default for TermCriteria {
    /// The ArUco detector's default: `MAX_ITER | EPS`, 30 iterations, 0.1 px.
    fn default() -> Self {
        TermCriteria::new(30, 0.1)
    }
}

/// OpenCV's `cornerSubPix` never iterates more than this.
const MAX_ITERS: i32 = 100;

/// `Rect(0, 0, cols, rows).contains(Point2f)` (the float comparison OpenCV 4.11+ does).
fn inside(p: [f32; 2], cols: usize, rows: usize) -> bool {
    0.0 <= p[0] && p[0] < cols as f32 && 0.0 <= p[1] && p[1] < rows as f32
}

/// Refines corner positions to sub-pixel accuracy, matching `cv::cornerSubPix`
/// (imgproc/src/cornersubpix.cpp) on an 8-bit image in an IPP-enabled OpenCV 4.14 build.
///
/// For each corner `q`, repeatedly: sample the `(2w+3)×(2h+3)` neighbourhood around `q`
/// bilinearly (as `getRectSubPix` does, see `rect_sub_pix`), take central-difference gradients
/// `g` in float, weight them with `exp(-x²)·exp(-y²)` over the normalised window (float), and solve
/// `Σ g gᵀ · q' = Σ g gᵀ · p` in double for the new position `q'` (2×2 inverse, OpenCV's order).
/// Stop after `max_iter` steps (capped to 100) or when the squared step is at most `epsilon²`;
/// a step that leaves the image is not taken, and a corner that ends more than the half window away
/// from where it started is put back.
///
/// `win` is the half window `(w, h)` and `zero_zone` the half size of the dead zone in the middle
/// (`(-1, -1)`: none). Errors (OpenCV asserts): `w` or `h` not positive, image smaller than
/// `(2w+5)×(2h+5)`, a corner outside the image. An empty `corners` slice is always fine.
pub fn corner_sub_pix(
    image: &GrayImage,
    corners: &mut [[f32; 2]],
    win: (i32, i32),
    zero_zone: (i32, i32),
    criteria: TermCriteria,
) -> Result<(), Error> {
    corner_sub_pix_counted(image, corners, win, zero_zone, criteria).map(|_| ())
}

/// [`corner_sub_pix`], also returning how many steps were taken for each corner (at most
/// `clamp(max_iter, 1, 100)` with `MAX_ITER`, at most 100 without).
pub fn corner_sub_pix_counted(
    image: &GrayImage,
    corners: &mut [[f32; 2]],
    win: (i32, i32),
    zero_zone: (i32, i32),
    criteria: TermCriteria,
) -> Result<Vec<u32>, Error> {
    if corners.is_empty() {
        return Ok(Vec::new());
    }
    let (ww, wh) = win;
    if ww <= 0 || wh <= 0 {
        return Err(Error::InvalidArgument(format!(
            "cornerSubPix: window half size must be positive, got {ww}x{wh}"
        )));
    }
    let (cols, rows) = (image.width() as usize, image.height() as usize);
    if (cols as i64) < 2 * ww as i64 + 5 || (rows as i64) < 2 * wh as i64 + 5 {
        return Err(Error::InvalidArgument(format!(
            "cornerSubPix: a {cols}x{rows} image is too small for half window {ww}x{wh} \
             (needs at least {}x{})",
            2 * ww as i64 + 5,
            2 * wh as i64 + 5
        )));
    }
    if let Some(p) = corners.iter().find(|p| !inside(**p, cols, rows)) {
        return Err(Error::InvalidArgument(format!(
            "cornerSubPix: initial corner ({}, {}) is outside the {cols}x{rows} image",
            p[0], p[1]
        )));
    }
    let max_iters = if criteria.kind & TermCriteria::MAX_ITER != 0 {
        criteria.max_iter.clamp(1, MAX_ITERS)
    } else {
        MAX_ITERS
    };
    let eps = if criteria.kind & TermCriteria::EPS != 0 {
        criteria.epsilon.max(0.0)
    } else {
        0.0
    };
    let eps = eps * eps;

    let (ww, wh) = (ww as usize, wh as usize);
    let (win_w, win_h) = (2 * ww + 1, 2 * wh + 1);
    let mask = gaussian_mask(ww, wh, zero_zone);
    let (pw, ph) = (win_w + 2, win_h + 2);
    let mut patch = vec![0f32; pw * ph];
    let src = image.as_raw();
    let mut steps = Vec::with_capacity(corners.len());

    for corner in corners.iter_mut() {
        let start = *corner;
        let mut ci = start;
        let mut iter = 0;
        loop {
            rect_sub_pix(src, cols, rows, pw, ph, ci, &mut patch);
            let (mut a, mut b, mut c, mut bb1, mut bb2) = (0f64, 0f64, 0f64, 0f64, 0f64);
            for i in 0..win_h {
                let py = i as f64 - wh as f64;
                let above = &patch[i * pw + 1..i * pw + 1 + win_w];
                let row = &patch[(i + 1) * pw..(i + 2) * pw];
                let below = &patch[(i + 2) * pw + 1..(i + 2) * pw + 1 + win_w];
                let m_row = &mask[i * win_w..(i + 1) * win_w];
                for j in 0..win_w {
                    let m = m_row[j] as f64;
                    let tgx = (row[j + 2] - row[j]) as f64;
                    let tgy = (below[j] - above[j]) as f64;
                    let gxx = tgx * tgx * m;
                    let gxy = tgx * tgy * m;
                    let gyy = tgy * tgy * m;
                    let px = j as f64 - ww as f64;
                    a += gxx;
                    b += gxy;
                    c += gyy;
                    bb1 += gxx * px + gxy * py;
                    bb2 += gxy * px + gyy * py;
                }
            }
            let det = a * c - b * b;
            if det.abs() <= f64::EPSILON * f64::EPSILON {
                break;
            }
            let scale = 1.0 / det;
            let next = [
                (ci[0] as f64 + c * scale * bb1 - b * scale * bb2) as f32,
                (ci[1] as f64 - b * scale * bb1 + a * scale * bb2) as f32,
            ];
            let (dx, dy) = (next[0] - ci[0], next[1] - ci[1]);
            let err = (dx * dx + dy * dy) as f64;
            if !inside(next, cols, rows) {
                break;
            }
            ci = next;
            iter += 1;
            if iter >= max_iters || err <= eps {
                break;
            }
        }
        if (ci[0] - start[0]).abs() > ww as f32 || (ci[1] - start[1]).abs() > wh as f32 {
            ci = start;
        }
        *corner = ci;
        steps.push(iter as u32);
    }
    Ok(steps)
}

/// The weight window of `cornerSubPix`: `exp(-y²)·exp(-x²)` in float over `x = (j-w)/w`,
/// `y = (i-h)/h`, zeroed over the dead zone when it is smaller than the window.
fn gaussian_mask(ww: usize, wh: usize, zero_zone: (i32, i32)) -> Vec<f32> {
    let (win_w, win_h) = (2 * ww + 1, 2 * wh + 1);
    let mut mask = vec![0f32; win_w * win_h];
    for i in 0..win_h {
        let y = (i as f32 - wh as f32) / wh as f32;
        let vy = (-y * y).exp();
        for j in 0..win_w {
            let x = (j as f32 - ww as f32) / ww as f32;
            mask[i * win_w + j] = vy * (-x * x).exp();
        }
    }
    let (zw, zh) = zero_zone;
    if zw >= 0
        && zh >= 0
        && (2 * zw as i64 + 1) < win_w as i64
        && (2 * zh as i64 + 1) < win_h as i64
    {
        let (zw, zh) = (zw as usize, zh as usize);
        for i in wh - zh..=wh + zh {
            for j in ww - zw..=ww + zw {
                mask[i * win_w + j] = 0.0;
            }
        }
    }
    mask
}

/// Bilinear patch sampling as `cv::getRectSubPix(image, Size(pw, ph), center, patch, CV_32F)`
/// computes it for an 8-bit image in OpenCV 4.14 with IPP (`ippiCopySubpixIntersect_8u32f_C1R`,
/// measured on this build: AVX-512 code path).
///
/// With `c = center − (size−1)/2` (float), `(ix, iy) = ⌊c⌋`, `a, b` the fractions and the float
/// weights `w00 = (1−a)(1−b)`, `w01 = a(1−b)`, `w10 = (1−a)b`, `w11 = ab`:
/// - inside the image: `(p00·w00 + p01·w01) + (p10·w10 + p11·w11)` when fewer than 25 patch
///   columns lie inside, else the fused chain `fma(p11,w11, fma(p10,w10, fma(p01,w01, p00·w00)))`;
/// - rows above/below the image (columns inside): the edge row, `fma(p01, a, p00·(1−a))`;
/// - columns left/right of the image (rows inside): the edge column, `p00·(1−b) + p10·b`
///   (fused `fma(p10, b, p00·(1−b))` in the 25-column case);
/// - both outside: the nearest corner pixel, except above-right where IPP takes `image[0][W−2]`.
///
/// `out` receives `pw × ph` values, row-major. The caller guarantees `cols ≥ 2` and a non-empty
/// patch; every index is clamped, so nothing here can go out of bounds.
pub(crate) fn rect_sub_pix(
    src: &[u8],
    cols: usize,
    rows: usize,
    pw: usize,
    ph: usize,
    center: [f32; 2],
    out: &mut [f32],
) {
    let cx = center[0] - (pw as f32 - 1.0) * 0.5;
    let cy = center[1] - (ph as f32 - 1.0) * 0.5;
    let fx = cx.floor();
    let fy = cy.floor();
    let a = cx - fx;
    let b = cy - fy;
    let (ix, iy) = (fx as i64, fy as i64);
    let (a1, b1) = (1.0 - a, 1.0 - b);
    let (w00, w01, w10, w11) = (a1 * b1, a * b1, a1 * b, a * b);
    let (cols_i, rows_i) = (cols as i64, rows as i64);
    // Patch columns j with both taps ix+j, ix+j+1 inside, and the same for rows.
    let jlo = (-ix).clamp(0, pw as i64) as usize;
    let jhi = (cols_i - 1 - ix).clamp(jlo as i64, pw as i64) as usize;
    let ilo = (-iy).clamp(0, ph as i64) as usize;
    let ihi = (rows_i - 1 - iy).clamp(ilo as i64, ph as i64) as usize;
    let wide = jhi - jlo >= 25;
    let px = |x: i64, y: i64| -> f32 {
        let x = x.clamp(0, cols_i - 1) as usize;
        let y = y.clamp(0, rows_i - 1) as usize;
        src[y * cols + x] as f32
    };
    for i in 0..ph {
        let y0 = iy + i as i64;
        let orow = &mut out[i * pw..(i + 1) * pw];
        if (ilo..ihi).contains(&i) {
            let r0 = &src[y0 as usize * cols..(y0 as usize + 1) * cols];
            let r1 = &src[(y0 as usize + 1) * cols..(y0 as usize + 2) * cols];
            if jlo < jhi {
                let x0 = (ix + jlo as i64) as usize;
                let n = jhi - jlo;
                let (s0, s1) = (&r0[x0..x0 + n + 1], &r1[x0..x0 + n + 1]);
                let o = &mut orow[jlo..jhi];
                if wide {
                    for (k, v) in o.iter_mut().enumerate() {
                        let t = (s0[k] as f32) * w00;
                        let t = (s0[k + 1] as f32).mul_add(w01, t);
                        let t = (s1[k] as f32).mul_add(w10, t);
                        *v = (s1[k + 1] as f32).mul_add(w11, t);
                    }
                } else {
                    for (k, v) in o.iter_mut().enumerate() {
                        let top = s0[k] as f32 * w00 + s0[k + 1] as f32 * w01;
                        let bottom = s1[k] as f32 * w10 + s1[k + 1] as f32 * w11;
                        *v = top + bottom;
                    }
                }
            }
            // Columns outside: interpolate vertically along the edge column.
            for j in (0..jlo).chain(jhi..pw) {
                let x = ix + j as i64;
                let p0 = px(x, y0);
                let p1 = px(x, y0 + 1);
                orow[j] = if wide {
                    p1.mul_add(b, p0 * b1)
                } else {
                    p0 * b1 + p1 * b
                };
            }
        } else {
            // Rows outside: interpolate horizontally along the edge row.
            for (j, o) in orow.iter_mut().enumerate().take(jhi).skip(jlo) {
                let x = ix + j as i64;
                let p0 = px(x, y0);
                let p1 = px(x + 1, y0);
                *o = p1.mul_add(a, p0 * a1);
            }
            for j in (0..jlo).chain(jhi..pw) {
                let x = ix + j as i64;
                orow[j] = if y0 < 0 && j >= jhi {
                    px(cols_i - 2, 0)
                } else {
                    px(x, y0)
                };
            }
        }
    }
}

/// Parameters of the ArUco detector's sub-pixel stage, named and defaulted as in
/// `cv::aruco::DetectorParameters`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubpixParams {
    /// `cornerRefinementWinSize` (default 5): the largest half window.
    pub corner_refinement_win_size: i32,
    /// `relativeCornerRefinmentWinSize` (default 0.3, float32): half window as a fraction of the
    /// average module size. (OpenCV's spelling.)
    pub relative_corner_refinment_win_size: f32,
    /// `cornerRefinementMaxIterations` (default 30).
    pub corner_refinement_max_iterations: i32,
    /// `cornerRefinementMinAccuracy` (default 0.1).
    pub corner_refinement_min_accuracy: f64,
    /// `markerBorderBits` (default 1).
    pub marker_border_bits: i32,
}

impl Default for SubpixParams {
    fn default() -> Self {
        SubpixParams {
            corner_refinement_win_size: 5,
            relative_corner_refinment_win_size: 0.3,
            corner_refinement_max_iterations: 30,
            corner_refinement_min_accuracy: 0.1,
            marker_border_bits: 1,
        }
    }
}

impl SubpixParams {
    fn validate(&self) -> Result<(), Error> {
        if self.corner_refinement_win_size > 0
            && self.corner_refinement_max_iterations > 0
            && self.corner_refinement_min_accuracy > 0.0
        {
            Ok(())
        } else {
            Err(Error::InvalidArgument(format!(
                "corner refinement needs cornerRefinementWinSize > 0, \
                 cornerRefinementMaxIterations > 0 and cornerRefinementMinAccuracy > 0 \
                 (got {}, {}, {})",
                self.corner_refinement_win_size,
                self.corner_refinement_max_iterations,
                self.corner_refinement_min_accuracy
            )))
        }
    }

    fn criteria(&self) -> TermCriteria {
        TermCriteria::new(
            self.corner_refinement_max_iterations,
            self.corner_refinement_min_accuracy,
        )
    }
}

/// The mean side length of a marker divided by its number of modules, in float32, matching
/// `getAverageModuleSize` (objdetect/src/aruco/aruco_detector.cpp):
/// `(Σᵢ sqrt(dxᵢ² + dyᵢ²)) / (4 · (markerSize + 2·markerBorderBits))`.
pub fn average_module_size(corners: &[[f32; 2]; 4], marker_size: i32, border_bits: i32) -> f32 {
    let mut sum = 0f32;
    for i in 0..4 {
        let (p, q) = (corners[i], corners[(i + 1) % 4]);
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        sum += (dx * dx + dy * dy).sqrt();
    }
    let modules = marker_size + border_bits * 2;
    sum / (4.0 * modules as f32)
}

/// The half window the ArUco detector gives `cornerSubPix` for one marker:
/// `min(max(1, round(relativeCornerRefinmentWinSize · averageModuleSize)), cornerRefinementWinSize)`
/// (float32 product, `cvRound` ties to even), as in `performCornerSubpixRefinement`.
pub fn aruco_subpix_window(
    corners: &[[f32; 2]; 4],
    marker_size: i32,
    params: &SubpixParams,
) -> i32 {
    let module = average_module_size(corners, marker_size, params.marker_border_bits);
    let rel = params.relative_corner_refinment_win_size * module;
    let win = cv_round_f32(rel).max(1);
    win.min(params.corner_refinement_win_size)
}

/// `cvRound(float)`: round half to even, saturated to `i32` (NaN gives `i32::MIN` like SSE's
/// `cvtss2si`).
pub(crate) fn cv_round_f32(v: f32) -> i32 {
    if v.is_nan() {
        i32::MIN
    } else {
        v.round_ties_even() as i32
    }
}

/// The ArUco detector's `CORNER_REFINE_SUBPIX` step for one marker without Aruco3
/// (`performCornerSubpixRefinement`): half window [`aruco_subpix_window`], no dead zone,
/// `TermCriteria(MAX_ITER | EPS, cornerRefinementMaxIterations, cornerRefinementMinAccuracy)`.
pub fn refine_marker_subpix(
    gray: &GrayImage,
    corners: &mut [[f32; 2]; 4],
    marker_size: i32,
    params: &SubpixParams,
) -> Result<(), Error> {
    params.validate()?;
    let win = aruco_subpix_window(corners, marker_size, params);
    corner_sub_pix(gray, corners, (win, win), (-1, -1), params.criteria())
}

/// The Aruco3 variant of the sub-pixel step (`findCornerInPyrImage`): corners found on the
/// downscaled segmentation image are scaled by `scale_init` (float32, skipped when 1) onto pyramid
/// level `closest_level`, then for each finer level down to 0 doubled and refined there with half
/// window 5 when the level's larger side exceeds 1080 pixels, else 3.
pub fn refine_marker_subpix_pyramid(
    pyramid: &[GrayImage],
    closest_level: usize,
    scale_init: f32,
    corners: &mut [[f32; 2]],
    params: &SubpixParams,
) -> Result<(), Error> {
    params.validate()?;
    if closest_level > 0 && closest_level >= pyramid.len() {
        return Err(Error::InvalidArgument(format!(
            "pyramid level {closest_level} does not exist ({} levels)",
            pyramid.len()
        )));
    }
    if scale_init != 1.0 {
        for p in corners.iter_mut() {
            p[0] *= scale_init;
            p[1] *= scale_init;
        }
    }
    for level in pyramid[..closest_level].iter().rev() {
        for p in corners.iter_mut() {
            p[0] *= 2.0;
            p[1] *= 2.0;
        }
        let win = if level.width().max(level.height()) > 1080 {
            5
        } else {
            3
        };
        corner_sub_pix(level, corners, (win, win), (-1, -1), params.criteria())?;
    }
    Ok(())
}

/// Refines a candidate's four corners from its contour, bit for bit as `_refineCandidateLines`
/// (objdetect/src/aruco/aruco_detector.cpp, `CORNER_REFINE_CONTOUR`) does.
///
/// The contour is split at the corners into four runs (points before the first corner join the
/// last run), a line is fitted to each run by least squares ([`fit_line`]), and each corner becomes
/// the intersection of two neighbouring lines ([`line_intersection`]); which two depends on the
/// contour's direction. The corners must be contour points (exact float equality, as OpenCV).
///
/// Errors where OpenCV throws: the first corner is not on the contour, or a run has fewer than two
/// points. OpenCV initialises only the first corner's index to "not found" (`int cornerIndex[4] =
/// {-1}`); a missing later corner counts as index 0, and so it does here.
pub fn refine_candidate_lines<P: Copy + Into<ContourPoint>>(
    contour: &[P],
    corners: &mut [[f32; 2]; 4],
) -> Result<(), Error> {
    let mut runs: [Vec<[f32; 2]>; 5] = Default::default();
    let mut corner_index: [i64; 4] = [-1, 0, 0, 0];
    let mut group = 4;
    for (i, &p) in contour.iter().enumerate() {
        let p: ContourPoint = p.into();
        let p = [p[0] as f32, p[1] as f32];
        for (j, c) in corners.iter().enumerate() {
            if *c == p {
                corner_index[j] = i as i64;
                group = j;
            }
        }
        runs[group].push(p);
    }
    if corner_index.contains(&-1) {
        return Err(Error::InvalidArgument(
            "contour refinement: the first corner is not a point of the contour".into(),
        ));
    }
    if !runs[4].is_empty() {
        let head = std::mem::take(&mut runs[4]);
        runs[group].extend(head);
    }
    let ci = corner_index;
    let mut inc = 1;
    if ci[0] > ci[1] && ci[3] > ci[0] {
        inc = -1;
    }
    if ci[2] > ci[3] && ci[1] > ci[2] {
        inc = -1;
    }
    let mut lines = [[0f32; 3]; 4];
    for (line, run) in lines.iter_mut().zip(&runs[..4]) {
        *line = fit_line(run)?;
    }
    for (i, corner) in corners.iter_mut().enumerate() {
        let other = if inc < 0 { (i + 1) % 4 } else { (i + 3) % 4 };
        *corner = line_intersection(lines[i], lines[other]);
    }
    Ok(())
}

/// Least-squares line through points, as `_interpolate2Dline` computes it: with the wider of the
/// x and y extents as the free variable `u` and the other as `v`, solve `[u 1]·[k d]ᵀ = v` with
/// `cv::solve(A, B, C, DECOMP_NORMAL)` on float32, and return the line `(k, −1, d)` (x free) or
/// `(−1, k, d)` (y free), i.e. `l₀x + l₁y + l₂ = 0`.
///
/// The normal equations are formed as OpenCV forms them: `AᵀA` by `mulTransposed` (double sums,
/// rounded to float), `Aᵀb` by `gemm` (double dot product below 100 rows; OpenBLAS's float FMA
/// `sgemm` blocked by 448 from 100 rows on, which OpenCV's Lapack HAL hands the product to), and
/// solved by OpenCV's float LU with partial pivoting. Two points are solved directly by LU.
/// A singular system returns what OpenCV leaves in the output (its partial elimination).
pub fn fit_line(points: &[[f32; 2]]) -> Result<[f32; 3], Error> {
    if points.len() < 2 {
        return Err(Error::InvalidArgument(format!(
            "contour refinement: a side has {} contour point(s), at least 2 are needed",
            points.len()
        )));
    }
    let (mut min_x, mut max_x) = (points[0][0], points[0][0]);
    let (mut min_y, mut max_y) = (points[0][1], points[0][1]);
    for p in points {
        min_x = if p[0] < min_x { p[0] } else { min_x };
        min_y = if p[1] < min_y { p[1] } else { min_y };
        max_x = if p[0] > max_x { p[0] } else { max_x };
        max_y = if p[1] > max_y { p[1] } else { max_y };
    }
    let x_free = max_x - min_x > max_y - min_y;
    let (u, v): (Vec<f32>, Vec<f32>) = points
        .iter()
        .map(|p| if x_free { (p[0], p[1]) } else { (p[1], p[0]) })
        .unzip();
    let sol = solve_normal_2(&u, &v);
    Ok(if x_free {
        [sol[0], -1.0, sol[1]]
    } else {
        [-1.0, sol[0], sol[1]]
    })
}

/// `cv::solve(A, b, x, DECOMP_NORMAL)` for float32 `A = [u 1]` (n×2) and `b = v` (n×1).
fn solve_normal_2(u: &[f32], v: &[f32]) -> [f32; 2] {
    let n = u.len();
    if n == 2 {
        // m == n: OpenCV drops the normal equations and runs LU on A itself.
        let mut a = [[u[0], 1.0], [u[1], 1.0]];
        let mut x = [v[0], v[1]];
        lu_solve_2(&mut a, &mut x);
        return x;
    }
    // AᵀA by MulTransposedR<float, float>: double accumulation per entry, rounded once.
    let (mut s_uu, mut s_u1, mut s_11) = (0f64, 0f64, 0f64);
    for &x in u {
        s_uu += x as f64 * x as f64;
    }
    for &x in u {
        s_u1 += x as f64 * 1.0;
    }
    for _ in u {
        s_11 += 1.0;
    }
    let mut a = [[s_uu as f32, s_u1 as f32], [s_u1 as f32, s_11 as f32]];
    // Aᵀb by gemm(A, b, 1, noArray(), 0, dst, GEMM_1_T).
    let mut x = if n >= 100 {
        [sgemm_dot(u, v), sgemm_dot_ones(v)]
    } else {
        [dot_f32_f64(u, v) as f32, sum_f64(v) as f32]
    };
    lu_solve_2(&mut a, &mut x);
    x
}

/// OpenCV's baseline (SSE2) `simdDotProduct_f32f64` followed by the scalar tail: float inputs,
/// double products and sums, in the order of its two-lane accumulators.
fn dot_f32_f64(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len();
    let p = |k: usize| a[k] as f64 * b[k] as f64;
    let mut vs = [[0f64; 2]; 4];
    let mut k = 0;
    while k + 8 <= n {
        for (l, acc) in vs.iter_mut().enumerate() {
            acc[0] += p(k + 2 * l);
            acc[1] += p(k + 2 * l + 1);
        }
        k += 8;
    }
    let mut s = [
        (vs[0][0] + vs[1][0]) + (vs[2][0] + vs[3][0]),
        (vs[0][1] + vs[1][1]) + (vs[2][1] + vs[3][1]),
    ];
    while k + 4 <= n {
        s[0] += p(k);
        s[1] += p(k + 1);
        s[0] += p(k + 2);
        s[1] += p(k + 3);
        k += 4;
    }
    let mut s0 = s[0] + s[1];
    while k < n {
        s0 += p(k);
        k += 1;
    }
    s0
}

/// [`dot_f32_f64`] with a column of ones.
fn sum_f64(b: &[f32]) -> f64 {
    let ones = vec![1f32; b.len()];
    dot_f32_f64(&ones, b)
}

/// OpenBLAS 0.3.15 (SkylakeX kernels) `sgemm` for one output element of `AᵀB` with `K = n`:
/// the K range is cut into blocks (`GEMM_Q = 448`; a remainder between 448 and 896 is halved and
/// rounded up to a multiple of `GEMM_UNROLL_M = 16`); within a block the kernel accumulates
/// `fma(aₖ, bₖ, acc)` in float from zero, and adds each block's sum to the output in float.
fn sgemm_dot(a: &[f32], b: &[f32]) -> f32 {
    const Q: usize = 448;
    const UNROLL: usize = 16;
    let k = a.len();
    let mut c = 0f32;
    let mut ls = 0;
    while ls < k {
        let mut min_l = k - ls;
        if min_l >= 2 * Q {
            min_l = Q;
        } else if min_l > Q {
            min_l = (min_l / 2).div_ceil(UNROLL) * UNROLL;
        }
        let mut acc = 0f32;
        for i in ls..ls + min_l {
            acc = fma_f32(a[i], b[i], acc);
        }
        c += acc;
        ls += min_l;
    }
    c
}

/// [`sgemm_dot`] with a column of ones.
fn sgemm_dot_ones(b: &[f32]) -> f32 {
    let ones = vec![1f32; b.len()];
    sgemm_dot(&ones, b)
}

/// `fma(a, b, c)` in float, single rounding. When the product is exact in float (always for the
/// integer pixel coordinates of contours below 2²⁴) this is a plain float addition, which avoids
/// the slow software `fmaf` on targets without FMA.
fn fma_f32(a: f32, b: f32, c: f32) -> f32 {
    let p = a as f64 * b as f64;
    if (p as f32) as f64 == p {
        p as f32 + c
    } else {
        a.mul_add(b, c)
    }
}

/// OpenCV's `LUImpl<float>` (core/src/matrix_decomp.cpp) for a 2×2 system with one right-hand
/// side, pivot threshold `10·FLT_EPSILON`. On a (near) singular pivot it stops and leaves `x` as
/// OpenCV leaves it.
fn lu_solve_2(a: &mut [[f32; 2]; 2], x: &mut [f32; 2]) {
    let eps = f32::EPSILON * 10.0;
    // i = 0
    let k = if a[1][0].abs() > a[0][0].abs() { 1 } else { 0 };
    if a[k][0].abs() < eps {
        return;
    }
    if k != 0 {
        a.swap(0, 1);
        x.swap(0, 1);
    }
    let d = -1.0 / a[0][0];
    let alpha = a[1][0] * d;
    a[1][1] += alpha * a[0][1];
    x[1] += alpha * x[0];
    // i = 1
    if a[1][1].abs() < eps {
        return;
    }
    // back substitution
    x[1] /= a[1][1];
    let s = x[0] - a[0][1] * x[1];
    x[0] = s / a[0][0];
}

/// Intersection of two lines `l₀x + l₁y + l₂ = 0`, as `_getCrossPoint` computes it with
/// `Matx22f::solve` (core operations.hpp, `Matx_FastSolveOp<float, 2, 2, 1>`): float determinant
/// `a₀₀a₁₁ − a₀₁a₁₀`, `(0, 0)` when it is zero, else Cramer's rule multiplied by the float `1/det`.
pub fn line_intersection(l1: [f32; 3], l2: [f32; 3]) -> [f32; 2] {
    let (a00, a01, a10, a11) = (l1[0], l1[1], l2[0], l2[1]);
    let (b0, b1) = (-l1[2], -l2[2]);
    let det = a00 * a11 - a01 * a10;
    if det == 0.0 {
        return [0.0, 0.0];
    }
    let d = 1.0 / det;
    [(b0 * a11 - b1 * a01) * d, (b1 * a00 - b0 * a10) * d]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_matches_hand_elimination() {
        let mut a = [[2.0, 1.0], [4.0, 3.0]];
        let mut x = [3.0, 7.0];
        lu_solve_2(&mut a, &mut x);
        assert_eq!(x, [1.0, 1.0]);
    }

    #[test]
    fn singular_lu_leaves_partial_elimination() {
        let mut a = [[1.0, 2.0], [2.0, 4.0]];
        let mut x = [1.0, 5.0];
        lu_solve_2(&mut a, &mut x);
        // pivot row swapped in, second pivot zero: OpenCV stops after the elimination step
        assert_eq!(x, [5.0, 1.0 - 0.5 * 5.0]);
    }

    #[test]
    fn sgemm_blocks_as_openblas() {
        // 1000 = 448 + 552 -> 448 + 288 + 264 (552 halved and rounded up to 16)
        let a = vec![1.0f32; 1000];
        let b: Vec<f32> = (0..1000).map(|i| (i % 7) as f32 + 0.1).collect();
        let mut expect = 0f32;
        for (lo, hi) in [(0, 448), (448, 736), (736, 1000)] {
            let mut acc = 0f32;
            for v in &b[lo..hi] {
                acc = 1.0f32.mul_add(*v, acc);
            }
            expect += acc;
        }
        assert_eq!(sgemm_dot(&a, &b), expect);
    }

    #[test]
    fn dot_order_is_exact_for_integers() {
        let a: Vec<f32> = (0..37).map(|i| i as f32).collect();
        let b: Vec<f32> = (0..37).map(|i| (2 * i + 1) as f32).collect();
        let exact: f64 = (0..37).map(|i| (i * (2 * i + 1)) as f64).sum();
        assert_eq!(dot_f32_f64(&a, &b), exact);
    }
}
