//! Vector pages for printing, behind one small drawing model with two back-ends: SVG (text) and
//! PDF (through `pdf-writer`). Lengths are millimetres, x to the right, y down from the page's
//! top-left corner, as in SVG; the PDF back-end converts to points (1/72 inch) with y up.
//!
//! The model has what marker sheets need and no more: filled sets of rectangles (one path per
//! set, so cells that touch leave no anti-aliasing seam between them), stroked lines (cut
//! marks, scale bars) and one-line labels in Helvetica (one of PDF's standard fonts, which every
//! reader has: nothing is embedded).

use crate::Error;
use pdf_writer::{Content, Finish, Name, Pdf, Rect, Ref, Str, TextStr};
use std::fmt::Write as _;

/// Millimetres per PDF point.
const MM_PER_PT: f64 = 25.4 / 72.0;

/// One drawing operation.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Rectangles `[x, y, width, height]` filled together, black or white.
    Fill {
        /// The rectangles (their union is filled).
        rects: Vec<[f64; 4]>,
        /// Black ink, or white (paper) drawn over black.
        black: bool,
    },
    /// A black line of the given width.
    Line {
        /// Start point.
        from: [f64; 2],
        /// End point.
        to: [f64; 2],
        /// Stroke width.
        width: f64,
    },
    /// Black text in Helvetica, `at` its baseline's left end, `size` its em height. ASCII only
    /// (what both back-ends encode the same way without a font file).
    Text {
        /// Baseline start.
        at: [f64; 2],
        /// Font size (em height).
        size: f64,
        /// The text.
        text: String,
    },
}

/// A page: its size and what is drawn on it, in order (later shapes over earlier ones).
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Width and height.
    pub size: [f64; 2],
    /// The shapes.
    pub shapes: Vec<Shape>,
}

/// A length for SVG: at most four decimals (0.1 µm), no trailing zeros. The same value always
/// prints the same, so shapes meeting at a line share its coordinate.
pub(super) fn mm(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn check_text(text: &str) -> Result<(), Error> {
    if text.chars().all(|c| c.is_ascii() && !c.is_ascii_control()) {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "label {text:?}: printable ASCII only"
        )))
    }
}

fn escape_xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The page as an SVG document at true size (`width="…mm"`, one user unit per millimetre).
pub fn page_svg(page: &Page, title: &str) -> Result<String, Error> {
    let [w, h] = page.size.map(mm);
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}mm\" height=\"{h}mm\" \
         viewBox=\"0 0 {w} {h}\">\n<title>{}</title>\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n",
        escape_xml(title)
    );
    for shape in &page.shapes {
        match shape {
            Shape::Fill { rects, black } => {
                let _ = write!(
                    svg,
                    "<path fill=\"{}\" shape-rendering=\"crispEdges\" d=\"",
                    if *black { "#000000" } else { "#ffffff" }
                );
                for &[x, y, rw, rh] in rects {
                    let (xa, xb, ya, yb) = (mm(x), mm(x + rw), mm(y), mm(y + rh));
                    let _ = write!(svg, "M{xa} {ya}H{xb}V{yb}H{xa}z");
                }
                svg.push_str("\"/>\n");
            }
            Shape::Line { from, to, width } => {
                let _ = writeln!(
                    svg,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#000000\" \
                     stroke-width=\"{}\"/>",
                    mm(from[0]),
                    mm(from[1]),
                    mm(to[0]),
                    mm(to[1]),
                    mm(*width)
                );
            }
            Shape::Text { at, size, text } => {
                check_text(text)?;
                let _ = writeln!(
                    svg,
                    "<text x=\"{}\" y=\"{}\" font-family=\"Helvetica, Arial, sans-serif\" \
                     font-size=\"{}\">{}</text>",
                    mm(at[0]),
                    mm(at[1]),
                    mm(*size),
                    escape_xml(text)
                );
            }
        }
    }
    svg.push_str("</svg>\n");
    Ok(svg)
}

