//! Polygon operations on contours and candidate corners, bit-for-bit as OpenCV 4.14:
//! Douglas–Peucker approximation (`cv::approxPolyDP`), the convexity test
//! (`cv::isContourConvex`), the point-in-polygon test (`cv::pointPolygonTest`) and the perimeter
//! (`cv::arcLength`).
//!
//! Integer contours are computed with OpenCV's integer and `double` arithmetic in the same
//! operation order, so the results are identical, not merely close. (Where OpenCV multiplies two
//! `int` coordinate differences this module multiplies in `i64`: the same value whenever OpenCV's
//! product does not overflow, i.e. for every coordinate below 46 341.)

use crate::Error;
use crate::geometry::{Point, Point2f};

/// Douglas–Peucker approximation of a curve, exactly as `cv::approxPolyDP(curve, approx,
/// epsilon, closed)` for `CV_32S` points (imgproc/src/approx.cpp, `approxPolyDP_`).
///
/// OpenCV's procedure, with `ε² = epsilon²`:
/// 1. Closed curve: from point 0, find the point farthest from it (squared distance, first
///    maximum wins); repeat twice more from the point found. If the last farthest squared
///    distance is `<= ε²` the result is the last start point alone. Otherwise the curve is split
///    into the slices start→far and far→start (cyclic). An open curve is the single slice
///    first→last (or, if its ends coincide, is treated as closed with one search round).
/// 2. Each slice (a stack, first slice first) keeps its start point if every inner point lies
///    within `ε` of the chord (distance to the segment: to the nearer end beyond either end,
///    measured as `d²·|chord|² <= ε²·|chord|²`), else it is split at the farthest point (first
///    maximum). The kept start points, in stack order, are the vertices; an open curve adds its
///    last point.
/// 3. Clean-up: a vertex is dropped when it lies within `ε/√2` of the line through its
///    neighbours (`cross² <= ε²·|chord|²/2`), strictly between them (non-negative inner product of
///    the two edges), and that chord is neither horizontal nor vertical.
///
/// An empty curve gives an empty result. Errors: `InvalidArgument` when `epsilon` is negative,
/// NaN or not below `1e30` (OpenCV's `StsOutOfRange`).
pub fn approx_poly_dp(points: &[Point], epsilon: f64, closed: bool) -> Result<Vec<Point>, Error> {
    let mut out = Vec::new();
    approx_poly_dp_into(points, epsilon, closed, &mut out)?;
    Ok(out)
}

/// [`approx_poly_dp`] writing into `out` (cleared first), to reuse its allocation.
pub fn approx_poly_dp_into(
    points: &[Point],
    epsilon: f64,
    closed: bool,
    out: &mut Vec<Point>,
) -> Result<(), Error> {
    approx_poly_dp_up_to(points, epsilon, closed, out, usize::MAX).map(|_| ())
}

/// [`approx_poly_dp_into`] of a closed curve for a caller that needs the result only when it
/// has at most `max_vertices` vertices (the ArUco detector keeps quadrilaterals): returns
/// `Ok(false)`, `out` cleared, as soon as the splitting shows that it has more, and otherwise
/// `Ok(true)` with `out` exactly [`approx_poly_dp`]'s result (which may still have more).
///
/// Why that can be known early: every slice on the splitting stack keeps at least its start
/// point, so the splitting ends with at least `kept + slices` vertices, and the clean-up
/// (step 3) drops at most every other one (after dropping a vertex it moves on two), i.e. at
/// most `⌈n/2⌉` of `n`. So from `2·max_vertices + 2` on the result has more than
/// `max_vertices`.
pub fn approx_closed_poly_dp_at_most(
    points: &[Point],
    epsilon: f64,
    max_vertices: usize,
    out: &mut Vec<Point>,
) -> Result<bool, Error> {
    let give_up_at = max_vertices.saturating_mul(2).saturating_add(2);
    approx_poly_dp_up_to(points, epsilon, true, out, give_up_at)
}

