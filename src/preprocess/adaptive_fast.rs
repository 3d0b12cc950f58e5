//! The fast path of [`adaptive_threshold`](super::adaptive_threshold): the bytes of OpenCV's box
//! filter followed by the comparison (the general path in adaptive.rs), computed column-first and
//! skipping windows whose pixels are all equal.
//!
//! * **Sums.** OpenCV sums each row over the kernel width, then the row sums over the kernel
//!   height. Integer addition is associative, so this module keeps running *column* sums over the
//!   kernel height (16-bit; one vectorised add and subtract per pixel and row) and sums those over
//!   the kernel width with a few vectorised passes: `L₀` = the column sums padded by the
//!   replicated border, `Lⱼ[i] = Lⱼ₋₁[i] + Lⱼ₋₁[i + 2ʲ⁻¹]` (sums of `2ʲ` columns), and the window
//!   sum is a handful of shifted `Lⱼ` ([`SumPlan`]) added in one fused pass that also divides
//!   and compares. The window sums are OpenCV's, so the means are too.
//! * **Division and comparison.** Windows of area ≤ 256 use OpenCV's 16-bit fixed-point
//!   division through its verified high-half-multiply form (see `blur::mulhi_multiplier`), then
//!   compare. Larger windows (OpenCV: `round_half_even(s · (1/d))` in `float` or `double`) skip
//!   the division: for an odd area `d < 16448` both roundings equal the exact `⌊(s + (d−1)/2) / d⌋`
//!   (the true `s/d` is at least `1/(2d)` from a half-integer, the float error at most
//!   `255·2⁻²³`; checked exhaustively in the tests), so `mean ≥ u ⇔ s + (d−1)/2 ≥ u·d`, one
//!   integer comparison with `u = src + δ`.
//! * **Constant windows.** When every pixel of a window has the value `v`, the window sum is
//!   `d · v` and the output a function of `v`, read from a 256-entry table made with OpenCV's
//!   division and comparison. Windows are tested per 16-pixel chunk: a source row's chunks are
//!   classified (one value or mixed); an output chunk is constant when the chunks its windows
//!   reach horizontally have one common value in every row of the window (a vertical run length
//!   of equal classifications). The column sums are still updated over the whole row (one
//!   vectorised pass). Rows are classified lazily: the middle row of each tile's windows is
//!   probed first, and output rows whose windows contain a probed row without any constant
//!   chunk are computed densely without classifying anything else, so busy images pay almost
//!   nothing for the test. The classes depend on the source only: calls on one source named by
//!   the caller (`adaptive_threshold_fast`'s `source`; the detector's window sizes) share them.

use super::GrayView;
use super::blur::{Scale, scale_for_area};

/// Chunk width of the constant-window test.
const CHUNK: usize = 16;
/// Classification of a chunk whose pixels are not all equal.
const MIXED: u16 = 256;
/// Shortest run of constant chunks filled from the table.
const MIN_CONST_RUN: usize = 3;
/// Output rows that share one constant-window plan.
const TILE_ROWS: usize = 8;
/// At most this many shifted `Lⱼ` per window sum (the fused pass is monomorphised per count).
const MAX_TERMS: usize = 8;
/// Largest odd area for which the exact-rounding comparison is used (see the module docs; the
/// bound proven there is 16448).
const MAX_EXACT_AREA: usize = 127 * 127;

/// How a window sum `s` becomes the mean, exactly as OpenCV's box filter (`ColumnSum`
/// specialisations, reproduced by [`blur`](super::blur)).
#[derive(Clone, Copy, Debug)]
enum MeanRule {
    /// Area ≤ 256 with a verified 16-bit high-half multiply: `(((s + dd)·m) >> 16) >> k`.
    MulHi { dd: u16, m: u16, k: u32 },
    /// Area ≤ 256: `((s + dd)·ds) >> 23`, saturated for `x < vec_end`, truncated after.
    Fixed { dd: u32, ds: u32, vec_end: usize },
    /// 256 < area ≤ 2²³: `round_half_even(f32(s)·f)` for `x < vec_end`, in `f64` after.
    Float { f: f32, d: f64, vec_end: usize },
}

