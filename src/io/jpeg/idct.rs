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
//! The arithmetic is jidctint.c's; the two passes run on eight columns (rows) at once, written
//! once ([`kernel`], generic over its lanes) and run portably ([`idct_islow`]) or in AVX2
//! instructions ([`idct_islow_avx2`], x86-64 with AVX2: explicit transposes and packs).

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

/// The arithmetic [`kernel`] needs from its lanes: wrapping 32-bit adds, subtractions,
/// multiplications by a constant and the shift by `CONST_BITS`, on one value (`i32`) or on
/// eight at once (`Avx2Lanes`).
trait Lanes: Copy {
    fn add(self, other: Self) -> Self;
    fn sub(self, other: Self) -> Self;
    fn mul(self, c: i32) -> Self;
    fn scale_up(self) -> Self;
}

impl Lanes for i32 {
    #[inline(always)]
    fn add(self, other: i32) -> i32 {
        self.wrapping_add(other)
    }
    #[inline(always)]
    fn sub(self, other: i32) -> i32 {
        self.wrapping_sub(other)
    }
    #[inline(always)]
    fn mul(self, c: i32) -> i32 {
        self.wrapping_mul(c)
    }
    #[inline(always)]
    fn scale_up(self) -> i32 {
        self.wrapping_shl(CONST_BITS)
    }
}

/// Eight 32-bit lanes in an AVX2 register, with the token that proves the CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2Lanes(pulp::core_arch::x86::Avx2, core::arch::x86_64::__m256i);

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx2Lanes {
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        Avx2Lanes(self.0, self.0._mm256_add_epi32(self.1, other.1))
    }
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        Avx2Lanes(self.0, self.0._mm256_sub_epi32(self.1, other.1))
    }
    #[inline(always)]
    fn mul(self, c: i32) -> Self {
        Avx2Lanes(
            self.0,
            self.0._mm256_mullo_epi32(self.1, pulp::cast([c; 8])),
        )
    }
    #[inline(always)]
    fn scale_up(self) -> Self {
        Avx2Lanes(
            self.0,
            self.0._mm256_slli_epi32::<{ CONST_BITS as i32 }>(self.1),
        )
    }
}

