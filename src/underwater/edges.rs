//! Corner refinement on the gray image: each side of the marker is located where the grey level
//! crosses half-way between the marker's border and its surroundings, lines are fitted to those
//! crossings and intersected.
//!
//! The outlines that binarisations give shift with their threshold: a blurred edge seen at a low
//! threshold lies inside the marker, at a high one outside. The half-way crossing of the local
//! levels is where a symmetric blur (defocus, forward scatter) leaves the true edge, whatever the
//! contrast; it is found to a fraction of a pixel by linear interpolation of the profile across
//! the edge. Near the corners blur rounds the outline, so the sides are sampled between 15 % and
//! 85 % of their length only.

use crate::math;
use image::GrayImage;

/// Bilinear grey level at `(x, y)`, `None` outside the image.
pub(crate) fn sample(gray: &GrayImage, x: f64, y: f64) -> Option<f64> {
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (h - 1) as f64) {
        return None;
    }
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let raw = gray.as_raw();
    let at = |xx: usize, yy: usize| f64::from(raw[yy * w + xx]);
    let top = at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx;
    let bottom = at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx;
    Some(top * (1.0 - fy) + bottom * fy)
}

/// A line `a·x + b·y = c` with `(a, b)` a unit normal, fitted to `points` by total least squares.
fn fit_line(points: &[[f64; 2]]) -> Option<[f64; 3]> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // The direction is the principal axis; the normal is perpendicular to it.
    let angle = 0.5 * math::atan2(2.0 * sxy, sxx - syy);
    let (a, b) = (-math::sin(angle), math::cos(angle));
    Some([a, b, a * mx + b * my])
}

fn intersect(l1: [f64; 3], l2: [f64; 3]) -> Option<[f64; 2]> {
    let det = l1[0] * l2[1] - l1[1] * l2[0];
    if det.abs() < 1e-9 {
        return None;
    }
    Some([
        (l1[2] * l2[1] - l1[1] * l2[2]) / det,
        (l1[0] * l2[2] - l1[2] * l2[0]) / det,
    ])
}

/// The half-way crossings along the side from `a` to `b` (the marker's centre on the inner side),
/// probing up to `reach` pixels to either side, and the number of places probed. A place counts
/// only where the outside is lighter than the inside (darker with `light_border`) by at least
/// `min_step` grey levels: an edge of the wrong sign is not this marker's border.
fn side_crossings(
    gray: &GrayImage,
    a: [f64; 2],
    b: [f64; 2],
    centre: [f64; 2],
    reach: f64,
    edge: &Edge,
) -> (Vec<[f64; 2]>, usize) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if len < 4.0 {
        return (Vec::new(), 0);
    }
    let mut normal = [-dy / len, dx / len];
    let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    if (mid[0] - centre[0]) * normal[0] + (mid[1] - centre[1]) * normal[1] < 0.0 {
        normal = [-normal[0], -normal[1]];
    }
    let samples = (len / 2.0).clamp(6.0, 40.0) as usize;
    let step = 0.25;
    let steps = (reach / step).ceil() as i64;
    let mut out = Vec::new();
    for k in 0..samples {
        let s = 0.15 + 0.7 * (k as f64 + 0.5) / samples as f64;
        let p = [a[0] + s * dx, a[1] + s * dy];
        let profile: Option<Vec<f64>> = (-steps..=steps)
            .map(|i| {
                let u = i as f64 * step;
                sample(gray, p[0] + u * normal[0], p[1] + u * normal[1])
            })
            .collect();
        let Some(profile) = profile else { continue };
        let m = profile.len();
        // Local levels: the outer thirds of the profile (inside the border, and beyond it).
        let third = m / 3;
        let inside = profile[..third].iter().sum::<f64>() / third as f64;
        let outside = profile[m - third..].iter().sum::<f64>() / third as f64;
        let contrast = if edge.light_border {
            inside - outside
        } else {
            outside - inside
        };
        if contrast < edge.min_step {
            continue;
        }
        let level = 0.5 * (inside + outside);
        // The crossing nearest to the current edge (the profile's centre).
        let centre_index = steps as usize;
        let mut best: Option<(f64, f64)> = None;
        for i in 0..m - 1 {
            let (v0, v1) = (profile[i] - level, profile[i + 1] - level);
            if (v0 <= 0.0) != (v1 <= 0.0) {
                let f = v0 / (v0 - v1);
                let at = i as f64 + f;
                let d = (at - centre_index as f64).abs();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, at));
                }
            }
        }
        if let Some((_, at)) = best {
            let u = (at - centre_index as f64) * step;
            out.push([p[0] + u * normal[0], p[1] + u * normal[1]]);
        }
    }
    (out, samples)
}

