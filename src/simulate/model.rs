//! Marker geometry for the ray caster, in the marker's own frame (metres): the marker's centre
//! at the origin, its face in the plane `z = 0` facing `+z`, `x` to the right and `y` up as the
//! marker is printed — OpenCV's marker frame, so a pose of this frame is OpenCV's `rvec`/`tvec`
//! and the outer corners `(∓s/2, ±s/2, 0)` are OpenCV's corner order (top-left, top-right,
//! bottom-right, bottom-left).
//!
//! Two kinds:
//! - a **flat** marker: the printed pattern (black border, code cells) with a white quiet zone of
//!   one cell, lying on the structure's surface;
//! - a **3D binary marker** (3D-BM): a thin white plate whose material is the printed marker's
//!   *black* cells and border and whose *white* cells are holes, held in front of a dark
//!   enclosure: back wall `depth` behind the plate, side walls `clearance` outside the plate's
//!   edge, `wall` thick, square, circular or hexagonal, optionally with a triangular relief on
//!   the back wall. Seen from the front it is an inverted marker (white code on dark); seen
//!   obliquely the holes show the walls at other depths (parallax), and the plate shadows the
//!   back wall.

use nalgebra::Vector3;

/// A point or direction in a marker's frame.
pub type V3 = Vector3<f64>;

/// The outline of a 3D marker's enclosure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnclosureShape {
    /// A square around the square plate.
    Square,
    /// A circle through the plate's corners plus the clearance.
    Circle,
    /// A regular hexagon (flat top and bottom) that holds the plate plus the clearance.
    Hexagon,
}

impl EnclosureShape {
    /// Every shape, in the order the CLI lists them.
    pub const ALL: [EnclosureShape; 3] = [
        EnclosureShape::Square,
        EnclosureShape::Circle,
        EnclosureShape::Hexagon,
    ];

    /// The CLI / truth-file name.
    pub fn name(self) -> &'static str {
        match self {
            EnclosureShape::Square => "square",
            EnclosureShape::Circle => "circle",
            EnclosureShape::Hexagon => "hexagon",
        }
    }
}

/// A 3D binary marker's enclosure (the paper's defaults in [`Enclosure::default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Enclosure {
    /// Outline of the side walls.
    pub shape: EnclosureShape,
    /// Gap between the plate's edge and the side walls (m).
    pub clearance: f64,
    /// Distance from the plate to the back wall (m).
    pub depth: f64,
    /// Thickness of the side walls and of the back wall (m).
    pub wall: f64,
    /// Triangular relief on the back wall: ridges along `x`, this period (m); `None`: flat.
    pub relief_period: Option<f64>,
}

impl Default for Enclosure {
    /// 1 cm clearance, back wall 10 cm behind the plate, 3 mm walls, square, no relief.
    fn default() -> Self {
        Enclosure {
            shape: EnclosureShape::Square,
            clearance: 0.01,
            depth: 0.10,
            wall: 0.003,
            relief_period: None,
        }
    }
}

/// What kind of marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MarkerKind {
    /// Printed on the structure.
    Flat,
    /// A 3D binary marker.
    Binary3d(Enclosure),
}

/// Which surface a ray hit (for shading and fouling).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// A white cell or the quiet zone of a flat marker, or the plate of a 3D marker.
    White,
    /// A black cell or the border of a flat marker.
    Black,
    /// The front rim of a 3D marker's enclosure.
    Rim,
    /// An inside wall (side or back) of a 3D marker's enclosure.
    Interior,
    /// The outside of an enclosure's side walls.
    Exterior,
}

/// A ray's first intersection with a marker.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Ray parameter: the point is `origin + t · direction`.
    pub t: f64,
    /// Unit surface normal facing the ray's origin side.
    pub normal: V3,
    /// The surface.
    pub surface: Surface,
}

