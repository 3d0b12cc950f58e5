//! Print sheets: markers at true size on A4, A3 or Letter pages, each with its id and
//! dictionary printed under it and cut marks at its corners, as many pages as the ids need.
//!
//! Each marker sits in a tile: the marker (`marker_mm`, its black border's outer edge, the length
//! a pose needs) inside a quiet zone one cell wide (white; black for inverted markers, whose
//! surround is the dark enclosure), which is where to cut. Cut marks are short lines on the
//! extensions of the tile's edges, 1 to 4 mm outside its corners, in the gaps between tiles. The
//! tiles fill the page row by row inside the margins, centred across; the last line of every page
//! says what is printed and carries a 50 mm scale bar to check that it printed at 100 %.

use super::draw::{Page, Shape};
use super::marker::cells;
use crate::{Dictionary, Error};

/// Paper sizes (millimetres, portrait).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Paper {
    /// ISO A4, 210 × 297 mm.
    A4,
    /// ISO A3, 297 × 420 mm.
    A3,
    /// US Letter, 8.5 × 11 in.
    Letter,
}

impl Paper {
    /// Width and height in millimetres.
    pub fn size_mm(self) -> [f64; 2] {
        match self {
            Paper::A4 => [210.0, 297.0],
            Paper::A3 => [297.0, 420.0],
            Paper::Letter => [215.9, 279.4],
        }
    }

    /// `a4`, `a3` or `letter` (any case).
    pub fn from_name(name: &str) -> Result<Paper, Error> {
        match name.to_ascii_lowercase().as_str() {
            "a4" => Ok(Paper::A4),
            "a3" => Ok(Paper::A3),
            "letter" => Ok(Paper::Letter),
            _ => Err(Error::InvalidArgument(format!(
                "paper {name:?}: a4, a3 or letter"
            ))),
        }
    }
}

/// What to print.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetSpec {
    /// Marker ids, in print order.
    pub ids: Vec<usize>,
    /// The marker's side in millimetres (outer edge of its black border).
    pub marker_mm: f64,
    /// Paper.
    pub paper: Paper,
    /// Page margin in millimetres (nothing is printed in it).
    pub margin_mm: f64,
    /// Border width in cells.
    pub border_bits: u32,
    /// White code on black (the plate of a 3D binary marker).
    pub inverted: bool,
}

/// Horizontal gap between tiles (room for both tiles' cut marks).
const GAP_X: f64 = 10.0;
/// Space under a tile for its label (below the cut marks), and the gap to the next row's marks.
const LABEL_H: f64 = 9.0;
const GAP_Y: f64 = LABEL_H + 5.0;
/// Footer height (info line and scale bar) above the bottom margin.
const FOOTER_H: f64 = 10.0;
/// Cut marks: from 1 mm to 4 mm outside the corner, 0.2 mm wide.
const MARK_FROM: f64 = 1.0;
const MARK_TO: f64 = 4.0;
const MARK_W: f64 = 0.2;
/// Label and footer text size.
const TEXT: f64 = 3.0;

/// Where one marker goes on a page.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    /// Page index (0-based).
    pub page: usize,
    /// Marker id.
    pub id: usize,
    /// Top-left corner of the marker (its black border), millimetres from the page's top-left.
    pub at: [f64; 2],
}

/// The pages of a sheet and where each marker is on them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sheet {
    /// The pages, ready for [`super::draw::page_svg`] or [`super::draw::pages_pdf`].
    pub pages: Vec<Page>,
    /// Every marker's placement, in `ids` order.
    pub placed: Vec<Placed>,
    /// Markers per page (columns × rows).
    pub grid: [usize; 2],
}

/// Parses an id list such as `0-11,20,30-32` (ranges inclusive) into ids in that order.
pub fn parse_ids(text: &str) -> Result<Vec<usize>, Error> {
    let bad = |part: &str, why: &str| {
        Error::InvalidArgument(format!(
            "ids {text:?}: {part:?} {why} (expected e.g. 0-11,20)"
        ))
    };
    let mut ids = Vec::new();
    for part in text.split(',').map(str::trim) {
        let num = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| bad(part, "is not a number"))
        };
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (num(a)?, num(b)?);
                if b < a {
                    return Err(bad(part, "runs backwards"));
                }
                if b - a >= 100_000 || ids.len() + (b - a) >= 100_000 {
                    return Err(bad(part, "is more than 100000 ids"));
                }
                ids.extend(a..=b);
            }
            None => ids.push(num(part)?),
        }
    }
    Ok(ids)
}

