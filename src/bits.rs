//! Marker bit extraction and identification, bit for bit as OpenCV 4.14's `ArucoDetector`
//! (objdetect/src/aruco/aruco_detector.cpp and aruco_dictionary.cpp).
//!
//! For one candidate quad the detector
//! 1. removes the perspective: the quad is mapped onto a canonical square of
//!    `(markerSize + 2·markerBorderBits) · perspectiveRemovePixelPerCell` pixels with
//!    nearest-neighbour sampling ([`canonical_image`], `crate::warp`);
//! 2. measures, per cell, the ratio of white pixels after Otsu thresholding, skipping a margin of
//!    `int(perspectiveRemoveIgnoredMarginPerCell · cellSize)` pixels; when the standard deviation
//!    of the canonical image (minus half a cell on each side) is below `minOtsuStdDev` every cell
//!    is white or black by the mean instead ([`cell_pixel_ratio`], `_extractCellPixelRatio`);
//! 3. counts border cells that are not black (and, for inverted markers, not white)
//!    ([`border_errors`], `_getBorderErrors`);
//! 4. looks the inner cells up in the dictionary, trying the four rotations, accepting the first
//!    marker within `int(maxCorrectionBits · errorCorrectionRate)` wrong cells ([`identify`],
//!    `Dictionary::identify` with `CellBitMasks`);
//! 5. rotates the corners so that the first is the marker's own top-left
//!    ([`correct_corner_position`]).
//!
//! [`identify_candidate`] composes the steps as `_identifyOneCandidate` does.

use image::GrayImage;

use crate::warp;
use crate::{Dictionary, Error};

/// The `DetectorParameters` fields that bit extraction and identification read, with OpenCV
/// 4.14's defaults and C++ types (`float` fields are `f32`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BitParams {
    /// `markerBorderBits` (int, default 1): width of the black border, in cells.
    pub marker_border_bits: u32,
    /// `perspectiveRemovePixelPerCell` (int, default 4): side of one cell in the canonical image.
    pub perspective_remove_pixel_per_cell: u32,
    /// `perspectiveRemoveIgnoredMarginPerCell` (double, default 0.13): fraction of a cell's side
    /// ignored on each side when counting its white pixels; in `[0, 0.5]`.
    pub perspective_remove_ignored_margin_per_cell: f64,
    /// `minOtsuStdDev` (double, default 5.0): below this standard deviation the canonical image
    /// is taken as uniform and Otsu is skipped.
    pub min_otsu_std_dev: f64,
    /// `maxErroneousBitsInBorderRate` (double, default 0.35): at most
    /// `int(markerSize² · rate)` border cells may be wrong.
    pub max_erroneous_bits_in_border_rate: f64,
    /// `validBitIdThreshold` (float, default 0.49): a cell counts as white (not black) when its
    /// white ratio exceeds this, as black (not white) when it is below `1 − threshold`.
    pub valid_bit_id_threshold: f32,
    /// `errorCorrectionRate` (double, default 0.6): fraction of the dictionary's
    /// `maxCorrectionBits` that may be corrected.
    pub error_correction_rate: f64,
    /// `detectInvertedMarker` (bool, default false): also accept white-bordered markers.
    pub detect_inverted_marker: bool,
}

impl Default for BitParams {
    fn default() -> Self {
        BitParams {
            marker_border_bits: 1,
            perspective_remove_pixel_per_cell: 4,
            perspective_remove_ignored_margin_per_cell: 0.13,
            min_otsu_std_dev: 5.0,
            max_erroneous_bits_in_border_rate: 0.35,
            valid_bit_id_threshold: 0.49,
            error_correction_rate: 0.6,
            detect_inverted_marker: false,
        }
    }
}

/// The largest canonical image side accepted (OpenCV's `remap` requires sizes below `SHRT_MAX`).
const MAX_CANONICAL_SIDE: u64 = i16::MAX as u64 - 1;

