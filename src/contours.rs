//! Border following: the contours of a binary image exactly as OpenCV 4.14's
//! `cv::findContours(image, contours, RETR_LIST, CHAIN_APPROX_NONE)` returns them
//! (imgproc/src/contours_new.cpp, and imgproc/src/contours_truco.cpp for the path the ArUco
//! detector takes).
//!
//! # What OpenCV computes
//! Nonzero pixels are foreground. The image is padded by one background pixel on every side
//! (`copyMakeBorder(.., BORDER_CONSTANT, 0)`), so foreground touching `x = 0`, `x = W−1`,
//! `y = 0` or `y = H−1` is traced like any other; coordinates are those of the unpadded image.
//! Then Suzuki & Abe's border following (1985) with 8-connected foreground:
//!
//! * Rows are scanned top to bottom, each left to right. A pixel starts an **outer border** when
//!   it is foreground, not yet on a traced border, and its left neighbour is background. A
//!   background pixel starts a **hole border**, traced from its left neighbour, when that left
//!   neighbour is foreground and was not marked "right" (see below) by an earlier trace.
//! * Directions are chain codes 0…7 = E, NE, N, NW, W, SW, S, SE (`y` grows downwards, so
//!   increasing codes turn counter-clockwise on screen). At the start pixel `i0` the first
//!   neighbour `i1` is searched clockwise (decreasing codes) starting just before W (outer) or
//!   E (hole); if there is none the contour is the single pixel `i0`. Otherwise, from each pixel
//!   the next one is the first foreground neighbour counter-clockwise after the direction back to
//!   the previous pixel (after `i1` at the start). Every visited pixel is emitted, the start pixel
//!   first; the trace stops when it is at `i1` about to step onto `i0`, so `i0` is not repeated.
//!   A filled rectangle's contour thus starts at its top-left pixel and goes down its left edge
//!   first; a hole's starts at the pixel left of the hole's first pixel and goes up-right first.
//! * A visited pixel whose search passed over its east neighbour (so that neighbour is
//!   background) is marked "right"; any other visited pixel is marked "visited" unless already
//!   marked. Marks are what stop a border from being traced twice.
//! * `RETR_LIST` returns the contours in the **reverse** of the order they were found
//!   (OpenCV's contour tree lists the root's children newest first; the TRUCO path reverses its
//!   list explicitly).
//!
//! OpenCV 4.14 has two implementations behind `findContours`: when the caller asks for no
//! hierarchy (the ArUco detector's `_findMarkerContours`) it runs the new TRUCO tracer
//! (`findTRUContours`, which starts each step's search one direction later and stops on Jacob's
//! criterion, then reverses its list); otherwise (e.g. every call from Python, which always
//! receives the hierarchy) the Suzuki scanner of contours_new.cpp. They give the same list: the
//! oracle compares every nonzero-area contour of every test input through both (TRUCO is
//! reachable from Python only through `SimpleBlobDetector`, which drops zero-area contours), with
//! 1 and 4 threads (see tests/fixtures/README.md, `golden/contours.json`).
//!
//! # Use
//! [`find_contours`] returns every contour as its own `Vec`. The detector, which sees 10⁵
//! contours per threshold scale and keeps a few hundred, should use a [`ContourFinder`] (reusable
//! buffers, one per thread) with a length filter: every border is still traced (the marks need
//! it; [`ContourFinder::visit_written`] skips only components, and holes, too small for any
//! kept contour) but only the kept ones are stored, all in one flat point buffer
//! ([`Contours`]); after the first image of a size nothing is allocated.

use image::GrayImage;

use crate::Error;
use crate::geometry::Point;

/// Background.
const BG: u8 = 0;
/// Foreground not (yet) on a traced border (OpenCV: value 1 after its `threshold`; 255 here, so
/// that a thresholded image can be written straight into the label buffer, see
/// [`ContourFinder::padded_buffer`]).
pub const FG: u8 = 255;
/// Foreground on a traced border (OpenCV: `nbd`).
const VISITED: u8 = 2;
/// Foreground on a traced border whose east neighbour was examined and is background
/// (OpenCV: `nbd | 0x80`, "right" flag).
const RIGHT: u8 = 3;
/// Background of a hole filled instead of traced ([`Tracer::fill_if_short_hole`]): nonzero, so
/// that the scan's masks see no event on it, and neither [`FG`] nor [`RIGHT`].
const FILLED_HOLE: u8 = 4;

/// Chain-code steps: 0 = E, 1 = NE, 2 = N, 3 = NW, 4 = W, 5 = SW, 6 = S, 7 = SE.
const DX: [i32; 8] = [1, 1, 0, -1, -1, -1, 0, 1];
const DY: [i32; 8] = [0, -1, -1, -1, 0, 1, 1, 1];

/// The steps packed as `dx + dy·2³²` (wrapping), for a point packed as `x + y·2³²`: one add
/// moves both coordinates. Exact while `x` stays in `0 .. 2³¹` (image columns): a step of
/// `dx = −1` borrows from the upper half and gives the carry back, so `y` moves by `dy`.
const DXY: [u64; 8] = {
    let mut t = [0u64; 8];
    let mut k = 0;
    while k < 8 {
        t[k] = ((DY[k] as i64) << 32).wrapping_add(DX[k] as i64) as u64;
        k += 1;
    }
    t
};

/// The largest width or height OpenCV can represent after padding (`int` sizes).
const MAX_SIDE: u32 = (i32::MAX - 2) as u32;

/// One contour: the border pixels in tracing order (OpenCV's `std::vector<cv::Point>`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Contour {
    /// The border pixels, start pixel first, each 8-adjacent to the next and the last to the
    /// first (a single pixel for an isolated pixel).
    pub points: Vec<Point>,
}