/// [`approx_poly_dp_into`]; gives up (`Ok(false)`, `out` cleared) once the splitting has
/// `give_up_at` vertices kept or pending.
fn approx_poly_dp_up_to(
    points: &[Point],
    epsilon: f64,
    closed: bool,
    out: &mut Vec<Point>,
    give_up_at: usize,
) -> Result<bool, Error> {
    out.clear();
    if epsilon.is_nan() || !(0.0..1e30).contains(&epsilon) {
        return Err(Error::InvalidArgument(format!(
            "approx_poly_dp: epsilon must be in [0, 1e30), got {epsilon}"
        )));
    }
    let count = points.len();
    if count == 0 {
        return Ok(true);
    }
    if count > i32::MAX as usize {
        return Err(Error::InvalidArgument(
            "approx_poly_dp: more than i32::MAX points".into(),
        ));
    }
    let src = points;
    let eps = epsilon * epsilon;
    let next = |i: usize| if i + 1 >= count { 0 } else { i + 1 };

    // Slices are (start, end) index pairs.
    let mut stack: Vec<(usize, usize)> = Vec::new();
    let mut is_closed = closed;
    let mut init_iters = 3;
    let mut right_start = 0usize;

    if !is_closed {
        if src[count - 1] != src[0] {
            stack.push((0, count - 1));
        } else {
            is_closed = true;
            init_iters = 1;
        }
    }

    if is_closed {
        // Image coordinates: step 1 can search on integers (see `Farthest`).
        let small = coordinates_below_2_15(src);
        // 1. Approximately the two farthest points.
        right_start = 0;
        let mut pos = 0usize;
        let mut start_pt = src[0];
        let mut le_eps = false;
        for _ in 0..init_iters {
            pos = (pos + right_start) % count;
            start_pt = src[pos];
            // Points pos+1 … count−1, then 0 … pos−1: `j` counts from 1.
            let parts = [&src[pos + 1..], &src[..pos]];
            let max_dist = if small {
                let (max, at) = crate::simd::widest(Farthest {
                    parts,
                    from: start_pt,
                });
                if max > 0 {
                    right_start = at + 1;
                }
                f64::from(max)
            } else {
                let mut max_dist = 0.0f64;
                let mut j = 1usize;
                for part in parts {
                    for pt in part {
                        let dx = (pt.x - start_pt.x) as f64;
                        let dy = (pt.y - start_pt.y) as f64;
                        let dist = dx * dx + dy * dy;
                        if dist > max_dist {
                            max_dist = dist;
                            right_start = j;
                        }
                        j += 1;
                    }
                }
                max_dist
            };
            le_eps = max_dist <= eps;
        }
        // 2. Initial slices.
        if !le_eps {
            let a = pos % count;
            let b = (right_start + a) % count;
            stack.push((b, a));
            stack.push((a, b));
        } else {
            out.push(start_pt);
        }
    }

    // 3. Recursive splitting.
    while let Some((s_start, s_end)) = stack.pop() {
        if out.len() + stack.len() + 1 >= give_up_at {
            out.clear();
            return Ok(false);
        }
        let end_pt = src[s_end];
        let start_pt = src[s_start];
        let pos = next(s_start);
        let le_eps;
        if pos != s_end {
            let dx = (end_pt.x - start_pt.x) as f64;
            let dy = (end_pt.y - start_pt.y) as f64;
            let segment_len_2 = dx * dx + dy * dy;
            if dx == 0.0 && dy == 0.0 {
                // OpenCV asserts here; unreachable for slices built as above.
                return Err(Error::InvalidArgument(
                    "approx_poly_dp: degenerate slice".into(),
                ));
            }
            // The inner points, pos … s_end−1 cyclically, as at most two runs.
            let (first, second) = if pos <= s_end {
                (pos..s_end, 0..0)
            } else {
                (pos..count, 0..s_end)
            };
            let mut max_d = 0.0f64;
            for run in [first, second] {
                let base = run.start;
                for (k, pt) in src[run].iter().enumerate() {
                    let px = pt.x - start_pt.x;
                    let py = pt.y - start_pt.y;
                    let projection = px as f64 * dx + py as f64 * dy;
                    let d = if projection < 0.0 {
                        sq_len(px, py) * segment_len_2
                    } else if projection > segment_len_2 {
                        sq_len(pt.x - end_pt.x, pt.y - end_pt.y) * segment_len_2
                    } else {
                        let dist = py as f64 * dx - px as f64 * dy;
                        dist * dist
                    };
                    if d > max_d {
                        max_d = d;
                        right_start = base + k;
                    }
                }
            }
            le_eps = max_d <= eps * segment_len_2;
        } else {
            le_eps = true;
        }
        if le_eps {
            out.push(start_pt);
        } else {
            stack.push((right_start, s_end));
            stack.push((s_start, right_start));
        }
    }

    if !is_closed {
        out.push(src[count - 1]);
    }

    cleanup(out, eps, closed);
    Ok(true)
}

