//! Triangle meshes for 3D printing: closed shells, the checks a printable solid must pass, and
//! the STL (binary and ASCII) and 3MF model writers. Millimetres throughout.
//!
//! A [`Shell`] is one closed, consistently oriented surface. An [`Object`] is one printed part
//! (one colour in a two-colour print) made of shells that may touch but never share an edge. The
//! checks ([`check_solid`]) work on positions alone, as a slicer sees an STL: every edge must be
//! used by exactly two triangles, once in each direction (closed, 2-manifold along edges,
//! consistently oriented), and the signed volume must be positive (normals outward).

use crate::Error;
use std::collections::HashMap;
use std::fmt::Write as _;

/// A point in millimetres.
pub type Point = [f64; 3];

/// One closed surface: vertices and counter-clockwise (seen from outside) triangles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Shell {
    /// Vertex positions.
    pub vertices: Vec<Point>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    index: HashMap<[u64; 3], u32>,
}

impl Shell {
    /// An empty shell.
    pub fn new() -> Shell {
        Shell::default()
    }

    /// The index of a vertex at `p` (the same position always gives the same index).
    pub fn vertex(&mut self, p: Point) -> u32 {
        let key = p.map(|v| (v + 0.0).to_bits());
        *self.index.entry(key).or_insert_with(|| {
            self.vertices.push(p);
            (self.vertices.len() - 1) as u32
        })
    }

    /// Adds the triangle `a, b, c` (counter-clockwise seen from outside).
    pub fn triangle(&mut self, a: Point, b: Point, c: Point) {
        let t = [self.vertex(a), self.vertex(b), self.vertex(c)];
        self.triangles.push(t);
    }

    /// Adds the planar quad `a, b, c, d` (counter-clockwise seen from outside) as two triangles.
    pub fn quad(&mut self, a: Point, b: Point, c: Point, d: Point) {
        self.triangle(a, b, c);
        self.triangle(a, c, d);
    }

    /// An axis-aligned box from `lo` to `hi`.
    pub fn cuboid(lo: Point, hi: Point) -> Shell {
        let mut s = Shell::new();
        let p = |x: usize, y: usize, z: usize| {
            [[lo[0], hi[0]][x], [lo[1], hi[1]][y], [lo[2], hi[2]][z]]
        };
        s.quad(p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0)); // bottom (−z)
        s.quad(p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)); // top (+z)
        s.quad(p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)); // −y
        s.quad(p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0)); // +y
        s.quad(p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)); // −x
        s.quad(p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1)); // +x
        s
    }

    /// The triangles as positions.
    pub fn faces(&self) -> impl Iterator<Item = [Point; 3]> + '_ {
        self.triangles
            .iter()
            .map(|t| t.map(|i| self.vertices[i as usize]))
    }
}

/// One printed part: a name and its shells.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Name (3MF object name, STL solid name).
    pub name: String,
    /// Its closed shells.
    pub shells: Vec<Shell>,
}

impl Object {
    /// Every triangle of the object as positions.
    pub fn faces(&self) -> impl Iterator<Item = [Point; 3]> + '_ {
        self.shells.iter().flat_map(Shell::faces)
    }
}

/// What [`check_solid`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolidStats {
    /// Triangles.
    pub triangles: usize,
    /// Enclosed volume (mm³), by the divergence theorem.
    pub volume: f64,
    /// Bounding box: minimum and maximum corner.
    pub bbox: [Point; 2],
}

fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: Point, b: Point) -> Point {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The unit normal of a counter-clockwise triangle (zero for a degenerate one).
pub fn normal(t: &[Point; 3]) -> Point {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 {
        n.map(|v| v / len)
    } else {
        [0.0; 3]
    }
}

/// Checks that triangles (as positions) form closed, edge-manifold, outward-oriented solids:
/// every directed edge appears exactly once and its reverse exactly once, no triangle is
/// degenerate, and the enclosed volume is positive. Positions are compared exactly (bit
/// patterns), as after an STL round trip.
pub fn check_solid<I: IntoIterator<Item = [Point; 3]>>(faces: I) -> Result<SolidStats, Error> {
    let key = |p: Point| p.map(|v| (v + 0.0).to_bits());
    let mut edges: HashMap<([u64; 3], [u64; 3]), u32> = HashMap::new();
    let (mut volume, mut count) = (0.0, 0);
    let mut bbox = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for t in faces {
        count += 1;
        if normal(&t) == [0.0; 3] {
            return Err(Error::InvalidArgument(format!("degenerate triangle {t:?}")));
        }
        for (i, p) in t.iter().enumerate() {
            for a in 0..3 {
                bbox[0][a] = bbox[0][a].min(p[a]);
                bbox[1][a] = bbox[1][a].max(p[a]);
            }
            *edges.entry((key(*p), key(t[(i + 1) % 3]))).or_insert(0) += 1;
        }
        // Signed volume of the tetrahedron (origin, a, b, c).
        let c = cross(t[1], t[2]);
        volume += (t[0][0] * c[0] + t[0][1] * c[1] + t[0][2] * c[2]) / 6.0;
    }
    for (&(a, b), &n) in &edges {
        let back = edges.get(&(b, a)).copied().unwrap_or(0);
        if n != 1 || back != 1 {
            let at = |k: [u64; 3]| k.map(f64::from_bits);
            return Err(Error::InvalidArgument(format!(
                "edge {:?} → {:?} is used {n} times and reversed {back} times (must be 1 and 1)",
                at(a),
                at(b)
            )));
        }
    }
    if volume.is_nan() || volume <= 0.0 {
        return Err(Error::InvalidArgument(format!(
            "enclosed volume {volume} mm³: the normals point inward"
        )));
    }
    Ok(SolidStats {
        triangles: count,
        volume,
        bbox,
    })
}

/// Binary STL of the objects' triangles (80-byte header, `f32` little-endian, normals from the
/// winding).
pub fn stl_binary(objects: &[Object], header: &str) -> Vec<u8> {
    let faces: Vec<[Point; 3]> = objects.iter().flat_map(Object::faces).collect();
    let mut out = Vec::with_capacity(84 + 50 * faces.len());
    let mut head = [b' '; 80];
    for (d, s) in head.iter_mut().zip(header.bytes().filter(u8::is_ascii)) {
        *d = s;
    }
    // A header starting with "solid" makes some readers take the file for ASCII.
    if head.starts_with(b"solid") {
        head[..5].copy_from_slice(b"SOLID");
    }
    out.extend_from_slice(&head);
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for t in &faces {
        for v in normal(t).iter().chain(t.iter().flatten()) {
            out.extend_from_slice(&(*v as f32).to_le_bytes());
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// ASCII STL, one `solid` per object.
pub fn stl_ascii(objects: &[Object]) -> String {
    let mut s = String::new();
    for o in objects {
        let name: String = o
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let _ = writeln!(s, "solid {name}");
        for t in o.faces() {
            let n = normal(&t).map(|v| v as f32);
            let _ = writeln!(
                s,
                "  facet normal {:e} {:e} {:e}\n    outer loop",
                n[0], n[1], n[2]
            );
            for v in t {
                let v = v.map(|c| c as f32);
                let _ = writeln!(s, "      vertex {:e} {:e} {:e}", v[0], v[1], v[2]);
            }
            s.push_str("    endloop\n  endfacet\n");
        }
        let _ = writeln!(s, "endsolid {name}");
    }
    s
}

/// Parses a binary STL into triangles (for tests and round trips): `None` if it is not one.
pub fn parse_stl_binary(bytes: &[u8]) -> Option<Vec<[Point; 3]>> {
    let n = u32::from_le_bytes(bytes.get(80..84)?.try_into().ok()?) as usize;
    if bytes.len() != 84 + 50 * n {
        return None;
    }
    let f = |at: usize| f64::from(f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()));
    Some(
        (0..n)
            .map(|i| {
                let base = 84 + 50 * i + 12;
                [0, 1, 2].map(|v| [0, 1, 2].map(|c| f(base + 12 * v + 4 * c)))
            })
            .collect(),
    )
}

/// The 3MF model part (`3D/3dmodel.model`): one mesh object per [`Object`], all in the build,
/// units millimetres. Coordinates are written as `f32` shortest round-trip decimals.
pub fn threemf_model(objects: &[Object]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" xml:lang=\"en-US\" \
         xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\n\
         <metadata name=\"Application\">seamark</metadata>\n<resources>\n",
    );
    for (k, o) in objects.iter().enumerate() {
        let name: String = o
            .name
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || matches!(c, ' ' | '_'))
            .collect();
        let _ = writeln!(
            s,
            "<object id=\"{}\" type=\"model\" name=\"{name}\">\n<mesh>\n<vertices>",
            k + 1
        );
        let mut base = Vec::new();
        let mut count = 0u32;
        for shell in &o.shells {
            base.push(count);
            for v in &shell.vertices {
                let v = v.map(|c| c as f32);
                let _ = writeln!(s, "<vertex x=\"{}\" y=\"{}\" z=\"{}\"/>", v[0], v[1], v[2]);
            }
            count += shell.vertices.len() as u32;
        }
        s.push_str("</vertices>\n<triangles>\n");
        for (shell, b) in o.shells.iter().zip(&base) {
            for t in &shell.triangles {
                let _ = writeln!(
                    s,
                    "<triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"/>",
                    t[0] + b,
                    t[1] + b,
                    t[2] + b
                );
            }
        }
        s.push_str("</triangles>\n</mesh>\n</object>\n");
    }
    s.push_str("</resources>\n<build>\n");
    for k in 0..objects.len() {
        let _ = writeln!(s, "<item objectid=\"{}\"/>", k + 1);
    }
    s.push_str("</build>\n</model>\n");
    s
}

/// The 3MF package's `[Content_Types].xml` and `_rels/.rels` (Open Packaging Conventions).
pub const THREEMF_CONTENT_TYPES: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\
<Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\
<Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\
</Types>\n";

/// See [`THREEMF_CONTENT_TYPES`].
pub const THREEMF_RELS: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\
<Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" \
Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/></Relationships>\n";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cuboid_is_a_closed_outward_solid() {
        let s = Shell::cuboid([0.0, 0.0, 0.0], [2.0, 3.0, 4.0]);
        let st = check_solid(s.faces()).unwrap();
        assert!((st.volume - 24.0).abs() < 1e-12);
        assert_eq!(st.bbox, [[0.0; 3], [2.0, 3.0, 4.0]]);
        assert_eq!(st.triangles, 12);
    }

    #[test]
    fn open_or_inverted_shells_fail() {
        let s = Shell::cuboid([0.0; 3], [1.0; 3]);
        let open: Vec<_> = s.faces().skip(1).collect();
        assert!(check_solid(open).is_err());
        let inverted: Vec<_> = s.faces().map(|[a, b, c]| [a, c, b]).collect();
        assert!(
            check_solid(inverted)
                .unwrap_err()
                .to_string()
                .contains("inward")
        );
        // Two cubes sharing an edge: that edge is used twice in each direction.
        let t = Shell::cuboid([1.0, 1.0, 0.0], [2.0, 2.0, 1.0]);
        assert!(check_solid(s.faces().chain(t.faces())).is_err());
    }

    #[test]
    fn binary_stl_round_trips() {
        let o = Object {
            name: "box".into(),
            shells: vec![Shell::cuboid([0.5, 0.0, 0.0], [2.0, 3.0, 4.25])],
        };
        let bytes = stl_binary(std::slice::from_ref(&o), "solid test");
        assert_eq!(&bytes[..5], b"SOLID");
        let faces = parse_stl_binary(&bytes).unwrap();
        assert_eq!(faces, o.faces().collect::<Vec<_>>());
        assert!(stl_ascii(&[o]).starts_with("solid box\n  facet normal"));
    }
}
