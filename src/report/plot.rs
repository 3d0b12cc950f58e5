//! The report's figures, drawn once through `plotters`' drawing API and rendered by two of its
//! back-ends: SVG (vector, text as `<text>`) and bitmap (PNG; text rasterised by `ab_glyph`
//! from the bundled DejaVu Sans subset, `fonts/DejaVuSans-subset.ttf`).
//!
//! Colours: the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal Design"), distinguishable
//! with every common colour-vision deficiency; series also differ by position (bars) or marker
//! shape (lines), so the figures survive grey-scale printing.

use crate::Error;
use crate::math;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// The font for every text of the figures.
const FONT: &[u8] = include_bytes!("fonts/DejaVuSans-subset.ttf");
const FAMILY: &str = "sans-serif";

/// Okabe–Ito, without its yellow (too light on white) and with black last.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0x00, 0x00, 0x00), // black
];

/// Figure size in pixels (the PNG's; the SVG's view box).
pub const SIZE: (u32, u32) = (960, 540);

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn ensure_font() -> Result<(), Error> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            result = Err(Error::Format(
                "the bundled report font could not be read".into(),
            ));
        }
    });
    result
}

fn draw_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Format(format!("drawing a figure: {e}"))
}

/// A named series of values.
#[derive(Debug, Clone, PartialEq)]
pub struct Series<T> {
    /// Legend text.
    pub name: String,
    /// The values.
    pub values: Vec<T>,
}

/// Grouped bars: one group per category, one bar per series.
#[derive(Debug, Clone, PartialEq)]
pub struct Bars {
    /// Title above the plot.
    pub title: String,
    /// X axis description.
    pub x_label: String,
    /// Y axis description (with its unit).
    pub y_label: String,
    /// Category names, left to right.
    pub categories: Vec<String>,
    /// One value per category; `None`: no bar (nothing counted).
    pub series: Vec<Series<Option<f64>>>,
    /// Fixed y maximum (100 for percentages); `None`: from the data.
    pub y_max: Option<f64>,
}

/// Lines with point marks.
#[derive(Debug, Clone, PartialEq)]
pub struct Lines {
    /// Title above the plot.
    pub title: String,
    /// X axis description (with its unit).
    pub x_label: String,
    /// Y axis description (with its unit).
    pub y_label: String,
    /// (x, y) points per series, in x order.
    pub series: Vec<Series<(f64, f64)>>,
    /// Fixed y range; `None`: from the data.
    pub y_range: Option<(f64, f64)>,
}

/// A figure of the report.
#[derive(Debug, Clone, PartialEq)]
pub enum Figure {
    /// Grouped bars.
    Bars(Bars),
    /// Lines.
    Lines(Lines),
}

impl Figure {
    /// The title.
    pub fn title(&self) -> &str {
        match self {
            Figure::Bars(b) => &b.title,
            Figure::Lines(l) => &l.title,
        }
    }
}

/// The figure as an SVG document.
pub fn render_svg(figure: &Figure) -> Result<String, Error> {
    ensure_font()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        draw(&root, figure)?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

/// The figure as a PNG file.
pub fn render_png(figure: &Figure) -> Result<Vec<u8>, Error> {
    ensure_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let font = ab_glyph::FontRef::try_from_slice(FONT)
            .map_err(|_| Error::Format("the bundled report font could not be read".into()))?;
        let backend = GlyphText {
            inner: BitMapBackend::with_buffer(&mut rgb, SIZE),
            font,
        };
        let root = backend.into_drawing_area();
        draw(&root, figure)?;
        root.present().map_err(draw_err)?;
    }
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| Error::Format(format!("encoding a figure as PNG: {e}")))?;
    Ok(png)
}

/// The bitmap back-end with text drawn here: plotters 0.3.7's `ab_glyph` text drops each
/// glyph's left bearing (it draws the outline from its bounding box at the pen position), which
/// puts uneven gaps into words. This places every glyph outline at its own pixel bounds on the
/// baseline (`ascent` below the top of the text box) and blends its coverage; everything else
/// goes to [`BitMapBackend`] unchanged.
struct GlyphText<'a> {
    inner: BitMapBackend<'a>,
    font: ab_glyph::FontRef<'static>,
}

type BackendResult<E> = Result<(), plotters_backend::DrawingErrorKind<E>>;

impl GlyphText<'_> {
    /// Width of `text` at `size` px: the advances plus kerning (as plotters measures it).
    fn width(&self, size: f32, text: &str) -> f32 {
        use ab_glyph::{Font, ScaleFont};
        let f = self.font.as_scaled(size);
        let mut x = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let g = f.glyph_id(c);
            if let Some(p) = prev {
                x += f.kern(p, g);
            }
            x += f.h_advance(g);
            prev = Some(g);
        }
        x
    }
}