/// The pages as one PDF document, each page its own size (MediaBox in points). Content streams
/// are left uncompressed: a sheet is a few hundred rectangles.
pub fn pages_pdf(pages: &[Page], title: &str) -> Result<Vec<u8>, Error> {
    if pages.is_empty() {
        return Err(Error::InvalidArgument(
            "a PDF needs at least one page".into(),
        ));
    }
    check_text(title)?;
    let mut pdf = Pdf::new();
    let catalog = Ref::new(1);
    let tree = Ref::new(2);
    let font = Ref::new(3);
    let info = Ref::new(4);
    let font_name = Name(b"F1");
    let page_ref = |i: usize| Ref::new(5 + 2 * i as i32);
    let content_ref = |i: usize| Ref::new(6 + 2 * i as i32);
    pdf.catalog(catalog).pages(tree);
    pdf.pages(tree)
        .kids((0..pages.len()).map(page_ref))
        .count(pages.len() as i32);
    pdf.type1_font(font).base_font(Name(b"Helvetica"));
    pdf.document_info(info)
        .title(TextStr(title))
        .creator(TextStr("seamark"));
    let pt = |v: f64| (v / MM_PER_PT) as f32;
    for (i, page) in pages.iter().enumerate() {
        let [w, h] = page.size;
        let mut p = pdf.page(page_ref(i));
        p.media_box(Rect::new(0.0, 0.0, pt(w), pt(h)));
        p.parent(tree);
        p.contents(content_ref(i));
        p.resources().fonts().pair(font_name, font);
        p.finish();
        // y up from the bottom: a point (x, y) of the page is (x, h − y) in PDF.
        let mut c = Content::new();
        for shape in &page.shapes {
            match shape {
                Shape::Fill { rects, black } => {
                    c.set_fill_gray(if *black { 0.0 } else { 1.0 });
                    for &[x, y, rw, rh] in rects {
                        // The same edge always converts to the same f32, as in the SVG.
                        let (x0, x1) = (pt(x), pt(x + rw));
                        let (y0, y1) = (pt(h - (y + rh)), pt(h - y));
                        c.rect(x0, y0, x1 - x0, y1 - y0);
                    }
                    c.fill_nonzero();
                }
                Shape::Line { from, to, width } => {
                    c.set_stroke_gray(0.0);
                    c.set_line_width(pt(*width));
                    c.move_to(pt(from[0]), pt(h - from[1]));
                    c.line_to(pt(to[0]), pt(h - to[1]));
                    c.stroke();
                }
                Shape::Text { at, size, text } => {
                    check_text(text)?;
                    c.set_fill_gray(0.0);
                    c.begin_text();
                    c.set_font(font_name, pt(*size));
                    c.next_line(pt(at[0]), pt(h - at[1]));
                    c.show(Str(text.as_bytes()));
                    c.end_text();
                }
            }
        }
        pdf.stream(content_ref(i), &c.finish());
    }
    Ok(pdf.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn page() -> Page {
        Page {
            size: [210.0, 297.0],
            shapes: vec![
                Shape::Fill {
                    rects: vec![[10.0, 20.0, 30.0, 30.0]],
                    black: true,
                },
                Shape::Line {
                    from: [5.0, 5.0],
                    to: [9.0, 5.0],
                    width: 0.2,
                },
                Shape::Text {
                    at: [10.0, 60.0],
                    size: 3.0,
                    text: "DICT_4X4_50 id 7 <&>".into(),
                },
            ],
        }
    }

    #[test]
    fn svg_is_true_size_with_escaped_text() {
        let svg = page_svg(&page(), "t").unwrap();
        assert!(svg.contains("width=\"210mm\" height=\"297mm\" viewBox=\"0 0 210 297\""));
        assert!(svg.contains("d=\"M10 20H40V50H10z\""));
        assert!(svg.contains("id 7 &lt;&amp;&gt;</text>"));
    }

    #[test]
    fn pdf_pages_have_their_size_and_flipped_rectangles() {
        let pdf = pages_pdf(&[page(), page()], "sheet").unwrap();
        let text = String::from_utf8_lossy(&pdf);
        assert!(text.starts_with("%PDF-"));
        assert!(text.contains("/Count 2"));
        // A4 in points, and the square 10 mm from the left, 20 mm from the top.
        assert!(
            text.contains("/MediaBox [0 0 595.2756 841.8898]"),
            "{text:.600}"
        );
        let (x, y, s) = (
            10.0 / MM_PER_PT,
            (297.0 - 50.0) / MM_PER_PT,
            30.0 / MM_PER_PT,
        );
        let re = format!("{} {} {} {} re", x as f32, y as f32, s as f32, s as f32);
        assert!(text.contains(&re[..8]), "{re}");
        assert!(text.contains("/BaseFont /Helvetica"));
    }

    #[test]
    fn non_ascii_text_is_refused() {
        let mut p = page();
        p.shapes.push(Shape::Text {
            at: [0.0, 0.0],
            size: 3.0,
            text: "5×7".into(),
        });
        assert!(page_svg(&p, "t").is_err());
        assert!(pages_pdf(&[p], "t").is_err());
        assert!(pages_pdf(&[], "t").is_err());
    }
}