/// A marker's geometry.
#[derive(Debug, Clone)]
pub struct MarkerModel {
    /// `cells × cells` modules of the printed marker, row 0 at the top: `true` = black (border
    /// included).
    black: Vec<bool>,
    cells: usize,
    /// Side of the printed marker's outer border (m).
    pub side: f64,
    /// Flat or 3D.
    pub kind: MarkerKind,
}

const EPS: f64 = 1e-9;

impl MarkerModel {
    /// A marker from its code bits (`n × n`, row-major, `1` = white as in OpenCV's
    /// `generateImageMarker`), a black border of `border` cells, the outer side `side` in metres.
    pub fn new(bits: &[u8], n: usize, border: usize, side: f64, kind: MarkerKind) -> MarkerModel {
        let cells = n + 2 * border;
        let mut black = vec![true; cells * cells];
        for r in 0..n {
            for c in 0..n {
                black[(r + border) * cells + c + border] = bits[r * n + c] == 0;
            }
        }
        MarkerModel {
            black,
            cells,
            side,
            kind,
        }
    }

    /// A marker from its face's modules: `modules × modules` values, row 0 at the top, `true`
    /// where the printed marker is black — for a 3D marker, where its plate has material. This is
    /// how a plate made by `seamark::generate::enclosure` (its `plate_mask`, ribs and corner
    /// fills included) is rendered: there a module is a seventh of a cell. (A flat marker's quiet
    /// zone is one module wide.)
    pub fn from_modules(
        black: Vec<bool>,
        modules: usize,
        side: f64,
        kind: MarkerKind,
    ) -> MarkerModel {
        assert_eq!(black.len(), modules * modules, "modules × modules values");
        MarkerModel {
            black,
            cells: modules,
            side,
            kind,
        }
    }

    /// The outer corners in OpenCV's order (top-left, top-right, bottom-right, bottom-left).
    pub fn corners(&self) -> [V3; 4] {
        let h = self.side / 2.0;
        [
            V3::new(-h, h, 0.0),
            V3::new(h, h, 0.0),
            V3::new(h, -h, 0.0),
            V3::new(-h, -h, 0.0),
        ]
    }

    /// The radius of the circle the marker and its quiet zone or enclosure occupy on the
    /// structure, for placing markers apart.
    pub fn footprint_radius(&self) -> f64 {
        let cell = self.side / self.cells as f64;
        match self.kind {
            MarkerKind::Flat => (self.side / 2.0 + cell) * std::f64::consts::SQRT_2,
            MarkerKind::Binary3d(e) => outer_circumradius(e, self.side / 2.0),
        }
    }

    /// How far the marker's face stands in front of the structure's surface.
    pub fn standoff(&self) -> f64 {
        match self.kind {
            MarkerKind::Flat => 0.0,
            MarkerKind::Binary3d(e) => e.depth + e.wall,
        }
    }

    /// Whether the printed marker is black at `(x, y)` on its face (inside the outer border).
    fn black_at(&self, x: f64, y: f64) -> bool {
        let h = self.side / 2.0;
        let cell = self.side / self.cells as f64;
        let c = (((x + h) / cell).floor() as isize).clamp(0, self.cells as isize - 1) as usize;
        let r = (((h - y) / cell).floor() as isize).clamp(0, self.cells as isize - 1) as usize;
        self.black[r * self.cells + c]
    }

    /// The first intersection of the ray `o + t·d` (`t > t_min`, `t < t_max`) with the marker.
    /// The structure behind it is not part of the model.
    pub fn intersect(&self, o: V3, d: V3, t_min: f64, t_max: f64) -> Option<Hit> {
        match self.kind {
            MarkerKind::Flat => self.intersect_flat(o, d, t_min, t_max),
            MarkerKind::Binary3d(e) => self.intersect_3d(&e, o, d, t_min, t_max, Cull::Yes),
        }
    }