/// The 1-D kernel of `jpeg_idct_islow` on one column or row `v` (frequencies 0–7), before the
/// final descaling: returns the eight outputs scaled by 2¹³ (on each lane, for vectors).
#[inline(always)]
fn kernel<L: Lanes>(v: [L; 8]) -> [L; 8] {
    // Even part: the rotator is sqrt(2)·c(-6).
    let (z2, z3) = (v[2], v[6]);
    let z1 = z2.add(z3).mul(FIX_0_541196100);
    let tmp2 = z1.add(z3.mul(-FIX_1_847759065));
    let tmp3 = z1.add(z2.mul(FIX_0_765366865));
    let tmp0 = v[0].add(v[4]).scale_up();
    let tmp1 = v[0].sub(v[4]).scale_up();
    let (tmp10, tmp13) = (tmp0.add(tmp3), tmp0.sub(tmp3));
    let (tmp11, tmp12) = (tmp1.add(tmp2), tmp1.sub(tmp2));
    // Odd part (figure 8 of the paper; i0..i3 are y7, y5, y3, y1).
    let (t0, t1, t2, t3) = (v[7], v[5], v[3], v[1]);
    let (z1, z2, z3, z4) = (t0.add(t3), t1.add(t2), t0.add(t2), t1.add(t3));
    let z5 = z3.add(z4).mul(FIX_1_175875602);
    let t0 = t0.mul(FIX_0_298631336);
    let t1 = t1.mul(FIX_2_053119869);
    let t2 = t2.mul(FIX_3_072711026);
    let t3 = t3.mul(FIX_1_501321110);
    let z1 = z1.mul(-FIX_0_899976223);
    let z2 = z2.mul(-FIX_2_562915447);
    let z3 = z3.mul(-FIX_1_961570560).add(z5);
    let z4 = z4.mul(-FIX_0_390180644).add(z5);
    let t0 = t0.add(z1.add(z3));
    let t1 = t1.add(z2.add(z4));
    let t2 = t2.add(z2.add(z3));
    let t3 = t3.add(z1.add(z4));
    [
        tmp10.add(t3),
        tmp11.add(t2),
        tmp12.add(t1),
        tmp13.add(t0),
        tmp13.sub(t0),
        tmp12.sub(t1),
        tmp11.sub(t2),
        tmp10.sub(t3),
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

/// [`idct_islow`] in AVX2 instructions, for a caller running in code compiled for x86-64-v3
/// (`crate::simd::widest`; `avx2` proves the CPU has them). The same integer operations on the
/// same 8-lane 32-bit vectors as the portable form, so the same bytes; what differs is the
/// data movement the compiler could not find by itself: the two transposes as the 24-shuffle
/// network of 32-bit unpacks, 64-bit unpacks and 128-bit lane swaps, and the output packed
/// with saturation (`packssdw`, then `packuswb`, the limit to 0–255) into whole rows of eight
/// bytes, where the portable form's code stored the 64 samples one byte at a time.
/// `quant` is the table in natural order, widened to 32 bits by rows.
///
/// No closures and no `array::map` here: those are functions of their own, compiled without
/// AVX2, into which the intrinsics' wrappers cannot be inlined (each would become a call).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn idct_islow_avx2(
    avx2: pulp::core_arch::x86::Avx2,
    coef: &[i16; 64],
    quant: &[[i32; 8]; 8],
    out: &mut [u8],
    stride: usize,
) {
    use core::arch::x86_64::{__m128i, __m256i};
    let rows16: [__m256i; 4] = pulp::cast(*coef);
    let not_dc: __m256i = pulp::cast(NOT_DC);
    let ac = avx2._mm256_or_si256(
        avx2._mm256_or_si256(avx2._mm256_and_si256(rows16[0], not_dc), rows16[1]),
        avx2._mm256_or_si256(rows16[2], rows16[3]),
    );
    if pulp::cast::<__m256i, [u64; 4]>(ac) == [0; 4] {
        let dc = i32::from(coef[0]).wrapping_mul(quant[0][0]);
        let v = limit(descale(dc.wrapping_shl(PASS1_BITS), PASS1_BITS + 3));
        for line in out.chunks_mut(stride).take(8) {
            line[..8].fill(v);
        }
        return;
    }
    let halves: [[i16; 8]; 8] = pulp::cast(*coef);
    let mut x: [__m256i; 8] = pulp::cast([[0i32; 8]; 8]);
    for k in 0..8 {
        let row = avx2._mm256_cvtepi16_epi32(pulp::cast::<[i16; 8], __m128i>(halves[k]));
        x[k] = avx2._mm256_mullo_epi32(row, pulp::cast(quant[k]));
    }
    let mut ws = kernel_avx2(avx2, x);
    let round1: __m256i = pulp::cast([1i32 << (CONST_BITS - PASS1_BITS - 1); 8]);
    for v in &mut ws {
        *v = avx2._mm256_srai_epi32::<{ (CONST_BITS - PASS1_BITS) as i32 }>(
            avx2._mm256_add_epi32(*v, round1),
        );
    }
    let mut r = kernel_avx2(avx2, transpose_avx2(avx2, ws));
    let round2: __m256i = pulp::cast([1i32 << (CONST_BITS + PASS1_BITS + 3 - 1); 8]);
    let centre: __m256i = pulp::cast([128i32; 8]);
    for v in &mut r {
        let d = avx2._mm256_srai_epi32::<{ (CONST_BITS + PASS1_BITS + 3) as i32 }>(
            avx2._mm256_add_epi32(*v, round2),
        );
        *v = avx2._mm256_add_epi32(d, centre);
    }
    // s[y] is output row y. Packing rows a, b gives per 128-bit lane four values of each (lane
    // 0: columns 0–3, lane 1: 4–7), so after two packs dword j of a lane holds four samples of
    // row j; one dword permutation puts them in row order.
    let s = transpose_avx2(avx2, r);
    let order: __m256i = pulp::cast([0i32, 4, 1, 5, 2, 6, 3, 7]);
    let out = &mut out[..7 * stride + 8];
    for half in 0..2 {
        let ab = avx2._mm256_packs_epi32(s[4 * half], s[4 * half + 1]);
        let cd = avx2._mm256_packs_epi32(s[4 * half + 2], s[4 * half + 3]);
        let bytes = avx2._mm256_permutevar8x32_epi32(avx2._mm256_packus_epi16(ab, cd), order);
        let lines: [[u8; 8]; 4] = pulp::cast(bytes);
        for (j, line) in lines.iter().enumerate() {
            let y = 4 * half + j;
            out[y * stride..y * stride + 8].copy_from_slice(line);
        }
    }
}

/// Every coefficient but the DC term (the mask of the AC test, as 16 16-bit lanes).
#[cfg(target_arch = "x86_64")]
const NOT_DC: [i16; 16] = [
    0, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
];

/// [`kernel`] on eight AVX2 vectors (lane = column or row).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn kernel_avx2(
    avx2: pulp::core_arch::x86::Avx2,
    v: [core::arch::x86_64::__m256i; 8],
) -> [core::arch::x86_64::__m256i; 8] {
    let [v0, v1, v2, v3, v4, v5, v6, v7] = v;
    let w = |x| Avx2Lanes(avx2, x);
    let [o0, o1, o2, o3, o4, o5, o6, o7] =
        kernel([w(v0), w(v1), w(v2), w(v3), w(v4), w(v5), w(v6), w(v7)]);
    [o0.1, o1.1, o2.1, o3.1, o4.1, o5.1, o6.1, o7.1]
}

