//! Perspective transforms, bit for bit as OpenCV 4.14 computes them on x86-64.
//!
//! * [`perspective_transform`] matches `cv::getPerspectiveTransform` (imgproc/src/imgwarp.cpp):
//!   the 8 × 8 system solved by `cv::solve(DECOMP_LU)`, which for an 8 × 8 matrix always runs
//!   OpenCV's own partial-pivoting Gaussian elimination (`hal::LU64f`, core/src/matrix_decomp.cpp;
//!   the Lapack HAL only takes matrices of 100 rows or more), with the SVD fallback for singular
//!   systems.
//! * [`invert_3x3`] matches `cv::invert(DECOMP_LU)` on a 3 × 3 double matrix (closed form,
//!   core/src/lapack.cpp).
//! * [`warp_perspective_nearest`] and [`warp_perspective_nearest_inverse`] match
//!   `cv::warpPerspective(src, dst, M, dsize, INTER_NEAREST[ | WARP_INVERSE_MAP], BORDER_CONSTANT, 0)`
//!   on 8-bit single-channel images (IPP's HAL declines 8U, so OpenCV's `WarpPerspectiveInvoker`
//!   runs: source coordinates in double, multiplied by the reciprocal of the projective
//!   denominator, rounded half to even).
//!
//! Every expression keeps OpenCV's operation order; none is fused into a multiply-add, because the
//! OpenCV code on these paths is compiled for the SSE3 baseline or SSE4.1 (no FMA).

use image::GrayImage;

use crate::Error;

/// `DBL_EPSILON * 100`: the pivot below which `hal::LU64f` reports a singular matrix.
const LU_EPS: f64 = f64::EPSILON * 100.0;

/// The 3 × 3 perspective matrix (row-major, double) that maps the four `src` points onto the four
/// `dst` points; matches `cv::getPerspectiveTransform(src, dst, DECOMP_LU)`.
///
/// OpenCV fixes `c22 = 1` and solves the 8 × 8 system
/// `[x y 1 0 0 0 −x·u −y·u] c = u`, `[0 0 0 x y 1 −x·v −y·v] c = v` by Gaussian elimination with
/// partial pivoting. The products `−x·u` are computed in `float` (the points are `Point2f`) and
/// then widened. If the elimination meets a pivot below `100·DBL_EPSILON`, or the residual
/// `‖A·c − b‖₂` is not below `1e-8`, OpenCV instead returns the right singular vector of the
/// smallest singular value of `[A | −b]` (normalised so that `Σ cᵢⱼ² = 1`), computed by its
/// one-sided Jacobi SVD of `[A | −b]ᵀ·[A | −b]`; this function does the same.
///
/// Returns `InvalidArgument` if a coordinate is not finite.
pub fn perspective_transform(src: [[f32; 2]; 4], dst: [[f32; 2]; 4]) -> Result<[f64; 9], Error> {
    if src
        .iter()
        .chain(dst.iter())
        .flatten()
        .any(|v| !v.is_finite())
    {
        return Err(Error::InvalidArgument(format!(
            "perspective_transform: every coordinate must be finite (src {src:?}, dst {dst:?})"
        )));
    }
    let mut a = [[0.0f64; 8]; 8];
    let mut b = [0.0f64; 8];
    for i in 0..4 {
        let [x, y] = src[i];
        let [u, v] = dst[i];
        a[i][0] = x as f64;
        a[i + 4][3] = x as f64;
        a[i][1] = y as f64;
        a[i + 4][4] = y as f64;
        a[i][2] = 1.0;
        a[i + 4][5] = 1.0;
        // float products, as in C++ (`-src[i].x*dst[i].x` with Point2f operands)
        a[i][6] = (-x * u) as f64;
        a[i][7] = (-y * u) as f64;
        a[i + 4][6] = (-x * v) as f64;
        a[i + 4][7] = (-y * v) as f64;
        b[i] = u as f64;
        b[i + 4] = v as f64;
    }

    let mut lu = a;
    let mut x = b;
    if lu_solve(&mut lu, &mut x) && residual_norm(&a, &x, &b) < 1e-8 {
        let mut m = [0.0; 9];
        m[..8].copy_from_slice(&x);
        m[8] = 1.0;
        return Ok(m);
    }
    Ok(smallest_singular_vector(&a, &b))
}