impl Contour {
    /// Number of points.
    #[inline]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the contour has no points (never for a contour from [`find_contours`]).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Contours stored in one flat point buffer, in OpenCV's list order.
///
/// Filled by [`ContourFinder::find`] (reuse it across calls to avoid allocations).
#[derive(Debug, Clone, Default)]
pub struct Contours {
    /// Points of the kept contours, in the order they were traced (the reverse of OpenCV's list).
    points: Vec<Point>,
    /// Per kept contour, in tracing order: offset of its first point in `points` and its number
    /// in tracing order among all contours.
    spans: Vec<(usize, usize)>,
    /// Number of contours traced, kept or not.
    total: usize,
}

impl Contours {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of contours kept.
    #[inline]
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    /// True when no contour was kept.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }

    /// Number of contours OpenCV returns for the image, before the length filter.
    #[inline]
    pub fn total_found(&self) -> usize {
        self.total
    }

    /// Contour `i` in OpenCV's order (0 = OpenCV's first contour among those kept).
    pub fn get(&self, i: usize) -> Option<&[Point]> {
        let k = self.spans.len().checked_sub(1)?.checked_sub(i)?;
        Some(self.span(k))
    }

    /// The index in OpenCV's unfiltered `findContours` list of kept contour `i`.
    pub fn opencv_index(&self, i: usize) -> Option<usize> {
        let k = self.spans.len().checked_sub(1)?.checked_sub(i)?;
        Some(self.total - 1 - self.spans[k].1)
    }

    /// The kept contours in OpenCV's order.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &[Point]> + ExactSizeIterator + '_ {
        (0..self.spans.len()).rev().map(move |k| self.span(k))
    }

    /// Copies the kept contours into one `Vec` each, in OpenCV's order.
    pub fn to_vec(&self) -> Vec<Contour> {
        self.iter()
            .map(|p| Contour { points: p.to_vec() })
            .collect()
    }

    fn span(&self, k: usize) -> &[Point] {
        let start = self.spans[k].0;
        let end = self
            .spans
            .get(k + 1)
            .map_or(self.points.len(), |&(next, _)| next);
        &self.points[start..end]
    }

    fn clear(&mut self) {
        self.points.clear();
        self.spans.clear();
        self.total = 0;
    }
}

/// Every contour of `binary` (nonzero = foreground), exactly as OpenCV 4.14's
/// `findContours(binary, RETR_LIST, CHAIN_APPROX_NONE)`: same contours, same point sequences
/// (start pixel and direction), same list order. See the [module documentation](self).
///
/// Errors: `InvalidArgument` when a side exceeds `i32::MAX − 2` (OpenCV cannot represent it).
pub fn find_contours(binary: &GrayImage) -> Result<Vec<Contour>, Error> {
    let mut out = Contours::new();
    ContourFinder::new().find(binary, 0, usize::MAX, &mut out)?;
    Ok(out.to_vec())
}

/// The contours of `binary` with `min_len <= len <= max_len` points, in OpenCV's order (the
/// subsequence of [`find_contours`]'s list that passes the filter). The ArUco detector keeps
/// contours with `minPerimeterPixels <= size <= maxPerimeterPixels`.
pub fn find_contours_filtered(
    binary: &GrayImage,
    min_len: usize,
    max_len: usize,
) -> Result<Contours, Error> {
    let mut out = Contours::new();
    ContourFinder::new().find(binary, min_len, max_len, &mut out)?;
    Ok(out)
}

/// Reusable working memory for contour finding: the padded label image (one byte per pixel)
/// and the point buffers. Create one per thread and call [`find`](Self::find) for each image.
#[derive(Debug, Clone, Default)]
pub struct ContourFinder {
    /// `(W + 2) × (H + 2)` labels: [`BG`], [`FG`], [`VISITED`], [`RIGHT`].
    labels: Vec<u8>,
    /// Scratch points of the contour being traced (visitor API).
    scratch: Vec<Point>,
    /// The size of the image handed out by [`padded_buffer`](Self::padded_buffer), until it is
    /// traced.
    written: Option<(usize, usize)>,
}

impl ContourFinder {
    /// A finder with no memory allocated yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Traces every contour of `binary` and stores in `out` (cleared first) those with
    /// `min_len <= len <= max_len` points, in OpenCV's order.
    pub fn find(
        &mut self,
        binary: &GrayImage,
        min_len: usize,
        max_len: usize,
        out: &mut Contours,
    ) -> Result<(), Error> {
        out.clear();
        if let Some(tracer) = self.prepare(binary)? {
            trace_filtered(tracer, min_len, max_len, out);
        }
        Ok(())
    }

    /// Calls `visit` with every contour of `binary` in the order they are traced, which is the
    /// **reverse** of OpenCV's list order; returns the number of contours.
    pub fn for_each_traced<F: FnMut(&[Point])>(
        &mut self,
        binary: &GrayImage,
        mut visit: F,
    ) -> Result<usize, Error> {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        let mut count = 0usize;
        if let Some(mut tracer) = self.prepare(binary)? {
            tracer.scan(&mut scratch, usize::MAX, |points, start, _| {
                visit(&points[start..]);
                points.clear();
                count += 1;
            });
        }
        self.scratch = scratch;
        Ok(count)
    }

    /// The label buffer for a `w × h` binary image that the caller writes itself (saving the
    /// copy [`find`](Self::find) makes): `(w + 2) × (h + 2)` bytes, row stride `w + 2`, pixel
    /// `(x, y)` at index `(y + 1)·(w + 2) + x + 1`. Write [`FG`] (255) for foreground and 0 for
    /// background into every pixel, then call [`find_written`](Self::find_written). (Other
    /// values give unspecified contours, never a panic; the one-pixel frame is cleared before
    /// tracing.) An empty image gives an empty buffer.
    pub fn padded_buffer(&mut self, w: u32, h: u32) -> Result<&mut [u8], Error> {
        let (pw, ph) = self.allocate(w, h)?;
        self.written = Some((pw, ph));
        Ok(&mut self.labels[..pw * ph])
    }

