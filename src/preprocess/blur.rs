//! Normalised box filter (`cv::blur`), and the box mean `cv::adaptiveThreshold` uses.
//!
//! OpenCV 4.14 runs its own separable box filter for these calls (imgproc/src/box_filter.simd.hpp):
//! the IPP HAL (`ipp_hal_boxFilter`) declines them because `blur` passes the anchor as (−1, −1),
//! which its anchor check does not accept. The filter sums each row over the kernel width, keeps
//! running column sums over the kernel height, and turns the window sum `s` of area `d = kw·kh`
//! into a pixel in one of three ways, which this module reproduces:
//!
//! * `d ≤ 256` (16-bit sums): `((s + dd) · ds) >> 23`, with `ds ≈ 2^23 / d` and `dd ≈ d / 2`
//!   chosen as in `ColumnSum<ushort, uchar>`. This is not always the rounded mean: for a
//!   two-pixel kernel (2×1 or 1×2) it is `⌊s/2⌋ + 1`, so a constant `c` becomes `c + 1`, and
//!   255 becomes 256, which OpenCV saturates to 255 in the first `⌊W/16⌋·16` pixels of a row
//!   (SIMD pack) and truncates to 0 in the rest (scalar `(uchar)` cast) — reproduced here;
//! * `256 < d ≤ 2^23` (32-bit sums): the first `⌊W/8⌋·8` pixels of each row go through OpenCV's
//!   SIMD code, `round_half_even(f32(s) · f32(1/d))`, the remaining `W mod 8` through its scalar
//!   tail, `round_half_even(s · (1/d))` in double (the two differ when `s/d` is within float
//!   rounding of a half — measured with OpenCV, not just read);
//! * `d > 2^23` (double sums): `round_half_even(s · (1/d))` in double everywhere.

use super::{Border, border_interpolate};
use crate::Error;
use image::GrayImage;
use std::sync::OnceLock;

/// Largest kernel side accepted (keeps the padded rows and sums of a call bounded).
pub const MAX_KERNEL_SIDE: u32 = 1 << 16;

/// Parameters of [`box_blur`]: the kernel size, OpenCV's `Size(width, height)`. `cv::blur` has no
/// default; 3×3 is the seed paper's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlurParams {
    /// Kernel width in pixels (≥ 1).
    pub kernel_width: u32,
    /// Kernel height in pixels (≥ 1).
    pub kernel_height: u32,
}

impl Default for BlurParams {
    fn default() -> Self {
        BlurParams {
            kernel_width: 3,
            kernel_height: 3,
        }
    }
}

impl BlurParams {
    /// A square `n × n` kernel.
    pub fn square(n: u32) -> Self {
        BlurParams {
            kernel_width: n,
            kernel_height: n,
        }
    }
}

/// Normalised box filter with OpenCV's default border, as `cv::blur(src, dst, Size(kw, kh))`
/// (anchor at the kernel centre `(kw/2, kh/2)`, `BORDER_REFLECT_101`): each pixel becomes the
/// mean of the `kw × kh` window, rounded exactly as OpenCV 4.14 rounds it (see the module docs).
/// Kernels larger than the image are fine (the border reflects repeatedly, as in OpenCV).
pub fn box_blur(image: &GrayImage, params: &BlurParams) -> Result<GrayImage, Error> {
    let (kw, kh) = (params.kernel_width, params.kernel_height);
    for (name, k) in [("width", kw), ("height", kh)] {
        if k == 0 || k > MAX_KERNEL_SIDE {
            return Err(Error::InvalidArgument(format!(
                "blur kernel {name} {k} must be in 1..={MAX_KERNEL_SIDE}"
            )));
        }
    }
    let (w, h) = (image.width() as usize, image.height() as usize);
    let mut out = Vec::with_capacity(w * h);
    if w > 0 && h > 0 {
        box_filter_rows(
            image,
            kw as usize,
            kh as usize,
            Border::Reflect101,
            &mut out,
            |_, _| {},
        );
    }
    Ok(super::image_from_vec(image.width(), image.height(), out))
}