/// Gaussian elimination with partial pivoting on `a · x = b`, in place (`x` holds `b` on entry);
/// matches `LUImpl<double>` (core/src/matrix_decomp.cpp) with `eps = 100·DBL_EPSILON`. Returns
/// false for a singular matrix.
#[allow(clippy::needless_range_loop)] // indices mirror OpenCV's loops over several arrays
fn lu_solve<const N: usize>(a: &mut [[f64; N]; N], x: &mut [f64; N]) -> bool {
    for i in 0..N {
        let mut k = i;
        for j in i + 1..N {
            if a[j][i].abs() > a[k][i].abs() {
                k = j;
            }
        }
        if a[k][i].abs() < LU_EPS {
            return false;
        }
        if k != i {
            for j in i..N {
                let t = a[i][j];
                a[i][j] = a[k][j];
                a[k][j] = t;
            }
            x.swap(i, k);
        }
        let d = -1.0 / a[i][i];
        for j in i + 1..N {
            let alpha = a[j][i] * d;
            for c in i + 1..N {
                a[j][c] += alpha * a[i][c];
            }
            x[j] += alpha * x[i];
        }
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for c in i + 1..N {
            s -= a[i][c] * x[c];
        }
        x[i] = s / a[i][i];
    }
    true
}

/// `‖A·x − b‖₂` as OpenCV computes `norm(A * X8, B)`: each row's dot product by `gemm`'s
/// two-lane SIMD kernel (the SSE baseline build: four two-lane partial sums over the eight
/// products, `((p0+p2)+(p4+p6)) + ((p1+p3)+(p5+p7))`), then the squared differences summed in
/// order (IPP's `normDiff`) and the square root.
fn residual_norm(a: &[[f64; 8]; 8], x: &[f64; 8], b: &[f64; 8]) -> f64 {
    let mut sq = 0.0;
    for (row, &bi) in a.iter().zip(b) {
        let p: [f64; 8] = std::array::from_fn(|k| row[k] * x[k]);
        let s = ((p[0] + p[2]) + (p[4] + p[6])) + ((p[1] + p[3]) + (p[5] + p[7]));
        let d = s - bi;
        sq += d * d;
    }
    sq.sqrt()
}

/// OpenCV's fallback for a singular system: `hconcat(A, −B)`, `mulTransposed(…, AtA, true)`,
/// `SVDecomp(AtA, D, U)`, and the last column of `U`.
fn smallest_singular_vector(a: &[[f64; 8]; 8], b: &[f64; 8]) -> [f64; 9] {
    let mut ab = [[0.0f64; 9]; 8];
    for (row, (src, &bi)) in ab.iter_mut().zip(a.iter().zip(b)) {
        row[..8].copy_from_slice(src);
        row[8] = -bi;
    }
    let ata = mul_transposed(&ab);
    // `_SVDcompute` hands JacobiSVD the transpose of its input (the same matrix: AtA is
    // symmetric) and returns U as the transpose of the rotated rows, so U's last column is the
    // last row of the rotated, sorted, normalised matrix.
    let u = jacobi_left_vectors(ata);
    u[8]
}

/// `AᵀA` for an 8 × 9 matrix as `MulTransposedR<double, double>` computes it (the upper
/// triangle, each entry summed over the rows in order, then mirrored by `completeSymm`; OpenCV
/// builds this function for the SSE baseline only, so there is no fused multiply-add).
#[allow(clippy::needless_range_loop)] // indices mirror OpenCV's loops over several arrays
fn mul_transposed(ab: &[[f64; 9]; 8]) -> [[f64; 9]; 9] {
    let mut out = [[0.0f64; 9]; 9];
    for i in 0..9 {
        for j in i..9 {
            let mut s = 0.0f64;
            for row in ab {
                s += row[i] * row[j];
            }
            out[i][j] = s;
        }
    }
    for i in 0..9 {
        for j in 0..i {
            out[i][j] = out[j][i];
        }
    }
    out
}