impl<'a> DrawingBackend for GlyphText<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: plotters_backend::BackendCoord,
        color: plotters_backend::BackendColor,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: plotters_backend::BackendCoord,
        to: plotters_backend::BackendCoord,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: plotters_backend::BackendCoord,
        bottom_right: plotters_backend::BackendCoord,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<
        S: plotters_backend::BackendStyle,
        I: IntoIterator<Item = plotters_backend::BackendCoord>,
    >(
        &mut self,
        path: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: plotters_backend::BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<
        S: plotters_backend::BackendStyle,
        I: IntoIterator<Item = plotters_backend::BackendCoord>,
    >(
        &mut self,
        vert: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: plotters_backend::BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> BackendResult<Self::ErrorType> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn draw_text<TStyle: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: plotters_backend::BackendCoord,
    ) -> BackendResult<Self::ErrorType> {
        use ab_glyph::{Font, ScaleFont, point};
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size() as f32;
        // The text box plotters lays out with: advance width × size / 1.24.
        let width = self.width(size, text).round() as i32;
        let height = (f64::from(size) / 1.24) as i32;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.get_size();
        let font = self.font.clone();
        let scaled = font.as_scaled(size);
        // Baseline: the box of height size/1.24 holds the ascent of DejaVu (0.76 em of the
        // scaled height), so the baseline sits `ascent · 0.8` below the top.
        let baseline = scaled.ascent() * 0.8;
        let mut pen = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(size, point(pen, baseline));
            pen += scaled.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let mut pixels = Vec::new();
            outline.draw(|x, y, coverage| pixels.push((x, y, coverage)));
            for (x, y, coverage) in pixels {
                if coverage <= 0.0 {
                    continue;
                }
                let lx = bounds.min.x as i32 + x as i32 + dx;
                let ly = bounds.min.y as i32 + y as i32 + dy;
                let (tx, ty) = transform.transform(lx, ly);
                let (px, py) = (pos.0 + tx, pos.1 + ty);
                if px >= 0 && px < w as i32 && py >= 0 && py < h as i32 {
                    let c = plotters_backend::BackendColor {
                        alpha: color.alpha * f64::from(coverage.min(1.0)),
                        rgb: color.rgb,
                    };
                    self.inner.draw_pixel((px, py), c)?;
                }
            }
        }
        Ok(())
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, figure: &Figure) -> Result<(), Error> {
    root.fill(&WHITE).map_err(draw_err)?;
    match figure {
        Figure::Bars(b) => draw_bars(root, b),
        Figure::Lines(l) => draw_lines(root, l),
    }
}

/// Width of the legend strip at the right of every figure (pixels).
const LEGEND_WIDTH: u32 = 170;

/// How a series is marked in the legend.
#[derive(Clone, Copy)]
enum Key {
    Bar,
    Line,
}