impl MeanRule {
    fn new(area: usize, w: usize) -> Option<Self> {
        if area < 3 {
            return None;
        }
        match scale_for_area(area as u64, w) {
            Scale::MulHi { dd, m, k } => Some(MeanRule::MulHi { dd, m, k }),
            Scale::Fixed { dd, ds, vec_end } => Some(MeanRule::Fixed { dd, ds, vec_end }),
            Scale::Float { f, d, vec_end } => Some(MeanRule::Float { f, d, vec_end }),
            Scale::Identity | Scale::Double { .. } => None,
        }
    }

    /// Pixels from `x = vec_end` on are computed by OpenCV's scalar tail (another rounding).
    fn vec_end(self, w: usize) -> usize {
        match self {
            MeanRule::MulHi { .. } => w,
            MeanRule::Fixed { vec_end, .. } | MeanRule::Float { vec_end, .. } => vec_end,
        }
    }

    /// The mean of window sum `s` in column `x`.
    #[inline(always)]
    fn mean(self, s: u32, x: usize) -> u8 {
        match self {
            MeanRule::MulHi { dd, m, k } => mulhi(s as u16, dd, m, k),
            MeanRule::Fixed { dd, ds, vec_end } => {
                let q = ((s + dd) * ds) >> 23;
                if x < vec_end {
                    q.min(255) as u8
                } else {
                    q as u8
                }
            }
            MeanRule::Float { f, d, vec_end } => {
                if x < vec_end {
                    super::saturate_u8_small(s as i32 as f32 * f)
                } else {
                    super::saturate_u8_f64(f64::from(s) * d)
                }
            }
        }
    }
}

#[inline(always)]
fn mulhi(s: u16, dd: u16, m: u16, k: u32) -> u8 {
    let t = s.wrapping_add(dd);
    (((u32::from(t) * u32::from(m)) >> 16) as u16 >> k) as u8
}

/// The comparison: `BINARY`: `v + idelta > m ? 255 : 0`; `BINARY_INV` (`flip = 0xFF`): its
/// complement.
#[inline(always)]
fn decide(v: u8, m: u8, idelta: i16, flip: u8) -> u8 {
    let above = i16::from(v).wrapping_add(idelta) > i16::from(m);
    u8::from(above).wrapping_neg() ^ flip
}

/// How the sum over `kw` padded column sums is assembled: the number of doubling levels to
/// build, the `(level, offset)` of each term (largest first), and how many leading terms are
/// widened to 32 bits one by one (`wide`; the others are summed in 16 bits first).
#[derive(Debug, Clone, PartialEq, Eq)]
struct SumPlan {
    levels: usize,
    terms: Vec<(usize, usize)>,
    wide: usize,
}

impl SumPlan {
    /// The cheapest plan (a level is one pass over the row, a term one load in the fused pass, a
    /// widening two instructions) whose terms fit 16 bits (`2ʲ · col_max ≤ 65535`). With
    /// `extra = Some(e)` the sum is 32-bit: the trailing terms are summed in 16 bits as long as
    /// their bound plus `e` fits. `None` when every plan has more than [`MAX_TERMS`] terms.
    fn new(kw: usize, col_max: usize, extra: Option<usize>) -> Option<Self> {
        let mut best: Option<(usize, SumPlan)> = None;
        let mut j = 0usize;
        while (1 << j) <= kw && (1usize << j) * col_max <= 0xFFFF {
            let size = 1usize << j;
            let mut terms = Vec::new();
            let mut offset = 0;
            for _ in 0..kw >> j {
                terms.push((j, offset));
                offset += size;
            }
            let rest = kw & (size - 1);
            for b in (0..j).rev() {
                if rest & (1 << b) != 0 {
                    terms.push((b, offset));
                    offset += 1 << b;
                }
            }
            let wide = match extra {
                None => 0,
                Some(e) => {
                    let bound = |from: usize| -> usize {
                        terms[from..]
                            .iter()
                            .map(|&(l, _)| col_max << l)
                            .sum::<usize>()
                            + e
                    };
                    (0..terms.len())
                        .find(|&g| bound(g) <= 0xFFFF)
                        .unwrap_or(terms.len())
                }
            };
            if terms.len() <= MAX_TERMS {
                let cost = 2 * j + terms.len() + 2 * wide;
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((
                        cost,
                        SumPlan {
                            levels: j,
                            terms,
                            wide,
                        },
                    ));
                }
            }
            j += 1;
        }
        best.map(|(_, p)| p)
    }
}