/// OpenCV's own `hypot` (core/src/lapack.cpp), not the C library's: `|a|·√(1 + (b/a)²)` for
/// `|a| > |b|`, else `|b|·√(1 + (a/b)²)`, 0 for two zeros.
fn cv_hypot(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    if a > b {
        let r = b / a;
        a * (1.0 + r * r).sqrt()
    } else if b > 0.0 {
        let r = a / b;
        b * (1.0 + r * r).sqrt()
    } else {
        0.0
    }
}

/// OpenCV's random generator (`cv::RNG`, multiply-with-carry), used by the Jacobi SVD to complete
/// the basis when a singular value is zero.
struct CvRng(u64);

impl CvRng {
    fn next(&mut self) -> u32 {
        self.0 = (self.0 as u32 as u64)
            .wrapping_mul(4_164_903_690)
            .wrapping_add(self.0 >> 32);
        self.0 as u32
    }
}

/// One-sided Jacobi SVD of a 9 × 9 matrix given as its rows `at` (`JacobiSVDImpl_<double>` with
/// `m = n = n1 = 9`, `minval = DBL_MIN`, `eps = 10·DBL_EPSILON`, core/src/lapack.cpp): rotates
/// pairs of rows until they are orthogonal, sorts them by decreasing norm and normalises them.
/// Returns the rotated rows (the left singular vectors, one per row).
#[allow(clippy::needless_range_loop)] // indices mirror OpenCV's loops over several arrays
fn jacobi_left_vectors(mut at: [[f64; 9]; 9]) -> [[f64; 9]; 9] {
    const N: usize = 9;
    let eps = f64::EPSILON * 10.0;
    let minval = f64::MIN_POSITIVE;
    let max_iter = 30;
    let mut w = [0.0f64; N];
    for (wi, row) in w.iter_mut().zip(&at) {
        let mut sd = 0.0;
        for &t in row {
            sd += t * t;
        }
        *wi = sd;
    }

    for _ in 0..max_iter {
        let mut changed = false;
        for i in 0..N - 1 {
            for j in i + 1..N {
                let (a, b) = (w[i], w[j]);
                let mut p = 0.0;
                for k in 0..N {
                    p += at[i][k] * at[j][k];
                }
                if p.abs() <= eps * (a * b).sqrt() {
                    continue;
                }
                p *= 2.0;
                let beta = a - b;
                let gamma = cv_hypot(p, beta);
                let (c, s);
                if beta < 0.0 {
                    let delta = (gamma - beta) * 0.5;
                    s = (delta / gamma).sqrt();
                    c = p / (gamma * s * 2.0);
                } else {
                    c = ((gamma + beta) / (gamma * 2.0)).sqrt();
                    s = p / (gamma * c * 2.0);
                }
                let (mut na, mut nb) = (0.0, 0.0);
                for k in 0..N {
                    let (ai, aj) = (at[i][k], at[j][k]);
                    let t0 = c * ai + s * aj;
                    let t1 = -s * ai + c * aj;
                    at[i][k] = t0;
                    at[j][k] = t1;
                    na += t0 * t0;
                    nb += t1 * t1;
                }
                w[i] = na;
                w[j] = nb;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }

    for (wi, row) in w.iter_mut().zip(&at) {
        let mut sd = 0.0;
        for &t in row {
            sd += t * t;
        }
        *wi = sd.sqrt();
    }
    for i in 0..N - 1 {
        let mut j = i;
        for k in i + 1..N {
            if w[j] < w[k] {
                j = k;
            }
        }
        if i != j {
            w.swap(i, j);
            at.swap(i, j);
        }
    }

    let mut rng = CvRng(0x1234_5678);
    for i in 0..N {
        let mut sd = w[i];
        let mut tries = 0;
        while tries < 100 && sd <= minval {
            tries += 1;
            let val0 = 1.0 / N as f64;
            for k in 0..N {
                at[i][k] = if rng.next() & 256 != 0 { val0 } else { -val0 };
            }
            for _ in 0..2 {
                for j in 0..i {
                    let mut d = 0.0;
                    for k in 0..N {
                        d += at[i][k] * at[j][k];
                    }
                    let mut asum = 0.0;
                    for k in 0..N {
                        let t = at[i][k] - d * at[j][k];
                        at[i][k] = t;
                        asum += t.abs();
                    }
                    let asum = if asum > eps * 100.0 { 1.0 / asum } else { 0.0 };
                    for v in at[i].iter_mut() {
                        *v *= asum;
                    }
                }
            }
            let mut s2 = 0.0;
            for &t in &at[i] {
                s2 += t * t;
            }
            sd = s2.sqrt();
        }
        let s = if sd > minval { 1.0 / sd } else { 0.0 };
        for v in at[i].iter_mut() {
            *v *= s;
        }
    }
    at
}

/// The inverse of a 3 × 3 matrix as `cv::invert(m, DECOMP_LU)` computes it for doubles: the
/// adjugate times `1/det`, with `det` expanded along the first row. `None` when `det == 0`
/// (OpenCV then returns the zero matrix).
pub fn invert_3x3(m: &[f64; 9]) -> Option<[f64; 9]> {
    let s = |r: usize, c: usize| m[r * 3 + c];
    let det = s(0, 0) * (s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1))
        - s(0, 1) * (s(1, 0) * s(2, 2) - s(1, 2) * s(2, 0))
        + s(0, 2) * (s(1, 0) * s(2, 1) - s(1, 1) * s(2, 0));
    if det == 0.0 {
        return None;
    }
    let d = 1.0 / det;
    Some([
        (s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1)) * d,
        (s(0, 2) * s(2, 1) - s(0, 1) * s(2, 2)) * d,
        (s(0, 1) * s(1, 2) - s(0, 2) * s(1, 1)) * d,
        (s(1, 2) * s(2, 0) - s(1, 0) * s(2, 2)) * d,
        (s(0, 0) * s(2, 2) - s(0, 2) * s(2, 0)) * d,
        (s(0, 2) * s(1, 0) - s(0, 0) * s(1, 2)) * d,
        (s(1, 0) * s(2, 1) - s(1, 1) * s(2, 0)) * d,
        (s(0, 1) * s(2, 0) - s(0, 0) * s(2, 1)) * d,
        (s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0)) * d,
    ])
}