/// Lays out the sheet: every id checked against the dictionary, tiles on as many pages as needed.
/// Errors when a marker cannot fit the paper, naming the largest that would.
pub fn sheet(dict: &Dictionary, spec: &SheetSpec) -> Result<Sheet, Error> {
    if spec.ids.is_empty() {
        return Err(Error::InvalidArgument("no marker ids to print".into()));
    }
    if !(spec.marker_mm.is_finite() && spec.marker_mm > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "marker size {} mm: a positive length",
            spec.marker_mm
        )));
    }
    if !(spec.margin_mm.is_finite() && spec.margin_mm >= 0.0) {
        return Err(Error::InvalidArgument(format!(
            "margin {} mm: zero or a positive length",
            spec.margin_mm
        )));
    }
    // Every id's cells, checked before anything is laid out.
    let codes = spec
        .ids
        .iter()
        .map(|&id| cells(dict, id, spec.border_bits))
        .collect::<Result<Vec<_>, _>>()?;
    let t = codes[0].0;
    let cell = spec.marker_mm / t as f64;
    let tile = spec.marker_mm + 2.0 * cell;
    let [pw, ph] = spec.paper.size_mm();
    let avail_w = pw - 2.0 * spec.margin_mm;
    let avail_h = ph - 2.0 * spec.margin_mm - FOOTER_H;
    let fit = |avail: f64, gap: f64| ((avail + gap) / (tile + gap)).floor().max(0.0) as usize;
    let (cols, rows) = (fit(avail_w, GAP_X), fit(avail_h - LABEL_H, GAP_Y));
    if cols == 0 || rows == 0 {
        // The tile is t + 2 cells wide: the largest marker whose tile and label fit.
        let largest = (avail_w.min(avail_h - LABEL_H) * t as f64 / (t + 2) as f64).max(0.0);
        let largest = (largest * 10.0).floor() / 10.0;
        return Err(Error::InvalidArgument(format!(
            "a {} mm marker (with its one-cell quiet zone and label) does not fit {:?} paper with \
             {} mm margins: at most {largest:.1} mm, or larger paper",
            spec.marker_mm, spec.paper, spec.margin_mm
        )));
    }
    let per_page = cols * rows;
    let page_count = spec.ids.len().div_ceil(per_page);
    let used_w = cols as f64 * tile + (cols - 1) as f64 * GAP_X;
    let left = spec.margin_mm + (avail_w - used_w) / 2.0;
    let top = spec.margin_mm;
    let mut pages: Vec<Page> = (0..page_count)
        .map(|_| Page {
            size: [pw, ph],
            shapes: Vec::new(),
        })
        .collect();
    let mut placed = Vec::with_capacity(spec.ids.len());
    for (k, (&id, (_, tiny))) in spec.ids.iter().zip(&codes).enumerate() {
        let (page, slot) = (k / per_page, k % per_page);
        let (c, r) = (slot % cols, slot / cols);
        let tx = left + c as f64 * (tile + GAP_X);
        let ty = top + r as f64 * (tile + GAP_Y);
        let shapes = &mut pages[page].shapes;
        // Edges on the grid of cells from the tile's corner: the tile, the marker and every
        // cell edge are the same numbers wherever they meet.
        let edge = |origin: f64, k: usize| origin + k as f64 * cell;
        let (mx, my) = (edge(tx, 1), edge(ty, 1));
        // Ink: the marker's black cells (and, inverted, the quiet zone around the white code).
        let ink_on = |v: u8| (v == 0) != spec.inverted;
        let mut ink = Vec::new();
        if spec.inverted {
            ink.push([tx, ty, tile, tile]);
        } else {
            ink.push([mx, my, spec.marker_mm, spec.marker_mm]);
        }
        let mut paper_runs = Vec::new();
        // Runs of paper colour inside the inked square.
        for (row, start, end) in super::marker::cell_runs(tiny, t, move |v| !ink_on(v)) {
            let (xa, xb) = (edge(mx, start), edge(mx, end));
            let (ya, yb) = (edge(my, row), edge(my, row + 1));
            paper_runs.push([xa, ya, xb - xa, yb - ya]);
        }
        shapes.push(Shape::Fill {
            rects: ink,
            black: true,
        });
        if !paper_runs.is_empty() {
            shapes.push(Shape::Fill {
                rects: paper_runs,
                black: false,
            });
        }
        cut_marks(shapes, [tx, ty], tile);
        let label = format!(
            "{} id {id}{}",
            dict.name(),
            if spec.inverted { " (inverted)" } else { "" }
        );
        // Helvetica's characters average under 0.6 em: shrink long labels to their tile and gap.
        let size = TEXT.min((tile + GAP_X - 2.0) / (0.6 * label.len() as f64));
        shapes.push(Shape::Text {
            at: [tx, ty + tile + MARK_TO + 1.0 + size],
            size,
            text: label,
        });
        placed.push(Placed {
            page,
            id,
            at: [mx, my],
        });
    }
    for (i, page) in pages.iter_mut().enumerate() {
        footer(page, spec, dict, i, page_count);
    }
    Ok(Sheet {
        pages,
        placed,
        grid: [cols, rows],
    })
}