/// How the output of a non-constant window is computed.
#[derive(Debug, Clone)]
enum Finish {
    /// 16-bit sums and OpenCV's 16-bit division ([`MeanRule::MulHi`]).
    MulHi {
        plan: SumPlan,
        dd: u16,
        m: u16,
        k: u32,
    },
    /// 32-bit sums compared as `s + (d−1)/2 ≥ (src + δ)·d` (odd `d ≤ MAX_EXACT_AREA`).
    Exact { plan: SumPlan, d: u32 },
    /// Any window: sums from a 32-bit running sum, OpenCV's division ([`MeanRule::mean`]).
    Prefix,
}

impl Finish {
    fn new(kw: usize, kh: usize, rule: MeanRule) -> Self {
        let area = kw * kh;
        let col_max = kh * 255;
        match rule {
            MeanRule::MulHi { dd, m, k } => match SumPlan::new(kw, col_max, None) {
                Some(plan) => Finish::MulHi { plan, dd, m, k },
                None => Finish::Prefix,
            },
            MeanRule::Float { .. } if area % 2 == 1 && area <= MAX_EXACT_AREA => {
                match SumPlan::new(kw, col_max, Some(area / 2)) {
                    Some(plan) if (1..=3).contains(&plan.wide) => Finish::Exact {
                        plan,
                        d: area as u32,
                    },
                    _ => Finish::Prefix,
                }
            }
            _ => Finish::Prefix,
        }
    }

    fn levels(&self) -> usize {
        match self {
            Finish::MulHi { plan, .. } | Finish::Exact { plan, .. } => plan.levels,
            Finish::Prefix => 0,
        }
    }
}

/// Lazily classified source rows.
struct Classes<'a> {
    nch: usize,
    /// Per row and chunk: the chunk's value if all its pixels are equal, else [`MIXED`].
    codes: &'a mut [u16],
    /// Per row: not yet classified (0), classified without a constant chunk (1), with one (2).
    state: &'a mut [u8],
}

impl<'a> Classes<'a> {
    /// Classes of a `w × h` source; with `keep`, the rows already classified (for this same
    /// source, by an earlier call) stay so.
    fn new(
        w: usize,
        h: usize,
        codes: &'a mut Vec<u16>,
        state: &'a mut Vec<u8>,
        keep: bool,
    ) -> Self {
        let nch = w.div_ceil(CHUNK);
        // Codes are written before they are read (state 0 = not classified).
        if codes.len() < h * nch {
            codes.resize(h * nch, MIXED);
        }
        if !keep || state.len() != h {
            state.clear();
            state.resize(h, 0);
        }
        Classes {
            nch,
            codes: &mut codes[..h * nch],
            state,
        }
    }

    /// Classifies row `r` if needed; whether it has a constant chunk.
    #[inline(always)]
    fn classify(&mut self, src: GrayView<'_>, r: usize) -> bool {
        if self.state[r] == 0 {
            let codes = &mut self.codes[r * self.nch..(r + 1) * self.nch];
            let row = src.row(r);
            let mut chunks = row.chunks_exact(CHUNK);
            let mut any = false;
            for (code, ch) in codes.iter_mut().zip(&mut chunks) {
                let f = ch[0];
                // (An array comparison vectorises; a fold over the bytes does not, as well.)
                let same = ch == [f; CHUNK];
                *code = if same { u16::from(f) } else { MIXED };
                any |= same;
            }
            let rest = chunks.remainder();
            if let (Some(&f), Some(code)) = (rest.first(), codes.last_mut()) {
                let same = rest.iter().all(|&x| x == f);
                *code = if same { u16::from(f) } else { MIXED };
                any |= same;
            }
            self.state[r] = 1 + u8::from(any);
        }
        self.state[r] == 2
    }

    #[inline(always)]
    fn row(&self, r: usize) -> &[u16] {
        &self.codes[r * self.nch..(r + 1) * self.nch]
    }
}