/// An accumulator type for window sums; wrapping arithmetic as in OpenCV's 16-bit sums (the true
/// sums always fit, so wrapping partial results are harmless).
trait Acc: Copy + Default {
    fn from_u8(v: u8) -> Self;
    fn wadd(self, o: Self) -> Self;
    fn wsub(self, o: Self) -> Self;
}

macro_rules! impl_acc {
    ($t:ty) => {
        impl Acc for $t {
            #[inline(always)]
            fn from_u8(v: u8) -> Self {
                v as $t
            }
            #[inline(always)]
            fn wadd(self, o: Self) -> Self {
                self.wrapping_add(o)
            }
            #[inline(always)]
            fn wsub(self, o: Self) -> Self {
                self.wrapping_sub(o)
            }
        }
    };
}
impl_acc!(u16);
impl_acc!(u32);
impl_acc!(u64);

/// Horizontal window sums for a kernel width known at compile time: one pass, vectorised.
#[inline(always)]
fn row_sums_k<A: Acc, const K: usize>(padded: &[u8], out: &mut [A]) {
    let w = out.len();
    let windows = padded[..w + K - 1].windows(K);
    for (o, win) in out.iter_mut().zip(windows) {
        let mut s = A::from_u8(win[0]);
        for &p in &win[1..K] {
            s = s.wadd(A::from_u8(p));
        }
        *o = s;
    }
}

/// Horizontal window sums of one padded row (`padded.len() == out.len() + kw - 1`).
fn row_sums<A: Acc>(padded: &[u8], kw: usize, out: &mut [A]) {
    let w = out.len();
    match kw {
        1 => row_sums_k::<A, 1>(padded, out),
        2 => row_sums_k::<A, 2>(padded, out),
        3 => row_sums_k::<A, 3>(padded, out),
        4 => row_sums_k::<A, 4>(padded, out),
        5 => row_sums_k::<A, 5>(padded, out),
        6 => row_sums_k::<A, 6>(padded, out),
        7 => row_sums_k::<A, 7>(padded, out),
        8 => row_sums_k::<A, 8>(padded, out),
        _ => {
            // Differences of a running prefix sum: one dependent addition per pixel, then a
            // vectorised subtraction (wrapping arithmetic is exact: every true sum fits in A).
            let mut prefix = Vec::with_capacity(w + kw);
            let mut acc = A::default();
            prefix.push(acc);
            for &p in &padded[..w + kw - 1] {
                acc = acc.wadd(A::from_u8(p));
                prefix.push(acc);
            }
            for ((o, &hi), &lo) in out.iter_mut().zip(&prefix[kw..]).zip(&prefix[..w]) {
                *o = hi.wsub(lo);
            }
        }
    }
}

/// Pads row `y` of `src` horizontally for a kernel of width `kw` with anchor `kw / 2`.
struct RowPadder<'a> {
    src: &'a [u8],
    w: usize,
    left: Vec<usize>,
    right: Vec<usize>,
    buf: Vec<u8>,
}

impl<'a> RowPadder<'a> {
    fn new(src: &'a [u8], w: usize, kw: usize, border: Border) -> Self {
        let ax = kw / 2;
        let left = (0..ax)
            .map(|i| border_interpolate(i as i64 - ax as i64, w as i64, border))
            .collect();
        let right = (0..kw - 1 - ax)
            .map(|i| border_interpolate((w + i) as i64, w as i64, border))
            .collect();
        RowPadder {
            src,
            w,
            left,
            right,
            buf: vec![0u8; w + kw - 1],
        }
    }