    fn intersect_flat(&self, o: V3, d: V3, t_min: f64, t_max: f64) -> Option<Hit> {
        let t = plane_t(o, d, 0.0)?;
        if t <= t_min || t >= t_max {
            return None;
        }
        let p = o + d * t;
        let h = self.side / 2.0;
        let q = h + self.side / self.cells as f64; // the quiet zone: one cell
        if p.x.abs() > q || p.y.abs() > q {
            return None;
        }
        let black = p.x.abs() <= h && p.y.abs() <= h && self.black_at(p.x, p.y);
        Some(Hit {
            t,
            normal: facing(V3::z(), d),
            surface: if black {
                Surface::Black
            } else {
                Surface::White
            },
        })
    }

    /// The first hit on a 3D marker; `cull` skips what the ray cannot reach (the same hits
    /// either way: `Cull::No` is the tests' reference).
    fn intersect_3d(
        &self,
        e: &Enclosure,
        o: V3,
        d: V3,
        t_min: f64,
        t_max: f64,
        cull: Cull,
    ) -> Option<Hit> {
        let h = self.side / 2.0;
        let inner = inner_radius(e, h);
        let outer = inner + e.wall;
        // Most rays of a frame pass beside the marker: they miss a box around every surface
        // below, so none of them can be hit (the box has a margin far above rounding errors,
        // so the rays kept find exactly what they found without it).
        if cull == Cull::Yes && misses_box(e, outer, o, d, t_min, t_max) {
            return None;
        }
        let mut best: Option<Hit> = None;
        let mut take = |hit: Hit| {
            if hit.t > t_min && hit.t < t_max && best.is_none_or(|b| hit.t < b.t) {
                best = Some(hit);
            }
        };
        // The front plane: the plate's material, or the rim between the walls' two outlines.
        if let Some(t) = plane_t(o, d, 0.0) {
            let p = o + d * t;
            let n = facing(V3::z(), d);
            if p.x.abs() <= h && p.y.abs() <= h {
                if self.black_at(p.x, p.y) {
                    take(Hit {
                        t,
                        normal: n,
                        surface: Surface::White,
                    });
                }
            } else if !inside(e.shape, inner, p.x, p.y) && inside(e.shape, outer, p.x, p.y) {
                take(Hit {
                    t,
                    normal: n,
                    surface: Surface::Rim,
                });
            }
        }
        // The back wall inside the enclosure (flat, or the relief's facets).
        match e.relief_period {
            None => {
                if let Some(t) = plane_t(o, d, -e.depth) {
                    let p = o + d * t;
                    if inside(e.shape, inner, p.x, p.y) {
                        take(Hit {
                            t,
                            normal: facing(V3::z(), d),
                            surface: Surface::Interior,
                        });
                    }
                }
            }
            Some(period) => relief_hits(e, inner, period, o, d, cull, &mut take),
        }
        // Leaving the inner outline while between the back wall and the plate: an inside wall.
        if let Some((t, n)) = prism_exit(e.shape, inner, o, d) {
            let z = o.z + d.z * t;
            if (-e.depth..=0.0).contains(&z) {
                take(Hit {
                    t,
                    normal: facing(n, d),
                    surface: Surface::Interior,
                });
            }
        }
        // Entering the outer outline from outside, beside the enclosure: an outside wall.
        if let Some((t, n)) = prism_entry(e.shape, outer, o, d) {
            let z = o.z + d.z * t;
            if (-(e.depth + e.wall)..=0.0).contains(&z) {
                take(Hit {
                    t,
                    normal: facing(n, d),
                    surface: Surface::Exterior,
                });
            }
        }
        best
    }
}

/// Half-width (square), radius (circle) or inradius (hexagon) of the enclosure's inside.
fn inner_radius(e: &Enclosure, h: f64) -> f64 {
    match e.shape {
        EnclosureShape::Square => h + e.clearance,
        EnclosureShape::Circle => h * std::f64::consts::SQRT_2 + e.clearance,
        // The square's corner (h, h) against the side whose normal is at 60°.
        EnclosureShape::Hexagon => h * (0.5 + 3f64.sqrt() / 2.0) + e.clearance,
    }
}