/// Working memory of the fast path, reusable across calls (nothing is allocated once it has
/// served an image of the same size).
#[derive(Debug, Clone, Default)]
pub struct AdaptiveScratch {
    codes: Vec<u16>,
    state: Vec<u8>,
    levels: Vec<Vec<u16>>,
    prefix: Vec<u32>,
    chunks: [Vec<u16>; 3],
    segments: Vec<(usize, usize, Option<u8>)>,
    /// The named source (and its size) whose rows `codes` and `state` classify (see
    /// [`adaptive_threshold_fast`]'s `source`).
    classes_of: Option<(u64, usize, usize)>,
}

/// Whether [`adaptive_threshold_fast`] handles a `w × h` image with a `kw × kh` window.
pub(super) fn is_supported(w: usize, h: usize, kw: usize, kh: usize) -> bool {
    w > 0 && h > 0 && kw % 2 == 1 && kh % 2 == 1 && kh <= 257 && MeanRule::new(kw * kh, w).is_some()
}

/// Writes the adaptive-threshold bytes of `src` (`w × h`) for a `kw × kh` window (odd
/// sides, `kh ≤ 257`, BORDER_REPLICATE, the comparison of the module docs with `idelta`) into
/// `out`, row `y` at `out[y·stride ..][..w]`; `false` (nothing written) when
/// [`is_supported`] does not hold or `out` is too short.
///
/// `source` names the source image (the same name must always stand for the same pixels):
/// when the call before on `scratch` classified the source of that name, its row classes
/// (which depend on the source only, not on the window) are used again, so the detector's
/// window sizes classify each row once instead of once each.
///
/// The loops run compiled for AVX2 where the CPU has it (`crate::simd`; integer arithmetic, so
/// the bytes do not depend on it).
#[allow(clippy::too_many_arguments)]
pub(super) fn adaptive_threshold_fast(
    src: GrayView<'_>,
    window: (usize, usize),
    idelta: i16,
    inverse: bool,
    out: &mut [u8],
    stride: usize,
    scratch: &mut AdaptiveScratch,
    source: Option<u64>,
) -> bool {
    crate::simd::widest(FastThreshold {
        src,
        window,
        idelta,
        inverse,
        out,
        stride,
        scratch,
        source,
    })
}

/// [`adaptive_threshold_fast`]'s arguments, as a [`crate::simd::Kernel`].
struct FastThreshold<'a, 'b> {
    src: GrayView<'a>,
    window: (usize, usize),
    idelta: i16,
    inverse: bool,
    out: &'b mut [u8],
    stride: usize,
    scratch: &'b mut AdaptiveScratch,
    source: Option<u64>,
}

