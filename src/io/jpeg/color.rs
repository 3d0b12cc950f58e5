//! Colour conversion as libjpeg-turbo's jdcolor.c does it, in its 16-bit fixed point
//! (`SCALEBITS = 16`, `FIX(x) = (long)(x·2¹⁶ + 0.5)`):
//!
//! * YCbCr → RGB (`ycc_rgb_convert`, tables of `build_ycc_rgb_table`):
//!   `R = Y + ((FIX(1.402)·(Cr−128) + 2¹⁵) >> 16)`,
//!   `G = Y + ((−FIX(0.34414)·(Cb−128) + 2¹⁵ − FIX(0.71414)·(Cr−128)) >> 16)`,
//!   `B = Y + ((FIX(1.772)·(Cb−128) + 2¹⁵) >> 16)`, each limited to 0–255;
//! * RGB → gray (`rgb_gray_convert`, `build_rgb_y_table`):
//!   `Y = (FIX(0.299)·R + FIX(0.587)·G + FIX(0.114)·B + 2¹⁵) >> 16`.
//!
//! The tables are these expressions evaluated once per input value; here they are evaluated in
//! place (the same integers), which vectorises. The gray value of an RGB pixel is then OpenCV's
//! `COLOR_BGR2GRAY` ([`gray_value`](crate::preprocess::gray::gray_value)).

const fn fix(x: f64) -> i32 {
    (x * 65536.0 + 0.5) as i32
}
const CR_R: i32 = fix(1.40200);
const CB_B: i32 = fix(1.77200);
const CR_G: i32 = fix(0.71414);
const CB_G: i32 = fix(0.34414);
const ONE_HALF: i32 = 1 << 15;
const R_Y: i32 = fix(0.29900);
const G_Y: i32 = fix(0.58700);
const B_Y: i32 = fix(0.11400);

/// One pixel YCbCr → (R, G, B).
#[inline(always)]
pub(crate) fn ycc_to_rgb(y: u8, cb: u8, cr: u8) -> (u8, u8, u8) {
    let (y, cb, cr) = (i32::from(y), i32::from(cb) - 128, i32::from(cr) - 128);
    let r = y + ((CR_R * cr + ONE_HALF) >> 16);
    let g = y + ((-CB_G * cb + ONE_HALF - CR_G * cr) >> 16);
    let b = y + ((CB_B * cb + ONE_HALF) >> 16);
    (
        r.clamp(0, 255) as u8,
        g.clamp(0, 255) as u8,
        b.clamp(0, 255) as u8,
    )
}

/// One pixel YCCK → CMYK (`ycck_cmyk_convert`): the YCbCr part to RGB, inverted; K unchanged.
#[inline(always)]
pub(crate) fn ycck_to_cmyk(y: u8, cb: u8, cr: u8, k: u8) -> [u8; 4] {
    let (y, cb, cr) = (i32::from(y), i32::from(cb) - 128, i32::from(cr) - 128);
    let r = 255 - (y + ((CR_R * cr + ONE_HALF) >> 16));
    let g = 255 - (y + ((-CB_G * cb + ONE_HALF - CR_G * cr) >> 16));
    let b = 255 - (y + ((CB_B * cb + ONE_HALF) >> 16));
    [
        r.clamp(0, 255) as u8,
        g.clamp(0, 255) as u8,
        b.clamp(0, 255) as u8,
        k,
    ]
}

/// OpenCV's CMYK → (R, G, B) for libjpeg's `JCS_CMYK` output (`icvCvt_CMYK2BGR_8u_C4C3R`,
/// imgcodecs/src/utils.cpp): `v' = k − ((255 − v)·k >> 8)` for each of C, M, Y, which become
/// R, G, B (Adobe's inverted CMYK).
#[inline(always)]
pub(crate) fn opencv_cmyk_to_rgb([c, m, y, k]: [u8; 4]) -> (u8, u8, u8) {
    let k = i32::from(k);
    let f = |v: u8| (k - (((255 - i32::from(v)) * k) >> 8)) as u8;
    (f(c), f(m), f(y))
}

/// OpenCV's gray of a CMYK pixel for `IMREAD_GRAYSCALE` (`icvCvt_CMYK2Gray_8u_C4C1R`): the
/// converted C, M, Y weighted as R, G, B with `icvCvt`'s 14-bit weights.
#[inline(always)]
pub(crate) fn opencv_cmyk_to_gray(cmyk: [u8; 4]) -> u8 {
    let (r, g, b) = opencv_cmyk_to_rgb(cmyk);
    ((u32::from(b) * 1868 + u32::from(g) * 9617 + u32::from(r) * 4899 + (1 << 13)) >> 14) as u8
}

