//! Soft-evidence verification of a decoded marker on the gray image itself.
//!
//! A candidate that some binarisation decoded as marker `id` is checked against the grey levels
//! it came from: the mean grey level of every cell (border included) is sampled through the
//! candidate's homography, the cells are split into the ones the code says are light and the
//! ones it says are dark, and the split must be
//!
//! * clear: the separation `d′ = (μ_light − μ_dark) / σ_within` (σ pooled over both groups, as in
//!   signal detection's sensitivity index) is at least [`VerifyParams::min_separation`];
//! * consistent: at most [`VerifyParams::max_cell_errors`] cells lie on the wrong side of the
//!   midpoint `(μ_light + μ_dark) / 2`;
//! * unambiguous: no other code of the dictionary (any id, any rotation) explains the cells
//!   nearly as well (its `d′` at least [`VerifyParams::min_margin`] lower).
//!
//! A binarisation reduces each cell to one bit and OpenCV's error correction then accepts codes
//! a few bits away; this test looks at the grey levels of all `(n + 2)²` cells at once, which is
//! what separates a fouled real marker (cells shifted but still ordered) from a pattern of noise
//! that one threshold happened to cut into a valid code.

use crate::Dictionary;
use crate::warp;
use image::GrayImage;

/// Acceptance rule of [`verify_marker`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyParams {
    /// Smallest accepted separation `d′` between light and dark cells.
    pub min_separation: f64,
    /// Most cells allowed on the wrong side of the midpoint.
    pub max_cell_errors: usize,
    /// Smallest accepted lead of the decoded code's `d′` over every other code's.
    pub min_margin: f64,
}

impl Default for VerifyParams {
    fn default() -> Self {
        VerifyParams {
            min_separation: 3.0,
            max_cell_errors: 1,
            min_margin: 1.0,
        }
    }
}

/// What [`verify_marker`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evidence {
    /// `d′` of the decoded code.
    pub separation: f64,
    /// Cells on the wrong side of the midpoint.
    pub cell_errors: usize,
    /// `d′` of the best other code (id and rotation), or `−∞` for a one-code dictionary.
    pub best_other: f64,
}

impl Evidence {
    /// Whether the evidence passes `params`.
    pub fn accepted(&self, params: &VerifyParams) -> bool {
        self.separation >= params.min_separation
            && self.cell_errors <= params.max_cell_errors
            && self.separation - self.best_other >= params.min_margin
    }
}

/// Samples per cell and axis: cell means from a 3 × 3 grid at a quarter, half and three quarters
/// of the cell (away from its edges, where blur mixes neighbouring cells).
const SAMPLES: [f64; 3] = [0.25, 0.5, 0.75];

/// Mean grey level of each of the `side × side` cells (row-major) of the marker whose outer
/// corners are `corners` (marker's top-left first, clockwise), by bilinear interpolation;
/// `None` when the homography is degenerate or a sample falls outside the image.
pub fn cell_means(gray: &GrayImage, corners: &[[f32; 2]; 4], side: usize) -> Option<Vec<f64>> {
    let s = side as f32;
    let h = warp::perspective_transform([[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]], *corners).ok()?;
    let mut out = Vec::with_capacity(side * side);
    for r in 0..side {
        for c in 0..side {
            let mut sum = 0.0;
            for &dy in &SAMPLES {
                for &dx in &SAMPLES {
                    let (u, v) = (c as f64 + dx, r as f64 + dy);
                    let z = h[6] * u + h[7] * v + h[8];
                    if z.abs() < 1e-12 {
                        return None;
                    }
                    let x = (h[0] * u + h[1] * v + h[2]) / z;
                    let y = (h[3] * u + h[4] * v + h[5]) / z;
                    sum += super::edges::sample(gray, x, y)?;
                }
            }
            out.push(sum / (SAMPLES.len() * SAMPLES.len()) as f64);
        }
    }
    Some(out)
}

/// The expected lightness (1 light, 0 dark) of every cell, border included, of marker `id` in
/// `rotation` with a one-cell border: dark border, the code's 1 bits light; all flipped for a
/// light-bordered (inverted) marker.
fn expected_cells(
    dictionary: &Dictionary,
    id: usize,
    rotation: usize,
    light_border: bool,
) -> Vec<u8> {
    let n = dictionary.marker_size();
    let side = n + 2;
    let bits = dictionary.marker_bits(id, rotation);
    let mut out = vec![0u8; side * side];
    for r in 0..n {
        for c in 0..n {
            out[(r + 1) * side + c + 1] = bits[r * n + c];
        }
    }
    if light_border {
        for v in &mut out {
            *v = 1 - *v;
        }
    }
    out
}

/// `d′` and wrong-side cells of `values` split by `expected`.
fn separation(values: &[f64], expected: &[u8]) -> (f64, usize) {
    let (mut s1, mut n1, mut s0, mut n0) = (0.0, 0usize, 0.0, 0usize);
    for (&v, &e) in values.iter().zip(expected) {
        if e == 1 {
            s1 += v;
            n1 += 1;
        } else {
            s0 += v;
            n0 += 1;
        }
    }
    if n1 == 0 || n0 == 0 {
        return (f64::NEG_INFINITY, values.len());
    }
    let (m1, m0) = (s1 / n1 as f64, s0 / n0 as f64);
    let mut ss = 0.0;
    let mut errors = 0;
    let mid = 0.5 * (m1 + m0);
    for (&v, &e) in values.iter().zip(expected) {
        let m = if e == 1 { m1 } else { m0 };
        ss += (v - m) * (v - m);
        if (e == 1) != (v > mid) {
            errors += 1;
        }
    }
    let dof = (values.len() - 2).max(1) as f64;
    // One grey level of spread at least: a noise-free synthetic marker has none.
    let sigma = (ss / dof).sqrt().max(1.0);
    ((m1 - m0) / sigma, errors)
}