/// `warpPerspective(image, dst, m, Size(width, height), INTER_NEAREST)` with OpenCV's default
/// border (BORDER_CONSTANT, value 0): `m` maps source to destination and is inverted first, as
/// OpenCV does without `WARP_INVERSE_MAP` ([`invert_3x3`]; a singular `m` becomes the zero matrix,
/// which maps every destination pixel to source pixel (0, 0)).
///
/// An empty source image gives an all-zero destination (OpenCV rejects it).
pub fn warp_perspective_nearest(
    image: &GrayImage,
    m: &[f64; 9],
    width: u32,
    height: u32,
) -> GrayImage {
    let inverse = invert_3x3(m).unwrap_or([0.0; 9]);
    warp_perspective_nearest_inverse(image, &inverse, width, height)
}

/// `warpPerspective(image, dst, m_inv, Size(width, height), INTER_NEAREST | WARP_INVERSE_MAP)`:
/// `m_inv` maps destination pixels to source pixels. See `warp_nearest_into` for the exact
/// arithmetic.
pub fn warp_perspective_nearest_inverse(
    image: &GrayImage,
    m_inv: &[f64; 9],
    width: u32,
    height: u32,
) -> GrayImage {
    let mut out = vec![0u8; width as usize * height as usize];
    warp_nearest_into(
        image.as_raw(),
        image.width() as usize,
        image.height() as usize,
        m_inv,
        &mut out,
        width as usize,
        height as usize,
    );
    GrayImage::from_raw(width, height, out).expect("buffer has width × height bytes")
}