    /// Horizontal window sums of row `y`. Short kernels read the interior straight from the
    /// image row and only the few border pixels through `border_interpolate`; others pad first.
    fn sums<A: Acc>(&mut self, y: usize, kw: usize, border: Border, out: &mut [A]) {
        let w = self.w;
        if kw > 8 || w < kw {
            row_sums(self.pad(y), kw, out);
            return;
        }
        let row = &self.src[y * w..(y + 1) * w];
        let ax = kw / 2;
        let inner = w - kw + 1;
        row_sums(row, kw, &mut out[ax..ax + inner]);
        for x in (0..ax).chain(ax + inner..w) {
            let mut s = A::default();
            for i in 0..kw {
                let p = border_interpolate(x as i64 + i as i64 - ax as i64, w as i64, border);
                s = s.wadd(A::from_u8(row[p]));
            }
            out[x] = s;
        }
    }

    fn pad(&mut self, y: usize) -> &[u8] {
        let row = &self.src[y * self.w..(y + 1) * self.w];
        let nl = self.left.len();
        for (b, &i) in self.buf[..nl].iter_mut().zip(&self.left) {
            *b = row[i];
        }
        self.buf[nl..nl + self.w].copy_from_slice(row);
        for (b, &i) in self.buf[nl + self.w..].iter_mut().zip(&self.right) {
            *b = row[i];
        }
        &self.buf
    }
}

/// How a window sum becomes a pixel.
#[derive(Clone, Copy)]
pub(super) enum Scale {
    /// 1×1 kernel: the sum is the pixel.
    Identity,
    /// `((s + dd) · ds) >> 23`, `ColumnSum<ushort, uchar>`; saturated to 255 for
    /// `x < vec_end` (SIMD pack), truncated to 8 bits after (scalar `(uchar)` cast).
    Fixed { dd: u32, ds: u32, vec_end: usize },
    /// The same value as `Fixed` computed as `(((s + dd) · m) >> 16) >> k` in 16-bit lanes, used
    /// only when it was verified equal to `Fixed` for every possible window sum of this area.
    MulHi { dd: u16, m: u16, k: u32 },
    /// float for `x < vec_end`, double after, `ColumnSum<int, uchar>`.
    Float { f: f32, d: f64, vec_end: usize },
    /// double everywhere, `ColumnSum<double, uchar>`.
    Double { d: f64 },
}

/// OpenCV's `divScale`/`divDelta` for a 16-bit-sum box filter of area `d` (≥ 2).
pub(crate) fn fixed_point(d: usize) -> (u32, u32) {
    const SHIFT: u32 = 23;
    let scale = 1.0 / d as f64;
    let d = (1.0 / scale).round_ties_even() as u32;
    let mut scalef = f64::from(1u32 << SHIFT) / f64::from(d);
    let mut ds = scalef.floor() as u32;
    scalef -= f64::from(ds);
    let mut dd = d / 2;
    if scalef < 0.5 {
        dd += 1;
    } else {
        ds += 1;
    }
    (dd, ds)
}

/// A 16-bit multiplier `m` and shift `k` with `(((s + dd) · m) >> 16) >> k == ((s + dd) · ds) >> 23`
/// for every window sum `s` of a kernel of area `d` (`0 ≤ s ≤ 255·d`), if there is one; found by
/// exhaustive check once per area and cached. Lets the 16-bit fixed-point division run as a
/// high-half multiply.
pub(crate) fn mulhi_multiplier(d: usize) -> Option<(u16, u32)> {
    static CACHE: [OnceLock<Option<(u16, u32)>>; 257] = [const { OnceLock::new() }; 257];
    if !(3..=256).contains(&d) {
        return None;
    }
    *CACHE[d].get_or_init(|| {
        let (dd, ds) = fixed_point(d);
        let (dd, ds) = (u64::from(dd), u64::from(ds));
        (0..8u32).find_map(|k| {
            let centre = (ds << k) / 128;
            (centre.saturating_sub(2)..=centre + 2)
                .filter(|&m| m <= u64::from(u16::MAX))
                .find(|&m| {
                    (0..=255 * d as u64)
                        .all(|s| (((s + dd) * m) >> 16) >> k == ((s + dd) * ds) >> 23)
                })
                .map(|m| (m as u16, k))
        })
    })
}