/// Whether every coordinate lies in `0..2^15`: then a squared distance `dx² + dy²` is below
/// `2^31`, exact in `u32` as in `double`, so integer comparisons order the distances exactly as
/// OpenCV's `double` ones. (Step 2's products reach `2^62` for such coordinates, where `double`
/// rounds; an integer form of it for coordinates below `2^12` was measured no faster.)
fn coordinates_below_2_15(points: &[Point]) -> bool {
    points
        .iter()
        .fold(0u32, |acc, p| acc | p.x as u32 | p.y as u32)
        < 1 << 15
}

/// The first maximum of `d` over `parts[0] ++ parts[1]` and its index there: the maximum is
/// taken per block of 64 points (a loop without branches, which the compiler vectorises), then
/// the first block that reaches it is searched. `(0, 0)` when every value is 0 — OpenCV's
/// loops, which start from 0 and keep the first strictly greater value, then keep their index.
#[inline(always)]
fn first_maximum(parts: [&[Point]; 2], d: impl Fn(&Point) -> u32) -> (u32, usize) {
    const BLOCK: usize = 64;
    let (mut best, mut best_block) = (0, None);
    let mut base = 0usize;
    for part in parts {
        for (b, block) in part.chunks(BLOCK).enumerate() {
            let m = block.iter().map(&d).fold(0, u32::max);
            if m > best {
                best = m;
                best_block = Some((block, base + b * BLOCK));
            }
        }
        base += part.len();
    }
    match best_block {
        None => (best, 0),
        Some((block, first)) => {
            let k = block.iter().position(|p| d(p) == best).unwrap_or(0);
            (best, first + k)
        }
    }
}

/// Step 1 of [`approx_poly_dp`] for coordinates in `0..2^15`: the first point farthest from
/// `from`, as `(squared distance, index)` by [`first_maximum`].
struct Farthest<'a> {
    parts: [&'a [Point]; 2],
    from: Point,
}

impl crate::simd::Kernel for Farthest<'_> {
    type Output = (u32, usize);

    #[inline(always)]
    fn run(self, _wide: bool) -> (u32, usize) {
        let s = self.from;
        first_maximum(self.parts, |p: &Point| {
            let (dx, dy) = (p.x.abs_diff(s.x), p.y.abs_diff(s.y));
            dx * dx + dy * dy
        })
    }
}

/// `(a² + b²)` in integer arithmetic, as OpenCV computes it for `int` points, then as `double`.
#[inline]
fn sq_len(a: i32, b: i32) -> f64 {
    let (a, b) = (a as i64, b as i64);
    (a * a + b * b) as f64
}

