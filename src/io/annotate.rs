//! Drawing detections onto an RGB image: marker outlines with the first corner highlighted and
//! the id written at the centre (as OpenCV's `cv::aruco::drawDetectedMarkers`,
//! objdetect/src/aruco/aruco_detector.cpp), and pose axes from already-projected points (as
//! `cv::drawFrameAxes`, calib3d/src/solvepnp.cpp: x red, y green, z blue).
//!
//! No anti-aliasing and no font files: lines are rasterised with Bresenham's algorithm after
//! clipping to the image, text uses a built-in 5×7 bitmap font (digits, `i d f t x y z`,
//! `= - . : ?` and space; any other character is drawn as `?`). Every function clips to the
//! image and silently skips non-finite coordinates: nothing here panics, whatever the points.
//!
//! Coordinates use OpenCV's convention (pixel centres at integers); like OpenCV, which converts
//! the corners to integer points before drawing, every point is rounded to the nearest pixel.

use crate::detection::Marker;
use image::{GrayImage, Rgb, RgbImage};

/// Red.
pub const RED: Rgb<u8> = Rgb([255, 0, 0]);
/// Green.
pub const GREEN: Rgb<u8> = Rgb([0, 255, 0]);
/// Blue.
pub const BLUE: Rgb<u8> = Rgb([0, 0, 255]);

/// Colours and sizes for [`draw_marker`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MarkerStyle {
    /// The outline's colour.
    pub border: Rgb<u8>,
    /// The 7×7 square around the first corner.
    pub corner: Rgb<u8>,
    /// The `id=N` text.
    pub text: Rgb<u8>,
    /// Outline thickness in pixels (OpenCV: 1).
    pub thickness: u32,
    /// Font scale: each font pixel becomes `text_scale`² image pixels (glyphs are 7 high).
    pub text_scale: u32,
}

impl MarkerStyle {
    /// OpenCV's colour scheme for a border colour: `drawDetectedMarkers` swaps two channels of
    /// the border colour for the text (in RGB: green ↔ blue) and two others for the first-corner
    /// mark (in RGB: red ↔ green).
    pub fn from_border(border: Rgb<u8>) -> Self {
        let [r, g, b] = border.0;
        MarkerStyle {
            border,
            corner: Rgb([g, r, b]),
            text: Rgb([r, b, g]),
            thickness: 1,
            text_scale: 2,
        }
    }
}

impl Default for MarkerStyle {
    /// OpenCV's default: green outline, red first corner, blue text.
    fn default() -> Self {
        Self::from_border(GREEN)
    }
}

/// The colour OpenCV's samples use for rejected candidates (`Scalar(100, 0, 255)` in BGR).
pub const REJECTED: Rgb<u8> = Rgb([255, 0, 100]);

/// A gray image as RGB (for drawing in colour on a frame).
pub fn gray_to_rgb(gray: &GrayImage) -> RgbImage {
    let mut raw = Vec::with_capacity(gray.as_raw().len() * 3);
    for &v in gray.as_raw() {
        raw.extend_from_slice(&[v, v, v]);
    }
    // Same dimensions and exactly 3 bytes per pixel: from_raw cannot fail; fall back to an
    // empty image rather than panic.
    RgbImage::from_raw(gray.width(), gray.height(), raw).unwrap_or_default()
}

/// Fills the axis-aligned square of `size` pixels whose top-left pixel is `(x, y)`, clipped.
fn stamp(img: &mut RgbImage, x: i64, y: i64, size: u32, color: Rgb<u8>) {
    let size = i64::from(size.max(1));
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let (x0, x1) = (x.max(0), x.saturating_add(size).min(w));
    let (y0, y1) = (y.max(0), y.saturating_add(size).min(h));
    for yy in y0..y1 {
        for xx in x0..x1 {
            img.put_pixel(xx as u32, yy as u32, color);
        }
    }
}

/// Largest brush or font scale used: anything larger covers any image anyway.
fn clamp_size(img: &RgbImage, size: u32) -> u32 {
    size.clamp(
        1,
        img.width()
            .max(img.height())
            .saturating_mul(2)
            .saturating_add(1),
    )
}

/// A finite coordinate rounded to a pixel index, clamped far outside any image (±2⁴⁰) so that
/// later arithmetic cannot overflow.
fn pixel_index(v: f32) -> i64 {
    const FAR: f64 = (1u64 << 40) as f64;
    f64::from(v).round().clamp(-FAR, FAR) as i64
}