impl BitParams {
    /// Checks the ranges OpenCV asserts (`markerBorderBits > 0`, `perspectiveRemovePixelPerCell >
    /// 0`, `0 ≤ perspectiveRemoveIgnoredMarginPerCell ≤ 0.5`, `minOtsuStdDev ≥ 0`) and that the
    /// rates are not NaN.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |m: String| Err(Error::InvalidArgument(m));
        if self.marker_border_bits == 0 {
            return bad("markerBorderBits must be at least 1".into());
        }
        if self.perspective_remove_pixel_per_cell == 0 {
            return bad("perspectiveRemovePixelPerCell must be at least 1".into());
        }
        let margin = self.perspective_remove_ignored_margin_per_cell;
        if !(0.0..=0.5).contains(&margin) {
            return bad(format!(
                "perspectiveRemoveIgnoredMarginPerCell must be in [0, 0.5], got {margin}"
            ));
        }
        if self.min_otsu_std_dev.is_nan() || self.min_otsu_std_dev < 0.0 {
            return bad(format!(
                "minOtsuStdDev must be at least 0, got {}",
                self.min_otsu_std_dev
            ));
        }
        for (name, v) in [
            (
                "maxErroneousBitsInBorderRate",
                self.max_erroneous_bits_in_border_rate,
            ),
            ("validBitIdThreshold", self.valid_bit_id_threshold as f64),
            ("errorCorrectionRate", self.error_correction_rate),
        ] {
            if v.is_nan() {
                return bad(format!("{name} must be a number, got NaN"));
            }
        }
        Ok(())
    }

    /// Cells per side of the canonical image, `markerSize + 2·markerBorderBits`, and its side in
    /// pixels; errors when the marker size is 0 or the image would be too large.
    fn canonical_size(&self, marker_size: usize) -> Result<(usize, usize), Error> {
        if marker_size == 0 {
            return Err(Error::InvalidArgument(
                "marker size must be at least 1".into(),
            ));
        }
        let cells = marker_size as u64 + 2 * self.marker_border_bits as u64;
        let side = cells * self.perspective_remove_pixel_per_cell as u64;
        if side > MAX_CANONICAL_SIDE {
            return Err(Error::InvalidArgument(format!(
                "canonical marker image of {cells} cells × {} px per cell is too large (at most {MAX_CANONICAL_SIDE} px)",
                self.perspective_remove_pixel_per_cell
            )));
        }
        Ok((cells as usize, side as usize))
    }
}

/// The canonical square's corners for a side of `side` pixels: `(0, 0)`, `(side−1, 0)`,
/// `(side−1, side−1)`, `(0, side−1)`, as `_extractCellPixelRatio` builds them.
pub fn canonical_corners(side: usize) -> [[f32; 2]; 4] {
    let s = side as f32 - 1.0;
    [[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]]
}

/// The perspective-free image of the candidate `corners` (top-left, top-right, bottom-right,
/// bottom-left in the candidate's order) and the matrix that maps the image onto it:
/// `getPerspectiveTransform(corners, canonical_corners(side))` then
/// `warpPerspective(image, …, Size(side, side), INTER_NEAREST)`, with
/// `side = (markerSize + 2·markerBorderBits) · perspectiveRemovePixelPerCell`.
pub fn canonical_image(
    image: &GrayImage,
    corners: &[[f32; 2]; 4],
    marker_size: usize,
    params: &BitParams,
) -> Result<(GrayImage, [f64; 9]), Error> {
    params.validate()?;
    let (_, side) = params.canonical_size(marker_size)?;
    let m = warp::perspective_transform(*corners, canonical_corners(side))?;
    Ok((
        warp::warp_perspective_nearest(image, &m, side as u32, side as u32),
        m,
    ))
}

