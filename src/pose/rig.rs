//! The pose of a rig — a rigid structure carrying several markers (a docking station, a frame,
//! an ArUco grid board) — from every detected marker of it at once.
//!
//! This is what OpenCV users write as
//! `obj, img = board.matchImagePoints(corners, ids)` followed by
//! `cv2.solvePnP(obj, img, K, D, flags=cv2.SOLVEPNP_ITERATIVE)`:
//!
//! - [`Rig::match_image_points`] is `cv::aruco::Board::matchImagePoints`
//!   (`modules/objdetect/src/aruco/aruco_board.cpp`): for each detected marker in detection order,
//!   every rig marker with its id contributes its four object corners and the detection's four
//!   image corners. Object points are `float` in OpenCV's `Board`, so the rig's corners are
//!   rounded to `f32` when the rig is built (a custom rig is `cv2.aruco.Board(objPoints, dict,
//!   ids)` with `float32` object points).
//! - [`Rig::grid`] is `cv::aruco::GridBoard(size, markerLength, markerSeparation, dict, ids)`:
//!   marker `(x, y)` (row-major from the top-left, ids `first_id, first_id + 1, …`, or those
//!   listed: [`Rig::grid_with_ids`]) has its top-left corner at `(x·(L+S), y·(L+S), 0)` and the
//!   others at `+L` along x, then y, with `float` arithmetic as in `GridBoard::Impl`; x to the
//!   right, y down, z into the board.
//! - [`rig_pose`] runs [`solve_pnp_iterative`] on all matched points (planar rigs: homography
//!   initialisation; non-planar ones: DLT, which needs at least 6 points, i.e. 2 markers).
//!
//! Rig files (JSON or YAML, read by [`crate::filestorage`]):
//! ```text
//! {"markers": [{"id": 3, "corners": [[x, y, z], [x, y, z], [x, y, z], [x, y, z]]}, ...]}
//! {"grid": {"markers_x": 5, "markers_y": 7, "marker_length": 0.04, "separation": 0.01,
//!           "first_id": 0}}
//! {"grid": {"markers_x": 2, "markers_y": 2, "marker_length": 0.04, "separation": 0.01,
//!           "ids": [7, 3, 12, 40]}}
//! ```
//! Corners are in the rig's frame (metres, or any unit: the translation comes out in it), in
//! OpenCV's corner order (top-left, top-right, bottom-right, bottom-left of the marker as
//! printed). An optional `"dictionary"` names the markers' dictionary (checked by the caller).

use super::camera::Camera;
use super::pnp::solve_pnp_iterative;
use super::{Pose, PoseSolution};
use crate::Error;
use crate::filestorage::{self, Ctx, Node};

/// One marker of a rig: its id and its corners in the rig's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigMarker {
    /// Dictionary id.
    pub id: u32,
    /// Corners (top-left, top-right, bottom-right, bottom-left), already rounded to `f32`.
    pub corners: [[f64; 3]; 4],
}

/// A rigid set of markers with known geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    markers: Vec<RigMarker>,
    dictionary: Option<String>,
}

/// Matched points of a rig: object points in the rig's frame and their detected image points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RigPoints {
    /// Object points (4 per used detection).
    pub object: Vec<[f64; 3]>,
    /// Image points, in the same order.
    pub image: Vec<[f32; 2]>,
    /// The ids of the detections used, in detection order (a repeated detection repeats).
    pub ids: Vec<u32>,
}

/// A rig's pose: rig frame → camera frame, with the markers it used.
#[derive(Debug, Clone, PartialEq)]
pub struct RigPose {
    /// The pose and its RMS reprojection error over all used corners (pixels).
    pub solution: PoseSolution,
    /// The ids of the detections used, in detection order.
    pub markers: Vec<u32>,
}

fn round_f32(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| f64::from(v as f32))
}

