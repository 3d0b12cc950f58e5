//! Properties of `find_contours` and the polygon functions on random binary images.

use image::GrayImage;
use proptest::prelude::*;
use seamark::Point;
use seamark::contours::{ContourFinder, Contours, find_contours, find_contours_filtered};
use seamark::polygon::{
    approx_closed_poly_dp_at_most, approx_poly_dp, arc_length, is_contour_convex,
};
use std::collections::HashSet;

/// A random binary image up to `max`×`max` (sides may be 0), foreground values 1..=255.
fn binary(max: u32) -> impl Strategy<Value = GrayImage> {
    (0..=max, 0..=max, 0u32..=100).prop_flat_map(|(w, h, density)| {
        let n = (w * h) as usize;
        prop::collection::vec((0u32..100, 1u8..=255), n).prop_map(move |px| {
            let data = px
                .into_iter()
                .map(|(r, v)| if r < density { v } else { 0 })
                .collect();
            GrayImage::from_raw(w, h, data).unwrap()
        })
    })
}

/// A random `w × h` image with at most 30 % foreground, from the given side ranges.
fn sparse(w: std::ops::Range<u32>, h: std::ops::Range<u32>) -> impl Strategy<Value = GrayImage> {
    (w, h, 0u32..=30).prop_flat_map(|(w, h, density)| {
        prop::collection::vec(0u32..100, (w * h) as usize).prop_map(move |px| {
            let data = px
                .into_iter()
                .map(|r| if r < density { 255 } else { 0 })
                .collect();
            GrayImage::from_raw(w, h, data).unwrap()
        })
    })
}

/// A random `w × h` image of a few 8-connected walks of up to 100 steps that mostly go straight
/// (each step turns by 45° with probability 1/2): thin components of tens of pixels whose
/// borders (about twice their length) are as long as the detector keeps, reaching in every
/// direction from their first pixel, at the sizes where [`ContourFinder::visit_written`] stops
/// erasing components untraced (up to `(lo − 1) / 4` pixels).
fn walks(w: std::ops::Range<u32>, h: std::ops::Range<u32>) -> impl Strategy<Value = GrayImage> {
    let walk = (
        0u32..1000,
        0u32..1000,
        0usize..8,
        prop::collection::vec(0usize..4, 0..100),
    );
    (w, h, prop::collection::vec(walk, 1..6)).prop_map(|(w, h, walks)| {
        const DX: [i64; 8] = [1, 1, 0, -1, -1, -1, 0, 1];
        const DY: [i64; 8] = [0, -1, -1, -1, 0, 1, 1, 1];
        let mut img = GrayImage::new(w, h);
        for (x, y, mut d, turns) in walks {
            let (mut x, mut y) = (i64::from(x % w), i64::from(y % h));
            img.put_pixel(x as u32, y as u32, image::Luma([255]));
            for t in turns {
                d = (d + [7, 0, 0, 1][t]) % 8;
                x = (x + DX[d]).clamp(0, i64::from(w) - 1);
                y = (y + DY[d]).clamp(0, i64::from(h) - 1);
                img.put_pixel(x as u32, y as u32, image::Luma([255]));
            }
        }
        img
    })
}