/// Per-cell white ratios of a candidate, with the statistics OpenCV computed on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct CellRatios {
    /// Cells per side, border included (`markerSize + 2·markerBorderBits`).
    pub side: usize,
    /// `side × side` ratios of white pixels, row-major (OpenCV's `cellPixelRatio`, CV_32F).
    pub ratios: Vec<f32>,
    /// Mean of the canonical image without half a cell on each side (`meanStdDev`).
    pub mean: f64,
    /// Its standard deviation (population, as `meanStdDev`).
    pub std_dev: f64,
    /// Otsu's level on the whole canonical image; `None` when the standard deviation is below
    /// `minOtsuStdDev` and the ratios are all 1 (mean above 127) or all 0.
    pub otsu_level: Option<u8>,
}

impl CellRatios {
    /// The inner `markerSize × markerSize` ratios (without `border` cells on each side), row-major.
    pub fn inner(&self, border: usize) -> Vec<f32> {
        let n = self.side.saturating_sub(2 * border);
        let mut out = Vec::with_capacity(n * n);
        for row in self.ratios.chunks_exact(self.side).skip(border).take(n) {
            out.extend_from_slice(&row[border..border + n]);
        }
        out
    }
}

/// `_extractCellPixelRatio`: the ratio of white pixels in each cell of the candidate, border
/// cells included.
///
/// The canonical image is [`canonical_image`]. Its centre region (without `cellSize / 2` pixels
/// on each side) gives `mean` and `std_dev` (`meanStdDev`: integer sums, `mean = Σv · (1/N)`,
/// `σ = √max(Σv² · (1/N) − mean², 0)`). If `σ < minOtsuStdDev` every ratio is 1 when
/// `mean > 127`, else 0. Otherwise the whole canonical image is thresholded at Otsu's level `t`
/// (`THRESH_BINARY | THRESH_OTSU`, white = `v > t`; the level equals
/// `imageproc::contrast::otsu_level`, which matches OpenCV's IPP Otsu on every tested case) and
/// each cell's ratio is `count / (float)area` in `f32` over the cell shrunk by
/// `int(perspectiveRemoveIgnoredMarginPerCell · cellSize)` pixels on each side.
pub fn cell_pixel_ratio(
    image: &GrayImage,
    corners: &[[f32; 2]; 4],
    marker_size: usize,
    params: &BitParams,
) -> Result<CellRatios, Error> {
    let (canonical, _) = canonical_image(image, corners, marker_size, params)?;
    let (cells, _) = params.canonical_size(marker_size)?;
    Ok(ratios_of_canonical(&canonical, cells, params))
}

/// Step 2 of [`cell_pixel_ratio`] on an existing canonical image of `cells × cells` cells.
fn ratios_of_canonical(canonical: &GrayImage, cells: usize, params: &BitParams) -> CellRatios {
    let cell = params.perspective_remove_pixel_per_cell as usize;
    let side = cells * cell;
    let px = canonical.as_raw();
    let (mean, std_dev) = mean_std_dev(px, side, cell / 2);
    let ratios;
    let otsu_level;
    if std_dev < params.min_otsu_std_dev {
        let v = if mean > 127.0 { 1.0 } else { 0.0 };
        ratios = vec![v; cells * cells];
        otsu_level = None;
    } else {
        let t = imageproc::contrast::otsu_level(canonical);
        otsu_level = Some(t);
        let margin = (params.perspective_remove_ignored_margin_per_cell * cell as f64) as usize;
        let inner = cell - 2 * margin;
        let area = (inner * inner) as f32;
        let mut r = Vec::with_capacity(cells * cells);
        for cy in 0..cells {
            for cx in 0..cells {
                let x0 = cx * cell + margin;
                let y0 = cy * cell + margin;
                let mut count = 0u32;
                for row in px[y0 * side..].chunks_exact(side).take(inner) {
                    count += row[x0..x0 + inner].iter().filter(|&&v| v > t).count() as u32;
                }
                r.push(count as f32 / area);
            }
        }
        ratios = r;
    }
    CellRatios {
        side: cells,
        ratios,
        mean,
        std_dev,
        otsu_level,
    }
}

