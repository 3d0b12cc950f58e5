//! The 8×8 inverse DCT of libjpeg-turbo's default `JDCT_ISLOW` method, `jpeg_idct_islow`
//! (jidctint.c): the Loeffler–Ligtenberg–Moschytz factorisation ("Practical fast 1-D DCT
//! algorithms with 11 multiplications", ICASSP 1989) in fixed point with `CONST_BITS = 13`
//! fractional bits for the constants and `PASS1_BITS = 2` extra bits kept between the column
//! pass and the row pass.
//!
//! With `DESCALE(x, n) = (x + 2ⁿ⁻¹) >> n`, the column pass writes `DESCALE(·, 11)` and the row
//! pass `DESCALE(·, 18)` (the 2³ of the 2-D normalisation folded in), then adds 128 and limits
//! to 0–255. libjpeg-turbo's C code limits through a 1024-entry table (`& RANGE_MASK`), its SIMD
//! code (which OpenCV's x86-64 and ARM builds run) saturates: the two agree for every output of
//! valid data (|x| < 512); here the result saturates, as the SIMD code does.
//!
//! The arithmetic is jidctint.c's; the two passes run on eight columns (rows) at once.

const CONST_BITS: u32 = 13;
const PASS1_BITS: u32 = 2;

// FIX(x) = round(x · 2¹³), as listed in jidctint.c.
const FIX_0_298631336: i32 = 2446;
const FIX_0_390180644: i32 = 3196;
const FIX_0_541196100: i32 = 4433;
const FIX_0_765366865: i32 = 6270;
const FIX_0_899976223: i32 = 7373;
const FIX_1_175875602: i32 = 9633;
const FIX_1_501321110: i32 = 12299;
const FIX_1_847759065: i32 = 15137;
const FIX_1_961570560: i32 = 16069;
const FIX_2_053119869: i32 = 16819;
const FIX_2_562915447: i32 = 20995;
const FIX_3_072711026: i32 = 25172;

/// The 1-D kernel of `jpeg_idct_islow` on one column or row `v` (frequencies 0–7), before the
/// final descaling: returns the eight outputs scaled by 2¹³.
#[inline(always)]
fn kernel(v: [i32; 8]) -> [i32; 8] {
    let m = i32::wrapping_mul;
    let a = i32::wrapping_add;
    let s = i32::wrapping_sub;
    // Even part: the rotator is sqrt(2)·c(-6).
    let (z2, z3) = (v[2], v[6]);
    let z1 = m(a(z2, z3), FIX_0_541196100);
    let tmp2 = a(z1, m(z3, -FIX_1_847759065));
    let tmp3 = a(z1, m(z2, FIX_0_765366865));
    let tmp0 = a(v[0], v[4]).wrapping_shl(CONST_BITS);
    let tmp1 = s(v[0], v[4]).wrapping_shl(CONST_BITS);
    let (tmp10, tmp13) = (a(tmp0, tmp3), s(tmp0, tmp3));
    let (tmp11, tmp12) = (a(tmp1, tmp2), s(tmp1, tmp2));
    // Odd part (figure 8 of the paper; i0..i3 are y7, y5, y3, y1).
    let (t0, t1, t2, t3) = (v[7], v[5], v[3], v[1]);
    let (z1, z2, z3, z4) = (a(t0, t3), a(t1, t2), a(t0, t2), a(t1, t3));
    let z5 = m(a(z3, z4), FIX_1_175875602);
    let t0 = m(t0, FIX_0_298631336);
    let t1 = m(t1, FIX_2_053119869);
    let t2 = m(t2, FIX_3_072711026);
    let t3 = m(t3, FIX_1_501321110);
    let z1 = m(z1, -FIX_0_899976223);
    let z2 = m(z2, -FIX_2_562915447);
    let z3 = a(m(z3, -FIX_1_961570560), z5);
    let z4 = a(m(z4, -FIX_0_390180644), z5);
    let t0 = a(t0, a(z1, z3));
    let t1 = a(t1, a(z2, z4));
    let t2 = a(t2, a(z2, z3));
    let t3 = a(t3, a(z1, z4));
    [
        a(tmp10, t3),
        a(tmp11, t2),
        a(tmp12, t1),
        a(tmp13, t0),
        s(tmp13, t0),
        s(tmp12, t1),
        s(tmp11, t2),
        s(tmp10, t3),
    ]
}

