//! The three-dimensional binary marker (3D-BM) as printable solids: a thin pattern plate whose
//! holes are the code's dark cells, held in front of a dark enclosure, so the marker is seen
//! inverted — white border and white 0-bits on the dark background (see `DetectorParameters::
//! detect_inverted_marker`).
//!
//! Geometry (millimetres; x right and y up as the marker is seen, z towards the viewer, the
//! enclosure's outside bottom at z = 0):
//! - **Plate**: `pattern_side` square, `plate` thick, its front face at the enclosure's rim
//!   (z = wall + depth + plate). Material is the marker's black cells (its border ring and the
//!   code's 0-bits): in front of the dark enclosure they read as the inverted marker's white. The
//!   code's 1-bits are holes.
//! - **Islands**: material cells connected to the border ring only through holes (or only at a
//!   corner) would fall out. Each is joined to the ring's side by a rib: a strip one seventh of a
//!   cell wide along the centres of the shortest chain of hole cells to an attached cell
//!   (breadth-first search; islands in row-major order of their first cell). Where two material
//!   regions touch only at a corner, the corner is filled by a square one seventh of a cell wide,
//!   so that the solid is 2-manifold there and the parts hold together.
//! - **Enclosure**: a cup of `wall` thickness whose inner cross-section (square, circle or
//!   regular hexagon) clears the plate by `clearance` on every side, `depth` deep from its back
//!   wall's inner face to the plate's back face. Four square posts (three fifths of a cell wide)
//!   stand on the back wall under the corners of the plate's border ring and carry it; from the
//!   front they hide behind the ring.
//! - **Pattern `triangles`**: ridges of triangular section (20 mm pitch, 10 mm high, 19.5 mm at
//!   the base: a 0.5 mm flat between neighbours)
//!   across the back wall's inner face, so that light entering the enclosure is not reflected
//!   straight back out between the cells; they stop short of the posts and the walls.
//!
//! The plate is one object, the enclosure (cup, posts, ridges) the other: two colours in a 3MF.
//! Every shell is closed; shells of one object touch (posts on the floor, plate on the posts)
//! but share no edge, which slicers join.

use super::marker::cells;
use super::mesh::{Object, Point, Shell};
use crate::{Dictionary, Error};
use std::collections::VecDeque;

/// Sub-squares per cell side: ribs and corner fillets are one sub-square wide.
const SUB: usize = 7;
/// Thinnest rib worth printing (mm).
const MIN_RIB_MM: f64 = 0.8;
/// Triangular relief: pitch and height (mm).
const RIDGE_PITCH: f64 = 20.0;
const RIDGE_HEIGHT: f64 = 10.0;
const RIDGE_FLAT: f64 = 0.5;
/// Segments of the circular enclosure (a multiple of 4: the bounding box is exact).
const CIRCLE_SEGMENTS: usize = 96;
/// Mount hole side (an M4 screw's clearance).
const HOLE: f64 = 4.5;

/// Cross-section of the enclosure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnclosureShape {
    /// Square, its sides parallel to the plate's.
    Square,
    /// Circle (a 96-gon).
    Circle,
    /// Regular hexagon with flat top and bottom.
    Hexagon,
}

/// Relief on the back wall's inner face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackPattern {
    /// Flat.
    None,
    /// Triangular ridges.
    Triangles,
}

/// What to build; [`EnclosureSpec::paper_defaults`] gives the seed paper's dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct EnclosureSpec {
    /// Marker id.
    pub id: usize,
    /// Enclosure cross-section.
    pub shape: EnclosureShape,
    /// Back wall relief.
    pub pattern: BackPattern,
    /// Side of the pattern plate (the marker, border included).
    pub pattern_side: f64,
    /// Plate thickness.
    pub plate: f64,
    /// Gap between the plate and the enclosure's inner wall.
    pub clearance: f64,
    /// Distance from the back wall's inner face to the plate's back face.
    pub depth: f64,
    /// Wall (and back wall) thickness.
    pub wall: f64,
    /// Four square through-holes in the back wall for M4 screws (4.5 mm, on the diagonals at a
    /// quarter of the plate side from the centre).
    pub mount_holes: bool,
}