/// `meanStdDev` of the `side × side` image without `cut` pixels on each side.
fn mean_std_dev(px: &[u8], side: usize, cut: usize) -> (f64, f64) {
    let (mut sum, mut sq) = (0u64, 0u64);
    let w = side - 2 * cut;
    for row in px.chunks_exact(side).skip(cut).take(w) {
        for &v in &row[cut..cut + w] {
            sum += v as u64;
            sq += v as u64 * v as u64;
        }
    }
    let n = (w * w) as u64;
    let scale = if n > 0 { 1.0 / n as f64 } else { 0.0 };
    let mean = sum as f64 * scale;
    let var = sq as f64 * scale - mean * mean;
    (mean, var.max(0.0).sqrt())
}

/// Wrong border cells of a candidate (`_getBorderErrors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BorderErrors {
    /// Border cells with ratio `> validBitIdThreshold` (not black): errors of a normal marker.
    pub black: u32,
    /// Border cells with ratio `< 1 − validBitIdThreshold` (not white): errors of an inverted one.
    pub white: u32,
}

/// Counts the border cells (`border` cells wide) of `cells` that contradict a black border and
/// those that contradict a white one, as `_getBorderErrors` (the threshold `1 − t` in `f32`).
pub fn border_errors(
    cells: &CellRatios,
    border: usize,
    valid_bit_id_threshold: f32,
) -> Result<BorderErrors, Error> {
    let side = cells.side;
    if border == 0 || 2 * border >= side || cells.ratios.len() != side * side {
        return Err(Error::InvalidArgument(format!(
            "border_errors: {side} × {side} cells with {} ratios cannot have a border of {border}",
            cells.ratios.len()
        )));
    }
    let inv = 1.0f32 - valid_bit_id_threshold;
    let mut e = BorderErrors { black: 0, white: 0 };
    let mut count = |r: f32| {
        if r > valid_bit_id_threshold {
            e.black += 1;
        }
        if r < inv {
            e.white += 1;
        }
    };
    for (y, row) in cells.ratios.chunks_exact(side).enumerate() {
        if y < border || y >= side - border {
            row.iter().for_each(|&r| count(r));
        } else {
            row[..border].iter().for_each(|&r| count(r));
            row[side - border..].iter().for_each(|&r| count(r));
        }
    }
    Ok(e)
}

/// A dictionary match: the marker id and the rotation of the dictionary's `bytesList` that the
/// observed cells equal (the rotation `correct_corner_position` undoes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Match {
    /// Marker id in the dictionary.
    pub id: usize,
    /// 0..4: `bytesList` rotation matched.
    pub rotation: u8,
}

/// OpenCV's `CellBitMasks`: the inner cells as two bit masks packed like `bytesList`
/// (row-major, most significant bit first, the last byte's bits in its low end):
/// `not0` = ratio `> t` (the cell is not black), `not1` = ratio `< 1 − t` (not white). The
/// bytes are held in 64-bit words (eight bytes per word, big-endian) so that a distance is a few
/// word operations; the packing does not change which bits are compared.
struct CellBitMasks {
    nbytes: usize,
    not0: Vec<u64>,
    not_xor: Vec<u64>,
}

/// `bytes` as big-endian 64-bit words, the last one padded with zero bytes.
fn words(bytes: &[u8]) -> impl Iterator<Item = u64> + '_ {
    bytes
        .chunks(8)
        .map(|c| c.iter().fold(0u64, |w, &b| (w << 8) | b as u64))
}