/// Step 3 of [`approx_poly_dp`]: drop vertices on almost straight runs (OpenCV's "last stage"),
/// in place, with OpenCV's cyclic read and write cursors.
fn cleanup(dst: &mut Vec<Point>, eps: f64, closed: bool) {
    let count = dst.len();
    if count == 0 {
        return;
    }
    let mut new_count = count;
    let open = usize::from(!closed);
    let wrap = |i: usize| if i + 1 >= count { 0 } else { i + 1 };
    let mut pos = if closed { count - 1 } else { 0 };
    let mut start_pt = dst[pos];
    pos = wrap(pos);
    let mut wpos = pos;
    let mut pt = dst[pos];
    pos = wrap(pos);

    let mut i = open;
    while i < count - open && new_count > 2 {
        let end_pt = dst[pos];
        pos = wrap(pos);
        let dx = (end_pt.x - start_pt.x) as f64;
        let dy = (end_pt.y - start_pt.y) as f64;
        let px = pt.x - start_pt.x;
        let py = pt.y - start_pt.y;
        let dist = (px as f64 * dy - py as f64 * dx).abs();
        let inner =
            (px as i64 * (end_pt.x - pt.x) as i64 + py as i64 * (end_pt.y - pt.y) as i64) as f64;
        if dist * dist <= 0.5 * eps * (dx * dx + dy * dy) && dx != 0.0 && dy != 0.0 && inner >= 0.0
        {
            new_count -= 1;
            start_pt = end_pt;
            dst[wpos] = end_pt;
            wpos = wrap(wpos);
            pt = dst[pos];
            pos = wrap(pos);
            i += 2;
            continue;
        }
        start_pt = pt;
        dst[wpos] = pt;
        wpos = wrap(wpos);
        pt = end_pt;
        i += 1;
    }
    if !closed {
        dst[wpos] = pt;
    }
    dst.truncate(new_count);
}

/// Whether a polygon is convex, exactly as `cv::isContourConvex` for `CV_32S` points
/// (imgproc/src/convhull.cpp): walking the closed polygon, every turn (sign of the cross product
/// of consecutive edges, compared as `dy·dx₀` against `dx·dy₀`) must have the same orientation,
/// and no turn may be zero (collinear or repeated vertices make it non-convex). An empty polygon
/// is not convex.
pub fn is_contour_convex(polygon: &[Point]) -> bool {
    let n = polygon.len();
    if n == 0 {
        return false;
    }
    let mut prev = polygon[(2 * n - 2) % n];
    let mut cur = polygon[n - 1];
    let mut dx0 = (cur.x - prev.x) as i64;
    let mut dy0 = (cur.y - prev.y) as i64;
    let mut orientation = 0u8;
    for &p in polygon {
        prev = cur;
        cur = p;
        let dx = (cur.x - prev.x) as i64;
        let dy = (cur.y - prev.y) as i64;
        let dxdy0 = dx * dy0;
        let dydx0 = dy * dx0;
        orientation |= if dydx0 > dxdy0 {
            1
        } else if dydx0 < dxdy0 {
            2
        } else {
            3
        };
        if orientation == 3 {
            return false;
        }
        dx0 = dx;
        dy0 = dy;
    }
    true
}