impl EnclosureSpec {
    /// The seed paper's 3D-BM: a 100 mm plate 1 mm thick, 100 mm in front of the back wall,
    /// 10 mm from the side walls, 3 mm walls, square, no relief.
    pub fn paper_defaults(id: usize) -> EnclosureSpec {
        EnclosureSpec {
            id,
            shape: EnclosureShape::Square,
            pattern: BackPattern::None,
            pattern_side: 100.0,
            plate: 1.0,
            clearance: 10.0,
            depth: 100.0,
            wall: 3.0,
            mount_holes: false,
        }
    }

    /// Half the enclosure's outer width across x and across y, and its height.
    pub fn outer_extent(&self) -> (f64, f64, f64) {
        let (rx, ry) = outer_radii(self);
        (rx, ry, self.wall + self.depth + self.plate)
    }
}

/// The built marker: two objects and what was done to hold the plate together.
#[derive(Debug, Clone, PartialEq)]
pub struct Enclosure {
    /// `[plate, enclosure]`.
    pub objects: Vec<Object>,
    /// Islands of the pattern found (and bridged with ribs).
    pub islands: usize,
    /// Hole cells a rib crosses, over all ribs.
    pub rib_cells: usize,
    /// Corners where two material regions met at a point, filled.
    pub corner_fillets: usize,
    /// Rib width (mm).
    pub rib_width: f64,
    /// The plate seen from the front, one value per sub-square (row-major from the top-left,
    /// `side × side`): `true` is material.
    pub plate_mask: Vec<bool>,
    /// Sub-squares per side of `plate_mask`.
    pub mask_side: usize,
}

fn positive(name: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} {v} mm: a positive length"
        )))
    }
}

/// Builds the plate and the enclosure. Errors for dimensions that cannot be printed (ribs
/// thinner than 0.8 mm, a relief deeper than the enclosure, non-positive lengths).
pub fn enclosure(dict: &Dictionary, spec: &EnclosureSpec) -> Result<Enclosure, Error> {
    for (name, v) in [
        ("pattern side", spec.pattern_side),
        ("plate thickness", spec.plate),
        ("clearance", spec.clearance),
        ("depth", spec.depth),
        ("wall", spec.wall),
    ] {
        positive(name, v)?;
    }
    if spec.pattern_side > 10_000.0 || spec.depth > 10_000.0 {
        return Err(Error::InvalidArgument(
            "a marker over 10 m: not a print".into(),
        ));
    }
    let (t, code) = cells(dict, spec.id, 1)?;
    let cell = spec.pattern_side / t as f64;
    let rib_width = cell / SUB as f64;
    if rib_width < MIN_RIB_MM {
        return Err(Error::InvalidArgument(format!(
            "a {} mm plate of {} ({t} cells of {cell:.2} mm) would need ribs {rib_width:.2} mm \
             wide, under the {MIN_RIB_MM} mm a printer holds: use --pattern-side-mm {:.0} or more",
            spec.pattern_side,
            dict.name(),
            MIN_RIB_MM * (SUB * t) as f64
        )));
    }
    if spec.pattern == BackPattern::Triangles && RIDGE_HEIGHT >= spec.depth {
        return Err(Error::InvalidArgument(format!(
            "the triangular relief is {RIDGE_HEIGHT} mm high: the depth must be more than that"
        )));
    }
    // Material where the marker is black (border and 0-bits).
    let material: Vec<bool> = code.iter().map(|&v| v == 0).collect();
    let (mask, islands, rib_cells, corner_fillets) = plate_mask(&material, t);
    let n = t * SUB;
    let top = spec.wall + spec.depth + spec.plate;
    let plate = extrude_mask(&mask, n, spec.pattern_side, top - spec.plate, top);
    let holes: Vec<[f64; 2]> = if spec.mount_holes {
        let d = spec.pattern_side / 4.0;
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(sx, sy)| [sx * d, sy * d])
            .collect()
    } else {
        Vec::new()
    };
    if spec.mount_holes && spec.pattern_side / 4.0 - HOLE / 2.0 < 2.0 {
        return Err(Error::InvalidArgument(format!(
            "mount holes need a plate of at least {} mm",
            4.0 * (HOLE / 2.0 + 2.0)
        )));
    }
    let mut shells = vec![cup(spec, &holes)];
    // Posts under the ring's corners, three fifths of a cell wide, centred in the ring.
    let post = 0.6 * cell;
    let centre = spec.pattern_side / 2.0 - cell / 2.0;
    let posts: Vec<[f64; 2]> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(sx, sy)| [sx * centre, sy * centre])
        .collect();
    for p in &posts {
        shells.push(Shell::cuboid(
            [p[0] - post / 2.0, p[1] - post / 2.0, spec.wall],
            [p[0] + post / 2.0, p[1] + post / 2.0, top - spec.plate],
        ));
    }
    if spec.pattern == BackPattern::Triangles {
        // Ridges keep clear of the posts and of the holes (a screw head needs the flat floor).
        let mut obstacles: Vec<([f64; 2], f64)> = posts.iter().map(|&p| (p, post)).collect();
        obstacles.extend(holes.iter().map(|&h| (h, HOLE + 6.0)));
        shells.extend(ridges(spec, &obstacles));
    }
    Ok(Enclosure {
        objects: vec![
            Object {
                name: format!("{} id {} plate", dict.name(), spec.id),
                shells: vec![plate],
            },
            Object {
                name: format!("{} id {} enclosure", dict.name(), spec.id),
                shells,
            },
        ],
        islands,
        rib_cells,
        corner_fillets,
        rib_width,
        plate_mask: mask,
        mask_side: n,
    })
}