    /// [`find`](Self::find) on the image written through [`padded_buffer`](Self::padded_buffer).
    /// Errors: `InvalidArgument` if no buffer was handed out since the last trace.
    pub fn find_written(
        &mut self,
        min_len: usize,
        max_len: usize,
        out: &mut Contours,
    ) -> Result<(), Error> {
        out.clear();
        let Some((pw, ph)) = self.take_written("find_written")? else {
            return Ok(());
        };
        let tracer = Tracer::new(&mut self.labels[..pw * ph], pw, ph);
        trace_filtered(tracer, min_len, max_len, out);
        Ok(())
    }

    /// The padded size of the image written through [`padded_buffer`](Self::padded_buffer),
    /// its frame cleared, ready to trace; `None` for an empty image. Errors: `InvalidArgument`
    /// (naming `caller`) if no buffer was handed out since the last trace.
    fn take_written(&mut self, caller: &str) -> Result<Option<(usize, usize)>, Error> {
        let (pw, ph) = self.written.take().ok_or_else(|| {
            Error::InvalidArgument(format!("{caller}: no image was written (padded_buffer)"))
        })?;
        if pw <= 2 || ph <= 2 {
            return Ok(None);
        }
        clear_frame(&mut self.labels[..pw * ph], pw, ph);
        Ok(Some((pw, ph)))
    }

    /// [`find_written`](Self::find_written) handing each kept contour to `visit` as soon as it
    /// is traced, in tracing order (the **reverse** of OpenCV's list order), instead of storing
    /// them: only the contour being traced is held (a noisy 1080p frame keeps about 10⁵ points
    /// per threshold, 1–2 MB with the stored list). Returns the number of contours traced.
    /// Errors: as [`find_written`](Self::find_written).
    ///
    /// A component (8-connected foreground) of `n` pixels has no border longer than `4n`
    /// points: a border passes through a pixel once per background gap around it, and the
    /// 8-neighbourhood has at most four. So a component of at most `⌊(min_len − 1)/4⌋` pixels
    /// has no contour to visit, and it is not traced: found at its first pixel in raster order
    /// (every outer-border start is one, Suzuki & Abe 1985), filled up to that size and, if it
    /// ends there, set to background. No other border changes: no pixel of another component
    /// is 8-adjacent to it, so no other trace reads it, and the scan's events on it vanish
    /// with it. On noisy adaptive-threshold images most contours are such specks
    /// (`benches/contours.rs`, `finder_visit_quads`), and most specks single pixels: those are
    /// found for a whole 64-column block at once from the masks of the rows above, at and
    /// below it, and simply left out of the scan's events (`Tracer::isolated`). Likewise a
    /// hole of up to four pixels whose border is too short is filled instead of traced
    /// (`Tracer::fill_if_short_hole`, with the argument why that changes no other border).
    pub fn visit_written<F: FnMut(&[Point])>(
        &mut self,
        min_len: usize,
        max_len: usize,
        mut visit: F,
    ) -> Result<usize, Error> {
        let Some((pw, ph)) = self.take_written("visit_written")? else {
            return Ok(0);
        };
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        let mut count = 0usize;
        let mut tracer = Tracer::new(&mut self.labels[..pw * ph], pw, ph);
        tracer.small = (min_len.saturating_sub(1) / 4).min(SMALL_MAX);
        tracer.scan(&mut scratch, max_len, |points, start, len| {
            if len >= min_len && len <= max_len {
                visit(&points[start..]);
            }
            points.clear();
            count += 1;
        });
        self.scratch = scratch;
        Ok(count)
    }

    /// Sizes the label buffer for a `w × h` image; returns the padded size.
    fn allocate(&mut self, w: u32, h: u32) -> Result<(usize, usize), Error> {
        if w > MAX_SIDE || h > MAX_SIDE {
            return Err(Error::InvalidArgument(format!(
                "find_contours: image {w}×{h} is larger than OpenCV's limit of {MAX_SIDE} per side"
            )));
        }
        if w == 0 || h == 0 {
            return Ok((w as usize, h as usize));
        }
        let (pw, ph) = (w as usize + 2, h as usize + 2);
        let total = pw
            .checked_mul(ph)
            .ok_or_else(|| Error::InvalidArgument("find_contours: image too large".into()))?;
        // Every byte is rewritten by the callers, so only growth pays for zeroing.
        if self.labels.len() < total {
            self.labels.resize(total, BG);
        }
        Ok((pw, ph))
    }

    /// Copies `binary` into the padded label image; `None` for an empty image.
    fn prepare(&mut self, binary: &GrayImage) -> Result<Option<Tracer<'_>>, Error> {
        self.written = None;
        let (w, h) = binary.dimensions();
        let (pw, ph) = self.allocate(w, h)?;
        if w == 0 || h == 0 {
            return Ok(None);
        }
        let w = w as usize;
        let labels = &mut self.labels[..pw * ph];
        let src = binary.as_raw();
        for (dst, row) in labels[pw..(ph - 1) * pw]
            .chunks_exact_mut(pw)
            .zip(src.chunks_exact(w))
        {
            for (d, &s) in dst[1..=w].iter_mut().zip(row) {
                *d = u8::from(s != 0).wrapping_neg();
            }
        }
        clear_frame(labels, pw, ph);
        Ok(Some(Tracer::new(labels, pw, ph)))
    }
}

/// Sets the one-pixel frame of a `pw × ph` label image to background.
fn clear_frame(labels: &mut [u8], pw: usize, ph: usize) {
    labels[..pw].fill(BG);
    labels[(ph - 1) * pw..].fill(BG);
    for row in labels.chunks_exact_mut(pw) {
        row[0] = BG;
        row[pw - 1] = BG;
    }
}

/// Traces every contour and keeps in `out` those with `min_len <= len <= max_len` points.
fn trace_filtered(mut tracer: Tracer<'_>, min_len: usize, max_len: usize, out: &mut Contours) {
    let points = &mut out.points;
    let spans = &mut out.spans;
    let mut seq = 0usize;
    tracer.scan(points, max_len, |points, start, len| {
        if len >= min_len && len <= max_len {
            spans.push((start, seq));
        } else {
            points.truncate(start);
        }
        seq += 1;
    });
    out.total = seq;
}

