//! A grid board: the raster image of OpenCV's `cv::aruco::GridBoard::generateImage`, byte for
//! byte, its exact vector version for printing, and the rig it is for `detect --rig`.
//!
//! OpenCV 4.14 (`Board::Impl::generateImage`, objdetect/src/aruco/aruco_board.cpp) paints the
//! whole `width × height` image white, shrinks it by the margin on every side, and maps the
//! board's object points (`float`) into that box with **independent** x and y scales:
//! `c = ((p − min) / size) · box` per axis, all in `float`. Each marker is then
//! `generateImageMarker(id, side)` with `side = min(cvRound(|c₁ − c₀|), cvRound(|c₂ − c₀|))`
//! (`c₂` is the opposite corner, so the width always decides) and is copied to the box at
//! `(cvRound(c₀.x), cvRound(c₀.y))`. Earlier OpenCV versions fitted the board into the box
//! keeping its aspect ratio; 4.14 does not, and when the x-scale exceeds the y-scale the last
//! row of markers runs past the box and OpenCV fails its ROI assertion (−215). This module
//! refuses exactly those sizes, with the height that would fit ([`min_board_height`]).
//!
//! A model of that arithmetic matched OpenCV 4.14 on 1 828 of 1 828 images and all 2 396
//! refusals before this was written; the oracle's `boards` stage is the proof kept in the tests.

use super::draw::mm;
use super::marker::{cells, marker_image};
use crate::pose::Rig;
use crate::{Dictionary, Error};
use image::GrayImage;
use std::fmt::Write as _;

/// Largest board image, in pixels (a 300-dpi A0 sheet is 139 M pixels).
pub const MAX_BOARD_PIXELS: u64 = 1 << 28;

/// `cv::aruco::GridBoard((markers_x, markers_y), marker_length, separation, dict, ids)` with ids
/// `first_id, first_id + 1, …` row by row from the top-left. Lengths in metres (any unit works:
/// the rig's poses come out in it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridBoard {
    /// Markers per row.
    pub markers_x: u32,
    /// Markers per column.
    pub markers_y: u32,
    /// Side of each marker (its black border included).
    pub marker_length: f64,
    /// Gap between neighbouring markers.
    pub separation: f64,
    /// Id of the top-left marker.
    pub first_id: u32,
}

impl GridBoard {
    /// The board's rig: its markers' corners (rounded to `f32` as OpenCV's `Board` stores them).
    pub fn rig(&self) -> Result<Rig, Error> {
        Rig::grid(
            self.markers_x,
            self.markers_y,
            self.marker_length,
            self.separation,
            self.first_id,
        )
    }

    /// Number of markers.
    pub fn count(&self) -> u64 {
        u64::from(self.markers_x) * u64::from(self.markers_y)
    }

    /// Width and height of the marker area (from the first marker's left edge to the last
    /// one's right edge), in the board's unit.
    pub fn extent(&self) -> (f64, f64) {
        let span = |n: u32| f64::from(n) * self.marker_length + f64::from(n - 1) * self.separation;
        (span(self.markers_x), span(self.markers_y))
    }

    /// The rig, checked against the dictionary: every id must be one of its markers.
    pub fn rig_in(&self, dict: &Dictionary) -> Result<Rig, Error> {
        let rig = self.rig()?;
        let last = u64::from(self.first_id) + self.count() - 1;
        if last >= dict.len() as u64 {
            return Err(Error::InvalidArgument(format!(
                "a {}×{} board from id {} needs ids up to {last}, but {} has ids 0 to {}",
                self.markers_x,
                self.markers_y,
                self.first_id,
                dict.name(),
                dict.len().saturating_sub(1)
            )));
        }
        Ok(rig)
    }
}

/// Where OpenCV puts one marker in the margin box: top-left pixel and side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Placement {
    x: i64,
    y: i64,
    side: i64,
}

/// `cvRound` of a `float`: round half to even (`_mm_cvtss_si32` under the default rounding mode).
fn cv_round(v: f32) -> i64 {
    v.round_ties_even() as i64
}

/// The board's markers as fractions of its extent, per axis (`(p − min) / size` in `float`, as
/// `Board::Impl::generateImage` computes them before scaling to the box): corners 0, 1 and 2.
struct Layout {
    markers: Vec<[(f32, f32); 3]>,
}