/// The plate's sub-square mask from the cell material: islands bridged, corner contacts filled.
fn plate_mask(material: &[bool], t: usize) -> (Vec<bool>, usize, usize, usize) {
    let n = t * SUB;
    let mut mask = vec![false; n * n];
    for r in 0..t {
        for c in 0..t {
            if material[r * t + c] {
                for y in r * SUB..(r + 1) * SUB {
                    mask[y * n + c * SUB..y * n + (c + 1) * SUB].fill(true);
                }
            }
        }
    }
    let neighbours = |k: usize| {
        let (r, c) = (k / t, k % t);
        [
            (r > 0).then(|| k - t),
            (r + 1 < t).then(|| k + t),
            (c > 0).then(|| k - 1),
            (c + 1 < t).then(|| k + 1),
        ]
        .into_iter()
        .flatten()
    };
    // Attached: material 4-connected to the border ring (cell 0 is always border).
    let mut attached = vec![false; t * t];
    let flood = |attached: &mut Vec<bool>, start: usize| {
        let mut queue = VecDeque::from([start]);
        attached[start] = true;
        while let Some(k) = queue.pop_front() {
            for m in neighbours(k) {
                if material[m] && !attached[m] {
                    attached[m] = true;
                    queue.push_back(m);
                }
            }
        }
    };
    flood(&mut attached, 0);
    let (mut islands, mut rib_cells) = (0, 0);
    while let Some(start) = (0..t * t).find(|&k| material[k] && !attached[k]) {
        islands += 1;
        // Shortest chain of hole cells from this island to attached material.
        let mut island = vec![false; t * t];
        {
            let mut queue = VecDeque::from([start]);
            island[start] = true;
            while let Some(k) = queue.pop_front() {
                for m in neighbours(k) {
                    if material[m] && !island[m] {
                        island[m] = true;
                        queue.push_back(m);
                    }
                }
            }
        }
        let mut from = vec![usize::MAX; t * t];
        let mut queue: VecDeque<usize> = (0..t * t).filter(|&k| island[k]).collect();
        for &k in &queue {
            from[k] = k;
        }
        let mut goal = None;
        'search: while let Some(k) = queue.pop_front() {
            for m in neighbours(k) {
                if from[m] != usize::MAX {
                    continue;
                }
                from[m] = k;
                if attached[m] {
                    goal = Some(m);
                    break 'search;
                }
                if !material[m] {
                    queue.push_back(m);
                }
            }
        }
        // The border ring surrounds everything, so a path always exists.
        let mut k = goal.expect("the border ring is reachable from every cell");
        while from[k] != k {
            let prev = from[k];
            if !material[prev] {
                rib_cells += 1;
            }
            rib(&mut mask, n, prev, k, t);
            k = prev;
        }
        for (a, &i) in attached.iter_mut().zip(&island) {
            *a |= i;
        }
    }
    let corner_fillets = fill_corner_contacts(&mut mask, n);
    (mask, islands, rib_cells, corner_fillets)
}