/// The 8×8 transpose of 32-bit lanes (`out[j]` lane `i` = `m[i]` lane `j`): pairs of rows
/// interleaved by 32 bits, then by 64 bits, then the 128-bit halves exchanged.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose_avx2(
    avx2: pulp::core_arch::x86::Avx2,
    m: [core::arch::x86_64::__m256i; 8],
) -> [core::arch::x86_64::__m256i; 8] {
    let t0 = avx2._mm256_unpacklo_epi32(m[0], m[1]);
    let t1 = avx2._mm256_unpackhi_epi32(m[0], m[1]);
    let t2 = avx2._mm256_unpacklo_epi32(m[2], m[3]);
    let t3 = avx2._mm256_unpackhi_epi32(m[2], m[3]);
    let t4 = avx2._mm256_unpacklo_epi32(m[4], m[5]);
    let t5 = avx2._mm256_unpackhi_epi32(m[4], m[5]);
    let t6 = avx2._mm256_unpacklo_epi32(m[6], m[7]);
    let t7 = avx2._mm256_unpackhi_epi32(m[6], m[7]);
    // u0 holds column 0 of rows 0–3 in its low half and column 4 in its high half; u1 columns
    // 1 and 5, u2 2 and 6, u3 3 and 7; u4–u7 the same of rows 4–7.
    let u0 = avx2._mm256_unpacklo_epi64(t0, t2);
    let u1 = avx2._mm256_unpackhi_epi64(t0, t2);
    let u2 = avx2._mm256_unpacklo_epi64(t1, t3);
    let u3 = avx2._mm256_unpackhi_epi64(t1, t3);
    let u4 = avx2._mm256_unpacklo_epi64(t4, t6);
    let u5 = avx2._mm256_unpackhi_epi64(t4, t6);
    let u6 = avx2._mm256_unpacklo_epi64(t5, t7);
    let u7 = avx2._mm256_unpackhi_epi64(t5, t7);
    [
        avx2._mm256_permute2x128_si256::<0x20>(u0, u4),
        avx2._mm256_permute2x128_si256::<0x20>(u1, u5),
        avx2._mm256_permute2x128_si256::<0x20>(u2, u6),
        avx2._mm256_permute2x128_si256::<0x20>(u3, u7),
        avx2._mm256_permute2x128_si256::<0x31>(u0, u4),
        avx2._mm256_permute2x128_si256::<0x31>(u1, u5),
        avx2._mm256_permute2x128_si256::<0x31>(u2, u6),
        avx2._mm256_permute2x128_si256::<0x31>(u3, u7),
    ]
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

    /// Pseudo-random blocks and tables (xorshift64): sparse blocks like real ones, then dense
    /// ones, with dequantised magnitudes of valid data — up to 2048 in sparse blocks, 400 in
    /// dense ones (where 64 of them add up).
    fn pseudo_random_blocks(n: usize) -> Vec<([i16; 64], [u16; 64])> {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        (0..n)
            .map(|case| {
                let mut coef = [0i16; 64];
                let mut quant = [1u16; 64];
                let density = if case % 2 == 0 { 8 } else { 64 };
                for k in 0..64 {
                    quant[k] = (next() % 60 + 1) as u16;
                    if (next() % 64) < density {
                        let cap = if density == 8 { 2048 } else { 400 };
                        let limit = (cap / quant[k] as u64).max(1);
                        coef[k] = ((next() % (2 * limit)) as i64 - limit as i64) as i16;
                    }
                }
                (coef, quant)
            })
            .collect()
    }

    #[test]
    fn matches_the_scalar_reference_on_pseudo_random_blocks() {
        for (case, (coef, quant)) in pseudo_random_blocks(20_000).iter().enumerate() {
            let mut out = [0u8; 64];
            idct_islow(coef, quant, &mut out, 8);
            let want = reference(coef, quant);
            assert_eq!(out, want, "case {case}: {coef:?}");
        }
    }

    /// The AVX2 form, run as the decoder runs it (inside `simd::widest`), against the scalar
    /// reference, writing into a wider plane (stride 24, the block at column 8): the 64 samples
    /// land in their rows and nothing around them changes. On a CPU without AVX2 the decoder
    /// runs the portable form, and so does this test.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_form_matches_the_scalar_reference_in_place() {
        struct Blocks<'a>(&'a [([i16; 64], [u16; 64])]);
        impl crate::simd::Kernel for Blocks<'_> {
            type Output = Vec<[u8; 24 * 8]>;
            #[inline(always)]
            fn run(self, wide: bool) -> Self::Output {
                let avx2 = pulp::core_arch::x86::Avx2::try_new().filter(|_| wide);
                let mut planes = Vec::with_capacity(self.0.len());
                for (coef, quant) in self.0 {
                    let mut plane = [0xA5u8; 24 * 8];
                    let out = &mut plane[8..];
                    match avx2 {
                        Some(avx2) => {
                            let mut q = [[0i32; 8]; 8];
                            for k in 0..64 {
                                q[k / 8][k % 8] = i32::from(quant[k]);
                            }
                            idct_islow_avx2(avx2, coef, &q, out, 24);
                        }
                        None => idct_islow(coef, quant, out, 24),
                    }
                    planes.push(plane);
                }
                planes
            }
        }
        let mut blocks = pseudo_random_blocks(20_000);
        // DC-only blocks too (the shortcut), and one whose only AC term is the last.
        for dc in -70..70 {
            let mut coef = [0i16; 64];
            coef[0] = dc;
            blocks.push((coef, [16; 64]));
        }
        let mut last_only = [0i16; 64];
        last_only[63] = 5;
        blocks.push((last_only, [16; 64]));
        let planes = crate::simd::widest(Blocks(&blocks));
        for (case, ((coef, quant), plane)) in blocks.iter().zip(&planes).enumerate() {
            let want = reference(coef, quant);
            for y in 0..8 {
                let line = &plane[y * 24..y * 24 + 24];
                assert_eq!(
                    &line[8..16],
                    &want[y * 8..y * 8 + 8],
                    "case {case}, row {y}"
                );
                assert!(
                    line[..8].iter().chain(&line[16..]).all(|&b| b == 0xA5),
                    "case {case}, row {y}: written outside the block"
                );
            }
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