impl crate::simd::Kernel for FastThreshold<'_, '_> {
    type Output = bool;
    #[inline(always)]
    fn run(self, _wide: bool) -> bool {
        let FastThreshold {
            src,
            window: (kw, kh),
            idelta,
            inverse,
            out,
            stride,
            scratch,
            source,
        } = self;
        let (w, h) = (src.width(), src.height());
        let source = source.map(|id| (id, w, h));
        if !is_supported(w, h, kw, kh) || stride < w || out.len() < (h - 1) * stride + w {
            return false;
        }
        let area = kw * kh;
        let Some(rule) = MeanRule::new(area, w) else {
            return false;
        };
        let finish = Finish::new(kw, kh, rule);
        let flip = if inverse { 0xFF } else { 0 };
        let (rx, ry) = (kw / 2, kh / 2);
        let pw = w + kw - 1;
        let vec_end = rule.vec_end(w);
        let row_params = RowParams {
            kw,
            rule,
            idelta,
            flip,
        };

        // The output of a constant window of value v.
        let constant: [u8; 256] =
            std::array::from_fn(|v| decide(v as u8, rule.mean((area * v) as u32, 0), idelta, flip));

        let keep = source.is_some() && scratch.classes_of == source;
        scratch.classes_of = source;
        let mut classes = Classes::new(w, h, &mut scratch.codes, &mut scratch.state, keep);
        let nch = classes.nch;
        // Chunks a window reaches on each side.
        let kc = rx.div_ceil(CHUNK);

        // levels[0]: the padded column sums (column x at index rx + x); levels[j]: 2^j columns.
        let levels = &mut scratch.levels;
        levels.resize_with(finish.levels() + 1, Vec::new);
        for l in levels.iter_mut() {
            l.clear();
            l.resize(pw, 0);
        }
        let prefix = &mut scratch.prefix;
        prefix.clear();
        if matches!(finish, Finish::Prefix) {
            prefix.resize(pw + 1, 0);
        }
        {
            let col = &mut levels[0][rx..rx + w];
            for k in 0..kh {
                let r = (k as i64 - ry as i64).clamp(0, h as i64 - 1) as usize;
                for (c, &p) in col.iter_mut().zip(src.row(r)) {
                    *c += u16::from(p);
                }
            }
            pad(&mut levels[0], rx, w);
        }

        let [vcode, hcode, tmp] = &mut scratch.chunks;
        for v in [&mut *vcode, &mut *hcode, &mut *tmp] {
            v.clear();
            v.resize(nch, MIXED);
        }
        let segments = &mut scratch.segments;
        // Chunks whose output may come from the table (none beyond `vec_end`, see MeanRule).
        let const_chunks =
            (vec_end / CHUNK).min(nch) + usize::from(vec_end >= w && !w.is_multiple_of(CHUNK));
        for y0 in (0..h).step_by(TILE_ROWS) {
            let y1 = (y0 + TILE_ROWS).min(h);
            // The source rows the windows of output rows y0..y1 cover.
            let (ea, eb) = (y0.saturating_sub(ry), (y1 - 1 + ry).min(h - 1));
            segments.clear();
            // A probed row without a constant chunk makes every window of these rows busy.
            let probe = (ea + eb) / 2;
            if classes.classify(src, probe) {
                // Per chunk: the value common to all source rows of the windows, then to the chunks
                // the windows reach on either side.
                vcode.copy_from_slice(classes.row(probe));
                for r in ea..=eb {
                    classes.classify(src, r);
                    for (v, &c) in vcode.iter_mut().zip(classes.row(r)) {
                        *v = if *v == c { c } else { MIXED };
                    }
                }
                neighbourhood(vcode, kc, hcode, tmp);
                hcode[const_chunks..].fill(MIXED);
                plan_segments(hcode, &constant, w, segments);
            } else {
                segments.push((0, w, None));
            }
            for y in y0..y1 {
                if y > 0 {
                    let add = (y + ry).min(h - 1);
                    let sub = (y - 1).saturating_sub(ry);
                    if add != sub {
                        let (ra, rs) = (src.row(add), src.row(sub));
                        update_columns(ra, rs, &mut levels[0][rx..rx + w]);
                        pad(&mut levels[0], rx, w);
                    }
                }
                let line = &mut out[y * stride..][..w];
                let srow = src.row(y);
                for &(x0, x1, fill) in segments.iter() {
                    match fill {
                        Some(v) => line[x0..x1].fill(v),
                        None => dense_range(
                            levels,
                            prefix,
                            &finish,
                            &row_params,
                            x0,
                            &srow[x0..x1],
                            &mut line[x0..x1],
                        ),
                    }
                }
            }
        }
        true
    }
}

/// Splits a row into segments `(x0, x1, fill)`: runs of at least [`MIN_CONST_RUN`] chunks whose
/// windows are all constant (`codes[c] != MIXED`) with one output value become `Some(value)`,
/// everything between them `None` (computed; a dense pass over a few more pixels costs less
/// than starting one more).
#[inline(always)]
fn plan_segments(
    codes: &[u16],
    constant: &[u8; 256],
    w: usize,
    out: &mut Vec<(usize, usize, Option<u8>)>,
) {
    let nch = codes.len();
    let value = |c: usize| (codes[c] != MIXED).then(|| constant[usize::from(codes[c])]);
    let mut dense_from = 0;
    let mut c = 0;
    while c < nch {
        let Some(v) = value(c) else {
            c += 1;
            continue;
        };
        let a = c;
        while c < nch && value(c) == Some(v) {
            c += 1;
        }
        if c - a >= MIN_CONST_RUN {
            if a > dense_from {
                out.push((dense_from * CHUNK, a * CHUNK, None));
            }
            out.push((a * CHUNK, (c * CHUNK).min(w), Some(v)));
            dense_from = c;
        }
    }
    if dense_from < nch {
        out.push((dense_from * CHUNK, w, None));
    }
}