/// Fills the centre strip between the centres of neighbouring cells `a` and `b`.
fn rib(mask: &mut [bool], n: usize, a: usize, b: usize, t: usize) {
    let centre = |k: usize| ((k / t) * SUB + SUB / 2, (k % t) * SUB + SUB / 2);
    let ((ra, ca), (rb, cb)) = (centre(a), centre(b));
    for y in ra.min(rb)..=ra.max(rb) {
        for x in ca.min(cb)..=ca.max(cb) {
            mask[y * n + x] = true;
        }
    }
}

/// Where two filled sub-squares touch only at a corner (a 2×2 block filled on one diagonal),
/// fills one of the other two, until none is left. Returns how many were filled.
fn fill_corner_contacts(mask: &mut [bool], n: usize) -> usize {
    let mut filled = 0;
    loop {
        let mut changed = false;
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let (a, b) = (mask[y * n + x], mask[y * n + x + 1]);
                let (c, d) = (mask[(y + 1) * n + x], mask[(y + 1) * n + x + 1]);
                if a == d && b == c && a != b {
                    // Fill the empty square of the upper row.
                    if a {
                        mask[y * n + x + 1] = true;
                    } else {
                        mask[y * n + x] = true;
                    }
                    filled += 1;
                    changed = true;
                }
            }
        }
        if !changed {
            return filled;
        }
    }
}

/// The mask extruded from `z0` to `z1`, centred on the z axis, `side` wide; row 0 at the top
/// (+y). Faces per filled sub-square (top, bottom) and per boundary side.
fn extrude_mask(mask: &[bool], n: usize, side: f64, z0: f64, z1: f64) -> Shell {
    let step = side / n as f64;
    let x = |i: usize| -side / 2.0 + i as f64 * step;
    let y = |j: usize| side / 2.0 - j as f64 * step;
    let filled = |i: isize, j: isize| {
        i >= 0
            && j >= 0
            && (i as usize) < n
            && (j as usize) < n
            && mask[j as usize * n + i as usize]
    };
    let mut s = Shell::new();
    for j in 0..n {
        for i in 0..n {
            if !mask[j * n + i] {
                continue;
            }
            let (xa, xb, ya, yb) = (x(i), x(i + 1), y(j + 1), y(j));
            let p = |xv: f64, yv: f64, z: f64| -> Point { [xv, yv, z] };
            s.quad(p(xa, ya, z1), p(xb, ya, z1), p(xb, yb, z1), p(xa, yb, z1));
            s.quad(p(xa, ya, z0), p(xa, yb, z0), p(xb, yb, z0), p(xb, ya, z0));
            let (ii, jj) = (i as isize, j as isize);
            if !filled(ii, jj + 1) {
                // Bottom side (−y).
                s.quad(p(xa, ya, z0), p(xb, ya, z0), p(xb, ya, z1), p(xa, ya, z1));
            }
            if !filled(ii, jj - 1) {
                s.quad(p(xb, yb, z0), p(xa, yb, z0), p(xa, yb, z1), p(xb, yb, z1));
            }
            if !filled(ii - 1, jj) {
                s.quad(p(xa, yb, z0), p(xa, ya, z0), p(xa, ya, z1), p(xa, yb, z1));
            }
            if !filled(ii + 1, jj) {
                s.quad(p(xb, ya, z0), p(xb, yb, z0), p(xb, yb, z1), p(xb, ya, z1));
            }
        }
    }
    s
}

