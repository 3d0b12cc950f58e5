//! Marker candidates: quadrilateral contours of the thresholded images, their corner order, and
//! the grouping of near-duplicate candidates across threshold scales, as OpenCV 4.14's
//! `ArucoDetector` does it (`_findMarkerContours`, `_reorderCandidatesCorners`,
//! `filterTooCloseCandidates` in objdetect/src/aruco/aruco_detector.cpp).
//!
//! Geometry is computed in `f32` where OpenCV uses `float` (perimeters, distances, module
//! sizes) and in `f64` where it uses `double`, in the same order, so that every comparison
//! decides as OpenCV's does.

use crate::contours::{ContourFinder, Contours};
use crate::geometry::{Point, Point2f};
use crate::{Error, polygon};
use image::GrayImage;

/// A quad corner, `(x, y)` in pixels with pixel centres at integer coordinates.
pub type Corner = [f32; 2];

/// A candidate: four corners and the contour they were approximated from.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Corners, clockwise in the image after [`reorder_corners`].
    pub corners: [Corner; 4],
    /// The contour (OpenCV's point sequence).
    pub contour: Vec<Point>,
}

impl Candidate {
    /// Moves the candidate by `(dx, dy)` pixels (a candidate found in a part of the image).
    pub fn translate(&mut self, dx: i32, dy: i32) {
        for c in &mut self.corners {
            c[0] += dx as f32;
            c[1] += dy as f32;
        }
        for p in &mut self.contour {
            p.x += dx;
            p.y += dy;
        }
    }
}

/// The filters of `_findMarkerContours`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadFilter {
    /// `minMarkerPerimeterRate`.
    pub min_perimeter_rate: f64,
    /// `maxMarkerPerimeterRate`.
    pub max_perimeter_rate: f64,
    /// `polygonalApproxAccuracyRate`.
    pub accuracy_rate: f64,
    /// `minCornerDistanceRate`.
    pub min_corner_distance_rate: f64,
    /// Aruco3's `minSideLengthCanonicalImg` (0 when Aruco3 is off): replaces the minimum
    /// perimeter by `4 · min_size` pixels.
    pub min_size: i32,
}

/// Quadrilateral candidates of one thresholded image, in contour order (`_findMarkerContours`):
/// contours whose length is within the perimeter limits (relative to the image's larger side),
/// whose `approxPolyDP` with epsilon `length · accuracy_rate` has 4 vertices and is convex, and
/// whose shortest side is at least `length · min_corner_distance_rate`.
pub fn find_quads(binary: &GrayImage, filter: &QuadFilter) -> Result<Vec<Candidate>, Error> {
    find_quads_with(&mut ContourFinder::new(), binary, filter)
}

/// [`find_quads`] with a reusable contour finder (no allocation per image of the same size).
pub fn find_quads_with(
    finder: &mut ContourFinder,
    binary: &GrayImage,
    filter: &QuadFilter,
) -> Result<Vec<Candidate>, Error> {
    let (w, h) = binary.dimensions();
    let (min_len, max_len) = filter.length_limits(w, h);
    let mut contours = Contours::new();
    finder.find(binary, min_len, max_len, &mut contours)?;
    let mut out = Vec::new();
    quads_from_contours(&contours, (w, h), filter, &mut out)?;
    Ok(out)
}

impl QuadFilter {
    /// The contour lengths `_findMarkerContours` keeps in a `w × h` image: from
    /// `minPerimeterRate · max(w, h)` (or `4 · min_size` with Aruco3) to
    /// `maxPerimeterRate · max(w, h)` points, each truncated to an unsigned int as OpenCV does.
    pub fn length_limits(&self, w: u32, h: u32) -> (usize, usize) {
        let max_side = w.max(h) as f64;
        let mut min_len = (self.min_perimeter_rate * max_side) as u32 as usize;
        let max_len = (self.max_perimeter_rate * max_side) as u32 as usize;
        if self.min_size != 0 {
            min_len = (4 * self.min_size) as u32 as usize;
        }
        (min_len, max_len)
    }
}

/// The quadrilateral candidates among `contours` (already limited to
/// [`QuadFilter::length_limits`]) of a `w × h` image, appended to `out` in contour order: the
/// rest of [`find_quads`].
pub fn quads_from_contours(
    contours: &Contours,
    (w, h): (u32, u32),
    filter: &QuadFilter,
    out: &mut Vec<Candidate>,
) -> Result<(), Error> {
    let mut approx = Vec::with_capacity(16);
    for points in contours.iter() {
        quad_from_contour(points, (w, h), filter, &mut approx, out)?;
    }
    Ok(())
}