/// Largest component [`Tracer::erase_if_small`] looks for.
const SMALL_MAX: usize = 63;
/// Largest hole [`Tracer::fill_if_short_hole`] fills: most holes short enough are of one to
/// four pixels, and a fill that has to give up on a larger hole costs more than it saves
/// (swept images of the iterative method have many large holes).
const HOLE_MAX: usize = 4;
/// A pixel of the component [`Tracer::erase_if_small`] is filling.
const FILLING: u8 = 1;

/// The border follower over a padded label image.
struct Tracer<'a> {
    labels: &'a mut [u8],
    pw: usize,
    ph: usize,
    /// Index offsets of the chain-code neighbours, repeated twice (codes 0…15).
    off: [isize; 16],
    /// Components of at most this many pixels are erased instead of traced (0: none).
    small: usize,
    /// [`erase_if_small`](Self::erase_if_small)'s queue, kept here so that it is not
    /// initialised again for every speck; also [`fill_if_short_hole`](Self::fill_if_short_hole)'s.
    fill: [usize; SMALL_MAX],
    /// The padded columns of `fill`'s pixels ([`fill_if_short_hole`](Self::fill_if_short_hole)).
    fill_x: [usize; HOLE_MAX],
}

impl<'a> Tracer<'a> {
    fn new(labels: &'a mut [u8], pw: usize, ph: usize) -> Self {
        let step = pw as isize;
        let mut off = [0isize; 16];
        for (k, o) in off.iter_mut().enumerate() {
            *o = DX[k & 7] as isize + DY[k & 7] as isize * step;
        }
        Tracer {
            labels,
            pw,
            ph,
            off,
            small: 0,
            fill: [0; SMALL_MAX],
            fill_x: [0; HOLE_MAX],
        }
    }

    /// If the component whose first pixel (in raster order) is `i0`, at padded column `x0`, has
    /// at most `self.small` pixels, sets it to background and returns true; otherwise leaves
    /// the labels as they were. Settled from an 8×8 window of labels where the component lies
    /// inside it ([`settle_in_window`](Self::settle_in_window), most specks), by a fill from
    /// `i0` otherwise.
    #[inline]
    fn erase_if_small(&mut self, i0: usize, x0: usize) -> bool {
        match self.settle_in_window(i0, x0) {
            Some(erased) => erased,
            None => self.erase_if_small_by_fill(i0),
        }
    }

    /// [`erase_if_small`](Self::erase_if_small) from a window of 8 rows and 8 columns, rows
    /// `y0 ..= y0 + 7` and columns `x0 − 3 ..= x0 + 4` around the first pixel `(x0, y0)`, as a
    /// 64-bit mask of its unmarked foreground ([`FG`], the only label with its high bit set),
    /// stored by columns (bit `8·c + r` for window row `r`, column `c`: each row's eight labels
    /// give their high bits with one shift and one mask). The component is grown from the first
    /// pixel by 8-neighbour dilations of the mask (symmetric, so the transposition does not
    /// matter), each intersected with the foreground, until it stops growing. If it then touches
    /// neither the window's first nor its last column nor its last row, it is the whole
    /// component: every 8-neighbour of its pixels lies in the window, but for those in the row
    /// above `y0`, which hold no pixel of it (`i0` is its first pixel in raster order, the fact
    /// the fill starts from too). Its size decides; it is erased row by row, with no branch per
    /// pixel. A component with more than `small` pixels in the window is settled too, wherever
    /// it reaches. `None` when a component small in the window may reach out of it, or the
    /// window out of the labels. Most specks fit: 95–97 % of those of 2 to 14 pixels in the
    /// adaptive-threshold images of `noisy_1080p_normal_0.png` (windows 3, 13 and 23).
    #[inline]
    fn settle_in_window(&mut self, i0: usize, x0: usize) -> Option<bool> {
        /// Bit 0 of every byte: window row 0 of each column.
        const LOW: u64 = 0x0101_0101_0101_0101;
        const ROW_FIRST: u64 = LOW;
        const ROW_LAST: u64 = LOW << 7;
        const COL_FIRST: u64 = 0xFF;
        const COL_LAST: u64 = 0xFF << 56;
        let pw = self.pw;
        if x0 < 3 || x0 + 5 > pw {
            return None;
        }
        let top_left = i0 - 3;
        let window = self.labels.get_mut(top_left..top_left + 7 * pw + 8)?;
        let mut rows = [0u64; 8];
        let mut fg = 0u64;
        for (r, row) in rows.iter_mut().enumerate() {
            *row = u64::from_le_bytes(*window[r * pw..].first_chunk::<8>()?);
            fg |= (*row >> 7 & LOW) << r;
        }
        let grow = |c: u64| {
            let tall = c | (c << 1 & !ROW_FIRST) | (c >> 1 & !ROW_LAST);
            (tall | tall << 8 | tall >> 8) & fg
        };
        // Two steps without a test (most specks are complete after one), then until it stops.
        let mut component = grow(grow(1u64 << 24));
        loop {
            let grown = grow(component);
            if grown == component {
                break;
            }
            component = grown;
        }
        // What grew is part of the component even where it touches the window's edges: more
        // pixels than `small` settle it (larger components mostly end here).
        if component.count_ones() as usize > self.small {
            return Some(false);
        }
        if component & (COL_FIRST | COL_LAST | ROW_LAST) != 0 {
            return None;
        }
        for (r, &row) in rows[..7].iter().enumerate() {
            let erase = (component >> r & LOW) * 0xFF;
            window[r * pw..][..8].copy_from_slice(&(row & !erase).to_le_bytes());
        }
        Some(true)
    }