/// `1.5 · 2⁵²`: adding it to a double of magnitude below 2⁵¹ rounds it to an integer, half to
/// even (the default rounding mode), and leaves that integer in two's complement in the low
/// 32 bits of the sum's representation — no libm call and no float-to-int conversion.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Rounds a source coordinate as `WarpPerspectiveInvoker` does: clamp to the `int` range, round
/// half to even (`cvRound` / `_mm_cvtpd_epi32`), saturate to `short`. NaN becomes `INT_MIN`, as
/// in OpenCV's SIMD path (OpenCV's scalar tail gives `INT_MAX`; both lie outside every image
/// OpenCV accepts, so the pixel gets the border value either way).
#[inline(always)]
fn source_index(v: f64) -> i32 {
    let v = v.max(i32::MIN as f64).min(i32::MAX as f64);
    let r = (v + ROUND_MAGIC).to_bits() as u32 as i32;
    r.clamp(i16::MIN as i32, i16::MAX as i32)
}

/// The nearest-neighbour warp core, writing `dst_w × dst_h` bytes (row-major) into `out` from an
/// `src_w × src_h` row-major source; `m` maps destination to source.
///
/// `WarpPerspectiveInvoker` works in blocks of `bw0 × bh0` destination pixels
/// (`bh0 = min(16, H)`, `bw0 = min(1024 / bh0, W)`). For destination row `y` and a block starting
/// at column `x` it computes `X0 = M0·x + M1·y + M2`, `Y0 = M3·x + M4·y + M5`,
/// `W0 = M6·x + M7·y + M8`, then for the block's column offset `x1`:
/// `W = W0 + M6·x1`, `w = W ≠ 0 ? 1/W : 0`, `sx = round((X0 + M0·x1)·w)`,
/// `sy = round((Y0 + M3·x1)·w)` — all in double, in this order, so the block layout matters.
/// Pixels whose source lies outside the image get the border value 0.
pub(crate) fn warp_nearest_into(
    src: &[u8],
    src_w: usize,
    src_h: usize,
    m: &[f64; 9],
    out: &mut [u8],
    dst_w: usize,
    dst_h: usize,
) {
    debug_assert_eq!(out.len(), dst_w * dst_h);
    if dst_w == 0 || dst_h == 0 {
        return;
    }
    let bh0 = dst_h.min(16);
    let bw0 = (1024 / bh0).min(dst_w);
    const LANES: usize = 16;
    for (y, row) in out.chunks_exact_mut(dst_w).enumerate() {
        let yf = y as f64;
        for (bx, block) in row.chunks_mut(bw0).enumerate() {
            let xf = (bx * bw0) as f64;
            let x0 = m[0] * xf + m[1] * yf + m[2];
            let y0 = m[3] * xf + m[4] * yf + m[5];
            let w0 = m[6] * xf + m[7] * yf + m[8];
            for (chunk_index, chunk) in block.chunks_mut(LANES).enumerate() {
                // Coordinates for LANES pixels at once (vectorised; 16 measured fastest), then
                // the gathers.
                let base = chunk_index * LANES;
                let mut sx = [0i32; LANES];
                let mut sy = [0i32; LANES];
                for lane in 0..LANES {
                    let x1 = (base + lane) as f64;
                    let w = w0 + m[6] * x1;
                    let w = if w != 0.0 { 1.0 / w } else { 0.0 };
                    sx[lane] = source_index((x0 + m[0] * x1) * w);
                    sy[lane] = source_index((y0 + m[3] * x1) * w);
                }
                for ((px, &x), &y) in chunk.iter_mut().zip(&sx).zip(&sy) {
                    // (unsigned) comparisons, as remapNearest: negative coordinates fail too.
                    let (x, y) = (x as u32 as usize, y as u32 as usize);
                    *px = if x < src_w && y < src_h {
                        src[y * src_w + x]
                    } else {
                        0
                    };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_to_scaled_square() {
        let src = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        let dst = [[0.0, 0.0], [23.0, 0.0], [23.0, 23.0], [0.0, 23.0]];
        let m = perspective_transform(src, dst).unwrap();
        assert_eq!(m, [2.3, 0.0, 0.0, 0.0, 2.3, 0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn non_finite_points_are_rejected() {
        let mut src = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        src[2][1] = f32::NAN;
        assert!(matches!(
            perspective_transform(src, src),
            Err(Error::InvalidArgument(_))
        ));
    }

    #[test]
    fn degenerate_quad_gives_unit_norm_matrix() {
        let src = [[3.0, 3.0]; 4];
        let dst = [[0.0, 0.0], [23.0, 0.0], [23.0, 23.0], [0.0, 23.0]];
        let m = perspective_transform(src, dst).unwrap();
        let norm: f64 = m.iter().map(|v| v * v).sum();
        assert!((norm - 1.0).abs() < 1e-12, "{m:?}");
    }

    #[test]
    fn identity_warp_copies_and_pads_with_zero() {
        let img = GrayImage::from_fn(5, 4, |x, y| image::Luma([(10 * y + x + 1) as u8]));
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let out = warp_perspective_nearest(&img, &id, 7, 6);
        for y in 0..6 {
            for x in 0..7 {
                let want = if x < 5 && y < 4 {
                    img.get_pixel(x, y)[0]
                } else {
                    0
                };
                assert_eq!(out.get_pixel(x, y)[0], want);
            }
        }
    }

    #[test]
    fn half_scale_rounds_ties_to_even() {
        // m_inv halves coordinates: destination x maps to x / 2, exact .5 ties for odd x.
        let img = GrayImage::from_fn(8, 1, |x, _| image::Luma([x as u8]));
        let m_inv = [0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let out = warp_perspective_nearest_inverse(&img, &m_inv, 8, 1);
        // 0, 0.5→0, 1, 1.5→2, 2, 2.5→2, 3, 3.5→4
        assert_eq!(out.as_raw(), &[0, 0, 1, 2, 2, 2, 3, 4]);
    }

    #[test]
    fn magic_rounding_is_round_half_even() {
        let mut vals = vec![
            0.5,
            1.5,
            2.5,
            -0.5,
            -1.5,
            -2.5,
            0.49999999999999994,
            32766.5,
            32767.5,
            -32768.5,
            2147483646.5,
            2147483647.0,
            -2147483648.0,
            1e300,
            -1e300,
        ];
        let mut z = 0x1234_5678_u64;
        for _ in 0..100_000 {
            z = z
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((z >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 80000.0;
            vals.push(v);
            vals.push(v.round() + 0.5);
        }
        for v in vals {
            let want = (v.clamp(i32::MIN as f64, i32::MAX as f64).round_ties_even() as i32)
                .clamp(i16::MIN as i32, i16::MAX as i32);
            assert_eq!(source_index(v), want, "{v}");
        }
        assert_eq!(source_index(f64::NAN), i16::MIN as i32);
    }

    #[test]
    fn singular_matrix_samples_the_origin_pixel() {
        let img = GrayImage::from_fn(3, 3, |x, y| image::Luma([(1 + x + 3 * y) as u8]));
        let out = warp_perspective_nearest(&img, &[0.0; 9], 4, 2);
        assert!(out.as_raw().iter().all(|&v| v == 1));
    }

    #[test]
    fn empty_source_or_destination() {
        let empty = GrayImage::new(0, 0);
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let out = warp_perspective_nearest(&empty, &id, 3, 2);
        assert_eq!(out.as_raw(), &[0; 6]);
        let img = GrayImage::new(4, 4);
        assert_eq!(warp_perspective_nearest(&img, &id, 0, 5).as_raw().len(), 0);
    }
}