/// Runs OpenCV's box filter (normalised, anchor at the centre) over `src`, appending the `h`
/// output rows to `out` (which starts empty), and calls `post(y, row)` on each output row as soon
/// as it is written (adaptive thresholding rewrites the mean row in place). `kw`, `kh` ≥ 1, `src`
/// non-empty.
pub(crate) fn box_filter_rows(
    src: &GrayImage,
    kw: usize,
    kh: usize,
    border: Border,
    out: &mut Vec<u8>,
    post: impl FnMut(usize, &mut [u8]),
) {
    let area = kw as u64 * kh as u64;
    let scale = scale_for_area(area, src.width() as usize);
    match scale {
        Scale::MulHi { .. } if kw == 3 && kh == 3 => {
            return crate::simd::widest(Run3x3 {
                src,
                border,
                out,
                post,
            });
        }
        Scale::MulHi { dd, m, k } if kh <= 8 && kh <= src.height() as usize => {
            return run_direct(src, kw, kh, border, (dd, m, k), out, post);
        }
        _ => {}
    }
    match scale {
        Scale::Identity | Scale::Fixed { .. } | Scale::MulHi { .. } => {
            run::<u16>(src, kw, kh, border, scale, out, post)
        }
        Scale::Float { .. } => run::<u32>(src, kw, kh, border, scale, out, post),
        Scale::Double { .. } => run::<u64>(src, kw, kh, border, scale, out, post),
    }
}

/// OpenCV's rounding of a window sum into a pixel for a box filter of `area` pixels on rows
/// `w` wide (the `ColumnSum` specialisation its sum type selects): 16-bit sums up to area 256,
/// 32-bit with `float` scaling up to 2²³, `double` beyond. Shared with the adaptive threshold's
/// fast path, which must round its means exactly as this filter does.
pub(super) fn scale_for_area(area: u64, w: usize) -> Scale {
    if area == 1 {
        Scale::Identity
    } else if area <= 256 {
        let (dd, ds) = fixed_point(area as usize);
        match mulhi_multiplier(area as usize) {
            Some((m, k)) => Scale::MulHi {
                dd: dd as u16,
                m,
                k,
            },
            None => Scale::Fixed {
                dd,
                ds,
                vec_end: w / 16 * 16,
            },
        }
    } else if area <= 1 << 23 {
        let d = 1.0 / area as f64;
        Scale::Float {
            f: d as f32,
            d,
            vec_end: w / 8 * 8,
        }
    } else {
        Scale::Double {
            d: 1.0 / area as f64,
        }
    }
}

