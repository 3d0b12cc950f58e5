//! The seed paper's pre-processing pipelines for underwater 3D markers.
//!
//! * [`method_clahe`]: CLAHE (clip 2.0, 8×8) → invert → normalize 0..255 → blur 3×3;
//! * [`method_normalize`]: normalize 0..255 → invert;
//! * [`iterative_threshold`]: for `t = 0, 5, …, 255`, inverse threshold at `t`, then blur 3×3 —
//!   one binarised image per `t`, for the detector to choose from.
//!
//! Each step is the corresponding OpenCV call, so each pipeline equals the same chain of OpenCV
//! calls byte for byte.

use super::{
    BlurParams, ClaheParams, NormalizeParams, box_blur, clahe, invert, min_max_normalize,
    threshold::threshold_at,
};
use crate::Error;
use image::GrayImage;

/// Parameters of [`method_clahe`] (the paper's values by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodClaheParams {
    /// The CLAHE step's parameters (default clip 2.0, 8×8 tiles).
    pub clahe: ClaheParams,
}

impl Default for MethodClaheParams {
    fn default() -> Self {
        MethodClaheParams {
            clahe: ClaheParams {
                clip_limit: 2.0,
                tiles_x: 8,
                tiles_y: 8,
            },
        }
    }
}

/// `blur(normalize(255 − clahe(src), 0, 255, NORM_MINMAX), 3×3)`.
pub fn method_clahe(image: &GrayImage, params: &MethodClaheParams) -> Result<GrayImage, Error> {
    let c = clahe(image, &params.clahe)?;
    let n = min_max_normalize(&invert(&c), &NormalizeParams::default())?;
    box_blur(&n, &BlurParams::default())
}

/// `255 − normalize(src, 0, 255, NORM_MINMAX)`.
pub fn method_normalize(image: &GrayImage) -> GrayImage {
    match min_max_normalize(image, &NormalizeParams::default()) {
        Ok(n) => invert(&n),
        // The default range is finite, so normalisation cannot fail.
        Err(_) => invert(image),
    }
}

/// Parameters of [`iterative_threshold`] (the paper's sweep by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IterativeThresholdParams {
    /// First threshold.
    pub start: u8,
    /// Step between thresholds (≥ 1).
    pub step: u8,
    /// Last threshold included if reached (`start + k·step ≤ end`).
    pub end: u8,
    /// Blur kernel applied after each threshold (3×3).
    pub blur: BlurParams,
}

impl Default for IterativeThresholdParams {
    fn default() -> Self {
        IterativeThresholdParams {
            start: 0,
            step: 5,
            end: 255,
            blur: BlurParams::default(),
        }
    }
}

/// The iterative-threshold sweep as a lazy iterator of `(t, blur(threshold_inv(src, t)))`:
/// `cv::threshold(src, b, t, 255, THRESH_BINARY_INV)` then `cv::blur(b, b, Size(3, 3))` for
/// each `t`. Each image is computed when the iterator reaches it.
pub fn iterative_threshold<'a>(
    image: &'a GrayImage,
    params: &IterativeThresholdParams,
) -> Result<IterativeThreshold<'a>, Error> {
    if params.step == 0 {
        return Err(Error::InvalidArgument(
            "iterative threshold step must be at least 1".into(),
        ));
    }
    // Validates the kernel once, so that next() cannot fail.
    box_blur(&GrayImage::new(1, 1), &params.blur)?;
    Ok(IterativeThreshold {
        image,
        params: *params,
        next: (params.start <= params.end).then_some(params.start),
    })
}

/// Iterator returned by [`iterative_threshold`].
#[derive(Debug, Clone)]
pub struct IterativeThreshold<'a> {
    image: &'a GrayImage,
    params: IterativeThresholdParams,
    next: Option<u8>,
}

impl Iterator for IterativeThreshold<'_> {
    type Item = (u8, GrayImage);

    fn next(&mut self) -> Option<Self::Item> {
        let t = self.next?;
        self.next = t
            .checked_add(self.params.step)
            .filter(|&n| n <= self.params.end);
        let binary = threshold_at(self.image, i32::from(t), true);
        let blurred = box_blur(&binary, &self.params.blur).unwrap_or(binary);
        Some((t, blurred))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = match self.next {
            None => 0,
            Some(t) => usize::from((self.params.end - t) / self.params.step) + 1,
        };
        (n, Some(n))
    }
}

impl ExactSizeIterator for IterativeThreshold<'_> {}