/// Inner polygon (counter-clockwise) of the enclosure's cross-section, and the outer one with
/// the same vertex count (offset by the wall along each side's normal).
fn polygons(spec: &EnclosureSpec) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let h = spec.pattern_side / 2.0;
    let ring = |apothem: f64, sides: usize, phase: f64| -> Vec<[f64; 2]> {
        // A regular polygon with the given apothem: vertices at radius apothem / cos(π/sides).
        let r = apothem / (std::f64::consts::PI / sides as f64).cos();
        (0..sides)
            .map(|k| {
                let a = phase + 2.0 * std::f64::consts::PI * k as f64 / sides as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    };
    match spec.shape {
        EnclosureShape::Square => {
            let sq = |a: f64| vec![[-a, -a], [a, -a], [a, a], [-a, a]];
            (sq(h + spec.clearance), sq(h + spec.clearance + spec.wall))
        }
        EnclosureShape::Circle => {
            // The 96-gon's edges must clear the plate's corners by the clearance.
            let n = CIRCLE_SEGMENTS;
            let apothem = h * std::f64::consts::SQRT_2 + spec.clearance;
            // A vertex at 0° (n is a multiple of 4): vertices on both axes, the bounding box exact.
            (ring(apothem, n, 0.0), ring(apothem + spec.wall, n, 0.0))
        }
        EnclosureShape::Hexagon => {
            // Flat top and bottom (vertices at 0°, 60°, …): the plate's corner (h, h) must be
            // `clearance` inside the slanted sides, whose normal is (cos 30°, sin 30°).
            let apothem = h * (3f64.sqrt() + 1.0) / 2.0 + spec.clearance;
            (ring(apothem, 6, 0.0), ring(apothem + spec.wall, 6, 0.0))
        }
    }
}

/// Half widths of the outer cross-section along x and y.
fn outer_radii(spec: &EnclosureSpec) -> (f64, f64) {
    let (_, outer) = polygons(spec);
    let rx = outer.iter().map(|p| p[0].abs()).fold(0.0, f64::max);
    let ry = outer.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    (rx, ry)
}

/// The cup: bottom, outer walls, rim, inner walls and the floor of the cavity; with mount holes,
/// the back wall's two faces leave the holes open and the holes get their four walls.
fn cup(spec: &EnclosureSpec, holes: &[[f64; 2]]) -> Shell {
    let (inner, outer) = polygons(spec);
    let top = spec.wall + spec.depth + spec.plate;
    let floor = spec.wall;
    let m = inner.len();
    let at = |p: [f64; 2], z: f64| -> Point { [p[0], p[1], z] };
    let mut s = Shell::new();
    for k in 0..m {
        let (o0, o1) = (outer[k], outer[(k + 1) % m]);
        let (i0, i1) = (inner[k], inner[(k + 1) % m]);
        // Outer wall.
        s.quad(at(o0, 0.0), at(o1, 0.0), at(o1, top), at(o0, top));
        // Rim (+z).
        s.quad(at(o0, top), at(o1, top), at(i1, top), at(i0, top));
        // Inner wall, facing the cavity.
        s.quad(at(i1, floor), at(i0, floor), at(i0, top), at(i1, top));
    }
    // Bottom (−z) and cavity floor (+z).
    back_face(&mut s, &outer, holes, 0.0, false);
    back_face(&mut s, &inner, holes, floor, true);
    for h in holes {
        let (x0, x1, y0, y1) = (
            h[0] - HOLE / 2.0,
            h[0] + HOLE / 2.0,
            h[1] - HOLE / 2.0,
            h[1] + HOLE / 2.0,
        );
        // Walls facing the hole's axis.
        s.quad(
            [x0, y0, 0.0],
            [x0, y0, floor],
            [x1, y0, floor],
            [x1, y0, 0.0],
        );
        s.quad(
            [x1, y0, 0.0],
            [x1, y0, floor],
            [x1, y1, floor],
            [x1, y1, 0.0],
        );
        s.quad(
            [x1, y1, 0.0],
            [x1, y1, floor],
            [x0, y1, floor],
            [x0, y1, 0.0],
        );
        s.quad(
            [x0, y1, 0.0],
            [x0, y1, floor],
            [x0, y0, floor],
            [x0, y0, 0.0],
        );
    }
    s
}

/// One face of the back wall at height `z`: the convex polygon `poly` (counter-clockwise about
/// the origin) less the square holes, facing +z when `up`. Without holes a fan from the centre.
/// With holes: a central square holding them is cut into a grid on the holes' edges (every cell
/// but the holes a quad), and the ring between the polygon and that square's subdivided boundary
/// is triangulated by merging the two vertex sequences by angle (both are convex and contain the
/// centre).
fn back_face(s: &mut Shell, poly: &[[f64; 2]], holes: &[[f64; 2]], z: f64, up: bool) {
    let tri = |s: &mut Shell, a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let (a, b, c) = ([a[0], a[1], z], [b[0], b[1], z], [c[0], c[1], z]);
        if up {
            s.triangle(a, b, c)
        } else {
            s.triangle(a, c, b)
        }
    };
    let m = poly.len();
    if holes.is_empty() {
        for k in 0..m {
            tri(s, [0.0, 0.0], poly[k], poly[(k + 1) % m]);
        }
        return;
    }
    let reach = holes
        .iter()
        .map(|h| h[0].abs().max(h[1].abs()))
        .fold(0.0, f64::max);
    let c = reach + HOLE / 2.0 + 2.0;
    let mut lines = vec![-c, c];
    for h in holes {
        lines.extend([
            h[0] - HOLE / 2.0,
            h[0] + HOLE / 2.0,
            h[1] - HOLE / 2.0,
            h[1] + HOLE / 2.0,
        ]);
    }
    lines.sort_by(f64::total_cmp);
    lines.dedup();
    let in_hole = |x: f64, y: f64| {
        holes
            .iter()
            .any(|h| (x - h[0]).abs() < HOLE / 2.0 && (y - h[1]).abs() < HOLE / 2.0)
    };
    for wy in lines.windows(2) {
        for wx in lines.windows(2) {
            if in_hole((wx[0] + wx[1]) / 2.0, (wy[0] + wy[1]) / 2.0) {
                continue;
            }
            let (a, b) = ([wx[0], wy[0]], [wx[1], wy[0]]);
            let (cc, d) = ([wx[1], wy[1]], [wx[0], wy[1]]);
            tri(s, a, b, cc);
            tri(s, a, cc, d);
        }
    }
    // The square's boundary, counter-clockwise from its bottom-left corner, through every line.
    let n = lines.len();
    let mut ring: Vec<[f64; 2]> = Vec::new();
    ring.extend((0..n - 1).map(|i| [lines[i], -c]));
    ring.extend((0..n - 1).map(|i| [c, lines[i]]));
    ring.extend((0..n - 1).map(|i| [lines[n - 1 - i], c]));
    ring.extend((0..n - 1).map(|i| [-c, lines[n - 1 - i]]));
    let angle = |p: [f64; 2]| {
        let a = p[1].atan2(p[0]);
        if a < 0.0 {
            a + std::f64::consts::TAU
        } else {
            a
        }
    };
    // Start both sequences at their smallest angle, then advance the one whose next vertex
    // comes first around the centre, unless the triangle that makes would be flipped or its new
    // side would cut through the square (a ring vertex hidden from the polygon's vertex behind
    // a corner of the square): then the other.
    let start = |v: &[[f64; 2]]| {
        (0..v.len())
            .min_by(|&a, &b| angle(v[a]).total_cmp(&angle(v[b])))
            .unwrap()
    };
    let (ps, rs) = (start(poly), start(&ring));
    let (mut i, mut j) = (0, 0);
    let (pn, rn) = (poly.len(), ring.len());
    let p_at = |k: usize| poly[(ps + k) % pn];
    let r_at = |k: usize| ring[(rs + k + rn) % rn];
    let unwrap = |a: f64, k: usize, len: usize| {
        if k >= len {
            a + std::f64::consts::TAU
        } else {
            a
        }
    };
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    };
    // Ring vertex k is visible from p (outside the square) when p is outside one of its edges.
    let visible = |p: [f64; 2], k: usize| {
        orient(r_at(k), r_at(k + 1), p) < 0.0 || orient(r_at(k + rn - 1), r_at(k), p) < 0.0
    };
    while i < pn || j < rn {
        let can_p =
            i < pn && orient(p_at(i), p_at(i + 1), r_at(j)) > 0.0 && visible(p_at(i + 1), j);
        let can_r =
            j < rn && orient(r_at(j + 1), r_at(j), p_at(i)) > 0.0 && visible(p_at(i), j + 1);
        let next_p = unwrap(angle(p_at(i + 1)), i + 1, pn);
        let next_r = unwrap(angle(r_at(j + 1)), j + 1, rn);
        let take_p = match (can_p, can_r) {
            (true, true) => next_p <= next_r,
            (p, r) => p || !r && i < pn,
        };
        if take_p {
            tri(s, p_at(i), p_at(i + 1), r_at(j));
            i += 1;
        } else {
            tri(s, r_at(j + 1), r_at(j), p_at(i));
            j += 1;
        }
    }
}