/// Where `pt` lies relative to a polygon, exactly as `cv::pointPolygonTest(contour, pt,
/// measure_dist)` for a `CV_32F` contour (imgproc/src/geometry.cpp).
///
/// Without `measure_dist`: `1.0` inside, `-1.0` outside, `0.0` on an edge or vertex (crossing
/// count of a ray towards +x, edge tests in `f32` differences promoted to `f64`). With
/// `measure_dist`: the signed Euclidean distance to the nearest edge (positive inside). An empty
/// polygon gives `-1.0`, or `-f64::MAX` with `measure_dist`.
pub fn point_polygon_test(polygon: &[Point2f], pt: Point2f, measure_dist: bool) -> f64 {
    let Some(&last) = polygon.last() else {
        return if measure_dist { -f64::MAX } else { -1.0 };
    };
    let mut counter = 0u32;
    let mut v = last;
    if !measure_dist {
        for &next in polygon {
            let v0 = v;
            v = next;
            if (v0.y <= pt.y && v.y <= pt.y)
                || (v0.y > pt.y && v.y > pt.y)
                || (v0.x < pt.x && v.x < pt.x)
            {
                if pt.y == v.y
                    && (pt.x == v.x
                        || (pt.y == v0.y
                            && ((v0.x <= pt.x && pt.x <= v.x) || (v.x <= pt.x && pt.x <= v0.x))))
                {
                    return 0.0;
                }
                continue;
            }
            let mut dist = (pt.y - v0.y) as f64 * (v.x - v0.x) as f64
                - (pt.x - v0.x) as f64 * (v.y - v0.y) as f64;
            if dist == 0.0 {
                return 0.0;
            }
            if v.y < v0.y {
                dist = -dist;
            }
            counter += u32::from(dist > 0.0);
        }
        return if counter.is_multiple_of(2) { -1.0 } else { 1.0 };
    }

    let mut min_dist_num = f32::MAX as f64;
    let mut min_dist_denom = 1.0f64;
    for &next in polygon {
        let v0 = v;
        v = next;
        let dx = (v.x - v0.x) as f64;
        let dy = (v.y - v0.y) as f64;
        let dx1 = (pt.x - v0.x) as f64;
        let dy1 = (pt.y - v0.y) as f64;
        let dx2 = (pt.x - v.x) as f64;
        let dy2 = (pt.y - v.y) as f64;
        let mut dist_denom = 1.0f64;
        let dist_num = if dx1 * dx + dy1 * dy <= 0.0 {
            dx1 * dx1 + dy1 * dy1
        } else if dx2 * dx + dy2 * dy >= 0.0 {
            dx2 * dx2 + dy2 * dy2
        } else {
            let d = dy1 * dx - dx1 * dy;
            dist_denom = dx * dx + dy * dy;
            d * d
        };
        if dist_num * min_dist_denom < min_dist_num * dist_denom {
            min_dist_num = dist_num;
            min_dist_denom = dist_denom;
            if min_dist_num == 0.0 {
                break;
            }
        }
        if (v0.y <= pt.y && v.y <= pt.y)
            || (v0.y > pt.y && v.y > pt.y)
            || (v0.x < pt.x && v.x < pt.x)
        {
            continue;
        }
        let mut d = dy1 * dx - dx1 * dy;
        if dy < 0.0 {
            d = -d;
        }
        counter += u32::from(d > 0.0);
    }
    let result = (min_dist_num / min_dist_denom).sqrt();
    if counter.is_multiple_of(2) {
        -result
    } else {
        result
    }
}