/// A random `w × h` image that is foreground but for holes: up to 40 4-connected walks of
/// background of up to 40 steps (compact or thin holes, single pixels, holes that merge or reach
/// the image's edge), then up to 12 foreground pixels put back anywhere, some of them inside
/// holes (components enclosed by a hole). The holes reach the sizes at which
/// [`ContourFinder::visit_written`] stops filling them untraced.
fn holes(w: std::ops::Range<u32>, h: std::ops::Range<u32>) -> impl Strategy<Value = GrayImage> {
    let walk = (
        0u32..1000,
        0u32..1000,
        prop::collection::vec(0usize..4, 0..40),
    );
    let dot = (0u32..1000, 0u32..1000);
    (
        w,
        h,
        prop::collection::vec(walk, 0..40),
        prop::collection::vec(dot, 0..12),
    )
        .prop_map(|(w, h, walks, dots)| {
            const DX: [i64; 4] = [1, 0, -1, 0];
            const DY: [i64; 4] = [0, -1, 0, 1];
            let mut img = GrayImage::from_pixel(w, h, image::Luma([255]));
            for (x, y, steps) in walks {
                let (mut x, mut y) = (i64::from(x % w), i64::from(y % h));
                img.put_pixel(x as u32, y as u32, image::Luma([0]));
                for d in steps {
                    x = (x + DX[d]).clamp(0, i64::from(w) - 1);
                    y = (y + DY[d]).clamp(0, i64::from(h) - 1);
                    img.put_pixel(x as u32, y as u32, image::Luma([0]));
                }
            }
            for (x, y) in dots {
                img.put_pixel(x % w, y % h, image::Luma([255]));
            }
            img
        })
}

/// [`ContourFinder::visit_written`] on `img` written into the finder's buffer visits (in reverse)
/// exactly the contours `find_contours_filtered(img, lo, hi)` keeps.
fn check_visited(img: &GrayImage, lo: usize, hi: usize) -> Result<(), TestCaseError> {
    let kept = find_contours_filtered(img, lo, hi).unwrap();
    let mut finder = ContourFinder::new();
    let (w, h) = img.dimensions();
    let buf = finder.padded_buffer(w, h).unwrap();
    for (y, row) in img.as_raw().chunks_exact(w.max(1) as usize).enumerate() {
        for (x, &v) in row.iter().enumerate() {
            buf[(y + 1) * (w as usize + 2) + x + 1] = if v != 0 { 255 } else { 0 };
        }
    }
    let mut seen: Vec<Vec<Point>> = Vec::new();
    let n = finder
        .visit_written(lo, hi, |c| seen.push(c.to_vec()))
        .unwrap();
    prop_assert!(n <= kept.total_found());
    seen.reverse();
    let expected: Vec<Vec<Point>> = kept.iter().map(|c| c.to_vec()).collect();
    prop_assert_eq!(seen, expected);
    Ok(())
}

/// `find_contours_filtered(img, lo, hi)` is the subsequence of `find_contours(img)` with
/// `lo <= len <= hi`, with OpenCV's indices.
fn check_filtered(img: &GrayImage, lo: usize, hi: usize) -> Result<(), TestCaseError> {
    let all = find_contours(img).unwrap();
    let kept = find_contours_filtered(img, lo, hi).unwrap();
    prop_assert_eq!(kept.total_found(), all.len());
    let expected: Vec<usize> = (0..all.len())
        .filter(|&i| (lo..=hi).contains(&all[i].len()))
        .collect();
    prop_assert_eq!(kept.len(), expected.len());
    for (k, &i) in expected.iter().enumerate() {
        prop_assert_eq!(kept.opencv_index(k), Some(i));
        prop_assert_eq!(kept.get(k), Some(all[i].points.as_slice()));
    }
    prop_assert_eq!(kept.get(expected.len()), None);
    Ok(())
}

fn fg(img: &GrayImage, x: i32, y: i32) -> bool {
    x >= 0
        && y >= 0
        && (x as u32) < img.width()
        && (y as u32) < img.height()
        && img.get_pixel(x as u32, y as u32)[0] != 0
}

/// Foreground pixels with a background (or outside) 4-neighbour.
fn border_pixels(img: &GrayImage) -> HashSet<(i32, i32)> {
    let mut s = HashSet::new();
    for y in 0..img.height() as i32 {
        for x in 0..img.width() as i32 {
            if fg(img, x, y)
                && (!fg(img, x - 1, y)
                    || !fg(img, x + 1, y)
                    || !fg(img, x, y - 1)
                    || !fg(img, x, y + 1))
            {
                s.insert((x, y));
            }
        }
    }
    s
}