trait ToSum: Acc {
    fn to_u32(self) -> u32;
    fn to_f64(self) -> f64;
}
impl ToSum for u16 {
    #[inline(always)]
    fn to_u32(self) -> u32 {
        u32::from(self)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}
impl ToSum for u32 {
    #[inline(always)]
    fn to_u32(self) -> u32 {
        self
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}
impl ToSum for u64 {
    #[inline(always)]
    fn to_u32(self) -> u32 {
        self as u32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// One output row: `s = acc + new`, pixel from `s`, `acc = s − old`.
#[inline(always)]
fn combine<A: ToSum>(acc: &mut [A], new: &[A], old: &[A], out: &mut [u8], scale: Scale) {
    let n = out.len();
    let (acc, new, old) = (&mut acc[..n], &new[..n], &old[..n]);
    match scale {
        Scale::Identity => {
            for i in 0..n {
                let s = acc[i].wadd(new[i]);
                out[i] = s.to_u32().min(255) as u8;
                acc[i] = s.wsub(old[i]);
            }
        }
        Scale::Fixed { dd, ds, vec_end } => {
            let v = vec_end.min(n);
            for i in 0..v {
                let s = acc[i].wadd(new[i]);
                out[i] = (((s.to_u32() + dd) * ds) >> 23).min(255) as u8;
                acc[i] = s.wsub(old[i]);
            }
            for i in v..n {
                let s = acc[i].wadd(new[i]);
                out[i] = (((s.to_u32() + dd) * ds) >> 23) as u8;
                acc[i] = s.wsub(old[i]);
            }
        }
        Scale::MulHi { dd, m, k } => {
            let m = u32::from(m);
            for i in 0..n {
                let s = acc[i].wadd(new[i]);
                let t = (s.to_u32() as u16).wrapping_add(dd);
                let q = ((u32::from(t) * m) >> 16) as u16;
                out[i] = (q >> k) as u8;
                acc[i] = s.wsub(old[i]);
            }
        }
        Scale::Float { f, d, vec_end } => {
            let v = vec_end.min(n);
            for i in 0..v {
                let s = acc[i].wadd(new[i]);
                // s·f ≤ 255 (a mean of 8-bit values)
                out[i] = super::saturate_u8_small(s.to_u32() as i32 as f32 * f);
                acc[i] = s.wsub(old[i]);
            }
            for i in v..n {
                let s = acc[i].wadd(new[i]);
                out[i] = super::saturate_u8_f64(s.to_f64() * d);
                acc[i] = s.wsub(old[i]);
            }
        }
        Scale::Double { d } => {
            for i in 0..n {
                let s = acc[i].wadd(new[i]);
                out[i] = super::saturate_u8_f64(s.to_f64() * d);
                acc[i] = s.wsub(old[i]);
            }
        }
    }
}

/// `out[x] = (((Σ_j rows[j][x] + dd) · m) >> 16) >> k` for a kernel height known at compile
/// time (16-bit sums; no running sum needed).
#[inline(always)]
fn direct_mulhi<const KH: usize>(rows: [&[u16]; KH], out: &mut [u8], dd: u16, m: u16, k: u32) {
    let n = out.len();
    let rows = rows.map(|r| &r[..n]);
    let m = u32::from(m);
    for (x, o) in out.iter_mut().enumerate() {
        let mut s = dd;
        for r in &rows {
            s = s.wrapping_add(r[x]);
        }
        let q = ((u32::from(s) * m) >> 16) as u16;
        *o = (q >> k) as u8;
    }
}

/// [`run_3x3`], dispatched to AVX2 where the CPU has it (`crate::simd`): the compiler's 256-bit
/// version of the two loops takes about a quarter less time than the SSE2 one (measured on a
/// 1920×1080 frame).
struct Run3x3<'a, P> {
    src: &'a GrayImage,
    border: Border,
    out: &'a mut Vec<u8>,
    post: P,
}

/// `dd` of the 3×3 box filter (`fixed_point(9).0`) and its high-half multiplier
/// (`mulhi_multiplier(9)`, which needs no shift); constants, so that the compiler can see that
/// every quotient fits in 15 bits and pack the means directly (test `constants_3x3`).
const DD_3X3: u16 = 4;
const M_3X3: u16 = 7282;

impl<P: FnMut(usize, &mut [u8])> crate::simd::Kernel for Run3x3<'_, P> {
    type Output = ();
    #[inline(always)]
    fn run(self, wide: bool) {
        run_3x3(self.src, self.border, self.out, self.post, wide)
    }
}

/// The 3×3 path: sum three source rows (bytes to 16 bits), pad that row of sums by the border
/// rule, sum three neighbours, divide with the high-half multiply. Same sums as the separable
/// order (addition of integers), fewer instructions per pixel. Output rows are made in pairs:
/// rows `y` and `y + 1` share the sum of source rows `y` and `y + 1`, so a pair reads four
/// source rows instead of six.
#[inline(always)]
fn run_3x3(
    src: &GrayImage,
    border: Border,
    out: &mut Vec<u8>,
    mut post: impl FnMut(usize, &mut [u8]),
    wide: bool,
) {
    let (w, h) = (src.width() as usize, src.height() as usize);
    let px = src.as_raw();
    let edges = (
        border_interpolate(-1, w as i64, border),
        border_interpolate(w as i64, w as i64, border),
    );
    let row = |y: usize, d: i64| &px[border_interpolate(y as i64 + d, h as i64, border) * w..][..w];
    // Vertical sums of two output rows, each padded by one sum on either side.
    let mut top = vec![0u16; w + 2];
    let mut bottom = vec![0u16; w + 2];
    let mut y = 0;
    while y + 1 < h {
        let (r0, r1, r2, r3) = (row(y, -1), row(y, 0), row(y, 1), row(y, 2));
        let sums = top[1..=w].iter_mut().zip(&mut bottom[1..=w]);
        for (((((t, b), &p0), &p1), &p2), &p3) in sums.zip(r0).zip(r1).zip(r2).zip(r3) {
            let mid = u16::from(p1) + u16::from(p2);
            *t = u16::from(p0) + mid;
            *b = mid + u16::from(p3);
        }
        post(y, mean_row_3(&mut top, edges, out, wide));
        post(y + 1, mean_row_3(&mut bottom, edges, out, wide));
        y += 2;
    }
    if y < h {
        let (r0, r1, r2) = (row(y, -1), row(y, 0), row(y, 1));
        for (((t, &p0), &p1), &p2) in top[1..=w].iter_mut().zip(r0).zip(r1).zip(r2) {
            *t = u16::from(p0) + u16::from(p1) + u16::from(p2);
        }
        post(y, mean_row_3(&mut top, edges, out, wide));
    }
}

/// Appends one output row of the 3×3 path to `out` and returns it: pads the vertical sums
/// `v[1..=w]` by the border columns `edges` (source columns −1 and `w`), then each pixel is
/// `q = ⌊(v₋₁ + v₀ + v₊₁ + dd)·m / 2¹⁶⌋`, a mean of bytes (≤ 255). Two spellings of the same
/// value: for AVX2 (`wide`) the plain cast compiles best (multiply, mask, one pack per 16
/// pixels); for SSE2 a clamp of the signed quotient does (a saturating pack without the mask).
#[inline(always)]
fn mean_row_3<'a>(
    v: &mut [u16],
    edges: (usize, usize),
    out: &'a mut Vec<u8>,
    wide: bool,
) -> &'a mut [u8] {
    let w = v.len() - 2;
    v[0] = v[1 + edges.0];
    v[w + 1] = v[1 + edges.1];
    let (v0, v1, v2) = (&v[..w], &v[1..w + 1], &v[2..w + 2]);
    let start = out.len();
    out.resize(start + w, 0);
    let line = &mut out[start..];
    let quotient =
        |s0: u16, s1: u16, s2: u16| (u32::from(s0 + s1 + s2 + DD_3X3) * u32::from(M_3X3)) >> 16;
    let sums = line.iter_mut().zip(v0).zip(v1).zip(v2);
    if wide {
        for (((o, &s0), &s1), &s2) in sums {
            *o = quotient(s0, s1, s2) as u8;
        }
    } else {
        for (((o, &s0), &s1), &s2) in sums {
            *o = (quotient(s0, s1, s2) as i16).clamp(0, 255) as u8;
        }
    }
    line
}