/// `out[c]` = the common classification of chunks `c − kc ..= c + kc` (clipped to the row), or
/// [`MIXED`].
#[inline(always)]
fn neighbourhood(codes: &[u16], kc: usize, out: &mut [u16], prev: &mut [u16]) {
    let n = codes.len();
    out.copy_from_slice(codes);
    if n < 2 {
        return;
    }
    for _ in 0..kc {
        prev.copy_from_slice(out);
        let same = |a: u16, b: u16| if a == b { a } else { MIXED };
        out[0] = same(prev[0], prev[1]);
        out[n - 1] = same(prev[n - 2], prev[n - 1]);
        for (((o, &a), &b), &c) in out[1..n - 1]
            .iter_mut()
            .zip(&prev[..n - 2])
            .zip(&prev[1..n - 1])
            .zip(&prev[2..])
        {
            *o = if a == b && b == c { b } else { MIXED };
        }
    }
}

/// Replicates the first and last column sums into the `rx` padding columns on each side.
#[inline(always)]
fn pad(l0: &mut [u16], rx: usize, w: usize) {
    let (first, last) = (l0[rx], l0[rx + w - 1]);
    l0[..rx].fill(first);
    l0[rx + w..].fill(last);
}

/// `col[x] += add[x] − sub[x]` (the rows entering and leaving the window).
#[inline(always)]
fn update_columns(add: &[u8], sub: &[u8], col: &mut [u16]) {
    for ((s, &a), &b) in col.iter_mut().zip(add).zip(sub) {
        *s = s.wrapping_add(u16::from(a)).wrapping_sub(u16::from(b));
    }
}

/// What every output range of the image shares.
struct RowParams {
    kw: usize,
    rule: MeanRule,
    idelta: i16,
    flip: u8,
}

/// Window sums, means and comparisons for the output columns `x0 .. x0 + out.len()` of the
/// current row (`src`: the same columns of the source row).
#[inline(always)]
fn dense_range(
    levels: &mut [Vec<u16>],
    prefix: &mut [u32],
    finish: &Finish,
    p: &RowParams,
    x0: usize,
    src: &[u8],
    out: &mut [u8],
) {
    let n = out.len();
    let kw = p.kw;
    let plan = match finish {
        Finish::MulHi { plan, .. } | Finish::Exact { plan, .. } => plan,
        Finish::Prefix => {
            return dense_range_prefix(&levels[0], prefix, p, x0, src, out);
        }
    };
    // Level j over padded indices x0 .. x0 + n + kw − 2^j.
    for j in 1..=plan.levels {
        let half = 1usize << (j - 1);
        let end = x0 + n + kw - (1 << j);
        let (lo, hi) = levels.split_at_mut(j);
        let prev = &lo[j - 1];
        let (a, b) = (&prev[x0..end], &prev[x0 + half..end + half]);
        for ((o, &p), &q) in hi[0][x0..end].iter_mut().zip(a).zip(b) {
            *o = p.wrapping_add(q);
        }
    }
    let lv: &[Vec<u16>] = levels;
    let term = |i: usize| -> &[u16] {
        let (j, o) = plan.terms[i];
        &lv[j][x0 + o..x0 + o + n]
    };
    match *finish {
        Finish::MulHi { dd, m, k, .. } => {
            macro_rules! go {
                ($($n:literal),*) => {
                    match plan.terms.len() {
                        $($n => finish_mulhi::<$n>(
                            std::array::from_fn(term), src, out, (dd, m, k), p.idelta, p.flip),)*
                        _ => unreachable!("SumPlan keeps 1..=MAX_TERMS terms"),
                    }
                };
            }
            go!(1, 2, 3, 4, 5, 6, 7, 8)
        }
        Finish::Exact { d, .. } => {
            let wide = plan.wide;
            let narrow = |i: usize| term(wide + i);
            // ge = s + (d − 1)/2 ≥ (v + δ)·d; BINARY_INV outputs 255 where ge holds.
            let flip = !p.flip;
            macro_rules! go {
                ($(($g:literal, $r:literal)),*) => {
                    match (wide, plan.terms.len() - wide) {
                        $(($g, $r) => finish_exact::<$g, $r>(
                            std::array::from_fn(term),
                            std::array::from_fn(narrow),
                            src, out, d, p.idelta, flip),)*
                        _ => unreachable!("Finish::new accepts 1..=3 wide terms"),
                    }
                };
            }
            go!(
                (1, 0),
                (1, 1),
                (1, 2),
                (1, 3),
                (1, 4),
                (1, 5),
                (1, 6),
                (1, 7),
                (2, 0),
                (2, 1),
                (2, 2),
                (2, 3),
                (2, 4),
                (2, 5),
                (2, 6),
                (3, 0),
                (3, 1),
                (3, 2),
                (3, 3),
                (3, 4),
                (3, 5)
            )
        }
        Finish::Prefix => unreachable!("handled above"),
    }
}