impl Rig {
    /// A rig of explicit markers. Ids must be distinct and coordinates finite; the corners are
    /// rounded to `f32` as OpenCV's `Board` stores them.
    pub fn new(markers: Vec<RigMarker>) -> Result<Rig, Error> {
        if markers.is_empty() {
            return Err(Error::InvalidArgument(
                "a rig needs at least one marker".into(),
            ));
        }
        let mut ids: Vec<u32> = markers.iter().map(|m| m.id).collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::InvalidArgument(format!(
                "marker id {} appears more than once in the rig",
                w[0]
            )));
        }
        let mut out = Vec::with_capacity(markers.len());
        for m in markers {
            if m.corners.iter().flatten().any(|v| !v.is_finite()) {
                return Err(Error::InvalidArgument(format!(
                    "marker {}: corners must be finite numbers",
                    m.id
                )));
            }
            let corners = m.corners.map(round_f32);
            if corners
                .iter()
                .enumerate()
                .any(|(i, a)| corners[i + 1..].iter().any(|b| a == b))
            {
                return Err(Error::InvalidArgument(format!(
                    "marker {}: two of its corners are the same point",
                    m.id
                )));
            }
            out.push(RigMarker { id: m.id, corners });
        }
        Ok(Rig {
            markers: out,
            dictionary: None,
        })
    }

    /// `cv::aruco::GridBoard((markers_x, markers_y), marker_length, separation, dict, ids)` with
    /// ids `first_id, first_id + 1, …` row by row from the top-left.
    pub fn grid(
        markers_x: u32,
        markers_y: u32,
        marker_length: f64,
        separation: f64,
        first_id: u32,
    ) -> Result<Rig, Error> {
        let count = grid_count(markers_x, markers_y)?;
        if u64::from(first_id) + count > u64::from(u32::MAX) {
            return Err(Error::InvalidArgument(format!(
                "a grid of {markers_x}×{markers_y} markers from id {first_id} is too large"
            )));
        }
        let ids: Vec<u32> = (first_id..).take(count as usize).collect();
        Rig::grid_with_ids(markers_x, markers_y, marker_length, separation, &ids)
    }

    /// [`grid`](Self::grid) with the markers `ids`, row by row from the top-left (OpenCV's
    /// `GridBoard(size, markerLength, markerSeparation, dict, ids)` for any ids): one per
    /// marker, and distinct, as in any rig.
    pub fn grid_with_ids(
        markers_x: u32,
        markers_y: u32,
        marker_length: f64,
        separation: f64,
        ids: &[u32],
    ) -> Result<Rig, Error> {
        let count = grid_count(markers_x, markers_y)?;
        if ids.len() as u64 != count {
            return Err(Error::InvalidArgument(format!(
                "a grid of {markers_x}×{markers_y} markers needs {count} ids, got {}",
                ids.len()
            )));
        }
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::InvalidArgument(format!(
                "id {} appears twice in the grid (a rig's ids must be distinct)",
                w[0]
            )));
        }
        if !(marker_length.is_finite() && marker_length > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "marker_length must be positive, got {marker_length}"
            )));
        }
        if !(separation.is_finite() && separation >= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "separation must be zero or positive, got {separation}"
            )));
        }
        // GridBoard::Impl works in float: the pitch, the origin and each corner are floats.
        let l = marker_length as f32;
        let pitch = l + separation as f32;
        let mut markers = Vec::with_capacity(ids.len());
        let mut ids = ids.iter();
        for y in 0..markers_y {
            for (x, &id) in (0..markers_x).zip(ids.by_ref()) {
                let x0 = x as f32 * pitch;
                let y0 = y as f32 * pitch;
                let c = [[x0, y0], [x0 + l, y0], [x0 + l, y0 + l], [x0, y0 + l]];
                markers.push(RigMarker {
                    id,
                    corners: c.map(|[a, b]| [f64::from(a), f64::from(b), 0.0]),
                });
            }
        }
        Ok(Rig {
            markers,
            dictionary: None,
        })
    }

    /// The rig's markers in file (or grid) order.
    pub fn markers(&self) -> &[RigMarker] {
        &self.markers
    }

    /// The dictionary the rig file names, if any.
    pub fn dictionary(&self) -> Option<&str> {
        self.dictionary.as_deref()
    }

    /// The largest id in the rig.
    pub fn max_id(&self) -> u32 {
        self.markers.iter().map(|m| m.id).max().unwrap_or(0)
    }

    /// `Board::matchImagePoints`: the object and image points of every detection whose id is in
    /// the rig, in detection order.
    pub fn match_image_points(&self, detections: &[(u32, [[f32; 2]; 4])]) -> RigPoints {
        let mut points = RigPoints::default();
        for (id, corners) in detections {
            for m in self.markers.iter().filter(|m| m.id == *id) {
                points.object.extend_from_slice(&m.corners);
                points.image.extend_from_slice(corners);
                points.ids.push(*id);
            }
        }
        points
    }
}