/// The short-kernel 16-bit path (`kh ≤ 8`, high-half multiply): row sums in a ring of `kh` rows,
/// each output row the direct sum of the ring.
fn run_direct(
    src: &GrayImage,
    kw: usize,
    kh: usize,
    border: Border,
    (dd, m, k): (u16, u16, u32),
    out: &mut Vec<u8>,
    mut post: impl FnMut(usize, &mut [u8]),
) {
    let (w, h) = (src.width() as usize, src.height() as usize);
    let ay = kh / 2;
    let mut padder = RowPadder::new(src.as_raw(), w, kw, border);
    let src_row = |k: usize| border_interpolate(k as i64 - ay as i64, h as i64, border);
    let mut ring = vec![0u16; kh * w];
    for kv in 0..kh - 1 {
        let sl = kv % kh;
        padder.sums(src_row(kv), kw, border, &mut ring[sl * w..(sl + 1) * w]);
    }
    for y in 0..h {
        let k_new = y + kh - 1;
        let sn = k_new % kh;
        padder.sums(src_row(k_new), kw, border, &mut ring[sn * w..(sn + 1) * w]);
        let rows: Vec<&[u16]> = ring.chunks_exact(w).collect();
        let start = out.len();
        out.resize(start + w, 0);
        let line = &mut out[start..];
        macro_rules! go {
            ($($n:literal),*) => {
                match kh {
                    $($n => direct_mulhi::<$n>(std::array::from_fn(|j| rows[j]), line, dd, m, k),)*
                    _ => unreachable!("kh ≤ 8 checked by the caller"),
                }
            };
        }
        go!(1, 2, 3, 4, 5, 6, 7, 8);
        post(y, line);
    }
}

