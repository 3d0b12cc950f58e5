//! Chroma upsampling as libjpeg-turbo's `jinit_upsampler` (jdsample.c) chooses it with
//! `do_fancy_upsampling` on (the default, and OpenCV does not change it):
//!
//! | component : image | method |
//! | --- | --- |
//! | same size | none |
//! | ½ wide, > 2 samples wide | `h2v1_fancy_upsample`: each output is ¾ of the nearer and ¼ of the further input sample, rounding `+1`/`+2` alternately |
//! | ½ tall | `h1v2_fancy_upsample`: the same vertically (bias 1 above, 2 below) |
//! | ½ wide and ½ tall, > 2 samples wide | `h2v2_fancy_upsample`: the triangle filter in both directions (9/16, 3/16, 3/16, 1/16), `+8`/`+7` |
//! | ½ wide, ≤ 2 samples wide (either height) | box (`h2v1_upsample`, `h2v2_upsample`) |
//! | any other integral ratio (4:1:1, …) | box (`int_upsample`) |
//!
//! The rows above the first and below the last are copies of them (jdmainct.c's context rows:
//! `make_funny_pointers`, `set_bottom_pointers` duplicate the last *real* row); the first and last
//! columns use themselves as the missing neighbour.

use super::JpegError;

/// A decoded component plane: `stride × rows` samples, of which `width × height`
/// (the component's `downsampled_width/height`) are real.
pub(crate) struct Plane {
    pub(crate) data: Vec<u8>,
    pub(crate) stride: usize,
    pub(crate) width: usize,
    pub(crate) height: usize,
}

impl Plane {
    /// The `width × height` samples, row after row: each row moved down to its place in the
    /// same buffer (a row never moves up, so it is read before anything overwrites it).
    pub(crate) fn into_rows(mut self) -> Vec<u8> {
        let (w, s) = (self.width, self.stride);
        if s != w {
            for y in 1..self.height {
                self.data.copy_within(y * s..y * s + w, y * w);
            }
        }
        self.data.truncate(w * self.height);
        // Narrow images pad most of each row (a 1-pixel column keeps 1 byte of 8): do not hold
        // the padding for the image's lifetime.
        if self.data.capacity() > 2 * self.data.len() {
            self.data.shrink_to_fit();
        }
        self.data
    }

    #[inline(always)]
    pub(crate) fn row(&self, y: usize) -> &[u8] {
        &self.data[y * self.stride..y * self.stride + self.width]
    }
}

/// How one component becomes full size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Method {
    Full,
    H2V1Fancy,
    H1V2Fancy,
    H2V2Fancy,
    /// Box: each sample repeated `h × v` times.
    Box(usize, usize),
}

/// The method for a component of sampling `(h, v)` in a frame of maximum `(max_h, max_v)`, whose
/// plane is `width` samples wide.
pub(crate) fn method(
    h: usize,
    v: usize,
    max_h: usize,
    max_v: usize,
    width: usize,
) -> Result<Method, JpegError> {
    if !max_h.is_multiple_of(h) || !max_v.is_multiple_of(v) {
        return Err(JpegError::Unsupported(format!(
            "fractional sampling ({h}x{v} of {max_h}x{max_v})"
        )));
    }
    let (eh, ev) = (max_h / h, max_v / v);
    Ok(match (eh, ev) {
        (1, 1) => Method::Full,
        (2, 1) if width > 2 => Method::H2V1Fancy,
        (1, 2) => Method::H1V2Fancy,
        (2, 2) if width > 2 => Method::H2V2Fancy,
        _ => Method::Box(eh, ev),
    })
}

/// Writes output row `y` of the component, upsampled, into `out`, which holds at least
/// [`padded_width`] samples; the first `image width` of them are the row, the rest scratch.
/// `sums` is scratch for the column sums of the two-dimensional filter.
#[inline(always)]
pub(crate) fn row(plane: &Plane, method: Method, y: usize, out: &mut [u8], sums: &mut Vec<u16>) {
    let last = plane.height - 1;
    match method {
        Method::Full => out[..plane.width].copy_from_slice(plane.row(y)),
        Method::Box(eh, ev) => {
            let src = plane.row(y / ev);
            for (chunk, &v) in out.chunks_exact_mut(eh).zip(src) {
                chunk.fill(v);
            }
        }
        Method::H2V1Fancy => h2v1(plane.row(y), out),
        Method::H1V2Fancy => {
            let i = y / 2;
            let (far, bias) = if y.is_multiple_of(2) {
                (plane.row(i.saturating_sub(1)), 1)
            } else {
                (plane.row((i + 1).min(last)), 2)
            };
            for ((o, &a), &b) in out.iter_mut().zip(plane.row(i)).zip(far) {
                *o = ((u16::from(a) * 3 + u16::from(b) + bias) >> 2) as u8;
            }
        }
        Method::H2V2Fancy => {
            let i = y / 2;
            let far = if y.is_multiple_of(2) {
                i.saturating_sub(1)
            } else {
                (i + 1).min(last)
            };
            sums.clear();
            sums.extend(
                plane
                    .row(i)
                    .iter()
                    .zip(plane.row(far))
                    .map(|(&a, &b)| u16::from(a) * 3 + u16::from(b)),
            );
            h2v2(sums, out);
        }
    }
}