#[inline(always)]
fn descale(x: i32, n: u32) -> i32 {
    x.wrapping_add(1 << (n - 1)) >> n
}

#[inline(always)]
fn limit(v: i32) -> u8 {
    (v.wrapping_add(128)).clamp(0, 255) as u8
}

/// The 1-D kernel on eight vectors at once: lane `l` of the outputs is [`kernel`] of lane `l`
/// of the inputs (`x[k][l]`, frequency `k`). Written as eight independent kernels over the
/// lanes, which the compiler turns into one kernel on 8-lane vectors.
#[inline(always)]
fn kernel_lanes(x: &[[i32; 8]; 8]) -> [[i32; 8]; 8] {
    let mut out = [[0i32; 8]; 8];
    for l in 0..8 {
        let v = kernel([
            x[0][l], x[1][l], x[2][l], x[3][l], x[4][l], x[5][l], x[6][l], x[7][l],
        ]);
        for n in 0..8 {
            out[n][l] = v[n];
        }
    }
    out
}

/// Inverse-transforms one block (`coef` in natural order, `quant` its quantisation table in
/// natural order) into the 8×8 samples at `out[0], out[stride], …` (8 bytes each).
///
/// Columns, then rows, as jidctint.c, each pass on all eight columns (rows) at once: the column
/// pass reads the block's rows as vectors (lane = column) and writes the workspace `ws[n][c]`,
/// descaled by 11 bits; the row pass runs on its transpose (lane = row) and its results are
/// transposed back into the output rows. jidctint.c's shortcuts for columns and rows without AC
/// terms give the same values as the full formula, so only the block without any AC
/// coefficient keeps its shortcut (both passes reduce to `DESCALE(DC · 2², 5)`).
#[inline(always)]
pub(crate) fn idct_islow(coef: &[i16; 64], quant: &[u16; 64], out: &mut [u8], stride: usize) {
    if coef[1..].iter().all(|&c| c == 0) {
        let dc = i32::from(coef[0]).wrapping_mul(i32::from(quant[0]));
        let v = limit(descale(dc.wrapping_shl(PASS1_BITS), PASS1_BITS + 3));
        for line in out.chunks_mut(stride).take(8) {
            line[..8].fill(v);
        }
        return;
    }
    let mut x = [[0i32; 8]; 8];
    for k in 0..8 {
        for c in 0..8 {
            x[k][c] = i32::from(coef[k * 8 + c]).wrapping_mul(i32::from(quant[k * 8 + c]));
        }
    }
    let ws = kernel_lanes(&x);
    // Transpose, descaling: t[u][y] is frequency u of workspace row y.
    let mut t = [[0i32; 8]; 8];
    for u in 0..8 {
        for y in 0..8 {
            t[u][y] = descale(ws[y][u], CONST_BITS - PASS1_BITS);
        }
    }
    let rows = kernel_lanes(&t);
    // rows[x][y] is sample (x, y) before descaling.
    let mut samples = [[0u8; 8]; 8];
    for x in 0..8 {
        for y in 0..8 {
            samples[x][y] = limit(descale(rows[x][y], CONST_BITS + PASS1_BITS + 3));
        }
    }
    for (y, line) in out.chunks_mut(stride).take(8).enumerate() {
        let line: &mut [u8; 8] = (&mut line[..8]).try_into().expect("8 samples");
        for x in 0..8 {
            line[x] = samples[x][y];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference: jidctint.c's loops written out in 64-bit scalar arithmetic (with the
    /// SIMD code's saturation), for comparison with the lane-parallel 32-bit version.
    fn reference(coef: &[i16; 64], quant: &[u16; 64]) -> [u8; 64] {
        let mut ws = [0i64; 64];
        let d = |x: i64, n: u32| (x + (1 << (n - 1))) >> n;
        let kernel = |v: [i64; 8]| -> [i64; 8] {
            let (z2, z3) = (v[2], v[6]);
            let z1 = (z2 + z3) * FIX_0_541196100 as i64;
            let tmp2 = z1 + z3 * -(FIX_1_847759065 as i64);
            let tmp3 = z1 + z2 * FIX_0_765366865 as i64;
            let tmp0 = (v[0] + v[4]) << 13;
            let tmp1 = (v[0] - v[4]) << 13;
            let (tmp10, tmp13, tmp11, tmp12) = (tmp0 + tmp3, tmp0 - tmp3, tmp1 + tmp2, tmp1 - tmp2);
            let (mut t0, mut t1, mut t2, mut t3) = (v[7], v[5], v[3], v[1]);
            let (z1, z2, z3, z4) = (t0 + t3, t1 + t2, t0 + t2, t1 + t3);
            let z5 = (z3 + z4) * FIX_1_175875602 as i64;
            t0 *= FIX_0_298631336 as i64;
            t1 *= FIX_2_053119869 as i64;
            t2 *= FIX_3_072711026 as i64;
            t3 *= FIX_1_501321110 as i64;
            let z1 = z1 * -(FIX_0_899976223 as i64);
            let z2 = z2 * -(FIX_2_562915447 as i64);
            let z3 = z3 * -(FIX_1_961570560 as i64) + z5;
            let z4 = z4 * -(FIX_0_390180644 as i64) + z5;
            t0 += z1 + z3;
            t1 += z2 + z4;
            t2 += z2 + z3;
            t3 += z1 + z4;
            [
                tmp10 + t3,
                tmp11 + t2,
                tmp12 + t1,
                tmp13 + t0,
                tmp13 - t0,
                tmp12 - t1,
                tmp11 - t2,
                tmp10 - t3,
            ]
        };
        for c in 0..8 {
            let v: [i64; 8] =
                std::array::from_fn(|k| coef[k * 8 + c] as i64 * quant[k * 8 + c] as i64);
            let o = kernel(v);
            for k in 0..8 {
                ws[k * 8 + c] = d(o[k], 11);
            }
        }
        let mut out = [0u8; 64];
        for y in 0..8 {
            let v: [i64; 8] = std::array::from_fn(|u| ws[y * 8 + u]);
            let o = kernel(v);
            for x in 0..8 {
                out[y * 8 + x] = (d(o[x], 18) + 128).clamp(0, 255) as u8;
            }
        }
        out
    }

    #[test]
    fn matches_the_scalar_reference_on_pseudo_random_blocks() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for case in 0..20_000 {
            let mut coef = [0i16; 64];
            let mut quant = [1u16; 64];
            // Sparse blocks like real ones, then dense ones; magnitudes of valid data.
            let density = if case % 2 == 0 { 8 } else { 64 };
            for k in 0..64 {
                quant[k] = (next() % 60 + 1) as u16;
                if (next() % 64) < density {
                    // Dequantised magnitudes of real data: up to 2048 in sparse blocks, 400
                    // in dense ones (where 64 of them add up).
                    let cap = if density == 8 { 2048 } else { 400 };
                    let limit = (cap / quant[k] as u64).max(1);
                    coef[k] = ((next() % (2 * limit)) as i64 - limit as i64) as i16;
                }
            }
            let mut out = [0u8; 64];
            idct_islow(&coef, &quant, &mut out, 8);
            let want = reference(&coef, &quant);
            assert_eq!(out, want, "case {case}: {coef:?}");
        }
    }

    /// C's range-limit table (`& RANGE_MASK` into `prepare_range_limit_table`'s layout) and the
    /// SIMD code's saturation agree on every value valid data can give (|x| < 512).
    #[test]
    fn range_limit_table_equals_saturation_for_valid_values() {
        let table = |i: usize| -> u8 {
            match i {
                0..128 => (i + 128) as u8,
                128..512 => 255,
                512..896 => 0,
                _ => (i - 896) as u8,
            }
        };
        for x in -512i32..512 {
            assert_eq!(table((x & 1023) as usize), limit(x), "{x}");
        }
    }

    #[test]
    fn dc_only_blocks_are_flat() {
        let mut coef = [0i16; 64];
        let quant = [16u16; 64];
        for dc in -70..70 {
            coef[0] = dc;
            let mut out = [0u8; 64];
            idct_islow(&coef, &quant, &mut out, 8);
            assert_eq!(out, reference(&coef, &quant), "dc {dc}");
        }
    }
}