/// One pixel RGB → libjpeg's gray (`rgb_gray_convert`).
#[inline(always)]
pub(crate) fn rgb_to_libjpeg_gray(r: u8, g: u8, b: u8) -> u8 {
    ((R_Y * i32::from(r) + G_Y * i32::from(g) + B_Y * i32::from(b) + ONE_HALF) >> 16) as u8
}

/// A row of YCbCr → OpenCV's gray of the RGB pixel (`cvtColor(imread(IMREAD_COLOR),
/// COLOR_BGR2GRAY)`), fused so that no BGR row is stored; dispatched to AVX2 where the CPU has
/// it (`crate::simd`): the products are 32-bit, which baseline x86-64 (SSE2) cannot multiply in
/// vectors, so there the loop stays scalar. With AVX2 a 1080p 4:4:4 colour read takes 131.6 M
/// instructions instead of 167.0 M (callgrind; 17 fewer per pixel).
pub(crate) fn ycc_row_to_gray(y: &[u8], cb: &[u8], cr: &[u8], out: &mut [u8]) {
    crate::simd::widest(YccRowToGray { y, cb, cr, out });
}

struct YccRowToGray<'a> {
    y: &'a [u8],
    cb: &'a [u8],
    cr: &'a [u8],
    out: &'a mut [u8],
}

impl crate::simd::Kernel for YccRowToGray<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, _wide: bool) {
        // Equal lengths up front, so that the indexed loop has no bounds checks and vectorises.
        let n = self.out.len();
        let (y, cb, cr, out) = (&self.y[..n], &self.cb[..n], &self.cr[..n], self.out);
        for i in 0..n {
            let (r, g, b) = ycc_to_rgb(y[i], cb[i], cr[i]);
            out[i] = crate::preprocess::gray::gray_value(r, g, b);
        }
    }
}

/// A row of YCbCr → interleaved BGR (`imread(IMREAD_COLOR)`, `JCS_EXT_BGR`).
#[inline(always)]
pub(crate) fn ycc_row_to_bgr(y: &[u8], cb: &[u8], cr: &[u8], out: &mut [u8]) {
    for (((o, &y), &cb), &cr) in out.chunks_exact_mut(3).zip(y).zip(cb).zip(cr) {
        let (r, g, b) = ycc_to_rgb(y, cb, cr);
        o[0] = b;
        o[1] = g;
        o[2] = r;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_libjpegs() {
        assert_eq!((CR_R, CB_B, CR_G, CB_G), (91881, 116130, 46802, 22554));
        assert_eq!((R_Y, G_Y, B_Y), (19595, 38470, 7471));
        assert_eq!(R_Y + G_Y + B_Y, 65536);
    }

    /// The row kernel, dispatched (AVX2 here) and baseline, equals the per-pixel formula on
    /// every (Y, Cb, Cr), at row lengths that leave every vector remainder.
    #[test]
    fn ycc_row_to_gray_is_the_pixel_formula_on_every_input() {
        let cb: Vec<u8> = (0..65536u32).map(|i| (i >> 8) as u8).collect();
        let cr: Vec<u8> = (0..65536u32).map(|i| i as u8).collect();
        let (mut wide, mut base) = (vec![0u8; 65536], vec![0u8; 65536]);
        for y in 0..=255u8 {
            let luma = vec![y; 65536];
            let n = 65536 - usize::from(y % 37);
            ycc_row_to_gray(&luma, &cb, &cr, &mut wide[..n]);
            crate::simd::baseline(YccRowToGray {
                y: &luma,
                cb: &cb,
                cr: &cr,
                out: &mut base[..n],
            });
            for i in 0..n {
                let (r, g, b) = ycc_to_rgb(y, cb[i], cr[i]);
                let want = crate::preprocess::gray::gray_value(r, g, b);
                assert_eq!(
                    (wide[i], base[i]),
                    (want, want),
                    "Y {y} Cb {} Cr {}",
                    cb[i],
                    cr[i]
                );
            }
        }
    }

    #[test]
    fn neutral_chroma_keeps_luma_and_extremes_saturate() {
        for y in 0..=255u8 {
            assert_eq!(ycc_to_rgb(y, 128, 128), (y, y, y));
            assert_eq!(rgb_to_libjpeg_gray(y, y, y), y);
        }
        assert_eq!(ycc_to_rgb(255, 255, 255).0, 255);
        assert_eq!(ycc_to_rgb(0, 0, 0), (0, 135, 0));
    }
}
