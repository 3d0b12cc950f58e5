//! Inversion, 255 − v.

use image::GrayImage;

/// Inverts every pixel: `dst = 255 − src`. Matches `cv::bitwise_not` on 8-bit images (and
/// `255 - img`). An involution: `invert(&invert(x)) == x`.
pub fn invert(image: &GrayImage) -> GrayImage {
    super::map_pixels(image, |v| !v)
}