/// The quadrilateral test of [`quads_from_contours`] on one contour (already within the length
/// limits): appends its candidate to `out` if it passes. `approx` is scratch space.
pub fn quad_from_contour(
    points: &[Point],
    (w, h): (u32, u32),
    filter: &QuadFilter,
    approx: &mut Vec<Point>,
    out: &mut Vec<Candidate>,
) -> Result<(), Error> {
    let max_side = i64::from(w.max(h));
    let len = points.len();
    let eps = len as f64 * filter.accuracy_rate;
    if !polygon::approx_closed_poly_dp_at_most(points, eps, 4, approx)?
        || approx.len() != 4
        || !polygon::is_contour_convex(approx)
    {
        return Ok(());
    }
    let mut min_dist_sq = (max_side * max_side) as f64;
    for j in 0..4 {
        let (a, b) = (approx[j], approx[(j + 1) % 4]);
        let dx = (a.x - b.x) as f64;
        let dy = (a.y - b.y) as f64;
        min_dist_sq = min_dist_sq.min(dx * dx + dy * dy);
    }
    let min_corner_dist = len as f64 * filter.min_corner_distance_rate;
    if min_dist_sq < min_corner_dist * min_corner_dist {
        return Ok(());
    }
    let corners = std::array::from_fn(|j| [approx[j].x as f32, approx[j].y as f32]);
    out.push(Candidate {
        corners,
        contour: points.to_vec(),
    });
    Ok(())
}

/// Makes the corner order clockwise in the image (`_reorderCandidatesCorners`): if the cross
/// product of (c1 − c0) and (c2 − c0) is negative, corners 1 and 3 are swapped.
pub fn reorder_corners(corners: &mut [Corner; 4]) {
    let dx1 = (corners[1][0] - corners[0][0]) as f64;
    let dy1 = (corners[1][1] - corners[0][1]) as f64;
    let dx2 = (corners[2][0] - corners[0][0]) as f64;
    let dy2 = (corners[2][1] - corners[0][1]) as f64;
    if dx1 * dy2 - dy1 * dx2 < 0.0 {
        corners.swap(1, 3);
    }
}

/// `sqrt(normL2Sqr<float>(a - b))`.
fn side(a: Corner, b: Corner) -> f32 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    (dx * dx + dy * dy).sqrt()
}

/// The quad's perimeter in `f32`, summed side by side from corner 0 (`MarkerCandidateTree`).
pub fn perimeter(c: &[Corner; 4]) -> f32 {
    let mut p = 0.0f32;
    for i in 0..4 {
        p += side(c[i], c[(i + 1) % 4]);
    }
    p
}

/// Average side length divided by the number of modules across the marker
/// (`getAverageModuleSize`).
pub fn average_module_size(c: &[Corner; 4], marker_size: usize, border_bits: i32) -> f32 {
    let mut sum = 0.0f32;
    for i in 0..4 {
        sum += side(c[i], c[(i + 1) % 4]);
    }
    let modules = marker_size as i32 + border_bits * 2;
    sum / (4.0f32 * modules as f32)
}

/// The root mean squared distance between corresponding corners, minimised over the 4 cyclic
/// correspondences (`getAverageDistance`).
pub fn average_distance(a: &[Corner; 4], b: &[Corner; 4]) -> f32 {
    let mut min_sq = f32::MAX;
    for fc in 0..4 {
        let mut sq = 0.0f32;
        for (c, bc) in b.iter().enumerate() {
            let m = (c + fc) % 4;
            let dx = a[m][0] - bc[0];
            let dy = a[m][1] - bc[1];
            sq += dx * dx + dy * dy;
        }
        sq /= 4.0;
        min_sq = min_sq.min(sq);
    }
    min_sq.sqrt()
}

/// Parameters of the grouping step (`filterTooCloseCandidates`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupParams {
    /// `minMarkerDistanceRate`.
    pub min_marker_distance_rate: f64,
    /// `minDistanceToBorder`.
    pub min_distance_to_border: i32,
    /// `minGroupDistance` (float in OpenCV).
    pub min_group_distance: f32,
    /// `markerBorderBits`.
    pub marker_border_bits: i32,
    /// `detectInvertedMarker`: keep the smallest outline of a group instead of the largest.
    pub detect_inverted_marker: bool,
}

/// A candidate that survived grouping (OpenCV's `MarkerCandidateTree`).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectedCandidate {
    /// The chosen outline.
    pub candidate: Candidate,
    /// Alternative outlines of the same group, tried in order if this one does not decode.
    pub close: Vec<Candidate>,
    /// Index (into the selected list) of the first larger candidate containing this one.
    pub parent: Option<usize>,
    /// Nesting depth: 0 for a candidate containing no other, else 1 + the deepest contained.
    pub depth: usize,
}

