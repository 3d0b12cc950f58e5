//! One marker: the raster image of OpenCV's `cv::aruco::generateImageMarker`, byte for byte, and
//! the same marker as exact vector cells (SVG).
//!
//! OpenCV (`Dictionary::generateImageMarker`, objdetect/src/aruco/aruco_dictionary.cpp) draws the
//! marker at one pixel per cell — a `t × t` image with `t = n + 2·border_bits`, black border, the
//! code's 1-bits white — and scales it to `side × side` with `resize(..., INTER_NEAREST)`. That
//! nearest-neighbour resize (`resizeNN`, imgproc/src/resize.cpp) takes for output column `x` the
//! source column `min(⌊x · ifx⌋, t − 1)` with `ifx = 1 / (side / t)` in double precision — the
//! reciprocal of the scale, not `t / side`: the two differ in the last bit for some sizes, and
//! `⌊x · t / side⌋` then picks the neighbouring cell (74 of 3 260 sizes tried with OpenCV 4.14).
//! Rows likewise.

use crate::{Dictionary, Error};
use image::GrayImage;
use std::fmt::Write as _;

/// The marker's cells at one pixel per cell: `t × t` values (row-major), 0 for the border and the
/// code's 0-bits, 255 for its 1-bits, `t = n + 2·border_bits`.
pub(super) fn cells(
    dict: &Dictionary,
    id: usize,
    border_bits: u32,
) -> Result<(usize, Vec<u8>), Error> {
    if id >= dict.len() {
        return Err(Error::InvalidArgument(format!(
            "marker id {id} is not in {} (ids 0 to {})",
            dict.name(),
            dict.len().saturating_sub(1)
        )));
    }
    if border_bits == 0 {
        return Err(Error::InvalidArgument(
            "the border must be at least one cell wide (border bits ≥ 1)".into(),
        ));
    }
    let n = dict.marker_size();
    let b = usize::try_from(border_bits)
        .ok()
        .filter(|&b| b <= 64)
        .ok_or_else(|| Error::InvalidArgument(format!("border bits {border_bits}: at most 64")))?;
    let t = n + 2 * b;
    let bits = dict.marker_bits(id, 0);
    let mut out = vec![0u8; t * t];
    for r in 0..n {
        for c in 0..n {
            out[(r + b) * t + c + b] = 255 * bits[r * n + c];
        }
    }
    Ok((t, out))
}

/// `cv::aruco::generateImageMarker(dict, id, side, img, border_bits)`: the marker, `side × side`
/// pixels, byte-identical to OpenCV 4.14's.
///
/// Errors as OpenCV's assertions: `id` outside the dictionary, `border_bits` 0, or `side` smaller
/// than `n + 2·border_bits` cells. The side is limited to 65 535 pixels (a 4 GB image).
pub fn marker_image(
    dict: &Dictionary,
    id: usize,
    side: u32,
    border_bits: u32,
) -> Result<GrayImage, Error> {
    let (t, tiny) = cells(dict, id, border_bits)?;
    let s = side as usize;
    if s < t {
        return Err(Error::InvalidArgument(format!(
            "a marker of {} with {border_bits} border bits is {t} cells wide: at least {t} pixels, \
             not {side}",
            dict.name()
        )));
    }
    if side > 65_535 {
        return Err(Error::InvalidArgument(format!(
            "marker side {side} pixels: at most 65535"
        )));
    }
    // resizeNN's source index per output index (the same table for rows and columns).
    let ifx = 1.0 / (s as f64 / t as f64);
    let source: Vec<usize> = (0..s)
        .map(|x| ((x as f64 * ifx).floor() as usize).min(t - 1))
        .collect();
    let mut pixels = vec![0u8; s * s];
    for (y, &sy) in source.iter().enumerate() {
        let (done, rest) = pixels.split_at_mut(y * s);
        let row = &mut rest[..s];
        if y > 0 && source[y - 1] == sy {
            // The same cell row as the row above (all but t of the s rows): a copy.
            row.copy_from_slice(&done[(y - 1) * s..]);
            continue;
        }
        let cells = &tiny[sy * t..(sy + 1) * t];
        for (p, &sx) in row.iter_mut().zip(&source) {
            *p = cells[sx];
        }
    }
    Ok(GrayImage::from_raw(side, side, pixels).expect("side² pixels"))
}

/// The printed size of an SVG drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SvgSide {
    /// CSS pixels (the SVG's default unit; 96 per inch).
    Pixels(u32),
    /// Millimetres, for printing at true size.
    Millimetres(f64),
}

impl SvgSide {
    fn attribute(self) -> Result<String, Error> {
        match self {
            SvgSide::Pixels(p) if p > 0 => Ok(p.to_string()),
            SvgSide::Millimetres(mm) if mm.is_finite() && mm > 0.0 => Ok(format!("{mm}mm")),
            _ => Err(Error::InvalidArgument(format!(
                "SVG side {self:?}: a positive length"
            ))),
        }
    }
}

