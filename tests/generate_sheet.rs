//! Print sheets (`seamark::generate::sheet`) through their files: the PDF's and the SVG's own
//! drawing operators are rasterised here (rectangle fills, the only ink the markers use), and
//! seamark must find on every page exactly the markers the sheet put there, at their true size.

use seamark::generate::{Paper, SheetSpec, page_svg, pages_pdf, parse_ids, sheet};
use seamark::{Detector, DetectorParameters, PredefinedDictionary};

/// Pixels per millimetre of the test renderings.
const PX_PER_MM: f64 = 4.0;

/// Paints the axis-aligned rectangles `[x0, y0, x1, y1]` (millimetres, y down) with their grey
/// (0 or 255), in order, sampling each pixel at its centre.
fn paint(size_mm: [f64; 2], fills: &[([f64; 4], u8)]) -> image::GrayImage {
    let (w, h) = (
        (size_mm[0] * PX_PER_MM).round() as u32,
        (size_mm[1] * PX_PER_MM).round() as u32,
    );
    let mut img = image::GrayImage::from_pixel(w, h, image::Luma([255]));
    for &([x0, y0, x1, y1], v) in fills {
        let lo = |a: f64| ((a * PX_PER_MM - 0.5).ceil().max(0.0)) as u32;
        let (ia, ib) = (lo(x0), lo(x1).min(w));
        let (ja, jb) = (lo(y0), lo(y1).min(h));
        for j in ja..jb {
            for i in ia..ib {
                img.put_pixel(i, j, image::Luma([v]));
            }
        }
    }
    img
}

/// The page contents of a PDF written by `pages_pdf` (uncompressed streams, in page order):
/// `g` sets the fill grey, `re` adds a rectangle, `f` fills them; text objects are skipped.
fn pdf_fills(pdf: &[u8], page_height_mm: f64) -> Vec<Vec<([f64; 4], u8)>> {
    let text = String::from_utf8_lossy(pdf);
    let pt = 25.4 / 72.0;
    let mut pages = Vec::new();
    for stream in text.split(">>\nstream\n").skip(1) {
        let body = stream.split("endstream").next().unwrap();
        let (mut fills, mut pending, mut grey) = (Vec::new(), Vec::new(), 0u8);
        let mut nums: Vec<f64> = Vec::new();
        let mut in_text = false;
        for tok in body.split_whitespace() {
            match tok {
                "BT" => in_text = true,
                "ET" => in_text = false,
                _ if in_text => {}
                "g" => grey = (nums.pop().unwrap() * 255.0).round() as u8,
                "re" => {
                    let n = nums.len();
                    let [x, y, w, h]: [f64; 4] = nums[n - 4..].try_into().unwrap();
                    // Back to millimetres, y down.
                    pending.push([
                        x * pt,
                        page_height_mm - (y + h) * pt,
                        (x + w) * pt,
                        page_height_mm - y * pt,
                    ]);
                }
                "f" => fills.extend(pending.drain(..).map(|r| (r, grey))),
                _ => {
                    if let Ok(v) = tok.parse::<f64>() {
                        nums.push(v);
                        continue;
                    }
                }
            }
            if !tok.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '.') {
                nums.clear();
            }
        }
        pages.push(fills);
    }
    pages
}

/// The fills of an SVG page written by `page_svg`: `<path fill=... d="M x y H x V y H x z...">`.
fn svg_fills(svg: &str) -> Vec<([f64; 4], u8)> {
    let mut fills = Vec::new();
    for path in svg.split("<path ").skip(1) {
        let grey = if path.starts_with("fill=\"#000000\"") {
            0
        } else {
            255
        };
        let d = path
            .split("d=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        for sub in d.split('M').filter(|s| !s.is_empty()) {
            let nums: Vec<f64> = sub
                .split(|c: char| c == ' ' || c.is_ascii_alphabetic())
                .filter(|s| !s.is_empty())
                .map(|s| s.parse().unwrap())
                .collect();
            // M x0 y0 H x1 V y1 H x0 z
            fills.push(([nums[0], nums[1], nums[2], nums[3]], grey));
        }
    }
    fills
}

fn found_ids(img: &image::GrayImage, inverted: bool) -> Vec<(u32, [[f32; 2]; 4])> {
    let dict = PredefinedDictionary::Dict5x5_100.get();
    let params = DetectorParameters {
        detect_inverted_marker: inverted,
        ..Default::default()
    };
    let mut found: Vec<_> = Detector::new(dict, params)
        .unwrap()
        .detect(img)
        .unwrap()
        .markers
        .into_iter()
        .map(|m| (m.id, m.corners))
        .collect();
    found.sort_by_key(|f| f.0);
    found
}

#[test]
fn every_page_of_the_pdf_and_svg_holds_its_markers_at_true_size() {
    let dict = PredefinedDictionary::Dict5x5_100.get();
    for (paper, inverted, ids, mm) in [
        (Paper::A4, false, "0-7,42,99", 40.0),
        (Paper::Letter, true, "10-14", 60.0),
        (Paper::A3, false, "3,1,2", 100.0),
    ] {
        let spec = SheetSpec {
            ids: parse_ids(ids).unwrap(),
            marker_mm: mm,
            paper,
            margin_mm: 10.0,
            border_bits: 1,
            inverted,
        };
        let s = sheet(dict, &spec).unwrap();
        let size = paper.size_mm();
        let pdf = pages_pdf(&s.pages, "test sheet").unwrap();
        let from_pdf = pdf_fills(&pdf, size[1]);
        assert_eq!(from_pdf.len(), s.pages.len(), "{paper:?}: pages in the PDF");
        for (p, page) in s.pages.iter().enumerate() {
            let svg = page_svg(page, "test sheet").unwrap();
            for (what, fills) in [("pdf", &from_pdf[p]), ("svg", &svg_fills(&svg))] {
                let img = paint(size, fills);
                let found = found_ids(&img, inverted);
                let mut want: Vec<_> = s.placed.iter().filter(|m| m.page == p).collect();
                want.sort_by_key(|m| m.id);
                assert_eq!(
                    found.iter().map(|f| f.0 as usize).collect::<Vec<_>>(),
                    want.iter().map(|m| m.id).collect::<Vec<_>>(),
                    "{paper:?} page {p} from the {what}"
                );
                for (f, m) in found.iter().zip(&want) {
                    // Top-left corner at the placement, the side at the requested millimetres.
                    let px = |v: f64| v * PX_PER_MM - 0.5;
                    let c = f.1;
                    assert!(
                        (f64::from(c[0][0]) - px(m.at[0])).abs() < 1.0
                            && (f64::from(c[0][1]) - px(m.at[1])).abs() < 1.0,
                        "{paper:?} {what} id {}: {:?} vs {:?}",
                        m.id,
                        c,
                        m.at
                    );
                    let side = f64::from(c[1][0] - c[0][0]) / PX_PER_MM;
                    assert!((side - mm).abs() < 0.5, "{what} id {}: {side} mm", m.id);
                }
            }
        }
    }
}
