//! Pre-processing, byte-identical to OpenCV 4.14 on 8-bit gray images.
//!
//! One module per operation; each is a pure function of a [`GrayImage`] and a
//! parameter struct whose `Default` is OpenCV's default (or, where OpenCV has none, the value the
//! seed paper and the ArUco detector use). None of them touches files or threads; invalid
//! parameters give [`Error::InvalidArgument`](crate::Error::InvalidArgument), and every operation
//! accepts any image size, including empty, 1×1 and 1×N images (an empty input gives an empty
//! output).
//!
//! | function | OpenCV |
//! | --- | --- |
//! | [`gray::to_gray`], [`gray::bgr_to_gray`] | `cv::cvtColor(COLOR_BGR2GRAY)` |
//! | [`clahe::clahe`] | `cv::createCLAHE(clip, Size(cols, rows))->apply` |
//! | [`normalize::min_max_normalize`] | `cv::normalize(NORM_MINMAX)` |
//! | [`invert::invert`] | `cv::bitwise_not` (255 − v) |
//! | [`blur::box_blur`] | `cv::blur` (BORDER_REFLECT_101) |
//! | [`threshold::threshold`] | `cv::threshold(THRESH_BINARY / THRESH_BINARY_INV)` |
//! | [`otsu::otsu`] | `cv::threshold(THRESH_OTSU)` |
//! | [`adaptive::adaptive_threshold`] | `cv::adaptiveThreshold(ADAPTIVE_THRESH_MEAN_C)` |
//! | [`methods`] | the seed paper's pipelines |

pub mod adaptive;
mod adaptive_fast;
pub mod blur;
pub mod clahe;
pub mod gray;
pub mod invert;
pub mod methods;
pub mod normalize;
pub mod otsu;
pub mod threshold;

pub(crate) use adaptive::adaptive_threshold_into;
pub use adaptive::{AdaptiveThresholdParams, adaptive_threshold};
pub(crate) use adaptive_fast::AdaptiveScratch;
pub use blur::{BlurParams, box_blur};
pub use clahe::{ClaheParams, clahe};
pub use gray::{bgr_to_gray, rgb_to_gray, to_gray};
pub use invert::invert;
pub(crate) use methods::inverse_threshold_blur_into;
pub use methods::{
    IterativeThreshold, IterativeThresholdParams, MethodClaheParams, inverse_threshold_blur,
    iterative_threshold, method_clahe, method_clahe_owned, method_normalize,
    method_normalize_in_place,
};
pub use normalize::{NormalizeParams, min_max_normalize};
pub use otsu::{OtsuParams, otsu, otsu_level};
pub use threshold::{ThresholdParams, threshold};

use image::GrayImage;

/// A rectangle of a gray image without a copy: `height` rows of `width` bytes, row `y` at
/// `data[y·stride ..]` (the detector searches a window of the frame in place).
#[derive(Debug, Clone, Copy)]
pub(crate) struct GrayView<'a> {
    data: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
}

impl<'a> GrayView<'a> {
    /// The whole image.
    pub(crate) fn of(image: &'a GrayImage) -> Self {
        let (w, h) = (image.width() as usize, image.height() as usize);
        GrayView {
            data: image.as_raw(),
            width: w,
            height: h,
            stride: w,
        }
    }

    /// The `w × h` rectangle at `(x, y)` of `image`; `None` unless it lies inside.
    pub(crate) fn window(image: &'a GrayImage, x: u32, y: u32, w: u32, h: u32) -> Option<Self> {
        let (iw, ih) = image.dimensions();
        if x.checked_add(w)? > iw || y.checked_add(h)? > ih {
            return None;
        }
        let stride = iw as usize;
        let start = y as usize * stride + x as usize;
        let data = if w == 0 || h == 0 {
            &image.as_raw()[..0]
        } else {
            &image.as_raw()[start..start + (h as usize - 1) * stride + w as usize]
        };
        Some(GrayView {
            data,
            width: w as usize,
            height: h as usize,
            stride,
        })
    }

    pub(crate) fn width(&self) -> usize {
        self.width
    }

    pub(crate) fn height(&self) -> usize {
        self.height
    }

    /// Row `y` (`y < height`).
    #[inline]
    pub(crate) fn row(&self, y: usize) -> &'a [u8] {
        &self.data[y * self.stride..y * self.stride + self.width]
    }

    /// A copy as an image of its own.
    pub(crate) fn to_image(self) -> GrayImage {
        let mut px = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            px.extend_from_slice(self.row(y));
        }
        image_from_vec(self.width as u32, self.height as u32, px)
    }
}