impl Layout {
    fn new(rig: &Rig) -> Self {
        let corners = rig.markers().iter().flat_map(|m| m.corners.iter());
        let (mut min_x, mut max_x, mut min_y, mut max_y) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
        for c in corners {
            let (x, y) = (c[0] as f32, c[1] as f32);
            min_x = min_x.min(x);
            max_x = max_x.max(x);
            min_y = min_y.min(y);
            max_y = max_y.max(y);
        }
        let (size_x, size_y) = (max_x - min_x, max_y - min_y);
        let unit = |c: &[f64; 3]| {
            (
                (c[0] as f32 - min_x) / size_x,
                (c[1] as f32 - min_y) / size_y,
            )
        };
        let markers = rig
            .markers()
            .iter()
            .map(|m| {
                [
                    unit(&m.corners[0]),
                    unit(&m.corners[1]),
                    unit(&m.corners[2]),
                ]
            })
            .collect();
        Layout { markers }
    }

    /// Every marker's placement in a `cols × rows` box (`float` arithmetic throughout; `norm`
    /// of a `Point2f` in double, then stored as `float`).
    fn placements(&self, cols: u32, rows: u32) -> impl Iterator<Item = Placement> + '_ {
        let (cols, rows) = (cols as f32, rows as f32);
        let to_box = move |(u, v): (f32, f32)| (u * cols, v * rows);
        self.markers.iter().map(move |m| {
            let [c0, c1, c2] = m.map(to_box);
            Placement {
                x: cv_round(c0.0),
                y: cv_round(c0.1),
                side: cv_round(norm(c0, c1)).min(cv_round(norm(c0, c2))),
            }
        })
    }
}

/// `cv::norm(b − a)` of two `Point2f`, stored as `float`.
fn norm(a: (f32, f32), b: (f32, f32)) -> f32 {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    (dx * dx + dy * dy).sqrt() as f32
}

fn check_size(width: u32, height: u32, margin: u32) -> Result<(u32, u32), Error> {
    if width == 0 || height == 0 {
        return Err(Error::InvalidArgument(format!(
            "board image {width}×{height}: both sides must be positive"
        )));
    }
    if u64::from(width) * u64::from(height) > MAX_BOARD_PIXELS {
        return Err(Error::InvalidArgument(format!(
            "board image {width}×{height}: at most {MAX_BOARD_PIXELS} pixels"
        )));
    }
    let cols = i64::from(width) - 2 * i64::from(margin);
    let rows = i64::from(height) - 2 * i64::from(margin);
    if cols <= 0 || rows <= 0 {
        return Err(Error::InvalidArgument(format!(
            "a margin of {margin} pixels leaves nothing of a {width}×{height} image"
        )));
    }
    Ok((cols as u32, rows as u32))
}

/// `cv::aruco::GridBoard(...).generateImage((width, height), margin, border_bits)`: the board,
/// byte-identical to OpenCV 4.14's — white, markers from
/// [`marker_image`].
///
/// Errors where OpenCV raises: ids outside the dictionary, a marker smaller than its cell count,
/// and markers running out of the margin box (the image is wider, relative to the board, than
/// it is tall: [`min_board_height`] gives the height that fits).
pub fn board_image(
    dict: &Dictionary,
    board: &GridBoard,
    width: u32,
    height: u32,
    margin: u32,
    border_bits: u32,
) -> Result<GrayImage, Error> {
    let rig = board.rig_in(dict)?;
    let ids: Vec<u32> = rig.markers().iter().map(|m| m.id).collect();
    draw_grid(dict, board, &rig, &ids, width, height, margin, border_bits)
}

/// [`board_image`] of `board`'s layout with the markers `ids`, row by row from the top-left, in
/// place of `first_id, first_id + 1, …` (`board.first_id` is not used): OpenCV's
/// `GridBoard(size, markerLength, markerSeparation, dictionary, ids).generateImage(…)` for any
/// ids. As OpenCV, ids may repeat (such a board is drawn, but it is no rig for a pose); each must
/// be in the dictionary, and there must be one per marker.
#[allow(clippy::too_many_arguments)]
pub fn board_image_with_ids(
    dict: &Dictionary,
    board: &GridBoard,
    ids: &[u32],
    width: u32,
    height: u32,
    margin: u32,
    border_bits: u32,
) -> Result<GrayImage, Error> {
    let rig = board.rig()?;
    check_ids(dict, board, ids)?;
    draw_grid(dict, board, &rig, ids, width, height, margin, border_bits)
}