impl CellBitMasks {
    fn new(inner: &[f32], n: usize, threshold: f32) -> Self {
        let nbytes = (n * n).div_ceil(8);
        let mut not0 = vec![0u8; nbytes];
        let mut not1 = vec![0u8; nbytes];
        let inv = 1.0f32 - threshold;
        let (mut b0, mut b1, mut bit, mut byte) = (0u8, 0u8, 0, 0);
        for &r in &inner[..n * n] {
            b0 = (b0 << 1) | (r > threshold) as u8;
            b1 = (b1 << 1) | (r < inv) as u8;
            bit += 1;
            if bit == 8 {
                not0[byte] = b0;
                not1[byte] = b1;
                (b0, b1, bit) = (0, 0, 0);
                byte += 1;
            }
        }
        if bit != 0 {
            not0[byte] = b0;
            not1[byte] = b1;
        }
        let not_xor: Vec<u8> = not0.iter().zip(&not1).map(|(a, b)| a ^ b).collect();
        CellBitMasks {
            nbytes,
            not0: words(&not0).collect(),
            not_xor: words(&not_xor).collect(),
        }
    }

    /// Wrong cells against one packed rotation: a cell is wrong when the code bit is 0 and the
    /// cell is not black, or the bit is 1 and the cell is not white, i.e.
    /// `popcount(not0 ^ ((not0 ^ not1) & code))`.
    #[inline]
    fn distance(&self, code: &[u8]) -> u32 {
        if let ([a], [x]) = (self.not0.as_slice(), self.not_xor.as_slice()) {
            // Up to 8 × 8 cells: one word.
            let c = code.iter().fold(0u64, |w, &b| (w << 8) | b as u64);
            return (a ^ (x & c)).count_ones();
        }
        self.not0
            .iter()
            .zip(&self.not_xor)
            .zip(words(code))
            .map(|((&a, &x), c)| (a ^ (x & c)).count_ones())
            .sum()
    }

    /// Smallest distance to marker `id` over the first `rotations` rotations and the first
    /// rotation reaching it (stopping at a perfect match), as `hammingDistanceToId`.
    fn distance_to_id(&self, dictionary: &Dictionary, id: usize, rotations: usize) -> (u32, u8) {
        let row = dictionary.bytes_list_row(id);
        let mut best = (dictionary.marker_size() * dictionary.marker_size()) as u32 + 1;
        let mut rotation = 0u8;
        for (r, code) in row.chunks_exact(self.nbytes).take(rotations).enumerate() {
            let d = self.distance(code);
            if d < best {
                best = d;
                rotation = r as u8;
                if d == 0 {
                    break;
                }
            }
        }
        (best, rotation)
    }
}

fn check_inner(dictionary: &Dictionary, inner: &[f32]) -> Result<usize, Error> {
    let n = dictionary.marker_size();
    if inner.len() != n * n {
        return Err(Error::InvalidArgument(format!(
            "{} has {n} × {n} bits, got {} cell ratios",
            dictionary.name(),
            inner.len()
        )));
    }
    Ok(n)
}

/// `Dictionary::identify(onlyCellPixelRatio, idx, rotation, maxCorrectionRate,
/// validBitIdThreshold)`: the first marker (in id order) whose distance over its four rotations
/// is at most `int(maxCorrectionBits · maxCorrectionRate)`, with the first rotation at the
/// smallest distance. `inner` holds the `markerSize²` inner ratios, row-major.
pub fn identify(
    dictionary: &Dictionary,
    inner: &[f32],
    max_correction_rate: f64,
    valid_bit_id_threshold: f32,
) -> Result<Option<Match>, Error> {
    let n = check_inner(dictionary, inner)?;
    let masks = CellBitMasks::new(inner, n, valid_bit_id_threshold);
    let max_correction = (dictionary.max_correction_bits() as f64 * max_correction_rate) as i64;
    for id in 0..dictionary.len() {
        let (d, rotation) = masks.distance_to_id(dictionary, id, 4);
        if d as i64 <= max_correction {
            return Ok(Some(Match { id, rotation }));
        }
    }
    Ok(None)
}