/// Triangular ridges along y on the floor, inside the inner polygon by 1 mm, cut around the
/// obstacles (centre, side) with 1 mm to spare.
fn ridges(spec: &EnclosureSpec, obstacles: &[([f64; 2], f64)]) -> Vec<Shell> {
    let (inner, _) = polygons(spec);
    let floor = spec.wall;
    let gap = 1.0;
    // Half-chord of the convex inner polygon at x: the smallest |y| of its boundary there.
    let half_chord = |x: f64| -> f64 {
        let m = inner.len();
        let mut ys = Vec::new();
        for k in 0..m {
            let (a, b) = (inner[k], inner[(k + 1) % m]);
            if (a[0] - x) * (b[0] - x) <= 0.0 && a[0] != b[0] {
                let u = (x - a[0]) / (b[0] - a[0]);
                ys.push((a[1] + u * (b[1] - a[1])).abs());
            }
        }
        ys.into_iter().fold(f64::INFINITY, f64::min)
    };
    let x_max = inner.iter().map(|p| p[0]).fold(f64::MIN, f64::max) - gap;
    let count = ((2.0 * x_max) / RIDGE_PITCH).floor() as usize;
    let x_start = -(count as f64) * RIDGE_PITCH / 2.0;
    let mut shells = Vec::new();
    for k in 0..count {
        let (xa, xb) = (
            x_start + k as f64 * RIDGE_PITCH,
            x_start + (k + 1) as f64 * RIDGE_PITCH,
        );
        let reach = half_chord(xa).min(half_chord(xb)) - gap;
        if reach <= gap {
            continue;
        }
        // y intervals free of posts.
        let mut cuts: Vec<(f64, f64)> = obstacles
            .iter()
            .filter(|(p, w)| p[0] + w / 2.0 + gap > xa && p[0] - w / 2.0 - gap < xb)
            .map(|(p, w)| (p[1] - w / 2.0 - gap, p[1] + w / 2.0 + gap))
            .collect();
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut y = -reach;
        let mut pieces = Vec::new();
        for (lo, hi) in cuts {
            if lo > y {
                pieces.push((y, lo.min(reach)));
            }
            y = y.max(hi);
        }
        if y < reach {
            pieces.push((y, reach));
        }
        for (ya, yb) in pieces.into_iter().filter(|(a, b)| b - a > 2.0 * gap) {
            let xm = (xa + xb) / 2.0;
            // Neighbouring ridges keep a 0.5 mm flat between them: separate shells must not
            // share an edge.
            let (xa, xb) = (xa + RIDGE_FLAT / 2.0, xb - RIDGE_FLAT / 2.0);
            let (z0, z1) = (floor, floor + RIDGE_HEIGHT);
            let mut s = Shell::new();
            let (a0, b0, m1) = ([xa, ya, z0], [xb, ya, z0], [xm, ya, z1]);
            let (a1, b1, m2) = ([xa, yb, z0], [xb, yb, z0], [xm, yb, z1]);
            s.triangle(a0, b0, m1); // −y end
            s.triangle(a1, m2, b1); // +y end
            s.quad(a0, a1, b1, b0); // base (−z)
            s.quad(a0, m1, m2, a1); // −x slope
            s.quad(b0, b1, m2, m1); // +x slope
            shells.push(s);
        }
    }
    shells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PredefinedDictionary;
    use crate::generate::mesh::check_solid;

    #[test]
    fn every_shell_is_a_closed_outward_solid() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        for shape in [
            EnclosureShape::Square,
            EnclosureShape::Circle,
            EnclosureShape::Hexagon,
        ] {
            for (pattern, mount_holes) in [
                (BackPattern::None, false),
                (BackPattern::Triangles, false),
                (BackPattern::None, true),
                (BackPattern::Triangles, true),
            ] {
                let spec = EnclosureSpec {
                    shape,
                    pattern,
                    mount_holes,
                    ..EnclosureSpec::paper_defaults(7)
                };
                let e = enclosure(dict, &spec).unwrap();
                for o in &e.objects {
                    for (k, s) in o.shells.iter().enumerate() {
                        check_solid(s.faces()).unwrap_or_else(|err| {
                            panic!("{shape:?} {pattern:?} {} #{k}: {err}", o.name)
                        });
                    }
                }
            }
        }
    }

    #[test]
    fn back_wall_faces_cover_their_polygon_less_the_holes_once() {
        // Overlapping or flipped triangles would not add up to the area (edges alone cannot
        // tell): the floor's +z triangles must cover the inner polygon less four holes exactly.
        for shape in [
            EnclosureShape::Square,
            EnclosureShape::Circle,
            EnclosureShape::Hexagon,
        ] {
            let spec = EnclosureSpec {
                shape,
                mount_holes: true,
                ..EnclosureSpec::paper_defaults(0)
            };
            let (inner, _) = polygons(&spec);
            let holes = [[25.0, 25.0], [-25.0, 25.0], [-25.0, -25.0], [25.0, -25.0]];
            for up in [true, false] {
                let mut s = Shell::new();
                back_face(&mut s, &inner, &holes, 3.0, up);
                let signed: f64 = s
                    .faces()
                    .map(|t| {
                        let (a, b, c) = (t[0], t[1], t[2]);
                        ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])) / 2.0
                    })
                    .sum();
                let all_positive = s.faces().all(|t| {
                    let (a, b, c) = (t[0], t[1], t[2]);
                    let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
                    (area > 0.0) == up
                });
                let m = inner.len();
                let poly: f64 = (0..m)
                    .map(|k| {
                        let (p, q) = (inner[k], inner[(k + 1) % m]);
                        p[0] * q[1] - q[0] * p[1]
                    })
                    .sum::<f64>()
                    / 2.0;
                let want = poly - 4.0 * HOLE * HOLE;
                assert!(all_positive, "{shape:?} up {up}: a triangle is flipped");
                assert!(
                    (signed.abs() - want).abs() < 1e-6 * want,
                    "{shape:?}: {signed} vs {want}"
                );
            }
        }
    }

    #[test]
    fn islands_are_bridged_and_corners_filled() {
        // One material cell alone in the middle of holes: an island, bridged by a rib.
        let t = 6;
        let mut material = vec![true; t * t];
        for r in 1..5 {
            for c in 1..5 {
                material[r * t + c] = false;
            }
        }
        material[2 * t + 2] = true;
        let (mask, islands, rib_cells, _) = plate_mask(&material, t);
        assert_eq!((islands, rib_cells), (1, 1));
        // The rib runs from the island's centre to the ring through cell (1, 2) or (2, 1).
        let n = t * SUB;
        let centre = |r: usize, c: usize| mask[(r * SUB + SUB / 2) * n + c * SUB + SUB / 2];
        assert!(centre(1, 2) || centre(2, 1));
        // A diagonal contact is filled.
        let mut material = vec![true; t * t];
        for r in 1..5 {
            for c in 1..5 {
                material[r * t + c] = false;
            }
        }
        material[2 * t + 2] = true;
        material[3 * t + 3] = true;
        material[3 * t + 4] = true;
        let (_, islands, _, fillets) = plate_mask(&material, t);
        assert_eq!(islands, 1);
        assert!(fillets >= 1);
    }

    #[test]
    fn too_small_plates_and_bad_lengths_are_refused() {
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let small = EnclosureSpec {
            pattern_side: 30.0,
            ..EnclosureSpec::paper_defaults(0)
        };
        let err = enclosure(dict, &small).unwrap_err().to_string();
        assert!(
            err.contains("ribs") && err.contains("--pattern-side-mm 34"),
            "{err}"
        );
        let bad = EnclosureSpec {
            depth: 0.0,
            ..EnclosureSpec::paper_defaults(0)
        };
        assert!(enclosure(dict, &bad).is_err());
        let shallow = EnclosureSpec {
            depth: 5.0,
            pattern: BackPattern::Triangles,
            ..EnclosureSpec::paper_defaults(0)
        };
        assert!(enclosure(dict, &shallow).is_err());
        assert!(enclosure(dict, &EnclosureSpec::paper_defaults(50)).is_err());
    }
}