/// The number of markers of a grid, checked: at least one in each direction, at most 100 000.
fn grid_count(markers_x: u32, markers_y: u32) -> Result<u64, Error> {
    if markers_x == 0 || markers_y == 0 {
        return Err(Error::InvalidArgument(format!(
            "a grid needs at least one marker in each direction, got {markers_x}×{markers_y}"
        )));
    }
    let count = u64::from(markers_x) * u64::from(markers_y);
    if count > 100_000 {
        return Err(Error::InvalidArgument(format!(
            "a grid of {markers_x}×{markers_y} markers is too large (at most 100 000)"
        )));
    }
    Ok(count)
}

/// The rig's pose from the detected markers (`(id, corners)` in detection order): `Ok(None)` when
/// no rig marker is among them, an error when the solver cannot give a pose (e.g. a non-planar
/// rig seen through a single marker: OpenCV's DLT needs 6 points).
pub fn rig_pose(
    camera: &Camera,
    rig: &Rig,
    detections: &[(u32, [[f32; 2]; 4])],
) -> Result<Option<RigPose>, Error> {
    let points = rig.match_image_points(detections);
    if points.ids.is_empty() {
        return Ok(None);
    }
    let solution = solve_pnp_iterative(camera, &points.object, &points.image)?;
    Ok(Some(RigPose {
        solution,
        markers: points.ids,
    }))
}

impl RigPose {
    /// The pose (rig frame → camera frame).
    pub fn pose(&self) -> &Pose {
        &self.solution.pose
    }
}

/// Parses a rig file (JSON or YAML; see the module docs). `name` (usually the path) starts every
/// error message.
pub fn parse_rig_file(text: &str, name: &str) -> Result<Rig, Error> {
    let root = filestorage::parse(text, name)?;
    let ctx = Ctx { file: name };
    let entries = root
        .as_map()
        .ok_or_else(|| ctx.err("", format!("expected a mapping, found {}", root.kind())))?;
    for (k, _) in entries {
        if !matches!(k.as_str(), "markers" | "grid" | "dictionary") {
            return Err(ctx.err(
                k,
                "unknown field (a rig file has `markers` or `grid`, and optionally `dictionary`)",
            ));
        }
    }
    let dictionary = match root.get("dictionary") {
        None | Some(Node::Null) => None,
        Some(Node::Scalar { text, .. }) => Some(text.clone()),
        Some(other) => {
            return Err(ctx.err(
                "dictionary",
                format!("expected a name, found {}", other.kind()),
            ));
        }
    };
    let wrap = |e: Error, field: &str| match e {
        Error::InvalidArgument(m) => ctx.err(field, m),
        other => other,
    };
    let mut rig = match (root.get("markers"), root.get("grid")) {
        (Some(_), Some(_)) => {
            return Err(ctx.err("", "give either `markers` or `grid`, not both"));
        }
        (None, None) => {
            return Err(ctx.err(
                "",
                "no `markers` list and no `grid`: nothing describes the rig",
            ));
        }
        (Some(list), None) => {
            let items = match list {
                Node::Seq(items) => items,
                other => {
                    return Err(ctx.err(
                        "markers",
                        format!("expected a list, found {}", other.kind()),
                    ));
                }
            };
            let mut markers = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                markers.push(parse_marker(&ctx, &format!("markers[{i}]"), item)?);
            }
            Rig::new(markers).map_err(|e| wrap(e, "markers"))?
        }
        (None, Some(grid)) => parse_grid(&ctx, grid)?,
    };
    rig.dictionary = dictionary;
    Ok(rig)
}