/// The radius of the circle around the enclosure's outside, for the footprint.
fn outer_circumradius(e: Enclosure, h: f64) -> f64 {
    let r = inner_radius(&e, h) + e.wall;
    match e.shape {
        EnclosureShape::Square => r * std::f64::consts::SQRT_2,
        EnclosureShape::Circle => r,
        EnclosureShape::Hexagon => r * 2.0 / 3f64.sqrt(),
    }
}

/// Unit normals of the outline's sides (both signs are sides): square 0°, 90°; hexagon 30°,
/// 90°, 150° (flat top and bottom).
fn side_normals(shape: EnclosureShape) -> &'static [(f64, f64)] {
    const S3: f64 = 0.866_025_403_784_438_6;
    match shape {
        EnclosureShape::Square => &[(1.0, 0.0), (0.0, 1.0)],
        EnclosureShape::Hexagon => &[(S3, 0.5), (0.0, 1.0), (-S3, 0.5)],
        EnclosureShape::Circle => &[],
    }
}

/// Whether `(x, y)` is inside the outline of size `r`.
pub(crate) fn inside(shape: EnclosureShape, r: f64, x: f64, y: f64) -> bool {
    match shape {
        EnclosureShape::Circle => x * x + y * y <= r * r,
        _ => side_normals(shape)
            .iter()
            .all(|&(nx, ny)| (nx * x + ny * y).abs() <= r),
    }
}

/// The parameter interval where the ray's `(x, y)` is inside the outline (an infinite prism along
/// `z`), with the outward normals at its two ends.
fn prism_interval(shape: EnclosureShape, r: f64, o: V3, d: V3) -> Option<(f64, V3, f64, V3)> {
    if shape == EnclosureShape::Circle {
        let a = d.x * d.x + d.y * d.y;
        if a < EPS * EPS {
            return None;
        }
        let b = o.x * d.x + o.y * d.y;
        let c = o.x * o.x + o.y * o.y - r * r;
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let (t0, t1) = ((-b - s) / a, (-b + s) / a);
        let n = |t: f64| {
            let p = o + d * t;
            V3::new(p.x, p.y, 0.0).normalize()
        };
        return Some((t0, n(t0), t1, n(t1)));
    }
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut n0, mut n1) = (V3::zeros(), V3::zeros());
    for &(nx, ny) in side_normals(shape) {
        let po = nx * o.x + ny * o.y;
        let pd = nx * d.x + ny * d.y;
        if pd.abs() < EPS {
            if po.abs() > r {
                return None;
            }
            continue;
        }
        // Slab -r <= po + t·pd <= r.
        let (ta, tb) = ((-r - po) / pd, (r - po) / pd);
        let (lo, hi, nlo, nhi) = if ta < tb {
            (ta, tb, V3::new(-nx, -ny, 0.0), V3::new(nx, ny, 0.0))
        } else {
            (tb, ta, V3::new(nx, ny, 0.0), V3::new(-nx, -ny, 0.0))
        };
        if lo > t0 {
            t0 = lo;
            n0 = nlo;
        }
        if hi < t1 {
            t1 = hi;
            n1 = nhi;
        }
    }
    (t0 <= t1 && t0.is_finite() && t1.is_finite()).then_some((t0, n0, t1, n1))
}

/// Where the ray leaves the prism (if it is inside it at some positive `t`).
fn prism_exit(shape: EnclosureShape, r: f64, o: V3, d: V3) -> Option<(f64, V3)> {
    let (_, _, t1, n1) = prism_interval(shape, r, o, d)?;
    (t1 > 0.0).then_some((t1, n1))
}

/// Where the ray enters the prism from outside (at a positive `t`).
fn prism_entry(shape: EnclosureShape, r: f64, o: V3, d: V3) -> Option<(f64, V3)> {
    let (t0, n0, _, _) = prism_interval(shape, r, o, d)?;
    (t0 > 0.0).then_some((t0, n0))
}