/// Groups candidates that describe the same marker, picks one outline per group and drops
/// groups too near the image border (`filterTooCloseCandidates`). The result is ordered by
/// perimeter, largest first (a stable sort of the input order), which is OpenCV's output order.
pub fn group_candidates(
    candidates: Vec<Candidate>,
    image_size: (u32, u32),
    marker_size: usize,
    p: &GroupParams,
) -> Vec<SelectedCandidate> {
    let mut tree: Vec<(f32, Candidate)> = candidates
        .into_iter()
        .map(|c| (perimeter(&c.corners), c))
        .collect();
    // std::stable_sort with `perimeter > other.perimeter`: descending, ties keep input order.
    tree.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal));
    let n = tree.len();
    let mut group_id: Vec<Option<usize>> = vec![None; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut selected = vec![true; n];
    let rate = p.min_marker_distance_rate as f32;
    for i in 0..n {
        for j in i + 1..n {
            let d = average_distance(&tree[i].1.corners, &tree[j].1.corners);
            if d < tree[j].0 * rate {
                selected[i] = false;
                selected[j] = false;
                match (group_id[i], group_id[j]) {
                    (None, None) => {
                        group_id[i] = Some(groups.len());
                        group_id[j] = Some(groups.len());
                        groups.push(vec![i, j]);
                    }
                    (Some(g), None) => {
                        group_id[j] = Some(g);
                        groups[g].push(j);
                    }
                    (None, Some(g)) => {
                        group_id[i] = Some(g);
                        groups[g].push(i);
                    }
                    (Some(_), Some(_)) => {}
                }
            }
        }
        if selected[i] {
            selected[i] = false;
            group_id[i] = Some(groups.len());
            groups.push(vec![i]);
        }
    }
    let (w, h) = (image_size.0 as i64, image_size.1 as i64);
    let border = p.min_distance_to_border as f32;
    let max_x = (w - 1 - p.min_distance_to_border as i64) as f32;
    let max_y = (h - 1 - p.min_distance_to_border as i64) as f32;
    let mut close: Vec<Vec<usize>> = vec![Vec::new(); n];
    for group in &mut groups {
        if p.detect_inverted_marker {
            group.sort_by(|a, b| b.cmp(a));
        } else {
            group.sort();
        }
        let first = group[0];
        let too_near = tree[first]
            .1
            .corners
            .iter()
            .any(|c| c[0] < border || c[1] < border || c[0] > max_x || c[1] > max_y);
        if too_near {
            continue;
        }
        selected[first] = true;
        let mut current = first;
        for &id in &group[1..] {
            let d = average_distance(&tree[id].1.corners, &tree[current].1.corners);
            let module =
                average_module_size(&tree[id].1.corners, marker_size, p.marker_border_bits);
            if d > p.min_group_distance * module {
                current = id;
                close[first].push(id);
            }
        }
    }
    let mut out: Vec<SelectedCandidate> = Vec::new();
    for i in 0..n {
        if selected[i] {
            let alternatives = close[i].iter().map(|&k| tree[k].1.clone()).collect();
            out.push(SelectedCandidate {
                candidate: tree[i].1.clone(),
                close: alternatives,
                parent: None,
                depth: 0,
            });
        }
    }
    // Hierarchy: the first (nearest larger) candidate that contains all four corners.
    for i in (0..out.len()).rev() {
        for j in (0..i).rev() {
            let inner = out[i].candidate.corners;
            let outer = out[j].candidate.corners.map(|[x, y]| Point2f::new(x, y));
            if inner.iter().all(|&[x, y]| {
                polygon::point_polygon_test(&outer, Point2f::new(x, y), false) >= 0.0
            }) {
                out[i].parent = Some(j);
                out[j].depth = out[j].depth.max(out[i].depth + 1);
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reorder_makes_clockwise() {
        let mut c = [[0.0, 0.0], [0.0, 10.0], [10.0, 10.0], [10.0, 0.0]];
        reorder_corners(&mut c);
        assert_eq!(c, [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]);
        let before = c;
        reorder_corners(&mut c);
        assert_eq!(c, before);
    }

    #[test]
    fn distances_and_sizes() {
        let a = [[0.0, 0.0], [12.0, 0.0], [12.0, 12.0], [0.0, 12.0]];
        assert_eq!(perimeter(&a), 48.0);
        assert_eq!(average_module_size(&a, 4, 1), 2.0);
        let b = [[0.0, 12.0], [0.0, 0.0], [12.0, 0.0], [12.0, 12.0]];
        assert_eq!(average_distance(&a, &b), 0.0);
    }
}
