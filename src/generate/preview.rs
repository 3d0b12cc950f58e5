//! Pictures of meshes: an orthographic z-buffer rendering with Lambert shading, for previews
//! and for the round trip (the 3D marker seen from the front must decode as its id).
//!
//! The camera looks along `-view` (a unit vector from the scene towards the viewer), with the
//! world's +z up on screen when looking from the front, and a light from the viewer's direction
//! raised a little. Object `k` is drawn with `albedo[k]` (0–255); the background is `background`.

use super::mesh::{Object, Point, normal};
use image::{GrayImage, Luma};

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Rotation about the vertical screen axis (degrees, 0 = straight at the front).
    pub yaw_deg: f64,
    /// Elevation above the front direction (degrees).
    pub pitch_deg: f64,
}

impl View {
    /// Straight at the marker's front (along −z).
    pub const FRONT: View = View {
        yaw_deg: 0.0,
        pitch_deg: 0.0,
    };
}

fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Renders `objects` seen from `view` at `px_per_mm`, `margin_mm` around their projection.
pub fn render(
    objects: &[Object],
    albedo: &[u8],
    background: u8,
    view: View,
    px_per_mm: f64,
    margin_mm: f64,
) -> GrayImage {
    let (yaw, pitch) = (view.yaw_deg.to_radians(), view.pitch_deg.to_radians());
    // Screen axes: right, up, and towards the viewer.
    let toward = [
        yaw.sin() * pitch.cos(),
        pitch.sin(),
        yaw.cos() * pitch.cos(),
    ];
    let right = [yaw.cos(), 0.0, -yaw.sin()];
    let up = [
        -yaw.sin() * pitch.sin(),
        pitch.cos(),
        -yaw.cos() * pitch.sin(),
    ];
    let light = {
        let l = [
            toward[0] + 0.3 * up[0],
            toward[1] + 0.3 * up[1],
            toward[2] + 0.3 * up[2],
        ];
        let n = dot(l, l).sqrt();
        l.map(|v| v / n)
    };
    let project = |p: Point| (dot(p, right), dot(p, up), dot(p, toward));
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for o in objects {
        for t in o.faces() {
            for p in t {
                let (u, v, _) = project(p);
                lo = [lo[0].min(u), lo[1].min(v)];
                hi = [hi[0].max(u), hi[1].max(v)];
            }
        }
    }
    if !lo[0].is_finite() {
        return GrayImage::from_pixel(1, 1, Luma([background]));
    }
    let w = ((hi[0] - lo[0] + 2.0 * margin_mm) * px_per_mm)
        .ceil()
        .max(1.0) as u32;
    let h = ((hi[1] - lo[1] + 2.0 * margin_mm) * px_per_mm)
        .ceil()
        .max(1.0) as u32;
    let mut img = GrayImage::from_pixel(w, h, Luma([background]));
    let mut depth = vec![f64::NEG_INFINITY; (w * h) as usize];
    for (o, &a) in objects.iter().zip(albedo) {
        for t in o.faces() {
            let n = normal(&t);
            if dot(n, toward) <= 0.0 {
                continue; // facing away
            }
            let shade = (0.25 + 0.75 * dot(n, light).max(0.0)).min(1.0);
            let value = (f64::from(a) * shade).round() as u8;
            // Pixel coordinates (x right, y down), pixel centres at +0.5.
            let s = t.map(|p| {
                let (u, v, d) = project(p);
                (
                    (u - lo[0] + margin_mm) * px_per_mm,
                    (hi[1] - v + margin_mm) * px_per_mm,
                    d,
                )
            });
            let area =
                (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
            if area.abs() < 1e-12 {
                continue;
            }
            let x0 = s
                .iter()
                .map(|p| p.0)
                .fold(f64::INFINITY, f64::min)
                .floor()
                .max(0.0) as u32;
            let x1 = s
                .iter()
                .map(|p| p.0)
                .fold(f64::NEG_INFINITY, f64::max)
                .ceil()
                .min(f64::from(w)) as u32;
            let y0 = s
                .iter()
                .map(|p| p.1)
                .fold(f64::INFINITY, f64::min)
                .floor()
                .max(0.0) as u32;
            let y1 = s
                .iter()
                .map(|p| p.1)
                .fold(f64::NEG_INFINITY, f64::max)
                .ceil()
                .min(f64::from(h)) as u32;
            for y in y0..y1 {
                for x in x0..x1 {
                    let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let edge = |a: (f64, f64, f64), b: (f64, f64, f64)| {
                        ((b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1)) / area
                    };
                    let (l0, l1, l2) = (edge(s[1], s[2]), edge(s[2], s[0]), edge(s[0], s[1]));
                    if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                        continue;
                    }
                    let d = l0 * s[0].2 + l1 * s[1].2 + l2 * s[2].2;
                    let k = (y * w + x) as usize;
                    if d > depth[k] {
                        depth[k] = d;
                        img.put_pixel(x, y, Luma([value]));
                    }
                }
            }
        }
    }
    img
}