fn run<A: ToSum>(
    src: &GrayImage,
    kw: usize,
    kh: usize,
    border: Border,
    scale: Scale,
    out: &mut Vec<u8>,
    mut post: impl FnMut(usize, &mut [u8]),
) {
    let (w, h) = (src.width() as usize, src.height() as usize);
    let ay = kh / 2;
    let mut padder = RowPadder::new(src.as_raw(), w, kw, border);
    let src_row = |k: usize| border_interpolate(k as i64 - ay as i64, h as i64, border);
    // Row sums either for every source row (kernel taller than the image: rows repeat) or in a
    // ring of the last kh virtual rows.
    let table = kh > h;
    let slots = if table { h } else { kh };
    let mut store = vec![A::default(); slots * w];
    if table {
        for y in 0..h {
            padder.sums(y, kw, border, &mut store[y * w..(y + 1) * w]);
        }
    }
    let slot = |k: usize| if table { src_row(k) } else { k % kh };
    let mut acc = vec![A::default(); w];
    for k in 0..kh - 1 {
        let sl = slot(k);
        if !table {
            padder.sums(src_row(k), kw, border, &mut store[sl * w..(sl + 1) * w]);
        }
        for (a, &v) in acc.iter_mut().zip(&store[sl * w..(sl + 1) * w]) {
            *a = a.wadd(v);
        }
    }
    for y in 0..h {
        let k_new = y + kh - 1;
        let sn = slot(k_new);
        if !table {
            padder.sums(src_row(k_new), kw, border, &mut store[sn * w..(sn + 1) * w]);
        }
        let so = slot(y);
        let new = &store[sn * w..(sn + 1) * w];
        let old = &store[so * w..(so + 1) * w];
        let start = out.len();
        out.resize(start + w, 0);
        let line = &mut out[start..];
        combine(&mut acc, new, old, line, scale);
        post(y, line);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_3x3() {
        assert_eq!(fixed_point(9).0, u32::from(DD_3X3));
        assert_eq!(mulhi_multiplier(9), Some((M_3X3, 0)));
    }

    /// The 3×3 path, compiled for the baseline and dispatched (AVX2 where the CPU has it), gives
    /// the bytes of the general separable filter with OpenCV's 16-bit rounding (`Scale::Fixed`),
    /// for both borders, odd and even heights (the pairs of rows), widths around the vector
    /// lengths, and the extremes of the sums. (The parity tests compare with OpenCV itself, on
    /// whichever path the machine takes.)
    #[test]
    fn path_3x3_equals_the_separable_filter_on_both_instruction_sets() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let (dd, ds) = fixed_point(9);
        for (w, h) in [
            (1, 1),
            (2, 1),
            (1, 2),
            (3, 3),
            (15, 4),
            (16, 5),
            (17, 2),
            (33, 7),
            (64, 6),
            (100, 9),
        ] {
            for fill in 0..3 {
                let g = GrayImage::from_fn(w, h, |_, _| match fill {
                    0 => image::Luma([next() as u8]),
                    1 => image::Luma([255]),
                    _ => image::Luma([if next() % 2 == 0 { 0 } else { 255 }]),
                });
                for border in [Border::Reflect101, Border::Replicate] {
                    let scale = Scale::Fixed {
                        dd,
                        ds,
                        vec_end: w as usize / 16 * 16,
                    };
                    let mut expect = Vec::new();
                    run::<u16>(&g, 3, 3, border, scale, &mut expect, |_, _| {});
                    let kernel = |out| Run3x3 {
                        src: &g,
                        border,
                        out,
                        post: |_: usize, _: &mut [u8]| {},
                    };
                    let (mut base, mut wide) = (Vec::new(), Vec::new());
                    crate::simd::baseline(kernel(&mut base));
                    crate::simd::widest(kernel(&mut wide));
                    assert_eq!(base, expect, "baseline {w}x{h} fill {fill} {border:?}");
                    assert_eq!(wide, expect, "dispatched {w}x{h} fill {fill} {border:?}");
                }
            }
        }
    }

    #[test]
    fn fixed_point_constants() {
        // 3×3: ds = round(2^23 / 9) = 932068, dd = 4.
        assert_eq!(fixed_point(9), (4, 932068));
        // exact power of two: no rounding of ds, dd one above d/2.
        assert_eq!(fixed_point(256), (129, 32768));
    }

    /// Measured with OpenCV 4.14: `cv2.blur(np.full((3, 5), c), (2, 1))` is `c + 1`, and 0 for
    /// c = 255 (width 5 < 16: all scalar); on a 20-wide row the first 16 pixels saturate to 255.
    #[test]
    fn two_pixel_kernel_quirk() {
        for (c, want) in [(0u8, 1u8), (1, 2), (100, 101), (255, 0)] {
            let img = GrayImage::from_pixel(5, 3, image::Luma([c]));
            for (kw, kh) in [(2, 1), (1, 2)] {
                let p = BlurParams {
                    kernel_width: kw,
                    kernel_height: kh,
                };
                let out = box_blur(&img, &p).unwrap();
                assert!(out.as_raw().iter().all(|&v| v == want), "c={c} {kw}x{kh}");
            }
        }
        let img = GrayImage::from_pixel(20, 2, image::Luma([255]));
        let out = box_blur(
            &img,
            &BlurParams {
                kernel_width: 2,
                kernel_height: 1,
            },
        )
        .unwrap();
        let row: Vec<u8> = (0..20).map(|x| if x < 16 { 255 } else { 0 }).collect();
        assert_eq!(&out.as_raw()[..20], &row[..]);
    }

    #[test]
    fn mulhi_is_exact_where_used() {
        // 3×3 must take the fast path; every multiplier returned was checked exhaustively.
        assert!(mulhi_multiplier(9).is_some());
        assert!(mulhi_multiplier(2).is_none());
        let found: Vec<usize> = (3..=256)
            .filter(|&d| mulhi_multiplier(d).is_some())
            .collect();
        eprintln!("mulhi areas: {} of 254", found.len());
        for d in [9, 15, 25, 49] {
            assert!(found.contains(&d), "area {d}: {found:?}");
        }
    }

    #[test]
    fn rejects_zero_kernel() {
        let img = GrayImage::new(4, 4);
        let p = BlurParams {
            kernel_width: 0,
            kernel_height: 3,
        };
        assert!(matches!(box_blur(&img, &p), Err(Error::InvalidArgument(_))));
    }
}