/// Listed ids for `board`: one per marker, each in `dict`.
fn check_ids(dict: &Dictionary, board: &GridBoard, ids: &[u32]) -> Result<(), Error> {
    if ids.len() as u64 != board.count() {
        return Err(Error::InvalidArgument(format!(
            "{} ids for a {}×{} board of {} markers",
            ids.len(),
            board.markers_x,
            board.markers_y,
            board.count()
        )));
    }
    if let Some(id) = ids.iter().find(|&&id| id as usize >= dict.len()) {
        return Err(Error::InvalidArgument(format!(
            "marker id {id} is not in {}, whose ids are 0 to {}",
            dict.name(),
            dict.len().saturating_sub(1)
        )));
    }
    Ok(())
}

/// `a to b` for consecutive ids, else the list (shortened past 12).
pub fn describe_ids(ids: &[u32]) -> String {
    let consecutive = ids.windows(2).all(|w| w[1] == w[0].wrapping_add(1));
    match (ids.first(), ids.last()) {
        (Some(a), Some(b)) if consecutive => format!("{a} to {b}"),
        _ if ids.len() <= 12 => {
            let list: Vec<String> = ids.iter().map(u32::to_string).collect();
            list.join(", ")
        }
        _ => {
            let head: Vec<String> = ids[..10].iter().map(u32::to_string).collect();
            format!("{}, … ({} in all)", head.join(", "), ids.len())
        }
    }
}

/// The drawing of [`board_image`]: `rig` is `board`'s layout and `ids[k]` the id drawn at its
/// k-th marker (the placements depend on the corners only).
#[allow(clippy::too_many_arguments)]
fn draw_grid(
    dict: &Dictionary,
    board: &GridBoard,
    rig: &Rig,
    ids: &[u32],
    width: u32,
    height: u32,
    margin: u32,
    border_bits: u32,
) -> Result<GrayImage, Error> {
    let (cols, rows) = check_size(width, height, margin)?;
    let places: Vec<Placement> = Layout::new(rig).placements(cols, rows).collect();
    if let Some(p) = places.iter().find(|p| !fits(p, cols, rows)) {
        let hint = match min_height_of(dict, board, rig, width, margin, border_bits) {
            Some(h) => format!("at {width} pixels wide it needs a height of at least {h}"),
            None => "no height fits it at this width".into(),
        };
        return Err(Error::InvalidArgument(format!(
            "the board does not fit {width}×{height} with a {margin}-pixel margin: a marker of \
             {} pixels at ({}, {}) runs out of the {cols}×{rows} box (OpenCV 4.14 scales x and y \
             separately and sizes markers by the width, and refuses this too); {hint}",
            p.side, p.x, p.y
        )));
    }
    let mut out = GrayImage::from_pixel(width, height, image::Luma([255]));
    for (&id, p) in ids.iter().zip(&places) {
        let side = u32::try_from(p.side).unwrap_or(0);
        let img = marker_image(dict, id as usize, side, border_bits).map_err(|e| {
            Error::InvalidArgument(format!(
                "the board's markers are {} pixels wide at {width}×{height}: {e}",
                p.side
            ))
        })?;
        let (x0, y0) = (p.x as u32 + margin, p.y as u32 + margin);
        for (r, row) in img.as_raw().chunks_exact(side as usize).enumerate() {
            let start = ((y0 as usize + r) * width as usize) + x0 as usize;
            out.as_mut()[start..start + side as usize].copy_from_slice(row);
        }
    }
    Ok(out)
}

fn fits(p: &Placement, cols: u32, rows: u32) -> bool {
    p.side > 0
        && p.x >= 0
        && p.y >= 0
        && p.x + p.side <= i64::from(cols)
        && p.y + p.side <= i64::from(rows)
}

/// The smallest image height at which [`board_image`] draws `board` `width` pixels wide (the
/// margin included), if one exists within [`MAX_BOARD_PIXELS`].
pub fn min_board_height(
    dict: &Dictionary,
    board: &GridBoard,
    width: u32,
    margin: u32,
    border_bits: u32,
) -> Option<u32> {
    let rig = board.rig_in(dict).ok()?;
    min_height_of(dict, board, &rig, width, margin, border_bits)
}