/// The legend in its own strip, so it never covers data: one row per series.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    names: &[&str],
    key: Key,
) -> Result<(), Error> {
    let style = TextStyle::from((FAMILY, 16).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (j, name) in names.iter().enumerate() {
        let y = 70 + 26 * j as i32;
        let c = colour(j);
        match key {
            Key::Bar => area
                .draw(&Rectangle::new([(8, y - 7), (24, y + 7)], c.filled()))
                .map_err(draw_err)?,
            Key::Line => {
                area.draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2)))
                    .map_err(draw_err)?;
                mark(area, (16, y), j, c)?;
            }
        }
        // Long names are cut to what fits the strip.
        let shown: String = if name.chars().count() > 16 {
            name.chars().take(15).chain(std::iter::once('…')).collect()
        } else {
            (*name).to_string()
        };
        area.draw(&Text::new(shown, (34, y), style.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// A line series' point mark: circle, triangle or cross by series index.
fn mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: (i32, i32),
    j: usize,
    c: RGBColor,
) -> Result<(), Error> {
    match j % 3 {
        0 => area.draw(&Circle::new(p, 4, c.filled())),
        1 => area.draw(&TriangleMarker::new(p, 5, c.filled())),
        _ => area.draw(&Cross::new(p, 4, c.stroke_width(2))),
    }
    .map_err(draw_err)
}

/// A "nice" upper limit for a y axis: 1, 2 or 5 × 10^k at or above `max`.
pub fn nice_max(max: f64) -> f64 {
    if !(max.is_finite() && max > 0.0) {
        return 1.0;
    }
    let p = math::pow(10.0, math::log10(max).floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * p >= max * 1.0001 {
            return m * p;
        }
    }
    10.0 * p
}

fn draw_bars<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &Bars) -> Result<(), Error> {
    let n = b.categories.len().max(1);
    let data_max = b
        .series
        .iter()
        .flat_map(|s| s.values.iter().flatten())
        .fold(0.0f64, |a, &v| a.max(v));
    let y_max = b.y_max.unwrap_or_else(|| nice_max(data_max * 1.1));
    let label_rows = if n > 16 { 2 } else { 1 };
    let (plot, legend) = root.split_horizontally(SIZE.0 - LEGEND_WIDTH);
    let names: Vec<&str> = b.series.iter().map(|s| s.name.as_str()).collect();
    draw_legend(&legend, &names, Key::Bar)?;
    let mut chart = ChartBuilder::on(&plot)
        .caption(&b.title, (FAMILY, 24))
        .margin(14)
        .x_label_area_size(44 + 18 * label_rows)
        .y_label_area_size(78)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0.0..y_max)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_label_formatter(&|_| String::new())
        .y_labels(6)
        .x_desc(b.x_label.as_str())
        .y_desc(b.y_label.as_str())
        .axis_desc_style((FAMILY, 18))
        .label_style((FAMILY, 16))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(draw_err)?;
    let k = b.series.len().max(1);
    let width = 0.8 / k as f64;
    for (j, s) in b.series.iter().enumerate() {
        let c = colour(j);
        let bars = s.values.iter().enumerate().filter_map(move |(i, v)| {
            v.map(|v| {
                let x0 = i as f64 - 0.4 + j as f64 * width;
                // A measured 0 shows as a sliver on the axis; "nothing counted" has no bar.
                let top = v.max(y_max * 0.006);
                Rectangle::new([(x0, 0.0), (x0 + width * 0.92, top)], c.filled())
            })
        });
        chart.draw_series(bars).map_err(draw_err)?;
    }
    // Category names under their groups (drawn here, so they sit exactly at the centres).
    let style = TextStyle::from((FAMILY, 16).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, name) in b.categories.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64, 0.0));
        let row = if label_rows == 2 {
            (i % 2) as i32 * 18
        } else {
            0
        };
        root.draw(&Text::new(name.clone(), (px, py + 6 + row), style.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_lines<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &Lines) -> Result<(), Error> {
    let xs = l.series.iter().flat_map(|s| s.values.iter().map(|p| p.0));
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !(x0.is_finite() && x1.is_finite()) {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 - x0 < 1e-9 {
        (x0, x1) = (x0 - 0.5, x1 + 0.5);
    }
    let pad = (x1 - x0) * 0.03;
    let (y0, y1) = l.y_range.unwrap_or_else(|| {
        let ys: Vec<f64> = l
            .series
            .iter()
            .flat_map(|s| s.values.iter().map(|p| p.1))
            .collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite() && hi.is_finite()) {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            let m = (hi - lo) * 0.08;
            (lo - m, hi + m)
        }
    });
    let (plot, legend) = root.split_horizontally(SIZE.0 - LEGEND_WIDTH);
    let names: Vec<&str> = l.series.iter().map(|s| s.name.as_str()).collect();
    draw_legend(&legend, &names, Key::Line)?;
    let mut chart = ChartBuilder::on(&plot)
        .caption(&l.title, (FAMILY, 24))
        .margin(14)
        .x_label_area_size(56)
        .y_label_area_size(86)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_labels(10)
        .y_labels(6)
        .x_desc(l.x_label.as_str())
        .y_desc(l.y_label.as_str())
        .axis_desc_style((FAMILY, 18))
        .label_style((FAMILY, 16))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(draw_err)?;
    for (j, s) in l.series.iter().enumerate() {
        let c = colour(j);
        chart
            .draw_series(LineSeries::new(s.values.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?;
        // Point marks differ by shape as well as colour.
        if s.values.len() <= 200 {
            for &p in &s.values {
                mark(root, chart.backend_coord(&p), j, c)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bars() -> Figure {
        Figure::Bars(Bars {
            title: "Detection per marker".into(),
            x_label: "Marker id".into(),
            y_label: "Frames with the marker detected (%)".into(),
            categories: vec!["3".into(), "7".into(), "12".into()],
            series: vec![
                Series {
                    name: "day 0".into(),
                    values: vec![Some(100.0), Some(50.0), None],
                },
                Series {
                    name: "day 20".into(),
                    values: vec![Some(80.0), Some(0.0), Some(10.0)],
                },
            ],
            y_max: Some(100.0),
        })
    }

    #[test]
    fn figures_render_as_svg_and_png() {
        let svg = render_svg(&bars()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(
            svg.contains("Marker id") && svg.contains("day 20") && svg.contains("\n12\n</text>")
        );
        let png = render_png(&bars()).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), SIZE);
        // The first series' colour is on the image (a bar), and text made dark pixels.
        assert!(img.pixels().any(|p| p.0 == [0x00, 0x72, 0xB2]));
        assert!(img.pixels().filter(|p| p.0 == [0, 0, 0]).count() > 200);
        let lines = Figure::Lines(Lines {
            title: "Rig position".into(),
            x_label: "Frame".into(),
            y_label: "Position (m)".into(),
            series: vec![Series {
                name: "x".into(),
                values: vec![(0.0, 1.0), (1.0, 1.5), (2.0, 1.25)],
            }],
            y_range: None,
        });
        assert!(render_svg(&lines).unwrap().contains("Rig position"));
        assert!(!render_png(&lines).unwrap().is_empty());
        // Degenerate inputs draw an empty frame rather than failing.
        let empty = Figure::Lines(Lines {
            title: "nothing".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![],
            y_range: None,
        });
        assert!(render_svg(&empty).is_ok());
    }

    #[test]
    fn nice_axis_maxima() {
        assert_eq!(nice_max(0.0), 1.0);
        assert_eq!(nice_max(0.8), 1.0);
        assert_eq!(nice_max(1.2), 2.0);
        assert_eq!(nice_max(37.0), 50.0);
        assert_eq!(nice_max(60.0), 100.0);
        assert_eq!(nice_max(100.0), 200.0);
    }
}