/// Clips the segment `a`–`b` to the rectangle `[lo, hi]²`-style box (Liang–Barsky); `None` when
/// it lies entirely outside.
fn clip(a: [f64; 2], b: [f64; 2], min: [f64; 2], max: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for axis in 0..2 {
        for (p, q) in [
            (-d[axis], a[axis] - min[axis]),
            (d[axis], max[axis] - a[axis]),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    if r > t1 {
                        return None;
                    }
                    t0 = t0.max(r);
                } else {
                    if r < t0 {
                        return None;
                    }
                    t1 = t1.min(r);
                }
            }
        }
    }
    Some((
        [a[0] + t0 * d[0], a[1] + t0 * d[1]],
        [a[0] + t1 * d[0], a[1] + t1 * d[1]],
    ))
}

/// Draws a straight line from `a` to `b`, `thickness` pixels wide (a square brush), clipped to
/// the image. Non-finite endpoints draw nothing.
pub fn draw_line(img: &mut RgbImage, a: [f32; 2], b: [f32; 2], color: Rgb<u8>, thickness: u32) {
    let a = [f64::from(a[0]), f64::from(a[1])];
    let b = [f64::from(b[0]), f64::from(b[1])];
    if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) || img.width() == 0 || img.height() == 0 {
        return;
    }
    let t = clamp_size(img, thickness);
    if t == 1
        && let (Some(p), Some(q)) = (inside_pixel(img, a), inside_pixel(img, b))
    {
        opencv_line_8(img, p, q, color);
        return;
    }
    let margin = f64::from(t) + 1.0;
    let min = [-margin, -margin];
    let max = [
        f64::from(img.width()) - 1.0 + margin,
        f64::from(img.height()) - 1.0 + margin,
    ];
    let Some((a, b)) = clip(a, b, min, max) else {
        return;
    };
    // After clipping every coordinate is within the image plus the margin: the casts are exact.
    let (mut x0, mut y0) = (a[0].round() as i64, a[1].round() as i64);
    let (x1, y1) = (b[0].round() as i64, b[1].round() as i64);
    let offset = i64::from((t - 1) / 2);
    let dx = (x1 - x0).abs();
    let dy = -(y1 - y0).abs();
    let sx = if x0 < x1 { 1 } else { -1 };
    let sy = if y0 < y1 { 1 } else { -1 };
    let mut err = dx + dy;
    loop {
        stamp(img, x0 - offset, y0 - offset, t, color);
        if x0 == x1 && y0 == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x0 += sx;
        }
        if e2 <= dx {
            err += dx;
            y0 += sy;
        }
    }
}

/// The pixel of a point with integral coordinates inside the image, else `None`.
fn inside_pixel(img: &RgbImage, p: [f64; 2]) -> Option<(i64, i64)> {
    let (x, y) = (p[0].round(), p[1].round());
    let inside = x >= 0.0 && y >= 0.0 && x < f64::from(img.width()) && y < f64::from(img.height());
    inside.then_some((x as i64, y as i64))
}

/// A one-pixel line between two pixels inside the image, pixel for pixel as OpenCV's
/// `cv::line(..., thickness 1, LINE_8)` draws it: `cv::LineIterator` with 8-connectivity,
/// walked left to right (imgproc/src/drawing.cpp, `Line`). Along the major axis one step per
/// pixel; the error starts at `major − 2·minor`, and a negative error (before the update) also
/// steps the minor axis — which decides the ties that a symmetric Bresenham breaks the other
/// way.
fn opencv_line_8(img: &mut RgbImage, p: (i64, i64), q: (i64, i64), color: Rgb<u8>) {
    let ((x0, y0), (x1, y1)) = if q.0 < p.0 { (q, p) } else { (p, q) };
    let dx = x1 - x0;
    let ystep = if y1 < y0 { -1 } else { 1 };
    let dy = (y1 - y0).abs();
    let x_major = dx >= dy;
    let (major, minor) = if x_major { (dx, dy) } else { (dy, dx) };
    let mut err = major - 2 * minor;
    let (mut x, mut y) = (x0, y0);
    for _ in 0..=major {
        // Both ends are inside and the walk stays between them: the casts are exact.
        img.put_pixel(x as u32, y as u32, color);
        let minor_step = err < 0;
        err += -2 * minor + if minor_step { 2 * major } else { 0 };
        if x_major {
            x += 1;
            if minor_step {
                y += ystep;
            }
        } else {
            y += ystep;
            if minor_step {
                x += 1;
            }
        }
    }
}