    /// [`erase_if_small`](Self::erase_if_small) by a fill from `i0` (a queue of at most
    /// `self.small` pixels).
    fn erase_if_small_by_fill(&mut self, i0: usize) -> bool {
        let labels = &mut *self.labels;
        // No single pixel comes here: the scan leaves those out of its events (`isolated`).
        let fill = &mut self.fill;
        let (off, k) = (&self.off, self.small);
        // Adds `j` if it is unfilled foreground; false if that would make more than `k`.
        #[inline(always)]
        fn take(labels: &mut [u8], fill: &mut [usize], n: &mut usize, k: usize, j: usize) -> bool {
            if labels[j] == FG {
                if *n == k {
                    return false;
                }
                labels[j] = FILLING;
                fill[*n] = j;
                *n += 1;
            }
            true
        }
        fill[0] = i0;
        labels[i0] = FILLING;
        let mut n = 1usize;
        // The first pixel's neighbours above it and to its left are background (it is first
        // in raster order), so only E, SW, S and SE can add to it.
        let mut complete = [0, 5, 6, 7]
            .iter()
            .all(|&d| take(labels, fill, &mut n, k, i0.wrapping_add_signed(off[d])));
        let mut head = 1usize;
        while complete && head < n {
            let i = fill[head];
            head += 1;
            complete = off[..8]
                .iter()
                .all(|&o| take(labels, fill, &mut n, k, i.wrapping_add_signed(o)));
        }
        if !complete {
            for &p in &fill[..n] {
                labels[p] = FG;
            }
            return false;
        }
        for &p in &fill[..n] {
            labels[p] = BG;
        }
        true
    }