/// [`min_board_height`] of `board`, whose layout is `rig` (the ids do not matter).
///
/// The search runs upwards over the box height and is bounded by the board's geometry, so a
/// width that no height fits is answered at once rather than after a million trials. A
/// marker's top edge (corners 0 and 1, which share their `float` y in every grid board) sets
/// its x and `s₀₁ = cvRound(|c₁ − c₀|)` from the width alone, and its side is
/// `min(s₀₁, s₀₂) ≤ s₀₁`. So a marker with x < 0 or `s₀₁` below its cell count never fits;
/// and one with `x + s₀₁ > cols` fits at no height where its diagonal `s₀₂` exceeds `s₀₁`
/// (there the side is `s₀₁`), which holds for good once its box height `|c₂.y − c₀.y|`, that
/// grows with the rows, reaches `s₀₁ + 1`.
fn min_height_of(
    dict: &Dictionary,
    board: &GridBoard,
    rig: &Rig,
    width: u32,
    margin: u32,
    border_bits: u32,
) -> Option<u32> {
    let cols = width.checked_sub(2 * margin).filter(|&c| c > 0)?;
    let (w, h) = board.extent();
    // Upwards from below any height that can fit: the markers' side is set by the width
    // (≈ L·cols/w), and the last row's top edge sits at (h − L)/h of the box, so the box must be
    // at least (side − ½)·h/L, i.e. above cols·h/w − h/L (less a pixel for the roundings).
    let low = (f64::from(cols) * h / w - h / board.marker_length).floor() - 2.0;
    let start = low.clamp(1.0, f64::from(u32::MAX)) as u32;
    let t = i64::from((dict.marker_size() as u32).saturating_add(2 * border_bits));
    let layout = Layout::new(rig);
    let last = rows_worth_trying(&layout, cols, t)?;
    (start..=last.max(start))
        .take(1 << 20)
        .map(|rows| (rows, rows.checked_add(2 * margin)))
        .take_while(|(_, h)| h.is_some_and(|h| u64::from(width) * u64::from(h) <= MAX_BOARD_PIXELS))
        .find(|&(rows, _)| {
            layout
                .placements(cols, rows)
                .all(|p| fits(&p, cols, rows) && p.side >= t)
        })
        .and_then(|(_, h)| h)
}

/// The largest box height (rows) at which `layout`, `cols` wide, may still fit with markers of
/// at least `t` pixels, or `None` if it fits at no height (see [`min_height_of`]).
fn rows_worth_trying(layout: &Layout, cols: u32, t: i64) -> Option<u32> {
    let cols_f = cols as f32;
    let mut last = u32::MAX;
    for [c0, c1, c2] in &layout.markers {
        if c0.1 != c1.1 {
            continue; // not a grid board's marker: no bound from it
        }
        let (x0, x1) = (c0.0 * cols_f, c1.0 * cols_f);
        let (x, s01) = (cv_round(x0), cv_round(norm((x0, 0.0), (x1, 0.0))));
        if x < 0 || s01 < t {
            return None;
        }
        if x + s01 > i64::from(cols) {
            // |c₂.y − c₀.y| in float is at least (k − 2⁻²²)·rows for rows < 2²⁸ (each of
            // rows→float, the two products and the difference is within 2⁻²⁴ relative, and the
            // fractions are at most 1); the norm is at least that, so cvRound of it exceeds s₀₁
            // from rows ≥ (s₀₁ + 1)/(k − 2⁻²²) on.
            let k = (f64::from(c2.1) - f64::from(c0.1)).abs() - 2f64.powi(-22);
            if k > 2f64.powi(-22) {
                let beyond = ((s01 + 1) as f64 / k).ceil();
                last = last.min(beyond.min(f64::from(u32::MAX)) as u32);
            }
        }
    }
    Some(last)
}