/// `Dictionary::getDistanceToId(onlyCellPixelRatio, id, allRotations, validBitIdThreshold)`:
/// the number of wrong cells against marker `id` (the smallest over the four rotations when
/// `all_rotations`, else rotation 0) and the rotation reaching it.
pub fn distance_to_id(
    dictionary: &Dictionary,
    inner: &[f32],
    id: usize,
    all_rotations: bool,
    valid_bit_id_threshold: f32,
) -> Result<(u32, u8), Error> {
    let n = check_inner(dictionary, inner)?;
    if id >= dictionary.len() {
        return Err(Error::InvalidArgument(format!(
            "{} has {} markers, no id {id}",
            dictionary.name(),
            dictionary.len()
        )));
    }
    let masks = CellBitMasks::new(inner, n, valid_bit_id_threshold);
    Ok(masks.distance_to_id(dictionary, id, if all_rotations { 4 } else { 1 }))
}

/// `correctCornerPosition`: `std::rotate(begin, begin + 4 − rotation, end)`, i.e. corner `i` of
/// the result is corner `(i + 4 − rotation) mod 4` of the candidate, so the first corner is the
/// marker's own top-left.
pub fn correct_corner_position(corners: [[f32; 2]; 4], rotation: u8) -> [[f32; 2]; 4] {
    let k = (4 - rotation as usize % 4) % 4;
    std::array::from_fn(|i| corners[(i + k) % 4])
}

/// `_getMarkerConfidence`: `1 − (Σ border ratios + Σ |bit − ratio| over inner cells) / side²`,
/// clamped to `[0, 1]`, summed in `f32` in OpenCV's order (border: per row the left then right
/// cells, then per column the top then bottom cells; inner: row-major). `bits` are the matched
/// marker's `markerSize²` bits in the matched rotation.
pub fn marker_confidence(bits: &[u8], cells: &CellRatios, border: usize) -> Result<f32, Error> {
    let side = cells.side;
    let n = side.saturating_sub(2 * border);
    if border == 0 || n == 0 || bits.len() != n * n || cells.ratios.len() != side * side {
        return Err(Error::InvalidArgument(format!(
            "marker_confidence: {} bits do not fit {side} × {side} cells with a border of {border}",
            bits.len()
        )));
    }
    let r = |y: usize, x: usize| cells.ratios[y * side + x];
    let mut border_unc = 0.0f32;
    for y in 0..side {
        for k in 0..border {
            border_unc += r(y, k);
            border_unc += r(y, side - 1 - k);
        }
    }
    for x in border..side - border {
        for k in 0..border {
            border_unc += r(k, x);
            border_unc += r(side - 1 - k, x);
        }
    }
    let mut inner_unc = 0.0f32;
    for y in border..border + n {
        for x in border..border + n {
            inner_unc += (bits[(y - border) * n + x - border] as f32 - r(y, x)).abs();
        }
    }
    let area = side as f32 * side as f32;
    let confidence = 1.0f32 - (inner_unc + border_unc) / area;
    // std::max(0.f, std::min(1.f, c)): NaN gives 1, as in C++.
    let upper = if confidence < 1.0 { confidence } else { 1.0 };
    Ok(if 0.0 < upper { upper } else { 0.0 })
}

/// A candidate identified as a marker (`_identifyOneCandidate` returned 1 or 2).
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// Marker id in the dictionary.
    pub id: usize,
    /// The matched `bytesList` rotation (0..4).
    pub rotation: u8,
    /// True for a white-bordered marker (OpenCV's candidate type 2, only with
    /// `detectInvertedMarker`); its ratios were inverted (`1 − r`) before identification.
    pub inverted: bool,
    /// The candidate's corners after [`correct_corner_position`] (unscaled).
    pub corners: [[f32; 2]; 4],
    /// The cell ratios identification used (inverted for an inverted marker).
    pub cells: CellRatios,
    /// [`marker_confidence`] of the match (OpenCV computes it for `detectMarkersWithConfidence`).
    pub confidence: f32,
}