/// What an edge of the marker must look like for [`refine_corners`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// The marker's border is lighter than its surroundings (a 3D marker's plate).
    pub light_border: bool,
    /// Smallest grey-level step across the edge.
    pub min_step: f64,
    /// Smallest share of the places probed along each side where the edge is found (after
    /// outlier rejection): fouling may hide part of a side, but a side mostly without an edge
    /// is not one.
    pub min_share: f64,
}

/// The corners (any consistent order) refined to the half-way edges of `gray`, probing `reach`
/// pixels across each side; `None` when a side has too few crossings (see [`Edge`]), or a corner
/// would move by more than `reach` (the outline was not this marker's edge).
pub fn refine_corners(
    gray: &GrayImage,
    corners: &[[f32; 2]; 4],
    reach: f64,
    edge: &Edge,
) -> Option<[[f32; 2]; 4]> {
    let c: Vec<[f64; 2]> = corners
        .iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    let centre = [
        c.iter().map(|p| p[0]).sum::<f64>() / 4.0,
        c.iter().map(|p| p[1]).sum::<f64>() / 4.0,
    ];
    let mut lines = Vec::with_capacity(4);
    for i in 0..4 {
        let (mut pts, probed) = side_crossings(gray, c[i], c[(i + 1) % 4], centre, reach, edge);
        let needed = ((edge.min_share * probed as f64).ceil() as usize).max(4);
        if pts.len() < needed {
            return None;
        }
        // One round of outlier rejection: crossings more than a pixel off the first fit are
        // fouling or snow on the edge.
        let line = fit_line(&pts)?;
        pts.retain(|p| (line[0] * p[0] + line[1] * p[1] - line[2]).abs() <= 1.0);
        if pts.len() < needed {
            return None;
        }
        lines.push(fit_line(&pts)?);
    }
    let mut out = [[0.0f32; 2]; 4];
    for i in 0..4 {
        // Corner i lies between side i−1 (from corner i−1 to i) and side i.
        let p = intersect(lines[(i + 3) % 4], lines[i])?;
        let moved = ((p[0] - c[i][0]).powi(2) + (p[1] - c[i][1]).powi(2)).sqrt();
        if !moved.is_finite() || moved > reach {
            return None;
        }
        out[i] = [p[0] as f32, p[1] as f32];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DARK: Edge = Edge {
        light_border: false,
        min_step: 10.0,
        min_share: 0.4,
    };

    /// A dark square (40 grey) on light (200), edges at x, y = 20.3 and 60.3, anti-aliased by
    /// area coverage.
    fn square() -> GrayImage {
        let (lo, hi) = (20.3f64, 60.3f64);
        let cover = |p: f64| ((p + 0.5).min(hi) - (p - 0.5).max(lo)).clamp(0.0, 1.0);
        GrayImage::from_fn(80, 80, |x, y| {
            let a = cover(x as f64) * cover(y as f64);
            image::Luma([(200.0 - 160.0 * a).round() as u8])
        })
    }

    #[test]
    fn finds_the_edges_to_a_tenth_of_a_pixel() {
        let img = square();
        // Outline off by up to 2 px, as a threshold's contour would be.
        let start = [[21.0, 19.0], [62.0, 21.0], [59.0, 61.0], [19.0, 59.0]];
        let got = refine_corners(&img, &start, 4.0, &DARK).unwrap();
        // Pixel centres at integers, so the edges lie at 20.3 and 60.3 exactly.
        let want = [[20.3, 20.3], [60.3, 20.3], [60.3, 60.3], [20.3, 60.3]];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g[0] as f64 - w[0]).abs() < 0.1 && (g[1] as f64 - w[1]).abs() < 0.1,
                "{got:?}"
            );
        }
    }

    #[test]
    fn no_edge_no_refinement() {
        let flat = GrayImage::from_pixel(80, 80, image::Luma([100]));
        let start = [[20.0, 20.0], [60.0, 20.0], [60.0, 60.0], [20.0, 60.0]];
        assert!(refine_corners(&flat, &start, 4.0, &DARK).is_none());
    }

    #[test]
    fn an_edge_of_the_other_sign_is_not_the_border() {
        let img = square();
        let start = [[20.0, 20.0], [60.0, 20.0], [60.0, 60.0], [20.0, 60.0]];
        let light = Edge {
            light_border: true,
            ..DARK
        };
        assert!(refine_corners(&img, &start, 4.0, &light).is_none());
    }

    #[test]
    fn a_bright_spot_has_no_sides() {
        // Marine snow: a light blob on a flat background, an outline around it.
        let img = GrayImage::from_fn(80, 80, |x, y| {
            let d = ((x as f64 - 40.0).powi(2) + (y as f64 - 40.0).powi(2)).sqrt();
            image::Luma([if d < 6.0 { 230 } else { 90 }])
        });
        let start = [[25.0, 25.0], [55.0, 25.0], [55.0, 55.0], [25.0, 55.0]];
        assert!(refine_corners(&img, &start, 4.0, &DARK).is_none());
    }
}