/// The image size that draws `board` at `px_per_unit` pixels per board unit (e.g. per metre)
/// with a `margin`-pixel white frame: the width is the board's, rounded, and the height the
/// board's, rounded, or the next that [`board_image`] draws (OpenCV's separate rounding of the
/// two scales can push the last row a pixel out of the proportional box). Both scales then agree
/// within a pixel over the board, so the printed board is its rig.
pub fn board_size_at_scale(
    dict: &Dictionary,
    board: &GridBoard,
    px_per_unit: f64,
    margin: u32,
    border_bits: u32,
) -> Result<(u32, u32), Error> {
    // The layout only: the ids are the drawing's to check.
    let rig = board.rig()?;
    let (w, h) = board.extent();
    let px = |v: f64| -> Result<u32, Error> {
        let p = (v * px_per_unit).round() + 2.0 * f64::from(margin);
        if !(px_per_unit.is_finite() && px_per_unit > 0.0 && (1.0..=65_535.0).contains(&p)) {
            return Err(Error::InvalidArgument(format!(
                "{px_per_unit} pixels per unit makes a board of {:.0} pixels: 1 to 65535 per side",
                p
            )));
        }
        Ok(p as u32)
    };
    let (width, height) = (px(w)?, px(h)?);
    let (cols, rows) = check_size(width, height, margin)?;
    let t = i64::from(dict.marker_size() as u32 + 2 * border_bits);
    let layout = Layout::new(&rig);
    for extra in 0..16 {
        let places: Vec<Placement> = layout.placements(cols, rows + extra).collect();
        if places.iter().all(|p| fits(p, cols, rows + extra)) {
            if let Some(small) = places.iter().find(|p| p.side < t) {
                return Err(Error::InvalidArgument(format!(
                    "at {px_per_unit} pixels per unit the markers are {} pixels wide, fewer than their {t} cells",
                    small.side
                )));
            }
            check_size(width, height + extra, margin)?;
            return Ok((width, height + extra));
        }
    }
    Err(Error::InvalidArgument(format!(
        "no image height near {height} draws this board {width} pixels wide"
    )))
}

/// The board as SVG at true size: width and height in millimetres (`unit_mm` millimetres per
/// board unit: 1000 for metres), a white sheet with `margin` board units around the markers,
/// each marker a black square with its white cells as one path (as [`super::marker_svg`]).
/// Cell edges are computed once per grid line, so neighbouring cells share them exactly.
pub fn board_svg(
    dict: &Dictionary,
    board: &GridBoard,
    margin: f64,
    border_bits: u32,
    unit_mm: f64,
) -> Result<String, Error> {
    let rig = board.rig_in(dict)?;
    let ids: Vec<u32> = rig.markers().iter().map(|m| m.id).collect();
    board_svg_with_ids(dict, board, &ids, margin, border_bits, unit_mm)
}

/// [`board_svg`] with the markers `ids` row by row from the top-left, in place of `first_id,
/// first_id + 1, …` (as [`board_image_with_ids`]: one per marker, each in the dictionary,
/// repeats allowed).
pub fn board_svg_with_ids(
    dict: &Dictionary,
    board: &GridBoard,
    ids: &[u32],
    margin: f64,
    border_bits: u32,
    unit_mm: f64,
) -> Result<String, Error> {
    board.rig()?;
    check_ids(dict, board, ids)?;
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(Error::InvalidArgument(format!(
            "margin {margin}: zero or a positive length"
        )));
    }
    if !(unit_mm.is_finite() && unit_mm > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "{unit_mm} mm per unit: a positive number"
        )));
    }
    let (w, h) = board.extent();
    let (page_w, page_h) = (
        mm((w + 2.0 * margin) * unit_mm),
        mm((h + 2.0 * margin) * unit_mm),
    );
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{page_w}mm\" height=\"{page_h}mm\" \
         viewBox=\"0 0 {page_w} {page_h}\" shape-rendering=\"crispEdges\">\n\
         <title>{} grid board {}×{}, ids {}, marker {} and separation {} (×{unit_mm} mm)\
         </title>\n<rect width=\"{page_w}\" height=\"{page_h}\" fill=\"#ffffff\"/>\n",
        dict.name(),
        board.markers_x,
        board.markers_y,
        describe_ids(ids),
        board.marker_length,
        board.separation
    );
    for (k, &id) in (0u32..).zip(ids) {
        let (t, tiny) = cells(dict, id as usize, border_bits)?;
        // The exact layout in f64 (the rig's corners are rounded to f32).
        let pitch = board.marker_length + board.separation;
        let x0 = (f64::from(k % board.markers_x) * pitch + margin) * unit_mm;
        let y0 = (f64::from(k / board.markers_x) * pitch + margin) * unit_mm;
        let cell = board.marker_length * unit_mm / t as f64;
        let edge = |origin: f64, k: usize| mm(origin + k as f64 * cell);
        let _ = write!(
            svg,
            "<g><title>id {}</title><rect x=\"{}\" y=\"{}\" width=\"{side}\" \
             height=\"{side}\" fill=\"#000000\"/><path fill=\"#ffffff\" d=\"",
            id,
            mm(x0),
            mm(y0),
            side = mm(board.marker_length * unit_mm)
        );
        for (r, start, end) in super::marker::cell_runs(&tiny, t, |v| v != 0) {
            let (xa, xb) = (edge(x0, start), edge(x0, end));
            let (ya, yb) = (edge(y0, r), edge(y0, r + 1));
            let _ = write!(svg, "M{xa} {ya}H{xb}V{yb}H{xa}z");
        }
        svg.push_str("\"/></g>\n");
    }
    svg.push_str("</svg>\n");
    Ok(svg)
}