/// Intersections with the back wall's triangular relief: ridges along `x` of the given period
/// and half that height, their feet on the back wall, apexes towards the plate.
/// Whether the ray caster skips surfaces a ray cannot reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cull {
    Yes,
    #[cfg_attr(not(test), allow(dead_code))]
    No,
}

/// Each hit goes to `take`, in order of the ridges along `y`.
fn relief_hits(
    e: &Enclosure,
    inner: f64,
    period: f64,
    o: V3,
    d: V3,
    cull: Cull,
    take: &mut impl FnMut(Hit),
) {
    let height = period / 2.0;
    let base = -e.depth;
    let k_max = (inner / period).ceil() as i64;
    // A hit lies between the relief's feet and apexes (z in [base, base + height]): only the
    // ridges within a period of where the ray crosses that slab can be hit.
    let (mut k_from, mut k_to) = (-k_max, k_max);
    if cull == Cull::Yes && d.z.abs() > EPS {
        let y_at = |z: f64| o.y + d.y * ((z - o.z) / d.z);
        let (ya, yb) = (y_at(base), y_at(base + height));
        let (lo, hi) = ((ya.min(yb) / period).floor(), (ya.max(yb) / period).floor());
        if lo.is_finite() && hi.is_finite() {
            k_from = k_from.max((lo - 1.0).max(-1e15) as i64);
            k_to = k_to.min((hi + 2.0).min(1e15) as i64);
        }
    }
    for k in k_from..k_to {
        let y0 = k as f64 * period;
        let ym = y0 + period / 2.0;
        // Two facets: from (y0, base) up to (ym, base + height), and down to (y0 + period, base).
        for (ya, yb, za, zb) in [
            (y0, ym, base, base + height),
            (ym, y0 + period, base + height, base),
        ] {
            // The facet's plane: points (y, z) on the line through (ya, za), (yb, zb), any x.
            let ty = yb - ya;
            let tz = zb - za;
            let n = V3::new(0.0, -tz, ty).normalize();
            let denom = n.dot(&d);
            if denom.abs() < EPS {
                continue;
            }
            let t = n.dot(&(V3::new(0.0, ya, za) - o)) / denom;
            let p = o + d * t;
            if p.y < ya.min(yb) || p.y > ya.max(yb) || !inside(e.shape, inner, p.x, p.y) {
                continue;
            }
            take(Hit {
                t,
                normal: facing(n, d),
                surface: Surface::Interior,
            });
        }
    }
}

/// Whether the ray `o + t·d`, `t` in `(t_min, t_max)`, misses the box that holds every surface
/// of a 3D marker whose enclosure's outer outline has size `outer`: `|x|, |y|` up to the
/// outline's circumradius (at most `outer·2/√3`, the hexagon's) and `z` from behind the
/// enclosure to the plate (or the relief's apexes), widened by 1 % and 1 µm.
fn misses_box(e: &Enclosure, outer: f64, o: V3, d: V3, t_min: f64, t_max: f64) -> bool {
    let r = outer * 1.2 + 1e-6;
    let back = e.depth + e.wall;
    let apex = e.relief_period.map_or(0.0, |p| p / 2.0 - e.depth).max(0.0);
    let margin = 0.01 * (back + apex) + 1e-6;
    let (mut enter, mut exit) = (t_min, t_max);
    for (o, d, lo, hi) in [
        (o.x, d.x, -r, r),
        (o.y, d.y, -r, r),
        (o.z, d.z, -back - margin, apex + margin),
    ] {
        if d.abs() < EPS {
            if o < lo || o > hi {
                return true;
            }
            continue;
        }
        let (a, b) = ((lo - o) / d, (hi - o) / d);
        enter = enter.max(a.min(b));
        exit = exit.min(a.max(b));
    }
    enter > exit // (a NaN bound culls nothing)
}