/// Two short lines at each corner of the tile, on its edges' extensions, outside it.
fn cut_marks(shapes: &mut Vec<Shape>, [x, y]: [f64; 2], side: f64) {
    for (cx, sx) in [(x, -1.0), (x + side, 1.0)] {
        for (cy, sy) in [(y, -1.0), (y + side, 1.0)] {
            shapes.push(Shape::Line {
                from: [cx + sx * MARK_FROM, cy],
                to: [cx + sx * MARK_TO, cy],
                width: MARK_W,
            });
            shapes.push(Shape::Line {
                from: [cx, cy + sy * MARK_FROM],
                to: [cx, cy + sy * MARK_TO],
                width: MARK_W,
            });
        }
    }
}

/// The page's last lines: a 50 mm bar, then what is printed, how to print it, the page number.
fn footer(page: &mut Page, spec: &SheetSpec, dict: &Dictionary, index: usize, count: usize) {
    let [_, ph] = page.size;
    let base = ph - spec.margin_mm - 1.0;
    let (x, y, bar) = (spec.margin_mm, base - 6.0, 50.0);
    page.shapes.push(Shape::Line {
        from: [x, y],
        to: [x + bar, y],
        width: 0.3,
    });
    for x in [x, x + bar] {
        page.shapes.push(Shape::Line {
            from: [x, y - 1.5],
            to: [x, y + 1.5],
            width: 0.3,
        });
    }
    page.shapes.push(Shape::Text {
        at: [x + bar + 2.0, y + 1.0],
        size: TEXT,
        text: "50 mm: check the print".into(),
    });
    let text = format!(
        "seamark: {}, markers {} mm (outer edge of the black border). Print at 100 % / actual \
         size. Page {} of {count}.",
        dict.name(),
        spec.marker_mm,
        index + 1
    );
    let size = TEXT.min((page.size[0] - 2.0 * spec.margin_mm) / (0.6 * text.len() as f64));
    page.shapes.push(Shape::Text {
        at: [spec.margin_mm, base],
        size,
        text,
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;

    fn spec(ids: &str, mm: f64) -> SheetSpec {
        SheetSpec {
            ids: parse_ids(ids).unwrap(),
            marker_mm: mm,
            paper: Paper::A4,
            margin_mm: 10.0,
            border_bits: 1,
            inverted: false,
        }
    }

    #[test]
    fn ids_parse_as_ranges_and_singles() {
        assert_eq!(parse_ids("0-3,7, 9-9").unwrap(), vec![0, 1, 2, 3, 7, 9]);
        for bad in ["", "3-1", "a", "1,,2", "0-1000000", "-2"] {
            assert!(parse_ids(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn tiles_fill_pages_without_overlap_inside_the_margins() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let s = sheet(dict, &spec("0-11,20", 50.0)).unwrap();
        // 50 mm markers (6 cells): tiles of 66.7 mm; A4 less 10 mm margins takes 2 × 3.
        assert_eq!(s.grid, [2, 3]);
        assert_eq!(s.pages.len(), 3);
        assert_eq!(s.placed.len(), 13);
        assert_eq!(s.placed[12].id, 20);
        let cell = 50.0 / 6.0;
        for (i, a) in s.placed.iter().enumerate() {
            let [x, y] = a.at;
            assert!(x - cell >= 10.0 && x + 50.0 + cell <= 200.0, "{a:?}");
            assert!(
                y - cell >= 10.0 && y + 50.0 + cell <= 297.0 - 10.0 - FOOTER_H,
                "{a:?}"
            );
            for b in &s.placed[i + 1..] {
                if a.page == b.page {
                    let apart = (a.at[0] - b.at[0]).abs().max((a.at[1] - b.at[1]).abs());
                    assert!(apart >= 50.0 + 2.0 * cell + GAP_X - 1e-9, "{a:?} {b:?}");
                }
            }
        }
    }

    #[test]
    fn a_marker_too_large_for_the_paper_is_an_error_naming_what_fits() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let err = sheet(dict, &spec("0", 200.0)).unwrap_err().to_string();
        assert!(err.contains("at most"), "{err}");
        let most: f64 = err.split("at most ").nth(1).unwrap()[..5]
            .trim()
            .parse()
            .unwrap();
        assert!(sheet(dict, &spec("0", most)).is_ok());
        assert!(sheet(dict, &spec("50", 50.0)).is_err());
        assert!(sheet(dict, &spec("0", 0.0)).is_err());
    }
}