/// The rig file of a board for `seamark detect --rig` (JSON; see [`crate::pose::parse_rig_file`]).
pub fn board_rig_json(dict: &Dictionary, board: &GridBoard) -> Result<String, Error> {
    board.rig_in(dict)?;
    Ok(rig_json(
        dict,
        board,
        &format!("\"first_id\": {}", board.first_id),
    ))
}

/// The rig file's text; `ids` is the grid's last field (`first_id` or the `ids` list).
fn rig_json(dict: &Dictionary, board: &GridBoard, ids: &str) -> String {
    format!(
        "{{\n  \"dictionary\": \"{}\",\n  \"grid\": {{\n    \"markers_x\": {},\n    \
         \"markers_y\": {},\n    \"marker_length\": {:?},\n    \"separation\": {:?},\n    \
         {ids}\n  }}\n}}\n",
        dict.name(),
        board.markers_x,
        board.markers_y,
        board.marker_length,
        board.separation,
    )
}

/// [`board_rig_json`] of a board whose markers are `ids`, row by row from the top-left (the
/// grid's `ids` list in place of `first_id`): one per marker, each in the dictionary, all
/// distinct (a rig's ids must be, for a pose).
pub fn board_rig_json_with_ids(
    dict: &Dictionary,
    board: &GridBoard,
    ids: &[u32],
) -> Result<String, Error> {
    check_ids(dict, board, ids)?;
    Rig::grid_with_ids(
        board.markers_x,
        board.markers_y,
        board.marker_length,
        board.separation,
        ids,
    )?;
    let list: Vec<String> = ids.iter().map(u32::to_string).collect();
    Ok(rig_json(
        dict,
        board,
        &format!("\"ids\": [{}]", list.join(", ")),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;
    use crate::pose::parse_rig_file;

    fn board() -> GridBoard {
        GridBoard {
            markers_x: 5,
            markers_y: 7,
            marker_length: 0.04,
            separation: 0.01,
            first_id: 0,
        }
    }

    /// The listed-id forms give the numbered ones' output for the numbered ids, and the rig file
    /// of listed ids reads back as their grid.
    #[test]
    fn listed_ids_match_the_numbered_board() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let board = GridBoard {
            markers_x: 3,
            markers_y: 2,
            marker_length: 0.1,
            separation: 0.02,
            first_id: 9,
        };
        let ids: Vec<u32> = (9..15).collect();
        assert_eq!(
            board_svg(dict, &board, 0.01, 1, 1000.0).unwrap(),
            board_svg_with_ids(dict, &board, &ids, 0.01, 1, 1000.0).unwrap()
        );
        let listed = [40, 41, 42, 7, 3, 12];
        let svg = board_svg_with_ids(dict, &board, &listed, 0.01, 1, 1000.0).unwrap();
        assert!(svg.contains("ids 40, 41, 42, 7, 3, 12"), "{svg:.300}");
        // Each marker where the numbered board has the marker of its place.
        let numbered = board_svg(dict, &board, 0.01, 1, 1000.0).unwrap();
        let rects = |t: &str| -> Vec<String> {
            t.split("<rect x=")
                .skip(1)
                .map(|r| r[..24].to_string())
                .collect()
        };
        assert_eq!(rects(&svg), rects(&numbered));
        let json = board_rig_json_with_ids(dict, &board, &listed).unwrap();
        let rig = crate::pose::parse_rig_file(&json, "rig.json").unwrap();
        assert_eq!(
            rig.markers(),
            Rig::grid_with_ids(3, 2, 0.1, 0.02, &listed)
                .unwrap()
                .markers()
        );
        assert_eq!(rig.dictionary(), Some("DICT_4X4_50"));
        for (bad, want) in [
            (&[1u32, 2, 3][..], "3 ids for a 3×2 board of 6 markers"),
            (
                &[1, 2, 3, 4, 5, 50][..],
                "marker id 50 is not in DICT_4X4_50",
            ),
            (&[1, 2, 3, 4, 5, 1][..], "id 1 appears twice"),
        ] {
            let e = board_rig_json_with_ids(dict, &board, bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{bad:?}: {e}");
        }
        assert!(board_svg_with_ids(dict, &board, &[1, 2, 3, 4, 5, 1], 0.0, 1, 1000.0).is_ok());
        assert_eq!(describe_ids(&ids), "9 to 14");
        let many: Vec<u32> = (0..20).rev().collect();
        assert_eq!(
            describe_ids(&many),
            "19, 18, 17, 16, 15, 14, 13, 12, 11, 10, … (20 in all)"
        );
    }

    #[test]
    fn markers_sit_where_the_object_points_map() {
        // A proportional image (240 px for 0.24 m, 340 px for 0.34 m): 1 px per mm, so each
        // marker is 40 px at (50·x, 50·y).
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let img = board_image(dict, &board(), 240 + 20, 340 + 20, 10, 1).unwrap();
        for (k, m) in board().rig().unwrap().markers().iter().enumerate() {
            let (x, y) = ((k % 5) as u32 * 50 + 10, (k / 5) as u32 * 50 + 10);
            let marker = marker_image(dict, m.id as usize, 40, 1).unwrap();
            for r in 0..40 {
                for c in 0..40 {
                    assert_eq!(img.get_pixel(x + c, y + r), marker.get_pixel(c, r));
                }
            }
            // The separation and margin are white.
            assert_eq!(img.get_pixel(x + 40, y)[0], 255);
            assert_eq!(img.get_pixel(x - 1, y)[0], 255);
        }
    }

    #[test]
    fn a_wide_image_is_refused_with_the_height_that_fits() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let err = board_image(dict, &board(), 600, 800, 0, 1).unwrap_err();
        let h = min_board_height(dict, &board(), 600, 0, 1).unwrap();
        assert!(err.to_string().contains(&format!("at least {h}")), "{err}");
        assert!(board_image(dict, &board(), 600, h, 0, 1).is_ok());
        assert!(board_image(dict, &board(), 600, h - 1, 0, 1).is_err());
    }

    /// The smallest image height in `1..=up_to` at which the board draws, trying every one.
    fn min_height_by_trial(
        dict: &Dictionary,
        board: &GridBoard,
        width: u32,
        margin: u32,
        border_bits: u32,
        up_to: u32,
    ) -> Option<u32> {
        (1..=up_to).find(|&h| board_image(dict, board, width, h, margin, border_bits).is_ok())
    }

    #[test]
    fn the_bounded_height_search_finds_what_trying_every_height_finds() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let layouts = [
            (1, 1, 0.04, 0.01),
            (2, 3, 0.05, 0.0125),
            (3, 2, 0.03, 0.02),
            (2, 2, 0.04, 0.0), // no gap: odd widths put half pixels on both sides of the seam
            (4, 1, 0.1, 0.001),
            (1, 4, 0.02, 0.03),
            (5, 7, 0.04, 0.01),
        ];
        let (mut found, mut none) = (0, 0);
        for (mx, my, length, gap) in layouts {
            let board = GridBoard {
                markers_x: mx,
                markers_y: my,
                marker_length: length,
                separation: gap,
                first_id: 0,
            };
            let (w, h) = board.extent();
            for width in (8..=60).chain([61, 97, 121, 200, 333, 401]) {
                for (margin, border_bits) in [(0, 1), (3, 2)] {
                    // Twice the proportional height, and more: every fit lies far below.
                    let up_to = (2.0 * f64::from(width) * h / w) as u32 + 40;
                    let fast = min_board_height(dict, &board, width, margin, border_bits);
                    let trial =
                        min_height_by_trial(dict, &board, width, margin, border_bits, up_to);
                    assert_eq!(fast, trial, "{board:?} {width} px wide, margin {margin}");
                    if fast.is_some() {
                        found += 1;
                    } else {
                        none += 1;
                    }
                }
            }
        }
        // Both answers occur, the second from tiny markers and from half pixels at seams.
        assert!(found > 300 && none > 100, "{found} fit, {none} do not");
    }

    #[test]
    fn a_width_no_height_fits_is_told_so() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        // 30 px for 0.24 m: markers of 5 px, fewer than their 6 cells, at any height.
        assert_eq!(min_board_height(dict, &board(), 30, 0, 1), None);
        let err = board_image(dict, &board(), 30, 20, 0, 1).unwrap_err();
        assert!(err.to_string().contains("no height fits"), "{err}");
        // Two markers with no gap, 11 px: both are 5.5 px from the seam, and cvRound (half to
        // even) makes the right one 6 px wide at x = 6, a pixel past the box, at every height
        // where the width sets its side.
        let seam = GridBoard {
            markers_x: 2,
            markers_y: 1,
            marker_length: 0.04,
            separation: 0.0,
            first_id: 0,
        };
        assert_eq!(min_board_height(dict, &seam, 11, 0, 1), None);
        assert_eq!(min_board_height(dict, &seam, 12, 0, 1), Some(6));
    }

    #[test]
    fn listed_ids_are_drawn_where_the_consecutive_ones_are() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let b = board();
        let consecutive: Vec<u32> = (0..35).collect();
        assert_eq!(
            board_image_with_ids(dict, &b, &consecutive, 260, 360, 10, 1).unwrap(),
            board_image(dict, &b, 260, 360, 10, 1).unwrap()
        );
        // Any ids, repeated ones too (as OpenCV), each at its grid place; first_id is not used.
        let mut ids: Vec<u32> = (1..35).map(|k| (k * 17 + 3) % 50).collect();
        ids.push(7); // also the 12th
        assert_eq!(ids.len(), 35);
        let b = GridBoard {
            first_id: 40,
            ..board()
        };
        let img = board_image_with_ids(dict, &b, &ids, 260, 360, 10, 1).unwrap();
        for (k, &id) in ids.iter().enumerate() {
            let (x, y) = ((k % 5) as u32 * 50 + 10, (k / 5) as u32 * 50 + 10);
            let marker = marker_image(dict, id as usize, 40, 1).unwrap();
            let drawn = image::imageops::crop_imm(&img, x, y, 40, 40).to_image();
            assert_eq!(drawn, marker, "marker {k} (id {id})");
        }
        // One id per marker, each in the dictionary.
        let err = board_image_with_ids(dict, &b, &ids[1..], 260, 360, 10, 1).unwrap_err();
        assert!(err.to_string().contains("34 ids for a 5×7 board"), "{err}");
        let mut outside = ids.clone();
        outside[9] = 50;
        let err = board_image_with_ids(dict, &b, &outside, 260, 360, 10, 1).unwrap_err();
        assert!(err.to_string().contains("id 50 is not in"), "{err}");
    }

    #[test]
    fn bad_boards_are_errors() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let too_many = GridBoard {
            first_id: 20,
            ..board()
        };
        assert!(board_image(dict, &too_many, 300, 400, 0, 1).is_err());
        assert!(board_rig_json(dict, &too_many).is_err());
        assert!(board_image(dict, &board(), 300, 400, 150, 1).is_err());
        assert!(board_image(dict, &board(), 0, 400, 0, 1).is_err());
        // Markers of 5 px cannot hold 6 cells.
        assert!(board_image(dict, &board(), 30, 50, 0, 1).is_err());
        assert!(board_svg(dict, &board(), -1.0, 1, 1000.0).is_err());
    }

    #[test]
    fn the_rig_file_is_the_boards_rig() {
        let dict = PredefinedDictionary::Dict5x5_100.get();
        let b = GridBoard {
            first_id: 7,
            separation: 0.0125,
            ..board()
        };
        let rig = parse_rig_file(&board_rig_json(dict, &b).unwrap(), "rig.json").unwrap();
        assert_eq!(rig.markers(), b.rig().unwrap().markers());
        assert_eq!(rig.dictionary(), Some(dict.name()));
    }

    #[test]
    fn the_svg_is_the_board_at_true_size() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let svg = board_svg(dict, &board(), 0.01, 1, 1000.0).unwrap();
        assert!(
            svg.contains("width=\"260mm\" height=\"360mm\""),
            "{svg:.300}"
        );
        assert_eq!(svg.matches("<g>").count(), 35);
        assert!(svg.contains("<title>id 34</title>"));
    }
}