fn parse_marker(ctx: &Ctx, field: &str, node: &Node) -> Result<RigMarker, Error> {
    let entries = node
        .as_map()
        .ok_or_else(|| ctx.err(field, format!("expected a mapping, found {}", node.kind())))?;
    for (k, _) in entries {
        if !matches!(k.as_str(), "id" | "corners") {
            return Err(ctx.err(
                &format!("{field}.{k}"),
                "unknown field (a marker has `id` and `corners`)",
            ));
        }
    }
    let id_node = node
        .get("id")
        .ok_or_else(|| ctx.err(&format!("{field}.id"), "missing"))?;
    let id = filestorage::integer(ctx, &format!("{field}.id"), id_node)?;
    let cfield = format!("{field}.corners");
    let corners = match node.get("corners") {
        Some(Node::Seq(c)) if c.len() == 4 => c,
        Some(Node::Seq(c)) => {
            return Err(ctx.err(
                &cfield,
                format!("expected 4 corners [x, y, z], found {}", c.len()),
            ));
        }
        Some(other) => {
            return Err(ctx.err(
                &cfield,
                format!("expected a list of 4 corners, found {}", other.kind()),
            ));
        }
        None => return Err(ctx.err(&cfield, "missing")),
    };
    let mut out = [[0.0; 3]; 4];
    for (k, c) in corners.iter().enumerate() {
        let f = format!("{cfield}[{k}]");
        let xyz = match c {
            Node::Seq(v) if v.len() == 3 => v,
            Node::Seq(v) => {
                return Err(ctx.err(&f, format!("expected [x, y, z], found {} numbers", v.len())));
            }
            other => return Err(ctx.err(&f, format!("expected [x, y, z], found {}", other.kind()))),
        };
        for (j, v) in xyz.iter().enumerate() {
            let value = filestorage::number(ctx, &format!("{f}[{j}]"), v)?;
            if !value.is_finite() {
                return Err(ctx.err(&format!("{f}[{j}]"), "must be a finite number"));
            }
            out[k][j] = value;
        }
    }
    Ok(RigMarker { id, corners: out })
}