/// The evidence on `gray` that `corners` (the marker's top-left first) hold marker `id` of
/// `dictionary` (one-cell border), dark-bordered or, with `light_border`, light-bordered; `None`
/// when its cells cannot be sampled (degenerate or partly outside the image).
pub fn verify_marker(
    gray: &GrayImage,
    corners: &[[f32; 2]; 4],
    dictionary: &Dictionary,
    id: usize,
    light_border: bool,
) -> Option<Evidence> {
    let side = dictionary.marker_size() + 2;
    let values = cell_means(gray, corners, side)?;
    let (sep, errors) = separation(&values, &expected_cells(dictionary, id, 0, light_border));
    let mut best_other = f64::NEG_INFINITY;
    for other in 0..dictionary.len() {
        for rotation in 0..4 {
            if other == id && rotation == 0 {
                continue;
            }
            let expected = expected_cells(dictionary, other, rotation, light_border);
            best_other = best_other.max(separation(&values, &expected).0);
        }
    }
    Some(Evidence {
        separation: sep,
        cell_errors: errors,
        best_other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;

    /// Marker `id` drawn at `cell` pixels per cell with `margin` pixels of quiet zone; grey
    /// levels `dark` / `light`.
    fn draw(
        dict: &Dictionary,
        id: usize,
        cell: u32,
        margin: u32,
        dark: u8,
        light: u8,
    ) -> GrayImage {
        let side = dict.marker_size() as u32 + 2;
        let size = side * cell + 2 * margin;
        let expected = expected_cells(dict, id, 0, false);
        GrayImage::from_fn(size, size, |x, y| {
            if x < margin || y < margin || x >= margin + side * cell || y >= margin + side * cell {
                return image::Luma([light]);
            }
            let (c, r) = ((x - margin) / cell, (y - margin) / cell);
            image::Luma([if expected[(r * side + c) as usize] == 1 {
                light
            } else {
                dark
            }])
        })
    }

    fn outer_corners(dict: &Dictionary, cell: u32, margin: u32) -> [[f32; 2]; 4] {
        // Pixel centres at integers: the marker's outer edge lies half a pixel before its first
        // pixel centre.
        let side = (dict.marker_size() as u32 + 2) * cell;
        let (a, b) = (margin as f32 - 0.5, (margin + side) as f32 - 0.5);
        [[a, a], [b, a], [b, b], [a, b]]
    }

    #[test]
    fn a_drawn_marker_verifies_and_other_ids_do_not() {
        let dict = PredefinedDictionary::from_name("4x4_50").unwrap().get();
        let img = draw(dict, 7, 10, 20, 40, 200);
        let corners = outer_corners(dict, 10, 20);
        let params = VerifyParams::default();
        let e = verify_marker(&img, &corners, dict, 7, false).unwrap();
        assert!(e.accepted(&params), "{e:?}");
        assert_eq!(e.cell_errors, 0);
        for other in [0, 6, 8, 49] {
            let e = verify_marker(&img, &corners, dict, other, false).unwrap();
            assert!(!e.accepted(&params), "id {other}: {e:?}");
        }
        // The wrong polarity explains nothing.
        let e = verify_marker(&img, &corners, dict, 7, true).unwrap();
        assert!(!e.accepted(&params), "{e:?}");
        // Rotated corners (the marker's top-left not first) are another code.
        let turned = [corners[1], corners[2], corners[3], corners[0]];
        assert!(
            !verify_marker(&img, &turned, dict, 7, false)
                .unwrap()
                .accepted(&params)
        );
    }

    #[test]
    fn low_contrast_still_verifies_but_flat_noise_does_not() {
        let dict = PredefinedDictionary::from_name("4x4_50").unwrap().get();
        // Eight grey levels between dark and light: below adaptiveThreshConstant's reach.
        let img = draw(dict, 3, 8, 16, 120, 128);
        let corners = outer_corners(dict, 8, 16);
        assert!(
            verify_marker(&img, &corners, dict, 3, false)
                .unwrap()
                .accepted(&VerifyParams::default())
        );
        let flat = GrayImage::from_pixel(img.width(), img.height(), image::Luma([90]));
        let e = verify_marker(&flat, &corners, dict, 3, false).unwrap();
        assert!(!e.accepted(&VerifyParams::default()), "{e:?}");
    }

    #[test]
    fn outside_the_image_is_none() {
        let dict = PredefinedDictionary::from_name("4x4_50").unwrap().get();
        let img = GrayImage::new(20, 20);
        let corners = [[-5.0, -5.0], [30.0, -5.0], [30.0, 30.0], [-5.0, 30.0]];
        assert!(verify_marker(&img, &corners, dict, 0, false).is_none());
    }
}