/// The fused pass for 16-bit sums.
#[inline(always)]
fn finish_mulhi<const N: usize>(
    terms: [&[u16]; N],
    src: &[u8],
    out: &mut [u8],
    (dd, m, k): (u16, u16, u32),
    idelta: i16,
    flip: u8,
) {
    let n = out.len();
    let src = &src[..n];
    let terms = terms.map(|t| &t[..n]);
    for (i, (o, &v)) in out.iter_mut().zip(src).enumerate() {
        let mut s = dd;
        for t in &terms {
            s = s.wrapping_add(t[i]);
        }
        let mean = (((u32::from(s) * u32::from(m)) >> 16) as u16 >> k) as u8;
        *o = decide(v, mean, idelta, flip);
    }
}

/// The fused pass for 32-bit sums with the exact-rounding comparison: `G` terms widened one by
/// one, `R` summed in 16 bits (with `(d − 1)/2`) and widened once.
#[inline(always)]
fn finish_exact<const G: usize, const R: usize>(
    wide: [&[u16]; G],
    narrow: [&[u16]; R],
    src: &[u8],
    out: &mut [u8],
    d: u32,
    idelta: i16,
    flip: u8,
) {
    let n = out.len();
    let src = &src[..n];
    let wide = wide.map(|t| &t[..n]);
    let narrow = narrow.map(|t| &t[..n]);
    let half = (d / 2) as u16;
    let d = d as u16;
    for (i, (o, &v)) in out.iter_mut().zip(src).enumerate() {
        let mut low = half;
        for t in &narrow {
            low = low.wrapping_add(t[i]);
        }
        let mut s = u32::from(low);
        for t in &wide {
            s += u32::from(t[i]);
        }
        // u ≤ 0: always; u > 255: never (s + (d−1)/2 < 256·d). Clamped, u·d is a product of
        // two 16-bit numbers (a single SSE2 multiply-add).
        let u = (i16::from(v) + idelta).clamp(0, 256) as u16;
        let ge = s >= u32::from(u) * u32::from(d);
        *o = u8::from(ge).wrapping_neg() ^ flip;
    }
}