/// The marker as SVG, one unit per cell, drawn `side` wide: a black square and the white cells
/// as one path of unit squares with integer corners. Neighbouring cells share their edges
/// exactly and belong to one filled path, so no renderer draws a hairline between them
/// (separate anti-aliased rectangles would show the background through their common edge).
/// `inverted` swaps black and white (the white-on-black code of a 3D binary marker).
pub fn marker_svg(
    dict: &Dictionary,
    id: usize,
    border_bits: u32,
    side: SvgSide,
    inverted: bool,
) -> Result<String, Error> {
    let size = side.attribute()?;
    let (t, tiny) = cells(dict, id, border_bits)?;
    let (ground, ink) = if inverted {
        ("#ffffff", "#000000")
    } else {
        ("#000000", "#ffffff")
    };
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{size}\" \
         viewBox=\"0 0 {t} {t}\" shape-rendering=\"crispEdges\">\n\
         <title>{} id {id}, {border_bits} border bits</title>\n\
         <rect width=\"{t}\" height=\"{t}\" fill=\"{ground}\"/>\n<path fill=\"{ink}\" d=\"",
        dict.name()
    );
    // One subpath per horizontal run of white cells: fewer commands, the same union.
    for (r, start, end) in cell_runs(&tiny, t, |v| v != 0) {
        let _ = write!(svg, "M{start} {r}h{}v1h-{}z", end - start, end - start);
    }
    svg.push_str("\"/>\n</svg>\n");
    Ok(svg)
}

/// The horizontal runs of cells for which `on` holds in a `t × t` cell grid (row-major), as
/// `(row, start, end)` with `end` exclusive, row by row, left to right: how the vector writers
/// draw a marker's cells of one colour with one rectangle per run.
pub(crate) fn cell_runs<'a, F: Fn(u8) -> bool + 'a>(
    cells: &'a [u8],
    t: usize,
    on: F,
) -> impl Iterator<Item = (usize, usize, usize)> + 'a {
    cells
        .chunks_exact(t.max(1))
        .take(t)
        .enumerate()
        .flat_map(move |(r, row)| {
            let mut runs = Vec::new();
            let mut c = 0;
            while c < row.len() {
                if !on(row[c]) {
                    c += 1;
                    continue;
                }
                let start = c;
                while c < row.len() && on(row[c]) {
                    c += 1;
                }
                runs.push((r, start, c));
            }
            runs
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;

    #[test]
    fn one_pixel_per_cell_is_the_code_with_its_border() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let img = marker_image(dict, 3, 6, 1).unwrap();
        let bits = dict.marker_bits(3, 0);
        for y in 0..6 {
            for x in 0..6 {
                let inner = (1..5).contains(&x) && (1..5).contains(&y);
                let want = if inner {
                    255 * bits[(y as usize - 1) * 4 + x as usize - 1]
                } else {
                    0
                };
                assert_eq!(img.get_pixel(x, y)[0], want, "({x}, {y})");
            }
        }
    }

    #[test]
    fn every_pixel_takes_the_cell_the_reciprocal_scale_picks() {
        // 6 cells in 34 pixels: ⌊x · (1 / (34 / 6))⌋ and ⌊x · 6 / 34⌋ differ at some x; the
        // image must follow the former (OpenCV's resizeNN).
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let (t, tiny) = cells(dict, 3, 1).unwrap();
        let img = marker_image(dict, 3, 34, 1).unwrap();
        let ifx = 1.0 / (34.0 / t as f64);
        for y in 0..34u32 {
            for x in 0..34u32 {
                let sx = ((f64::from(x) * ifx).floor() as usize).min(t - 1);
                let sy = ((f64::from(y) * ifx).floor() as usize).min(t - 1);
                assert_eq!(img.get_pixel(x, y)[0], tiny[sy * t + sx]);
            }
        }
    }

    #[test]
    fn bad_arguments_are_errors() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        assert!(marker_image(dict, 50, 100, 1).is_err());
        assert!(marker_image(dict, 0, 100, 0).is_err());
        assert!(marker_image(dict, 0, 5, 1).is_err());
        assert!(marker_image(dict, 0, 7, 2).is_err());
        assert!(marker_image(dict, 0, 8, 2).is_ok());
        assert!(marker_svg(dict, 0, 1, SvgSide::Millimetres(0.0), false).is_err());
        assert!(marker_svg(dict, 0, 1, SvgSide::Millimetres(f64::NAN), false).is_err());
        assert!(marker_svg(dict, 0, 1, SvgSide::Pixels(0), false).is_err());
    }

    #[test]
    fn svg_cells_are_the_image_cells() {
        // Rasterise the SVG's runs back onto the cell grid: the white cells are the image's.
        let dict = PredefinedDictionary::Dict6x6_250.get();
        let svg = marker_svg(dict, 17, 2, SvgSide::Millimetres(100.0), false).unwrap();
        let (t, tiny) = cells(dict, 17, 2).unwrap();
        let d = svg.split("d=\"").nth(1).unwrap().split('"').next().unwrap();
        let mut grid = vec![0u8; t * t];
        for run in d.split('M').filter(|s| !s.is_empty()) {
            let (xy, rest) = run.split_once('h').unwrap();
            let (x, y) = xy.split_once(' ').unwrap();
            let len: usize = rest.split('v').next().unwrap().parse().unwrap();
            let (x, y): (usize, usize) = (x.parse().unwrap(), y.parse().unwrap());
            for c in x..x + len {
                assert_eq!(grid[y * t + c], 0, "cell ({c}, {y}) drawn twice");
                grid[y * t + c] = 255;
            }
        }
        assert_eq!(grid, tiny);
        assert!(svg.contains("width=\"100mm\"") && svg.contains("viewBox=\"0 0 10 10\""));
    }
}