/// Draws the outline of the square from `center - half` to `center + half` (OpenCV's first-corner
/// mark is `half = 3`).
pub fn draw_square(img: &mut RgbImage, center: [f32; 2], half: f32, color: Rgb<u8>) {
    let [x, y] = center;
    let (l, r, t, b) = (x - half, x + half, y - half, y + half);
    draw_line(img, [l, t], [r, t], color, 1);
    draw_line(img, [r, t], [r, b], color, 1);
    draw_line(img, [r, b], [l, b], color, 1);
    draw_line(img, [l, b], [l, t], color, 1);
}

/// Glyph height and width of the built-in font, in font pixels; characters advance by 6.
const GLYPH_H: u32 = 7;
const GLYPH_W: u32 = 5;
const ADVANCE: u32 = 6;

/// The 5×7 glyph of `c`: one byte per row, bit 4 the leftmost column.
fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'i' => [0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E],
        'd' => [0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F],
        'f' => [0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08],
        't' => [0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06],
        'x' => [0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11],
        'y' => [0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E],
        'z' => [0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        ' ' => [0x00; 7],
        _ => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04],
    }
}

/// Width and height in pixels of `text` drawn at `scale`.
pub fn text_size(text: &str, scale: u32) -> (u32, u32) {
    let n = text.chars().count() as u32;
    let w = if n == 0 {
        0
    } else {
        (n - 1) * ADVANCE + GLYPH_W
    };
    (w.saturating_mul(scale), GLYPH_H.saturating_mul(scale))
}

/// Writes `text` with its bottom-left corner at `origin` (as `cv::putText`'s `org`), each font
/// pixel a `scale`×`scale` square.
pub fn draw_text(img: &mut RgbImage, origin: [f32; 2], text: &str, color: Rgb<u8>, scale: u32) {
    if !(origin[0].is_finite() && origin[1].is_finite()) {
        return;
    }
    let scale = clamp_size(img, scale);
    let s = i64::from(scale);
    let x0 = pixel_index(origin[0]);
    let top = pixel_index(origin[1]) - i64::from(GLYPH_H) * s + 1;
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    for (k, c) in text.chars().enumerate() {
        let gx = x0 + k as i64 * i64::from(ADVANCE) * s;
        if gx >= w {
            break;
        }
        if gx + i64::from(GLYPH_W) * s < 0 || top >= h || top + i64::from(GLYPH_H) * s < 0 {
            continue;
        }
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..GLYPH_W {
                if bits & (0x10 >> col) != 0 {
                    stamp(
                        img,
                        gx + i64::from(col) * s,
                        top + row as i64 * s,
                        scale,
                        color,
                    );
                }
            }
        }
    }
}

/// Rounds a point to its pixel, as OpenCV's conversion to integer points does (`cvRound`:
/// halves to even).
fn round_point(p: [f32; 2]) -> [f32; 2] {
    [p[0].round_ties_even(), p[1].round_ties_even()]
}

/// Draws one marker as `cv::aruco::drawDetectedMarkers` does: the four sides, a square of
/// half-size 3 around the first corner, and `id=N` with its bottom-left at the corners' mean.
pub fn draw_marker(
    img: &mut RgbImage,
    corners: &[[f32; 2]; 4],
    id: Option<u32>,
    style: &MarkerStyle,
) {
    let c = corners.map(round_point);
    for j in 0..4 {
        draw_line(img, c[j], c[(j + 1) % 4], style.border, style.thickness);
    }
    draw_square(img, c[0], 3.0, style.corner);
    if let Some(id) = id {
        let cx = (c[0][0] + c[1][0] + c[2][0] + c[3][0]) / 4.0;
        let cy = (c[0][1] + c[1][1] + c[2][1] + c[3][1]) / 4.0;
        draw_text(
            img,
            [cx, cy],
            &format!("id={id}"),
            style.text,
            style.text_scale,
        );
    }
}

/// Draws every marker with its id.
pub fn draw_markers(img: &mut RgbImage, markers: &[Marker], style: &MarkerStyle) {
    for m in markers {
        draw_marker(img, &m.corners, Some(m.id), style);
    }
}

/// Draws rejected candidates (outlines and first-corner marks, no ids) in `color`.
pub fn draw_rejected(img: &mut RgbImage, quads: &[[[f32; 2]; 4]], color: Rgb<u8>) {
    let style = MarkerStyle::from_border(color);
    for q in quads {
        draw_marker(img, q, None, &style);
    }
}