/// Wraps row-major pixels into an image. The callers always pass `width * height` bytes; should
/// that ever not hold, a black image of the right size is returned rather than panicking.
pub(crate) fn image_from_vec(width: u32, height: u32, pixels: Vec<u8>) -> GrayImage {
    GrayImage::from_raw(width, height, pixels).unwrap_or_else(|| GrayImage::new(width, height))
}

/// Applies `f` to every pixel (the shape of invert and the fixed thresholds).
pub(crate) fn map_pixels(image: &GrayImage, f: impl Fn(u8) -> u8) -> GrayImage {
    let out: Vec<u8> = image.as_raw().iter().map(|&v| f(v)).collect();
    image_from_vec(image.width(), image.height(), out)
}

/// How a filter reads pixels outside the image (OpenCV's `BorderTypes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Border {
    /// `BORDER_REFLECT_101`: `gfedcb|abcdefgh|gfedcba`.
    Reflect101,
    /// `BORDER_REPLICATE`: `aaaaaa|abcdefgh|hhhhhhh`.
    Replicate,
}

/// Maps a coordinate `p` (possibly outside `0..len`) to the pixel it reads, exactly as
/// `cv::borderInterpolate` (core/src/copy.cpp) does, including the repeated reflection needed when
/// the border is wider than the image. `len` must be at least 1.
pub(crate) fn border_interpolate(p: i64, len: i64, border: Border) -> usize {
    if (0..len).contains(&p) {
        return p as usize;
    }
    match border {
        Border::Replicate => {
            if p < 0 {
                0
            } else {
                (len - 1) as usize
            }
        }
        Border::Reflect101 => {
            if len == 1 {
                return 0;
            }
            // Reflection with period 2 * (len - 1); equivalent to OpenCV's loop.
            let period = 2 * (len - 1);
            let mut q = p.rem_euclid(period);
            if q >= len {
                q = period - q;
            }
            q as usize
        }
    }
}

/// Rounds half to even and saturates to `0..=255`, as `cv::saturate_cast<uchar>(double)` does
/// (`cvRound` is `lrint` under the default rounding mode).
#[inline]
pub(crate) fn saturate_u8_f64(v: f64) -> u8 {
    let r = v.round_ties_even();
    if r.is_nan() {
        0
    } else {
        r.clamp(0.0, 255.0) as u8
    }
}

/// [`saturate_u8_f32`] for `v` known to lie in `[-2^22, 2^22]`, in integer arithmetic after one
/// float addition (vectorises; float-to-int casts with saturation do not on SSE2): the bits of
/// `v + 1.5·2^23` are `0x4B40_0000 + round_half_even(v)` in that range.
#[inline(always)]
pub(crate) fn saturate_u8_small(v: f32) -> u8 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2^23
    let r = (v + MAGIC).to_bits() as i32 - 0x4B40_0000;
    r.clamp(0, 255) as u8
}

/// As [`saturate_u8_f64`] for a float (`cv::saturate_cast<uchar>(float)`, SIMD `v_round` + pack).
#[inline]
pub(crate) fn saturate_u8_f32(v: f32) -> u8 {
    let r = v.round_ties_even();
    if r.is_nan() {
        0
    } else {
        r.clamp(0.0, 255.0) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenCV's loop, for comparison with the closed form.
    fn reference(mut p: i64, len: i64) -> i64 {
        if len == 1 {
            return 0;
        }
        while p < 0 || p >= len {
            if p < 0 {
                p = -p;
            } else {
                p = len - 1 - (p - len) - 1;
            }
        }
        p
    }

    #[test]
    fn reflect101_matches_opencv_loop() {
        for len in 1..12 {
            for p in -40..40 {
                assert_eq!(
                    border_interpolate(p, len, Border::Reflect101) as i64,
                    reference(p, len),
                    "p={p} len={len}"
                );
            }
        }
    }

    #[test]
    fn small_saturation_matches_the_general_one() {
        let mut v = -4000.0f32;
        while v < 4000.0 {
            assert_eq!(saturate_u8_small(v), saturate_u8_f32(v), "{v}");
            v += 0.0625;
        }
        for v in [4194304.0f32, -4194304.0, 255.49998, 255.5, 254.5, 0.5, -0.5] {
            assert_eq!(saturate_u8_small(v), saturate_u8_f32(v), "{v}");
        }
    }

    #[test]
    fn replicate_clamps() {
        assert_eq!(border_interpolate(-5, 4, Border::Replicate), 0);
        assert_eq!(border_interpolate(9, 4, Border::Replicate), 3);
        assert_eq!(border_interpolate(2, 4, Border::Replicate), 2);
    }
}