    /// If the hole whose first pixel (in raster order) is `q0`, at padded column `x0`, has at
    /// most [`HOLE_MAX`] pixels and can have no border of `4·small + 1` points or more — nor
    /// can anything inside it — fills it with [`FILLED_HOLE`] and returns true; otherwise
    /// leaves the labels as they were (`4·small < min_len`, see `visit_written`).
    ///
    /// A hole is a 4-connected region of background enclosed by one component. The scan meets
    /// it first at `q0`, whose left neighbour `p0` is foreground and not yet marked "right": a
    /// pixel is marked so only by a trace that examined its east neighbour, and every
    /// background pixel a trace examines belongs to the region that border bounds. The hole's
    /// border passes only through foreground pixels with a 4-neighbour in the hole (Suzuki &
    /// Abe's border points), each at most four times (once per background gap around it), so
    /// it has at most `4·P` points, `P` being the number of (hole pixel, foreground
    /// 4-neighbour) pairs, counted by the fill. Components inside the hole lie in its bounding
    /// box, off its own pixels, so none has a border longer than `4·(bw·bh − m)` (a component
    /// of `n` pixels has none longer than `4n`, see [`ContourFinder::visit_written`]).
    ///
    /// When both bounds are at most `4·small`, no border the hole's trace would find, nor any
    /// border inside it, is one the caller keeps. Filling the hole with a nonzero label leaves
    /// every other border as it was: a trace examines only background of the region its
    /// border bounds before it stops at the next foreground pixel, so a filled pixel is never
    /// examined where it was, and every step stops on the same pixel. The marks the hole's
    /// trace would have made are read by no later event either: its "right" marks only decide
    /// events on the hole's own pixels, which have none once they are nonzero (the scan also
    /// checks the labels behind its stale row masks, see [`scan`](Self::scan)), and the
    /// foreground pixels right of other background pixels are marked by those regions' own
    /// traces, which come earlier in raster order. Components inside the hole are left
    /// untraced (their left neighbours are no longer background).
    fn fill_if_short_hole(&mut self, q0: usize, x0: usize) -> bool {
        let labels = &mut *self.labels;
        let (pw, ph, limit) = (self.pw, self.ph, self.small);
        let (fill, fill_x) = (&mut self.fill, &mut self.fill_x);
        let last_row = (ph - 1) * pw;
        fill[0] = q0;
        fill_x[0] = x0;
        labels[q0] = FILLING;
        let (mut n, mut head, mut pairs) = (1usize, 0usize, 0usize);
        let (mut x_lo, mut x_hi, mut i_lo, mut i_hi) = (x0, x0, q0, q0);
        let mut short = true;
        'fill: while head < n {
            let (i, x) = (fill[head], fill_x[head]);
            head += 1;
            // Background reaching the padding is outside every component, not a hole.
            if x == 0 || x == pw - 1 || i < pw || i >= last_row {
                short = false;
                break;
            }
            (x_lo, x_hi) = (x_lo.min(x), x_hi.max(x));
            (i_lo, i_hi) = (i_lo.min(i), i_hi.max(i));
            for (j, xj) in [(i + 1, x + 1), (i - pw, x), (i - 1, x - 1), (i + pw, x)] {
                match labels[j] {
                    BG => {
                        if n == HOLE_MAX {
                            short = false;
                            break 'fill;
                        }
                        labels[j] = FILLING;
                        fill[n] = j;
                        fill_x[n] = xj;
                        n += 1;
                    }
                    FILLING => {}
                    _ => {
                        pairs += 1;
                        if pairs > limit {
                            short = false;
                            break 'fill;
                        }
                    }
                }
            }
        }
        if short {
            let (bw, bh) = (x_hi - x_lo + 1, i_hi / pw - i_lo / pw + 1);
            short = bw * bh - n <= limit;
        }
        let value = if short { FILLED_HOLE } else { BG };
        for &p in &fill[..n] {
            labels[p] = value;
        }
        short
    }

    /// Raster scan; calls `done(points, start, len)` after each traced contour of `len` points,
    /// whose points are `points[start..]` — all of them when `len <= max_len`, otherwise only
    /// the first `max_len` (a contour longer than any the caller keeps is still traced, for
    /// its marks, but not stored: the outline of a whole noisy frame can have 10⁵ points).
    ///
    /// Each row is read 64 pixels at a time as a bit mask of its foreground; the scan's events
    /// are the starts of foreground runs (outer borders start there if the pixel is unmarked)
    /// and the first background pixels after runs (hole borders start left of them unless that
    /// pixel is marked "right"), in column order. Tracing only relabels foreground pixels, so a
    /// mask stays valid while its row is scanned; the labels themselves are read when an event
    /// is reached. A speck's erasure or a hole's fill (with `small > 0`) can change the row
    /// after its mask was made. An erased speck makes no event of its own (a pixel next to it
    /// was part of it); for the fills, every event also checks the two labels that make it
    /// one: a run start needs background on its left, a hole's start background itself.
    /// (Checking them only after a fill in the row compiled to a slower scan.) Events that can
    /// start nothing whatever happens before them in the row — run starts on marked pixels,
    /// run ends after a pixel marked "right" — are dropped with the block's masks of unmarked
    /// and "right" labels (most run starts in noisy images are on borders traced from above).
    fn scan<F: FnMut(&mut Vec<Point>, usize, usize)>(
        &mut self,
        points: &mut Vec<Point>,
        max_len: usize,
        mut done: F,
    ) {
        let pw = self.pw;
        // The last interior column; the scan, like OpenCV's, never starts anything at x = pw − 1.
        let last = pw - 2;
        for y in 1..self.ph - 1 {
            let row0 = y * pw;
            // Foreground and "right" bits of the column left of the current block.
            let (mut carry, mut right_carry) = (0u64, 0u64);
            let mut base = 0usize;
            while base <= last {
                let masks = label_masks(&self.labels[row0 + base..row0 + pw]);
                let mut nz = masks.nonzero;
                if self.small > 0 && nz != 0 {
                    // Single-pixel specks (most of them) settled for the whole block at once:
                    // left foreground and dropped from the events (see `isolated`).
                    nz &= !self.isolated(row0, base, nz);
                }
                let shifted = (nz << 1) | carry;
                carry = nz >> 63;
                let right_of_left = (masks.right << 1) | right_carry;
                right_carry = masks.right >> 63;
                // Run starts on marked pixels and run ends after a pixel marked "right" start
                // nothing, now or later in the row: a mark is never undone (only the fills'
                // temporary labels go back) and "right" is never overwritten.
                let live = (nz & masks.unmarked) | (!nz & !right_of_left);
                let mut events = (nz ^ shifted) & live & columns_up_to(last - base);
                base += 64;
                if events == 0 {
                    continue;
                }
                let block = base - 64;
                while events != 0 {
                    let j = events.trailing_zeros() as usize;
                    events &= events - 1;
                    let x = block + j;
                    if nz >> j & 1 == 1 {
                        // Start of a run of foreground: its left neighbour is background
                        // (unless a hole filled since the mask was made ends there).
                        if self.labels[row0 + x] == FG && self.labels[row0 + x - 1] == BG {
                            if self.small > 0 && self.erase_if_small(row0 + x, x) {
                                continue;
                            }
                            let start = points.len();
                            let len = self.trace(
                                row0 + x,
                                x as i32 - 1,
                                y as i32 - 1,
                                false,
                                max_len,
                                points,
                            );
                            done(points, start, len);
                        }
                    } else if !matches!(self.labels[row0 + x - 1], RIGHT | BG)
                        && self.labels[row0 + x] == BG
                    {
                        // The first background pixel after a run (not of a hole filled since
                        // the mask was made), and a hole's first pixel: filled if it is short.
                        if self.small > 0 && self.fill_if_short_hole(row0 + x, x) {
                            continue;
                        }
                        let start = points.len();
                        let len = self.trace(
                            row0 + x - 1,
                            x as i32 - 2,
                            y as i32 - 1,
                            true,
                            max_len,
                            points,
                        );
                        done(points, start, len);
                    }
                }
            }
        }
    }

    /// Bit `j` set iff the pixel at column `base + j` of the row starting at label index `row0`
    /// is foreground (`nz`, that block's mask) and none of its eight neighbours is.
    ///
    /// Such a pixel is a component of one pixel, so with `small ≥ 1` it has no contour to
    /// visit. Instead of being erased it can be left as it is, if the scan drops its two
    /// events (the start of its run and the background pixel after it): no trace and no fill
    /// of another component reads it (it is adjacent to none), and the rows below never
    /// start anything on it. The labels read here tell what was foreground in the binary
    /// image wherever it matters: marks stay nonzero, and a neighbour set to background by
    /// an erased speck would have made this pixel part of that speck, erased too.
    #[inline]
    fn isolated(&self, row0: usize, base: usize, nz: u64) -> u64 {
        let (l, pw) = (&*self.labels, self.pw);
        let (above, below) = (row0 - pw, row0 + pw);
        let bit = |i: usize| u64::from(l[i] != BG);
        // First the pixels alone in their row, which needs no other row.
        let beside = |m: u64, left: u64, right: u64| m << 1 | left | m >> 1 | right << 63;
        let (row_left, row_right) = (
            if base > 0 { bit(row0 + base - 1) } else { 0 },
            if base + 64 < pw {
                bit(row0 + base + 64)
            } else {
                0
            },
        );
        let alone = nz & !beside(nz, row_left, row_right);
        if alone == 0 {
            return 0;
        }
        let vertical =
            foreground_mask(&l[above + base..row0]) | foreground_mask(&l[below + base..below + pw]);
        let column = |c: usize| bit(above + c) | bit(below + c);
        let left = if base > 0 { column(base - 1) } else { 0 };
        let right = if base + 64 < pw { column(base + 64) } else { 0 };
        alone & !(vertical | beside(vertical, left, right))
    }

    /// Follows the border that starts at label index `i0` (image point `x0, y0`), marking it,
    /// and appends its points to `out` (OpenCV's `icvFetchContourEx`, CHAIN_APPROX_NONE).
    /// Returns the contour's length; only its first `cap` points are appended.
    #[inline]
    fn trace(
        &mut self,
        i0: usize,
        x0: i32,
        y0: i32,
        hole: bool,
        cap: usize,
        out: &mut Vec<Point>,
    ) -> usize {
        let labels = &mut *self.labels;
        let off = &self.off;
        let at = |i: usize, s: usize| i.wrapping_add_signed(off[s]);

        // First neighbour, searched clockwise from just before W (outer) or E (hole).
        let s_end = if hole { 0 } else { 4 };
        let mut s = s_end;
        let i1 = loop {
            s = (s + 7) & 7;
            let i = at(i0, s);
            if labels[i] != BG || s == s_end {
                break i;
            }
        };
        if s == s_end {
            // Isolated pixel.
            labels[i0] = RIGHT;
            if cap > 0 {
                out.push(Point::new(x0, y0));
            }
            return 1;
        }

        // x and y in one register (see `DXY`): one add per step, and no spill of `y`.
        let mut xy = (y0 as u32 as u64) << 32 | x0 as u32 as u64;
        let mut i3 = i0;
        let mut n = 0usize;
        loop {
            let back = s;
            // Counter-clockwise from the direction after `back`. The previous pixel (at
            // `back` + 8; `i1` at the start) is foreground, so when none of the seven
            // directions before it is, the step goes back to it (OpenCV searches on up to
            // code 15 but cannot pass it).
            let mut t = s + 8;
            let mut i4 = at(i3, t);
            for k in s + 1..s + 8 {
                let i = at(i3, k);
                if labels[i] != BG {
                    t = k;
                    i4 = i;
                    break;
                }
            }
            let d = t & 7;
            // The search passed direction 0 (E) iff it wrapped to 1 ..= back.
            if d.wrapping_sub(1) < back {
                labels[i3] = RIGHT;
            } else if labels[i3] == FG {
                labels[i3] = VISITED;
            }
            if n < cap {
                out.push(Point::new(xy as u32 as i32, (xy >> 32) as u32 as i32));
            }
            n += 1;
            xy = xy.wrapping_add(DXY[d]);
            if i4 == i0 && i3 == i1 {
                break;
            }
            i3 = i4;
            s = (d + 4) & 7;
        }
        n
    }
}