/// `t` where the ray meets the plane `z = z0`, if it is not parallel.
pub(crate) fn plane_t(o: V3, d: V3, z0: f64) -> Option<f64> {
    (d.z.abs() > EPS).then(|| (z0 - o.z) / d.z)
}

/// `n` or `−n`, whichever faces against `d` (towards the ray's origin).
pub(crate) fn facing(n: V3, d: V3) -> V3 {
    if n.dot(&d) > 0.0 { -n } else { n }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(kind: MarkerKind) -> MarkerModel {
        // A 2×2 code: white, black / black, white.
        MarkerModel::new(&[1, 0, 0, 1], 2, 1, 0.4, kind)
    }

    #[test]
    fn culling_keeps_every_hit_of_a_3d_marker() {
        use crate::simulate::rng::Rng;
        let mut rng = Rng::new(11);
        let mut hits = 0;
        for shape in EnclosureShape::ALL {
            for relief in [None, Some(0.02), Some(0.3)] {
                let e = Enclosure {
                    shape,
                    relief_period: relief,
                    ..Enclosure::default()
                };
                let m = model(MarkerKind::Binary3d(e));
                for _ in 0..4000 {
                    // Origins around and in front of the marker, directions all round (grazing
                    // ones included), some rays starting inside the enclosure.
                    let o = V3::new(
                        rng.uniform(-0.8, 0.8),
                        rng.uniform(-0.8, 0.8),
                        rng.uniform(-0.3, 1.5),
                    );
                    // Half aimed at the enclosure, half anywhere.
                    let mut d = if rng.chance(0.5) {
                        V3::new(
                            rng.uniform(-0.4, 0.4),
                            rng.uniform(-0.4, 0.4),
                            rng.uniform(-0.15, 0.05),
                        ) - o
                    } else {
                        V3::new(
                            rng.uniform(-1.0, 1.0),
                            rng.uniform(-1.0, 1.0),
                            rng.uniform(-1.0, 1.0),
                        )
                    };
                    if rng.uniform(0.0, 1.0) < 0.1 {
                        d.z *= 1e-6;
                    }
                    let d = d.normalize();
                    let t_max = rng.uniform(0.1, 3.0);
                    let culled = m.intersect_3d(&e, o, d, 1e-7, t_max, Cull::Yes);
                    let all = m.intersect_3d(&e, o, d, 1e-7, t_max, Cull::No);
                    let key = |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.normal, h.surface));
                    assert_eq!(key(culled), key(all), "{shape:?} {relief:?} {o:?} {d:?}");
                    hits += usize::from(all.is_some());
                }
            }
        }
        assert!(hits > 5000, "{hits} of 36000 rays hit");
    }

    fn down(x: f64, y: f64) -> Option<Hit> {
        let m = model(MarkerKind::Binary3d(Enclosure::default()));
        m.intersect(V3::new(x, y, 1.0), V3::new(0.0, 0.0, -1.0), 0.0, 10.0)
    }

    #[test]
    fn flat_marker_cells_and_quiet_zone() {
        let m = model(MarkerKind::Flat);
        let at = |x: f64, y: f64| {
            m.intersect(V3::new(x, y, 1.0), V3::new(0.0, 0.0, -1.0), 0.0, 10.0)
                .map(|h| h.surface)
        };
        assert_eq!(at(-0.19, 0.19), Some(Surface::Black)); // border
        assert_eq!(at(-0.05, 0.05), Some(Surface::White)); // code cell (0, 0): white
        assert_eq!(at(0.05, 0.05), Some(Surface::Black)); // code cell (0, 1): black
        assert_eq!(at(0.21, 0.0), Some(Surface::White)); // quiet zone
        assert_eq!(at(0.31, 0.0), None);
    }

    #[test]
    fn binary_3d_marker_holes_show_the_back_wall() {
        // The plate is the printed black: border and black cells; white cells are holes.
        let plate = down(-0.19, 0.19).unwrap();
        assert_eq!((plate.surface, plate.t), (Surface::White, 1.0));
        let hole = down(-0.05, 0.05).unwrap();
        assert_eq!(hole.surface, Surface::Interior);
        assert!((hole.t - 1.1).abs() < 1e-12, "{}", hole.t);
        assert_eq!(down(0.05, 0.05).unwrap().surface, Surface::White);
        // The clearance gap, then the rim, then outside the enclosure.
        assert_eq!(down(0.205, 0.0).unwrap().surface, Surface::Interior);
        assert_eq!(down(0.2115, 0.0).unwrap().surface, Surface::Rim);
        assert!(down(0.22, 0.0).is_none());
    }

    #[test]
    fn oblique_rays_through_a_hole_meet_a_side_wall() {
        let m = model(MarkerKind::Binary3d(Enclosure::default()));
        // Into the hole at (-0.05, 0.05), steeply to the left: the left inside wall at x = -0.21.
        let o = V3::new(-0.05 + 0.5, 0.05, 0.1);
        let d = V3::new(-5.0, 0.0, -1.0).normalize();
        let h = m.intersect(o, d, 0.0, 10.0).unwrap();
        let p = o + d * h.t;
        assert_eq!(h.surface, Surface::Interior);
        assert!(
            (p.x + 0.21).abs() < 1e-9 && p.z < 0.0 && p.z > -0.1,
            "{p:?}"
        );
        assert!((h.normal - V3::x()).norm() < 1e-12);
        // From the side, level with the enclosure: its outside wall.
        let o = V3::new(1.0, 0.0, -0.05);
        let h = m.intersect(o, -V3::x(), 0.0, 10.0).unwrap();
        assert_eq!(h.surface, Surface::Exterior);
        assert!((h.t - (1.0 - 0.213)).abs() < 1e-9);
    }

    #[test]
    fn shapes_hold_the_plate_with_its_clearance() {
        let h = 0.2;
        for shape in EnclosureShape::ALL {
            let e = Enclosure {
                shape,
                ..Enclosure::default()
            };
            let r = inner_radius(&e, h);
            // Everything within the clearance of the plate's corners is inside the outline.
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                for k in 0..32 {
                    let a = k as f64 * std::f64::consts::TAU / 32.0;
                    let d = e.clearance * 0.999;
                    let (x, y) = (h * sx + d * a.cos(), h * sy + d * a.sin());
                    assert!(inside(shape, r, x, y), "{shape:?} at ({x}, {y})");
                }
            }
            let m = MarkerModel::new(&[1, 0, 0, 1], 2, 1, 2.0 * h, MarkerKind::Binary3d(e));
            let hit = m
                .intersect(V3::new(0.0, 0.0, 1.0), -V3::z(), 0.0, 10.0)
                .unwrap();
            assert_eq!(
                hit.surface,
                Surface::Interior,
                "{shape:?}: the centre cell is a hole"
            );
        }
        // And no more than that for the square: just beyond the clearance is the wall.
        assert!(!inside(EnclosureShape::Square, h + 0.01, h + 0.0101, 0.0));
    }

    #[test]
    fn relief_facets_stand_in_front_of_the_back_wall() {
        let e = Enclosure {
            relief_period: Some(0.02),
            ..Enclosure::default()
        };
        let m = MarkerModel::new(&[1, 1, 1, 1], 2, 1, 0.4, MarkerKind::Binary3d(e));
        // Straight down through the hole onto a ridge's apex (y = 0.01) and a foot (y = 0).
        let at = |y: f64| {
            m.intersect(V3::new(0.0, y, 1.0), -V3::z(), 0.0, 10.0)
                .unwrap()
                .t
        };
        assert!((at(0.01) - (1.0 + 0.1 - 0.01)).abs() < 1e-9);
        assert!((at(0.0) - 1.1).abs() < 1e-9);
        assert!((at(0.005) - (1.1 - 0.005)).abs() < 1e-9);
    }
}