/// [`dense_range`] without a [`SumPlan`]: window sums as differences of a 32-bit running sum
/// (exact: every window sum fits), then OpenCV's division and the comparison.
#[inline(always)]
fn dense_range_prefix(
    l0: &[u16],
    prefix: &mut [u32],
    p: &RowParams,
    x0: usize,
    src: &[u8],
    out: &mut [u8],
) {
    let n = out.len();
    let kw = p.kw;
    let mut acc = 0u32;
    prefix[0] = 0;
    for (q, &c) in prefix[1..n + kw].iter_mut().zip(&l0[x0..x0 + n + kw - 1]) {
        acc = acc.wrapping_add(u32::from(c));
        *q = acc;
    }
    for (i, (o, &v)) in out.iter_mut().zip(src).enumerate() {
        let s = prefix[i + kw].wrapping_sub(prefix[i]);
        *o = decide(v, p.rule.mean(s, x0 + i), p.idelta, p.flip);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sum_plans_cover_the_window() {
        for kh in [1usize, 3, 13, 23, 51, 101, 257] {
            for kw in (1..=63).step_by(2) {
                for extra in [None, Some(kw * kh / 2)] {
                    let Some(p) = SumPlan::new(kw, kh * 255, extra) else {
                        continue;
                    };
                    let mut covered = 0;
                    for &(j, o) in &p.terms {
                        assert_eq!(o, covered, "kw {kw} kh {kh}: {p:?}");
                        assert!((1usize << j) * kh * 255 <= 0xFFFF);
                        assert!(j <= p.levels);
                        covered += 1 << j;
                    }
                    assert_eq!(covered, kw, "kw {kw} kh {kh}: {p:?}");
                    if let Some(e) = extra {
                        let narrow: usize = p.terms[p.wide..]
                            .iter()
                            .map(|&(j, _)| (kh * 255) << j)
                            .sum();
                        assert!(narrow + e <= 0xFFFF, "kw {kw} kh {kh}: {p:?}");
                    }
                }
            }
        }
    }

    /// The detector's default windows (3, 13, 23) take the two fused finishes.
    /// The copy compiled for AVX2 (taken on this CPU if it has AVX2) and the baseline copy
    /// write the same bytes: dense windows, constant regions (the table fills) and every finish.
    #[test]
    fn dispatched_and_baseline_copies_agree() {
        let (w, h) = (301usize, 67usize);
        let img = image::GrayImage::from_fn(w as u32, h as u32, |x, y| {
            let v = if x > 180 && y < 40 {
                90 // a constant block
            } else {
                (x * 29 + y * 53 + (x * y) % 17) % 256
            };
            image::Luma([v as u8])
        });
        let view = GrayView::of(&img);
        for (kw, kh) in [(3, 3), (13, 13), (23, 23), (5, 9), (31, 31), (61, 3)] {
            for (idelta, inverse) in [(7i16, true), (-3, false), (0, true)] {
                let run = |baseline: bool| {
                    let mut out = vec![0u8; w * h];
                    let mut scratch = AdaptiveScratch::default();
                    let k = FastThreshold {
                        src: view,
                        window: (kw, kh),
                        idelta,
                        inverse,
                        out: &mut out,
                        stride: w,
                        scratch: &mut scratch,
                        source: None,
                    };
                    let done = if baseline {
                        crate::simd::baseline(k)
                    } else {
                        crate::simd::widest(k)
                    };
                    assert!(done, "{kw}x{kh}");
                    out
                };
                assert_eq!(run(false), run(true), "{kw}x{kh} idelta {idelta}");
            }
        }
    }

    #[test]
    fn detector_windows_have_fused_finishes() {
        for b in [3usize, 13] {
            let rule = MeanRule::new(b * b, 1920).unwrap();
            assert!(
                matches!(Finish::new(b, b, rule), Finish::MulHi { .. }),
                "{b}"
            );
        }
        for b in [17usize, 23, 31] {
            let rule = MeanRule::new(b * b, 1920).unwrap();
            assert!(
                matches!(Finish::new(b, b, rule), Finish::Exact { .. }),
                "{b}"
            );
        }
    }

    /// OpenCV's float and double roundings of `s/d` are the exact rounding for every odd area up
    /// to [`MAX_EXACT_AREA`] that a window can have here: all odd squares (square windows) and
    /// every odd area up to 2001 (windows of one-row or one-column images), for every window sum.
    #[test]
    fn float_division_is_exact_rounding_for_odd_areas() {
        let squares = (17..=127usize).step_by(2).map(|b| b * b);
        let thin = (257..=2001usize).step_by(2);
        for d in squares.chain(thin) {
            assert!(d <= MAX_EXACT_AREA);
            let MeanRule::Float { f, d: df, .. } = MeanRule::new(d, 8).unwrap() else {
                panic!("area {d} is not on the float path");
            };
            for s in 0..=255 * d as u32 {
                let exact = ((s as usize + d / 2) / d) as u8;
                assert_eq!(
                    super::super::saturate_u8_small(s as f32 * f),
                    exact,
                    "d {d} s {s}"
                );
                assert_eq!(
                    super::super::saturate_u8_f64(f64::from(s) * df),
                    exact,
                    "d {d} s {s}"
                );
            }
        }
    }
}