/// How many samples [`row`] may write for an image `width` wide: whole groups of up to 4.
pub(crate) fn padded_width(width: usize) -> usize {
    width + 4
}

/// `h2v1_fancy_upsample` for one row of `n > 2` samples into `2n` outputs: sample `2j` is
/// `(3·s[j] + s[j−1] + 1) >> 2`, sample `2j+1` is `(3·s[j] + s[j+1] + 2) >> 2`; the end samples
/// are copied.
#[inline(always)]
fn h2v1(src: &[u8], out: &mut [u8]) {
    let n = src.len();
    let out = &mut out[..2 * n];
    out[0] = src[0];
    out[2 * n - 1] = src[n - 1];
    out[1] = ((u16::from(src[0]) * 3 + u16::from(src[1]) + 2) >> 2) as u8;
    out[2 * n - 2] = ((u16::from(src[n - 1]) * 3 + u16::from(src[n - 2]) + 1) >> 2) as u8;
    for (o, w) in out[2..2 * n - 2].chunks_exact_mut(2).zip(src.windows(3)) {
        let c = u16::from(w[1]) * 3;
        o[0] = ((c + u16::from(w[0]) + 1) >> 2) as u8;
        o[1] = ((c + u16::from(w[2]) + 2) >> 2) as u8;
    }
}

/// `h2v2_fancy_upsample` for one output row from the column sums `3·nearer + further` of
/// `n > 2` samples: `(3·c[j] + c[j∓1] + 8 | 7) >> 4`, the ends `(4·c + 8 | 7) >> 4`.
#[inline(always)]
fn h2v2(sums: &[u16], out: &mut [u8]) {
    let n = sums.len();
    let out = &mut out[..2 * n];
    out[0] = ((sums[0] * 4 + 8) >> 4) as u8;
    out[1] = ((sums[0] * 3 + sums[1] + 7) >> 4) as u8;
    out[2 * n - 2] = ((sums[n - 1] * 3 + sums[n - 2] + 8) >> 4) as u8;
    out[2 * n - 1] = ((sums[n - 1] * 4 + 7) >> 4) as u8;
    for (o, w) in out[2..2 * n - 2].chunks_exact_mut(2).zip(sums.windows(3)) {
        let c = w[1] * 3;
        o[0] = ((c + w[0] + 8) >> 4) as u8;
        o[1] = ((c + w[2] + 7) >> 4) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `into_rows` gives the rows `row` reads, for planes padded to whole blocks (and not).
    #[test]
    fn into_rows_is_the_rows_in_order() {
        for (width, height, stride, rows) in [
            (1, 1, 8, 8),
            (5, 3, 8, 8),
            (16, 9, 16, 16),
            (13, 17, 24, 24),
        ] {
            let data: Vec<u8> = (0..stride * rows).map(|i| (i * 37 % 251) as u8).collect();
            let plane = Plane {
                data,
                stride,
                width,
                height,
            };
            let want: Vec<u8> = (0..height).flat_map(|y| plane.row(y).to_vec()).collect();
            assert_eq!(
                plane.into_rows(),
                want,
                "{width}x{height} in {stride}x{rows}"
            );
        }
    }

    #[test]
    fn methods_follow_jinit_upsampler() {
        assert_eq!(method(1, 1, 1, 1, 5).unwrap(), Method::Full);
        assert_eq!(method(1, 1, 2, 1, 3).unwrap(), Method::H2V1Fancy);
        assert_eq!(method(1, 1, 2, 1, 2).unwrap(), Method::Box(2, 1));
        assert_eq!(method(1, 1, 1, 2, 1).unwrap(), Method::H1V2Fancy);
        assert_eq!(method(1, 1, 2, 2, 3).unwrap(), Method::H2V2Fancy);
        assert_eq!(method(1, 1, 2, 2, 1).unwrap(), Method::Box(2, 2));
        assert_eq!(method(1, 1, 4, 1, 40).unwrap(), Method::Box(4, 1));
        assert!(method(2, 1, 3, 1, 40).is_err());
    }

    #[test]
    fn h2v1_weights_and_ends() {
        let src = [0u8, 100, 200];
        let mut out = [0u8; 6];
        h2v1(&src, &mut out);
        // 0 | (0·3+100+2)>>2=25 | (300+0+1)>>2=75 | (300+200+2)>>2=125 | (600+100+1)>>2=175 | 200
        assert_eq!(out, [0, 25, 75, 125, 175, 200]);
    }

    #[test]
    fn h2v2_of_a_flat_field_is_flat() {
        let sums = [77u16 * 4; 9];
        let mut out = [0u8; 18];
        h2v2(&sums, &mut out);
        assert!(out.iter().all(|&v| v == 77));
    }
}