/// Perimeter of a curve, exactly as `cv::arcLength(curve, closed)` for `CV_32S` points
/// (imgproc/src/shapedescr.cpp): coordinates converted to `f32`, each edge length
/// `sqrtf(dx² + dy²)` in `f32`, summed in `f64`. Fewer than two points give 0.
pub fn arc_length(points: &[Point], closed: bool) -> f64 {
    if points.len() <= 1 {
        return 0.0;
    }
    let last = if closed { points.len() - 1 } else { 0 };
    let mut prev = Point2f::from(points[last]);
    let mut perimeter = 0.0f64;
    for &p in points {
        let p = Point2f::from(p);
        let dx = p.x - prev.x;
        let dy = p.y - prev.y;
        perimeter += (dx * dx + dy * dy).sqrt() as f64;
        prev = p;
    }
    perimeter
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(v: &[(i32, i32)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn rectangle_outline_gives_its_corners() {
        // The border of a filled 10×6 rectangle as find_contours traces it.
        let mut c = Vec::new();
        for y in 0..6 {
            c.push((0, y));
        }
        for x in 1..10 {
            c.push((x, 5));
        }
        for y in (0..5).rev() {
            c.push((9, y));
        }
        for x in (1..9).rev() {
            c.push((x, 0));
        }
        let c = p(&c);
        let eps = 0.03 * c.len() as f64;
        let a = approx_poly_dp(&c, eps, true).unwrap();
        assert_eq!(a, p(&[(0, 0), (0, 5), (9, 5), (9, 0)]));
        assert!(is_contour_convex(&a));
    }

    #[test]
    fn bad_epsilon_is_an_error() {
        let c = p(&[(0, 0), (1, 1)]);
        assert!(approx_poly_dp(&c, -1.0, true).is_err());
        assert!(approx_poly_dp(&c, f64::NAN, true).is_err());
        assert!(approx_poly_dp(&c, 1e30, true).is_err());
        assert!(approx_poly_dp(&[], 1.0, true).unwrap().is_empty());
    }

    #[test]
    fn degenerate_polygons_are_not_convex() {
        assert!(!is_contour_convex(&[]));
        assert!(!is_contour_convex(&p(&[(1, 1)])));
        assert!(!is_contour_convex(&p(&[(1, 1), (2, 3)])));
        assert!(is_contour_convex(&p(&[(0, 0), (4, 0), (0, 4)])));
        assert!(!is_contour_convex(&p(&[(0, 0), (4, 0), (1, 1), (0, 4)])));
    }

    #[test]
    fn point_polygon_test_basic() {
        let q: Vec<Point2f> = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]
            .iter()
            .map(|&(x, y)| Point2f::new(x, y))
            .collect();
        assert_eq!(point_polygon_test(&q, Point2f::new(2.0, 2.0), false), 1.0);
        assert_eq!(point_polygon_test(&q, Point2f::new(5.0, 2.0), false), -1.0);
        assert_eq!(point_polygon_test(&q, Point2f::new(4.0, 2.0), false), 0.0);
        assert_eq!(point_polygon_test(&q, Point2f::new(2.0, 1.0), true), 1.0);
        assert_eq!(point_polygon_test(&q, Point2f::new(7.0, 4.0), true), -3.0);
        assert_eq!(point_polygon_test(&[], Point2f::new(0.0, 0.0), false), -1.0);
    }

    /// The clean-up never drops more than `⌈n/2⌉` of `n` vertices (what
    /// [`approx_closed_poly_dp_at_most`] relies on): random polygons on a small grid with a
    /// large epsilon, where most vertices lie near their neighbours' chord; and an odd polygon
    /// that does lose `⌈n/2⌉` (one of those the random search finds), so that giving up at
    /// `2k + 1` vertices would be wrong.
    #[test]
    fn cleanup_drops_at_most_every_other_vertex_and_can_drop_that_many() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let mut runner = TestRunner::new(Config {
            cases: 4000,
            ..Config::default()
        });
        let polygons = (
            prop::collection::vec((0i32..6, 0i32..6), 3..12),
            0.0f64..8.0,
        );
        runner
            .run(&polygons, |(v, eps)| {
                let mut dst: Vec<Point> = v.iter().map(|&(x, y)| Point::new(x, y)).collect();
                let n = dst.len();
                cleanup(&mut dst, eps * eps, true);
                let dropped = n - dst.len();
                prop_assert!(dropped <= n.div_ceil(2), "{n} vertices, {dropped} dropped");
                Ok(())
            })
            .unwrap();
        let mut seven = p(&[(3, 1), (4, 3), (2, 3), (1, 5), (1, 2), (2, 1), (3, 1)]);
        cleanup(&mut seven, 4.9 * 4.9, true);
        assert_eq!(seven.len(), 3, "{seven:?}");
    }

    /// [`approx_closed_poly_dp_at_most`] cannot give up below `2k + 1`: this octagon (points on
    /// a circle of radius 6, found by a search over such curves) keeps all eight vertices
    /// through the splitting and loses every other one in the clean-up, so its result is a
    /// quadrilateral (OpenCV 4.14's `approxPolyDP` gives the same four points), and giving up
    /// at `2k = 8` would reject it. Whether `2k + 1` could ever be wrong is not shown: in
    /// searches over 1.6·10⁷ random point lists and points on circles, no curve with a result of
    /// `f` vertices reached `2f + 1` kept or pending; `2k + 2` is what the proof gives.
    #[test]
    fn giving_up_at_twice_the_vertices_would_be_wrong() {
        let octagon = p(&[
            (6, 0),
            (4, 5),
            (0, 6),
            (-5, 4),
            (-6, 0),
            (-4, -5),
            (0, -6),
            (5, -4),
        ]);
        let eps = 2.121;
        let full = approx_poly_dp(&octagon, eps, true).unwrap();
        assert_eq!(full, p(&[(4, 5), (-5, 4), (-4, -5), (5, -4)]));
        let mut out = Vec::new();
        assert!(approx_closed_poly_dp_at_most(&octagon, eps, 4, &mut out).unwrap());
        assert_eq!(out, full);
        assert!(!approx_poly_dp_up_to(&octagon, eps, true, &mut out, 8).unwrap());
        assert!(out.is_empty());
        assert!(approx_poly_dp_up_to(&octagon, eps, true, &mut out, 9).unwrap());
        assert_eq!(out, full);
    }
}