fn rect_image(w: u32, h: u32, rx: u32, ry: u32, rw: u32, rh: u32) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        image::Luma([if x >= rx && x < rx + rw && y >= ry && y < ry + rh {
            255
        } else {
            0
        }])
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn contours_are_closed_8_connected_borders(img in binary(24)) {
        let contours = find_contours(&img).unwrap();
        let border = border_pixels(&img);
        let mut covered = HashSet::new();
        for c in &contours {
            prop_assert!(!c.points.is_empty());
            for (k, p) in c.points.iter().enumerate() {
                prop_assert!(fg(&img, p.x, p.y), "point {p:?} is not foreground");
                prop_assert!(border.contains(&(p.x, p.y)), "point {p:?} is not on a border");
                covered.insert((p.x, p.y));
                if c.points.len() > 1 {
                    let q = c.points[(k + 1) % c.points.len()];
                    let step = ((q.x - p.x).abs(), (q.y - p.y).abs());
                    prop_assert!(step.0 <= 1 && step.1 <= 1 && step != (0, 0),
                        "{p:?} -> {q:?} is not an 8-neighbour step");
                }
            }
        }
        // Every border pixel lies on some traced border.
        prop_assert_eq!(covered, border);
    }

    #[test]
    fn filter_keeps_the_subsequence_in_order(img in binary(32), lo in 0usize..12, span in 0usize..40) {
        check_filtered(&img, lo, lo + span)?;
    }

    /// Wide sparse images: isolated pixels (counted, not traced, when the filter drops
    /// one-point contours) on both sides of the scan's 64-column block edges, next to other
    /// contours and holes.
    #[test]
    fn filter_counts_isolated_pixels_across_blocks(
        img in sparse(60..200, 1..9), lo in 1usize..6, span in 0usize..30,
    ) {
        check_filtered(&img, lo, lo + span)?;
    }

    /// The detector's path: the image written into the finder's own buffer, kept contours
    /// visited as they are traced (and long ones never stored; components too small for `lo`
    /// erased untraced, hence `lo` up to 80: components of up to 19 pixels).
    #[test]
    fn written_and_visited_equals_filtered(img in binary(40), lo in 0usize..80, span in 0usize..200) {
        check_visited(&img, lo, lo + span)?;
    }

    /// The same on wide sparse images, where single pixels (settled a block at a time from the
    /// row masks) and small specks sit on both sides of the 64-column block edges.
    #[test]
    fn written_and_visited_equals_filtered_across_blocks(
        img in sparse(60..260, 1..12), lo in 0usize..40, span in 0usize..60,
    ) {
        check_visited(&img, lo, lo + span)?;
    }

    /// Long thin components around the size limit of the untraced erasure: `lo` from 60
    /// (components of up to 14 pixels erased) to 139 (34), borders kept from `lo` on.
    #[test]
    fn written_and_visited_equals_filtered_for_components_near_the_erasure_limit(
        img in walks(1..200, 1..80), lo in 60usize..140, span in 0usize..200,
    ) {
        check_visited(&img, lo, lo + span)?;
    }

    /// Holes around the size limit of the untraced fill: `lo` from 0 to 199 (holes with up to
    /// 49 pairs of a hole pixel and a foreground 4-neighbour filled), borders kept from `lo` on.
    #[test]
    fn written_and_visited_equals_filtered_for_holes_near_the_fill_limit(
        img in holes(1..90, 1..70), lo in 0usize..200, span in 0usize..300,
    ) {
        check_visited(&img, lo, lo + span)?;
    }

    #[test]
    fn visitor_sees_the_reverse_order(img in binary(20)) {
        let all = find_contours(&img).unwrap();
        let mut seen: Vec<Vec<Point>> = Vec::new();
        let n = ContourFinder::new().for_each_traced(&img, |c| seen.push(c.to_vec())).unwrap();
        prop_assert_eq!(n, all.len());
        seen.reverse();
        let all: Vec<Vec<Point>> = all.into_iter().map(|c| c.points).collect();
        prop_assert_eq!(seen, all);
    }

    #[test]
    fn reused_finder_equals_a_fresh_one(imgs in prop::collection::vec(binary(20), 1..6)) {
        let mut finder = ContourFinder::new();
        let mut set = Contours::new();
        for img in &imgs {
            finder.find(img, 0, usize::MAX, &mut set).unwrap();
            prop_assert_eq!(set.to_vec(), find_contours(img).unwrap());
        }
    }

    #[test]
    fn any_nonzero_value_is_foreground(img in binary(20)) {
        let as_255 = GrayImage::from_fn(img.width(), img.height(), |x, y| {
            image::Luma([if img.get_pixel(x, y)[0] != 0 { 255 } else { 0 }])
        });
        prop_assert_eq!(find_contours(&img).unwrap(), find_contours(&as_255).unwrap());
    }

    #[test]
    fn no_panic_on_thin_or_empty_images(w in 0u32..300, h in 0u32..3, v in 0u8..=255, transpose: bool) {
        let (w, h) = if transpose { (h, w) } else { (w, h) };
        let img = GrayImage::from_pixel(w, h, image::Luma([v]));
        let c = find_contours(&img).unwrap();
        if w == 0 || h == 0 || v == 0 {
            prop_assert!(c.is_empty());
        } else {
            // A constant foreground image is one outer border along the image edge.
            prop_assert_eq!(c.len(), 1);
            let n = if w == 1 || h == 1 { 2 * (w.max(h) as usize) - 2 } else { 2 * (w + h) as usize - 4 };
            prop_assert_eq!(c[0].len(), n.max(1));
        }
    }

    #[test]
    fn filled_rectangle_has_one_contour_and_four_corners(
        w in 8u32..60, h in 8u32..60, fx in 0u32..100, fy in 0u32..100, fw in 0u32..100, fh in 0u32..100,
    ) {
        // A rectangle of 5+ pixels a side, aspect at most 3, anywhere (also touching the edges).
        let rw = 5 + fw * (w - 5) / 100;
        let rh = (5 + fh * (h - 5) / 100).clamp(rw.div_ceil(3).max(5), 3 * rw);
        prop_assume!(rh <= h);
        let rx = fx * (w - rw) / 100;
        let ry = fy * (h - rh) / 100;
        let img = rect_image(w, h, rx, ry, rw, rh);
        let c = find_contours(&img).unwrap();
        prop_assert_eq!(c.len(), 1);
        let pts = &c[0].points;
        prop_assert_eq!(pts.len(), 2 * (rw + rh) as usize - 4);
        let (x0, y0, x1, y1) = (rx as i32, ry as i32, (rx + rw - 1) as i32, (ry + rh - 1) as i32);
        // OpenCV's start: the top-left pixel, then down the left edge.
        prop_assert_eq!(pts[0], Point::new(x0, y0));
        prop_assert_eq!(pts[1], Point::new(x0, y0 + 1));
        let a = approx_poly_dp(pts, 0.03 * pts.len() as f64, true).unwrap();
        prop_assert_eq!(a.len(), 4, "{:?}", a);
        prop_assert!(is_contour_convex(&a));
        let corners = [Point::new(x0, y0), Point::new(x0, y1), Point::new(x1, y1), Point::new(x1, y0)];
        let k = corners.iter().position(|&p| p == a[0]).expect("first vertex is a corner");
        for j in 0..4 {
            prop_assert_eq!(a[j], corners[(k + j) % 4]);
        }
        prop_assert_eq!(arc_length(&a, true), 2.0 * f64::from(rw - 1 + rh - 1));
    }

    /// Every step of `approxPolyDP` reads coordinate differences only, so translating the curve
    /// translates the result. Coordinates in 0..2^15 take the integer search for the farthest
    /// point (step 1), negative ones OpenCV's `double` loop; so this compares the two, near 0 and
    /// near 2^15 (small coordinates give many ties, and up to 300 points span several of the
    /// search's 64-point blocks).
    #[test]
    fn approx_is_translation_invariant_across_the_farthest_point_searches(
        pts in proptest::collection::vec((0i32..24, 0i32..24), 0..300),
        rate in 0.0f64..0.2,
        closed in any::<bool>(),
    ) {
        let pts: Vec<Point> = pts.into_iter().map(|(x, y)| Point::new(x, y)).collect();
        let eps = rate * pts.len() as f64;
        let approx_moved = |(ox, oy): (i32, i32)| {
            let moved: Vec<Point> = pts.iter().map(|p| Point::new(p.x + ox, p.y + oy)).collect();
            approx_poly_dp(&moved, eps, closed)
                .map(|v| v.into_iter().map(|p| Point::new(p.x - ox, p.y - oy)).collect::<Vec<_>>())
                .map_err(|e| e.to_string())
        };
        let integer = approx_moved((0, 0));
        prop_assert_eq!(&integer, &approx_moved((32_700, 32_740)));
        prop_assert_eq!(&integer, &approx_moved((-40_000, 50_000)));
    }

    /// `approx_closed_poly_dp_at_most(.., k, ..)` gives `approx_poly_dp`'s result whenever that
    /// has at most `k` vertices, and gives up only on results with more: on contours of random
    /// images and on random point lists (whose approximations have many vertices).
    #[test]
    fn approx_at_most_gives_up_only_on_results_with_more_vertices(
        img in binary(32),
        pts in proptest::collection::vec((0i32..40, 0i32..40), 0..200),
        rate in 0.0f64..0.15,
        k in 0usize..12,
    ) {
        let pts: Vec<Point> = pts.into_iter().map(|(x, y)| Point::new(x, y)).collect();
        let contours = find_contours(&img).unwrap();
        let mut out = vec![Point::new(-1, -1)];
        for curve in contours.iter().map(|c| c.points.as_slice()).chain([pts.as_slice()]) {
            let eps = rate * curve.len() as f64;
            let full = approx_poly_dp(curve, eps, true).unwrap();
            let complete = approx_closed_poly_dp_at_most(curve, eps, k, &mut out).unwrap();
            if complete {
                prop_assert_eq!(&out, &full);
            } else {
                prop_assert!(full.len() > k, "gave up on {} vertices, k = {}", full.len(), k);
                prop_assert!(out.is_empty());
            }
        }
    }

    #[test]
    fn approx_keeps_endpoints_of_open_curves_and_is_a_subsequence(img in binary(24), rate in 0.0f64..0.3) {
        for c in find_contours(&img).unwrap() {
            let pts = &c.points;
            for closed in [true, false] {
                let a = approx_poly_dp(pts, rate * pts.len() as f64, closed).unwrap();
                prop_assert!(!a.is_empty() && a.len() <= pts.len());
                prop_assert!(a.iter().all(|p| pts.contains(p)));
                if !closed && pts.len() > 1 && pts[0] != pts[pts.len() - 1] {
                    prop_assert_eq!(a[0], pts[0]);
                    prop_assert_eq!(a[a.len() - 1], pts[pts.len() - 1]);
                }
            }
        }
    }
}

#[test]
fn rectangle_with_hole_lists_the_hole_first() {
    let mut img = rect_image(12, 10, 1, 1, 10, 8);
    for y in 3..7 {
        for x in 4..8 {
            img.put_pixel(x, y, image::Luma([0]));
        }
    }
    let c = find_contours(&img).unwrap();
    assert_eq!(c.len(), 2);
    // Found second (its first background pixel comes after the outer border's start), so
    // listed first; it starts left of the hole's first pixel and goes up-right.
    assert_eq!(c[0].points[0], Point::new(3, 3));
    assert_eq!(c[0].points[1], Point::new(4, 2));
    assert_eq!(c[1].points[0], Point::new(1, 1));
}