/// Bits `0 ..= k` set (all 64 for `k ≥ 63`).
#[inline]
fn columns_up_to(k: usize) -> u64 {
    if k >= 63 { u64::MAX } else { (2u64 << k) - 1 }
}

/// Bit `j` set iff `row[j]` is nonzero, for the first 64 bytes of `row` (missing bytes count as
/// zero).
#[inline]
fn foreground_mask(row: &[u8]) -> u64 {
    label_masks(row).nonzero
}

/// Three bit masks of up to 64 labels (bit `j` for `row[j]`; missing bytes count as
/// background).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LabelMasks {
    /// Nonzero: foreground of the binary image, marked or not.
    nonzero: u64,
    /// Unmarked foreground ([`FG`]).
    unmarked: u64,
    /// Marked [`RIGHT`].
    right: u64,
}

/// [`LabelMasks`] of the first 64 bytes of `row`.
#[inline]
fn label_masks(row: &[u8]) -> LabelMasks {
    if let Some(block) = row.first_chunk::<64>() {
        block_masks(block)
    } else {
        let mut padded = [0u8; 64];
        padded[..row.len()].copy_from_slice(row);
        block_masks(&padded)
    }
}

/// [`label_masks`] of a whole block: on x86-64 with SSE2 (part of its baseline, so always
/// there; `pulp` holds the safe wrappers) sixteen bytes per compare and `pmovmskb`, elsewhere
/// eight per `u64` ([`byte_flags`]). Both give the same bits (test `foreground_masks`).
#[inline(always)]
fn block_masks(block: &[u8; 64]) -> LabelMasks {
    #[cfg(target_arch = "x86_64")]
    if let Some(sse2) = pulp::core_arch::x86::Sse2::try_new() {
        return block_masks_sse2(sse2, block);
    }
    block_masks_words(block)
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn block_masks_sse2(sse2: pulp::core_arch::x86::Sse2, block: &[u8; 64]) -> LabelMasks {
    use core::arch::x86_64::__m128i;
    let splat = |v: u8| -> __m128i { pulp::cast([v; 16]) };
    let (zero, fg, right) = (splat(BG), splat(FG), splat(RIGHT));
    let mut m = LabelMasks {
        nonzero: 0,
        unmarked: 0,
        right: 0,
    };
    let chunks: [__m128i; 4] = core::array::from_fn(|k| {
        let bytes: [u8; 16] = block[16 * k..16 * k + 16]
            .try_into()
            .expect("16-byte chunk");
        pulp::cast(bytes)
    });
    let equal = |v: __m128i, c: __m128i| {
        u64::from(sse2._mm_movemask_epi8(sse2._mm_cmpeq_epi8(v, c)) as u32)
    };
    for (k, &v) in chunks.iter().enumerate() {
        m.nonzero |= (!equal(v, zero) & 0xFFFF) << (16 * k);
    }
    // Most blocks of a thresholded image are empty.
    if m.nonzero != 0 {
        for (k, &v) in chunks.iter().enumerate() {
            m.unmarked |= equal(v, fg) << (16 * k);
            m.right |= equal(v, right) << (16 * k);
        }
    }
    m
}

#[inline(always)]
fn block_masks_words(block: &[u8; 64]) -> LabelMasks {
    let mut words = [0u64; 8];
    for (w, c) in words.iter_mut().zip(block.chunks_exact(8)) {
        *w = u64::from_le_bytes(c.try_into().expect("8-byte chunk"));
    }
    let mut m = LabelMasks {
        nonzero: 0,
        unmarked: 0,
        right: 0,
    };
    if words.iter().fold(0, |a, &w| a | w) == 0 {
        return m;
    }
    let splat = |v: u8| u64::from_le_bytes([v; 8]);
    for (k, &w) in words.iter().enumerate() {
        m.nonzero |= byte_flags(w) << (8 * k);
        m.unmarked |= (!byte_flags(w ^ splat(FG)) & 0xFF) << (8 * k);
        m.right |= (!byte_flags(w ^ splat(RIGHT)) & 0xFF) << (8 * k);
    }
    m
}

/// Bit `i` set iff byte `i` of `w` (little-endian) is nonzero.
#[inline(always)]
fn byte_flags(w: u64) -> u64 {
    const LOW7: u64 = 0x7F7F_7F7F_7F7F_7F7F;
    // High bit of each byte: set iff the byte is nonzero (no carries between bytes).
    let high = (((w & LOW7) + LOW7) | w) & !LOW7;
    // Gather the eight high bits into the top byte.
    (high >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, rows: &[&str]) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| {
            image::Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' {
                255
            } else {
                0
            }])
        })
    }

    fn pts(c: &Contour) -> Vec<(i32, i32)> {
        c.points.iter().map(|p| (p.x, p.y)).collect()
    }

    #[test]
    fn foreground_masks() {
        for k in 0..64 {
            for v in [1u8, 0x7F, 0x80, 0xFF] {
                let mut row = vec![0u8; 64];
                row[k] = v;
                assert_eq!(foreground_mask(&row), 1 << k);
                let mut full = vec![3u8; 64];
                full[k] = 0;
                assert_eq!(foreground_mask(&full), !(1u64 << k));
                assert_eq!(foreground_mask(&row[..k + 1]), 1 << k, "short row");
            }
        }
        assert_eq!(foreground_mask(&[]), 0);
        // The SIMD and the word-wise forms agree (a xorshift stream of sparse and dense blocks).
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for round in 0..2000 {
            let mut block = [0u8; 64];
            for b in &mut block {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Nonzero bytes are mostly labels, some arbitrary.
                *b = if (state >> 8) % 8 < round % 9 {
                    match (state >> 16) % 8 {
                        0 => VISITED,
                        1 => RIGHT,
                        2 => FILLED_HOLE,
                        3 => FILLING,
                        4 | 5 => FG,
                        _ => state as u8 | 1,
                    }
                } else {
                    0
                };
            }
            let of =
                |f: &dyn Fn(u8) -> bool| (0..64).fold(0u64, |m, j| m | u64::from(f(block[j])) << j);
            let expected = LabelMasks {
                nonzero: of(&|b| b != BG),
                unmarked: of(&|b| b == FG),
                right: of(&|b| b == RIGHT),
            };
            assert_eq!(block_masks_words(&block), expected);
            assert_eq!(block_masks(&block), expected);
            let short = &block[..(round % 65) as usize];
            let cut = if short.len() == 64 {
                u64::MAX
            } else {
                (1u64 << short.len()) - 1
            };
            let m = label_masks(short);
            assert_eq!(m.nonzero, expected.nonzero & cut, "short row");
            assert_eq!(m.unmarked, expected.unmarked & cut, "short row");
            assert_eq!(m.right, expected.right & cut, "short row");
        }
        assert_eq!(columns_up_to(0), 1);
        assert_eq!(columns_up_to(62), u64::MAX >> 1);
        assert_eq!(columns_up_to(63), u64::MAX);
        assert_eq!(columns_up_to(500), u64::MAX);
    }

    /// The window's answer is the fill's, labels included, for the first pixel of every
    /// component of random images of several densities; both answers and the give-up occur.
    #[test]
    fn speck_window_agrees_with_the_fill() {
        let (w, h) = (29usize, 23usize);
        let (pw, ph) = (w + 2, h + 2);
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut seen = [0usize; 3]; // window: erased, kept; fell back to the fill
        for round in 0..600 {
            let density = 1 + round % 7; // in eighths
            let mut labels = vec![BG; pw * ph];
            for y in 1..=h {
                for x in 1..=w {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    if (state >> 20) % 8 < density as u64 {
                        labels[y * pw + x] = FG;
                    }
                }
            }
            // The first pixel (raster order) of each 8-connected component.
            let mut component = vec![usize::MAX; pw * ph];
            let mut firsts = Vec::new();
            for i in 0..pw * ph {
                if labels[i] != FG || component[i] != usize::MAX {
                    continue;
                }
                firsts.push(i);
                let mut stack = vec![i];
                component[i] = i;
                while let Some(j) = stack.pop() {
                    for (dx, dy) in DX.iter().zip(DY.iter()) {
                        let k = (j as isize + *dx as isize + *dy as isize * pw as isize) as usize;
                        if labels[k] == FG && component[k] == usize::MAX {
                            component[k] = i;
                            stack.push(k);
                        }
                    }
                }
            }
            let small = 1 + round % 20;
            for &i0 in &firsts {
                let x0 = i0 % pw;
                let mut by_window = labels.clone();
                let mut tracer = Tracer::new(&mut by_window, pw, ph);
                tracer.small = small;
                let Some(erased) = tracer.settle_in_window(i0, x0) else {
                    seen[2] += 1;
                    continue;
                };
                let mut by_fill = labels.clone();
                let mut tracer = Tracer::new(&mut by_fill, pw, ph);
                tracer.small = small;
                assert_eq!(
                    erased,
                    tracer.erase_if_small_by_fill(i0),
                    "round {round}, pixel {i0}"
                );
                assert!(
                    by_window == by_fill,
                    "round {round}, pixel {i0}: labels differ"
                );
                seen[usize::from(!erased)] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n > 100), "{seen:?}");
    }

    #[test]
    fn filled_square_and_its_hole() {
        // 3×3 ring: outer border from the top-left pixel down the left side, then the hole.
        let c = find_contours(&img(3, 3, &["###", "#.#", "###"])).unwrap();
        assert_eq!(c.len(), 2);
        // OpenCV's order is the reverse of discovery: the hole (found second) comes first.
        assert_eq!(pts(&c[0]), vec![(0, 1), (1, 0), (2, 1), (1, 2)]);
        assert_eq!(
            pts(&c[1]),
            vec![
                (0, 0),
                (0, 1),
                (0, 2),
                (1, 2),
                (2, 2),
                (2, 1),
                (2, 0),
                (1, 0)
            ]
        );
    }

    #[test]
    fn single_pixel_and_empty() {
        let c = find_contours(&img(1, 1, &["#"])).unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(pts(&c[0]), vec![(0, 0)]);
        assert!(find_contours(&GrayImage::new(0, 5)).unwrap().is_empty());
        assert!(find_contours(&GrayImage::new(4, 4)).unwrap().is_empty());
    }
}