fn parse_grid(ctx: &Ctx, node: &Node) -> Result<Rig, Error> {
    let entries = node
        .as_map()
        .ok_or_else(|| ctx.err("grid", format!("expected a mapping, found {}", node.kind())))?;
    const FIELDS: [&str; 6] = [
        "markers_x",
        "markers_y",
        "marker_length",
        "separation",
        "first_id",
        "ids",
    ];
    for (k, _) in entries {
        if !FIELDS.contains(&k.as_str()) {
            return Err(ctx.err(
                &format!("grid.{k}"),
                format!("unknown field (a grid has {})", FIELDS.join(", ")),
            ));
        }
    }
    let get = |k: &str| {
        node.get(k)
            .ok_or_else(|| ctx.err(&format!("grid.{k}"), "missing"))
    };
    let markers_x = filestorage::integer(ctx, "grid.markers_x", get("markers_x")?)?;
    let markers_y = filestorage::integer(ctx, "grid.markers_y", get("markers_y")?)?;
    let marker_length = filestorage::number(ctx, "grid.marker_length", get("marker_length")?)?;
    let separation = filestorage::number(ctx, "grid.separation", get("separation")?)?;
    let rig = match (node.get("first_id"), node.get("ids")) {
        (Some(_), Some(_)) => {
            return Err(ctx.err("grid.ids", "give either first_id or ids, not both"));
        }
        (None, Some(Node::Seq(items))) => {
            let mut ids = Vec::with_capacity(items.len());
            for (i, n) in items.iter().enumerate() {
                ids.push(filestorage::integer(ctx, &format!("grid.ids[{i}]"), n)?);
            }
            Rig::grid_with_ids(markers_x, markers_y, marker_length, separation, &ids)
        }
        (None, Some(other)) => {
            return Err(ctx.err(
                "grid.ids",
                format!("expected a list of ids, found {}", other.kind()),
            ));
        }
        (first_id, None) => {
            let first_id = match first_id {
                None => 0,
                Some(n) => filestorage::integer(ctx, "grid.first_id", n)?,
            };
            Rig::grid(markers_x, markers_y, marker_length, separation, first_id)
        }
    };
    rig.map_err(|e| match e {
        Error::InvalidArgument(m) => ctx.err("grid", m),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_opencv_float_layout() {
        // cv2.aruco.GridBoard((3, 2), 0.04, 0.01, dict).getObjPoints(): float32 values.
        let rig = Rig::grid(3, 2, 0.04, 0.01, 0).unwrap();
        assert_eq!(rig.markers().len(), 6);
        let m2 = rig.markers()[2];
        assert_eq!(m2.id, 2);
        assert_eq!(m2.corners[0][0], f64::from(2.0f32 * (0.04f32 + 0.01f32)));
        assert_eq!(m2.corners[0][0] as f32, 0.099_999_994_f32);
        assert_eq!(m2.corners[1][0] as f32, 0.099_999_994_f32 + 0.04f32);
        let m3 = rig.markers()[3];
        assert_eq!(
            (m3.corners[0][0], m3.corners[0][1] as f32),
            (0.0, 0.04f32 + 0.01f32)
        );
        assert_eq!(m3.corners[2][1] as f32, 0.04f32 + 0.01f32 + 0.04f32);
        let shifted = Rig::grid(2, 2, 0.04, 0.01, 7).unwrap();
        let ids: Vec<u32> = shifted.markers().iter().map(|m| m.id).collect();
        assert_eq!(ids, vec![7, 8, 9, 10]);
    }

    #[test]
    fn match_image_points_follows_detection_order() {
        let rig = Rig::grid(2, 1, 1.0, 0.5, 4).unwrap();
        let c = |v: f32| [[v, v], [v + 1.0, v], [v + 1.0, v + 1.0], [v, v + 1.0]];
        let p = rig.match_image_points(&[(5, c(10.0)), (9, c(0.0)), (4, c(20.0)), (5, c(30.0))]);
        assert_eq!(p.ids, vec![5, 4, 5]);
        assert_eq!(p.object.len(), 12);
        assert_eq!(p.object[0], [1.5, 0.0, 0.0]);
        assert_eq!(p.object[4], [0.0, 0.0, 0.0]);
        assert_eq!(p.image[4], [20.0, 20.0]);
        assert_eq!(p.image[8], [30.0, 30.0]);
        assert!(rig.match_image_points(&[(3, c(0.0))]).ids.is_empty());
    }

    #[test]
    fn parses_json_and_yaml_rigs() {
        let json = r#"{"dictionary": "4x4_50", "markers": [
            {"id": 3, "corners": [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]]},
            {"id": 8, "corners": [[0.2, 0, 0], [0.2, 0, -0.1], [0.2, 0.1, -0.1], [0.2, 0.1, 0]]}]}"#;
        let rig = parse_rig_file(json, "rig.json").unwrap();
        assert_eq!(rig.dictionary(), Some("4x4_50"));
        assert_eq!(rig.markers()[1].id, 8);
        assert_eq!(rig.markers()[1].corners[1][2], f64::from(-0.1f32));
        let yaml = "grid:\n  markers_x: 5\n  markers_y: 7\n  marker_length: 0.04\n  separation: 0.01\n  first_id: 2\n";
        let rig = parse_rig_file(yaml, "rig.yml").unwrap();
        assert_eq!(rig.markers().len(), 35);
        assert_eq!(rig.max_id(), 36);
        let flow =
            "markers:\n  - id: 1\n    corners: [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]\n";
        assert_eq!(parse_rig_file(flow, "r.yml").unwrap().markers().len(), 1);
        // A grid of listed ids: the same corners as the numbered grid, the ids row by row.
        let listed = r#"{"grid": {"markers_x": 3, "markers_y": 2, "marker_length": 0.1,
            "separation": 0.02, "ids": [40, 41, 42, 7, 3, 12]}}"#;
        let rig = parse_rig_file(listed, "rig.json").unwrap();
        let numbered = Rig::grid(3, 2, 0.1, 0.02, 0).unwrap();
        let ids: Vec<u32> = rig.markers().iter().map(|m| m.id).collect();
        assert_eq!(ids, [40, 41, 42, 7, 3, 12]);
        for (a, b) in rig.markers().iter().zip(numbered.markers()) {
            assert_eq!(a.corners, b.corners);
        }
        assert_eq!(
            rig,
            Rig::grid_with_ids(3, 2, 0.1, 0.02, &[40, 41, 42, 7, 3, 12]).unwrap()
        );
    }

    #[test]
    fn bad_rig_files_are_clear_errors() {
        let cases = [
            ("[1, 2]", "rig.json"),
            ("{}", "nothing describes the rig"),
            (r#"{"markers": []}"#, "at least one marker"),
            (r#"{"grid": {"markers_x": 2}}"#, "grid.markers_y"),
            (
                r#"{"grid": {"markers_x": 0, "markers_y": 1, "marker_length": 1, "separation": 0}}"#,
                "at least one marker",
            ),
            (
                r#"{"grid": {"markers_x": 1, "markers_y": 1, "marker_length": -1, "separation": 0}}"#,
                "marker_length must be positive",
            ),
            (
                r#"{"markers": [{"id": 1, "corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0]]}]}"#,
                "expected 4 corners",
            ),
            (
                r#"{"markers": [{"id": 1, "corners": [[0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]}]}"#,
                "markers[0].corners[0]",
            ),
            (
                r#"{"markers": [{"id": -1, "corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]}]}"#,
                "markers[0].id",
            ),
            (
                r#"{"markers": [{"id": 1, "corners": [[0, 0, 0], [0, 0, 0], [1, 1, 0], [0, 1, 0]]}]}"#,
                "same point",
            ),
            (
                r#"{"markers": [{"id": 1, "corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]},
                               {"id": 1, "corners": [[2, 0, 0], [3, 0, 0], [3, 1, 0], [2, 1, 0]]}]}"#,
                "more than once",
            ),
            (
                r#"{"grid": {"markers_x": 2, "markers_y": 1, "marker_length": 1, "separation": 0, "ids": [4]}}"#,
                "needs 2 ids, got 1",
            ),
            (
                r#"{"grid": {"markers_x": 2, "markers_y": 1, "marker_length": 1, "separation": 0, "ids": [4, 4]}}"#,
                "id 4 appears twice",
            ),
            (
                r#"{"grid": {"markers_x": 2, "markers_y": 1, "marker_length": 1, "separation": 0, "ids": [4, 5], "first_id": 4}}"#,
                "either first_id or ids",
            ),
            (
                r#"{"grid": {"markers_x": 2, "markers_y": 1, "marker_length": 1, "separation": 0, "ids": 4}}"#,
                "expected a list of ids",
            ),
            (
                r#"{"grid": {"markers_x": 2, "markers_y": 1, "marker_length": 1, "separation": 0, "ids": [4, -5]}}"#,
                "grid.ids[1]",
            ),
            (r#"{"marker": []}"#, "unknown field"),
            (
                r#"{"markers": [{"id": 1, "corner": []}]}"#,
                "markers[0].corner",
            ),
            ("{\"markers\": ", "invalid JSON"),
        ];
        for (text, want) in cases {
            let e = parse_rig_file(text, "rig.json").unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
            assert!(e.contains("rig.json"), "{text}: {e}");
        }
    }

    #[test]
    fn recovers_a_known_pose_of_a_non_planar_rig() {
        let camera = Camera::new(800.0, 800.0, 320.0, 240.0).unwrap();
        let face = |o: [f64; 3], u: [f64; 3], v: [f64; 3]| {
            let p = |a: f64, b: f64| [0, 1, 2].map(|k| o[k] + a * u[k] + b * v[k]);
            [p(0.0, 0.0), p(0.1, 0.0), p(0.1, 0.1), p(0.0, 0.1)]
        };
        let rig = Rig::new(vec![
            RigMarker {
                id: 0,
                corners: face([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            },
            RigMarker {
                id: 1,
                corners: face([0.15, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            },
        ])
        .unwrap();
        let truth = Pose::from_rvec_tvec([0.2, -0.5, 0.1], [-0.05, -0.05, 0.8]);
        let detections: Vec<(u32, [[f32; 2]; 4])> = rig
            .markers()
            .iter()
            .map(|m| {
                let p = camera.project_points_with_matrix(&m.corners, &truth.rotation, truth.tvec);
                (m.id, [0, 1, 2, 3].map(|k| [p[k][0] as f32, p[k][1] as f32]))
            })
            .collect();
        let got = rig_pose(&camera, &rig, &detections).unwrap().unwrap();
        assert_eq!(got.markers, vec![0, 1]);
        for k in 0..3 {
            assert!((got.pose().tvec[k] - truth.tvec[k]).abs() < 1e-4, "{got:?}");
            assert!((got.pose().rvec[k] - truth.rvec[k]).abs() < 1e-3, "{got:?}");
        }
        assert!(got.solution.reprojection_error < 0.05);
        // One marker of a non-planar rig: 4 coplanar points, the planar branch applies.
        assert!(rig_pose(&camera, &rig, &detections[..1]).unwrap().is_some());
        assert_eq!(rig_pose(&camera, &rig, &[]).unwrap(), None);
    }
}