/// `_identifyOneCandidate`: extracts the candidate's cells on `image` (corners multiplied by
/// `scale` in `f32`, as for Aruco3's pyramid levels; 1 otherwise), rejects it when more than
/// `int(markerSize² · maxErroneousBitsInBorderRate)` border cells are wrong, and looks the inner
/// cells up in `dictionary`. With `detectInvertedMarker`, a candidate with fewer white-border
/// errors than black-border errors is treated as inverted: its ratios become `1 − r`.
pub fn identify_candidate(
    image: &GrayImage,
    corners: &[[f32; 2]; 4],
    dictionary: &Dictionary,
    params: &BitParams,
    scale: f32,
) -> Result<Option<Identified>, Error> {
    if !scale.is_finite() {
        return Err(Error::InvalidArgument(format!(
            "scale must be finite, got {scale}"
        )));
    }
    let n = dictionary.marker_size();
    let scaled = corners.map(|[x, y]| [x * scale, y * scale]);
    let mut cells = cell_pixel_ratio(image, &scaled, n, params)?;
    let border = params.marker_border_bits as usize;
    let max_border_errors = ((n * n) as f64 * params.max_erroneous_bits_in_border_rate) as i64;
    let errors = border_errors(&cells, border, params.valid_bit_id_threshold)?;
    let mut wrong = errors.black;
    let inverted = params.detect_inverted_marker && errors.white < errors.black;
    if inverted {
        wrong = errors.white;
        for r in cells.ratios.iter_mut() {
            *r = 1.0f32 - *r;
        }
    }
    if wrong as i64 > max_border_errors {
        return Ok(None);
    }
    let inner = cells.inner(border);
    let Some(m) = identify(
        dictionary,
        &inner,
        params.error_correction_rate,
        params.valid_bit_id_threshold,
    )?
    else {
        return Ok(None);
    };
    let bits = dictionary.marker_bits(m.id, m.rotation as usize);
    let confidence = marker_confidence(&bits, &cells, border)?;
    Ok(Some(Identified {
        id: m.id,
        rotation: m.rotation,
        inverted,
        corners: correct_corner_position(*corners, m.rotation),
        cells,
        confidence,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;

    /// A marker drawn axis-aligned with `px` pixels per cell and a `pad`-pixel white margin.
    fn draw(dict: &Dictionary, id: usize, rotation: usize, px: u32, pad: u32) -> GrayImage {
        let n = dict.marker_size() as u32;
        let bits = dict.marker_bits(id, rotation);
        let side = (n + 2) * px + 2 * pad;
        GrayImage::from_fn(side, side, |x, y| {
            let inside = |v: u32| v >= pad && v < pad + (n + 2) * px;
            if !inside(x) || !inside(y) {
                return image::Luma([255]);
            }
            let (cx, cy) = ((x - pad) / px, (y - pad) / px);
            if cx == 0 || cy == 0 || cx == n + 1 || cy == n + 1 {
                return image::Luma([0]);
            }
            let b = bits[((cy - 1) * n + cx - 1) as usize];
            image::Luma([if b == 1 { 255 } else { 0 }])
        })
    }

    fn quad(pad: f32, side: f32) -> [[f32; 2]; 4] {
        let (a, b) = (pad, pad + side - 1.0);
        [[a, a], [b, a], [b, b], [a, b]]
    }

    #[test]
    fn upright_marker_is_identified_with_rotation_zero() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let img = draw(dict, 7, 0, 10, 10);
        let found = identify_candidate(&img, &quad(10.0, 60.0), dict, &BitParams::default(), 1.0)
            .unwrap()
            .expect("marker found");
        assert_eq!((found.id, found.rotation, found.inverted), (7, 0, false));
        assert_eq!(found.confidence, 1.0);
    }

    #[test]
    fn drawn_rotation_is_reported_and_corrected() {
        let dict = PredefinedDictionary::Dict5x5_100.get();
        for r in 0..4 {
            let img = draw(dict, 42, r, 8, 6);
            let q = quad(6.0, 56.0);
            let found = identify_candidate(&img, &q, dict, &BitParams::default(), 1.0)
                .unwrap()
                .expect("marker found");
            assert_eq!((found.id, found.rotation as usize), (42, r));
            assert_eq!(found.corners, correct_corner_position(q, r as u8));
        }
    }

    #[test]
    fn corner_rotation_matches_std_rotate() {
        let c = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(correct_corner_position(c, 0), c);
        // std::rotate(begin, begin + 3, end) moves the last element to the front.
        assert_eq!(correct_corner_position(c, 1), [c[3], c[0], c[1], c[2]]);
        assert_eq!(correct_corner_position(c, 2), [c[2], c[3], c[0], c[1]]);
        assert_eq!(correct_corner_position(c, 3), [c[1], c[2], c[3], c[0]]);
    }

    #[test]
    fn uniform_image_takes_the_std_dev_shortcut() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let img = GrayImage::from_pixel(50, 50, image::Luma([200]));
        let cells = cell_pixel_ratio(&img, &quad(5.0, 30.0), 4, &BitParams::default()).unwrap();
        assert_eq!(cells.otsu_level, None);
        assert!(cells.ratios.iter().all(|&r| r == 1.0));
        assert_eq!(
            identify_candidate(&img, &quad(5.0, 30.0), dict, &BitParams::default(), 1.0).unwrap(),
            None
        );
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let img = GrayImage::new(10, 10);
        let q = quad(0.0, 10.0);
        let dict = PredefinedDictionary::Dict4x4_50.get();
        for p in [
            BitParams {
                marker_border_bits: 0,
                ..Default::default()
            },
            BitParams {
                perspective_remove_pixel_per_cell: 0,
                ..Default::default()
            },
            BitParams {
                perspective_remove_ignored_margin_per_cell: 0.6,
                ..Default::default()
            },
            BitParams {
                min_otsu_std_dev: -1.0,
                ..Default::default()
            },
            BitParams {
                error_correction_rate: f64::NAN,
                ..Default::default()
            },
            BitParams {
                perspective_remove_pixel_per_cell: 10_000,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                identify_candidate(&img, &q, dict, &p, 1.0),
                Err(Error::InvalidArgument(_))
            ));
        }
        assert!(cell_pixel_ratio(&img, &q, 0, &BitParams::default()).is_err());
        assert!(identify(dict, &[0.0; 15], 0.6, 0.49).is_err());
        assert!(distance_to_id(dict, &[0.0; 16], 50, true, 0.49).is_err());
        assert!(identify_candidate(&img, &q, dict, &BitParams::default(), f32::NAN).is_err());
    }

    #[test]
    fn degenerate_images_do_not_panic() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        for (w, h) in [(0, 0), (1, 1), (1, 7), (7, 1)] {
            let img = GrayImage::from_pixel(w, h, image::Luma([9]));
            for q in [quad(0.0, 1.0), quad(-5.0, 20.0), [[0.0, 0.0]; 4]] {
                identify_candidate(&img, &q, dict, &BitParams::default(), 1.0).unwrap();
            }
        }
    }

    #[test]
    fn full_margin_gives_nan_ratios_like_opencv() {
        // margin 0.5 with an even cell size leaves 0 × 0 pixels per cell: 0 / 0 = NaN.
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let img = draw(dict, 3, 0, 8, 8);
        let p = BitParams {
            perspective_remove_ignored_margin_per_cell: 0.5,
            ..Default::default()
        };
        let cells = cell_pixel_ratio(&img, &quad(8.0, 48.0), 4, &p).unwrap();
        assert!(cells.ratios.iter().all(|r| r.is_nan()));
    }
}