/// A pose's axes projected into the image: the marker's origin and the ends of its x, y and z
/// axes (for `cv::drawFrameAxes`, the projections of (0,0,0), (L,0,0), (0,L,0), (0,0,L)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxesPoints {
    /// The projected origin.
    pub origin: [f32; 2],
    /// The projected end of the x axis.
    pub x: [f32; 2],
    /// The projected end of the y axis.
    pub y: [f32; 2],
    /// The projected end of the z axis.
    pub z: [f32; 2],
}

/// Draws pose axes as `cv::drawFrameAxes` does: x red, y green, z blue, in that order, each
/// `thickness` pixels wide (OpenCV's default 3).
pub fn draw_axes(img: &mut RgbImage, axes: &AxesPoints, thickness: u32) {
    let o = round_point(axes.origin);
    draw_line(img, o, round_point(axes.x), RED, thickness);
    draw_line(img, o, round_point(axes.y), GREEN, thickness);
    draw_line(img, o, round_point(axes.z), BLUE, thickness);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(img: &RgbImage, c: Rgb<u8>) -> usize {
        img.pixels().filter(|p| **p == c).count()
    }

    #[test]
    fn horizontal_and_diagonal_lines() {
        let mut img = RgbImage::new(10, 10);
        draw_line(&mut img, [1.0, 2.0], [8.0, 2.0], RED, 1);
        assert_eq!(count(&img, RED), 8);
        for x in 1..=8 {
            assert_eq!(*img.get_pixel(x, 2), RED);
        }
        let mut img = RgbImage::new(10, 10);
        draw_line(&mut img, [0.0, 0.0], [9.0, 9.0], GREEN, 1);
        assert_eq!(count(&img, GREEN), 10);
        for i in 0..10 {
            assert_eq!(*img.get_pixel(i, i), GREEN);
        }
    }

    #[test]
    fn thick_line() {
        let mut img = RgbImage::new(20, 20);
        draw_line(&mut img, [5.0, 10.0], [14.0, 10.0], BLUE, 3);
        // Square caps: the brush reaches one pixel past each end.
        assert_eq!(count(&img, BLUE), 12 * 3);
        assert_eq!(*img.get_pixel(4, 10), BLUE);
        assert_eq!(*img.get_pixel(15, 10), BLUE);
        assert_eq!(*img.get_pixel(3, 10), Rgb([0, 0, 0]));
        assert_eq!(*img.get_pixel(5, 9), BLUE);
        assert_eq!(*img.get_pixel(5, 11), BLUE);
        assert_eq!(*img.get_pixel(5, 12), Rgb([0, 0, 0]));
    }

    #[test]
    fn clipping_matches_the_visible_part() {
        // A line from far outside crossing the image draws exactly its visible pixels.
        let mut img = RgbImage::new(10, 10);
        draw_line(&mut img, [-1e9, 4.0], [1e9, 4.0], RED, 1);
        assert_eq!(count(&img, RED), 10);
        let mut img = RgbImage::new(10, 10);
        draw_line(&mut img, [-5.0, -5.0], [14.0, 14.0], RED, 1);
        assert_eq!(count(&img, RED), 10);
        // Entirely outside: nothing.
        let mut img = RgbImage::new(10, 10);
        draw_line(&mut img, [-5.0, -1.0], [-1.0, -5.0], RED, 1);
        draw_line(&mut img, [20.0, 0.0], [30.0, 9.0], RED, 5);
        assert_eq!(count(&img, RED), 0);
    }

    #[test]
    fn never_panics_on_wild_points() {
        let wild = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN,
            -0.0,
            1e30,
            -1e30,
            3.5,
        ];
        for (w, h) in [(0, 0), (1, 1), (0, 5), (7, 3)] {
            let mut img = RgbImage::new(w, h);
            for &a in &wild {
                for &b in &wild {
                    draw_line(&mut img, [a, b], [b, a], RED, 1);
                    draw_line(&mut img, [a, 1.0], [2.0, b], RED, 7);
                    draw_text(&mut img, [a, b], "id=42?", BLUE, 3);
                    draw_text(&mut img, [b, a], "0123456789", BLUE, u32::MAX);
                    draw_line(&mut img, [a, b], [0.0, 0.0], GREEN, u32::MAX);
                    draw_marker(
                        &mut img,
                        &[[a, b], [b, a], [1.0, 1.0], [a, a]],
                        Some(u32::MAX),
                        &MarkerStyle::default(),
                    );
                    draw_axes(
                        &mut img,
                        &AxesPoints {
                            origin: [a, b],
                            x: [b, b],
                            y: [a, a],
                            z: [0.0, b],
                        },
                        9,
                    );
                }
            }
        }
    }

    #[test]
    fn opencv_colours() {
        let s = MarkerStyle::default();
        assert_eq!((s.border, s.corner, s.text), (GREEN, RED, BLUE));
        let r = MarkerStyle::from_border(REJECTED);
        // BGR (100, 0, 255): text swaps B and G, corner swaps G and R (in BGR).
        assert_eq!(r.text, Rgb([255, 100, 0]));
        assert_eq!(r.corner, Rgb([0, 255, 100]));
    }

    #[test]
    fn marker_outline_corner_and_id() {
        let mut img = RgbImage::new(100, 100);
        let corners = [[20.0, 20.0], [80.0, 20.0], [80.0, 80.0], [20.0, 80.0]];
        draw_marker(&mut img, &corners, Some(7), &MarkerStyle::default());
        // Sides in green except where the red corner square overwrites them.
        assert_eq!(*img.get_pixel(50, 20), GREEN);
        assert_eq!(*img.get_pixel(80, 50), GREEN);
        assert_eq!(*img.get_pixel(50, 80), GREEN);
        assert_eq!(*img.get_pixel(20, 50), GREEN);
        // First-corner square: 7×7 outline around (20, 20).
        assert_eq!(*img.get_pixel(17, 17), RED);
        assert_eq!(*img.get_pixel(23, 23), RED);
        assert_eq!(*img.get_pixel(17, 23), RED);
        assert_eq!(count(&img, RED), 24);
        // "id=7": bottom-left at the centre (50, 50), 7×2 = 14 pixels tall, 23×2 wide.
        let blue: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| **p == BLUE)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(!blue.is_empty());
        let (minx, maxx) = (
            blue.iter().map(|p| p.0).min().unwrap(),
            blue.iter().map(|p| p.0).max().unwrap(),
        );
        let (miny, maxy) = (
            blue.iter().map(|p| p.1).min().unwrap(),
            blue.iter().map(|p| p.1).max().unwrap(),
        );
        // The text box starts at x = 50; the `i` glyph's leftmost lit column is its second.
        assert_eq!((minx, maxy), (52, 50));
        assert_eq!(maxy - miny + 1, 14);
        assert_eq!(maxx - 50 + 1, text_size("id=7", 2).0);
    }

    #[test]
    fn glyphs_are_distinct() {
        let chars: Vec<char> = "0123456789idftxyz=-.: ".chars().collect();
        for (i, a) in chars.iter().enumerate() {
            for b in &chars[i + 1..] {
                assert_ne!(glyph(*a), glyph(*b), "{a} and {b} look the same");
            }
            assert!(glyph(*a).iter().all(|r| *r < 0x20));
        }
        assert_eq!(glyph('Q'), glyph('?'));
    }

    #[test]
    fn text_pixels_follow_the_glyph() {
        let mut img = RgbImage::new(12, 10);
        draw_text(&mut img, [1.0, 8.0], "1", RED, 1);
        let g = glyph('1');
        for row in 0..7u32 {
            for col in 0..5u32 {
                let on = g[row as usize] & (0x10 >> col) != 0;
                assert_eq!(
                    *img.get_pixel(1 + col, 2 + row) == RED,
                    on,
                    "row {row} col {col}"
                );
            }
        }
        assert_eq!(
            count(&img, RED),
            g.iter().map(|r| r.count_ones() as usize).sum::<usize>()
        );
    }

    #[test]
    fn axes_colours() {
        let mut img = RgbImage::new(50, 50);
        let axes = AxesPoints {
            origin: [25.0, 25.0],
            x: [45.0, 25.0],
            y: [25.0, 45.0],
            z: [25.0, 5.0],
        };
        draw_axes(&mut img, &axes, 1);
        assert_eq!(*img.get_pixel(40, 25), RED);
        assert_eq!(*img.get_pixel(25, 40), GREEN);
        assert_eq!(*img.get_pixel(25, 10), BLUE);
        // z is drawn last, so the origin is blue.
        assert_eq!(*img.get_pixel(25, 25), BLUE);
    }

    #[test]
    fn gray_conversion() {
        let g = GrayImage::from_raw(2, 1, vec![3, 200]).unwrap();
        let rgb = gray_to_rgb(&g);
        assert_eq!(rgb.as_raw(), &vec![3, 3, 3, 200, 200, 200]);
    }
}
