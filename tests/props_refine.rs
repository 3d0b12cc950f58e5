//! Properties of corner refinement and image scaling that hold for any input.

use image::{GrayImage, Luma};
use proptest::prelude::*;
use seamark::pyramid::{build_pyramid, pyr_down, resize_linear};
use seamark::refine::{
    TermCriteria, corner_sub_pix, corner_sub_pix_counted, fit_line, line_intersection,
    refine_candidate_lines,
};

/// A 48×48 image with a bright quadrant `x ≥ cx, y ≥ cy`, pixel-area anti-aliased and blurred 3×3.
/// Pixel `(x, y)` covers `[x − 0.5, x + 0.5]` (OpenCV's pixel-centre convention); its coverage of
/// `[cx, ∞)` is `clamp(x + 0.5 − cx, 0, 1)`, so the corner point is `(cx, cy)` itself.
fn blurred_corner(cx: f64, cy: f64, dark: f64, bright: f64) -> GrayImage {
    let n = 48u32;
    let cov = |v: f64, c: f64| (v + 0.5 - c).clamp(0.0, 1.0);
    let sharp: Vec<f64> = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64, (i / n) as f64);
            dark + (bright - dark) * cov(x, cx) * cov(y, cy)
        })
        .collect();
    GrayImage::from_fn(n, n, |x, y| {
        let mut s = 0.0;
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let xx = (x as i64 + dx).clamp(0, n as i64 - 1) as u32;
                let yy = (y as i64 + dy).clamp(0, n as i64 - 1) as u32;
                s += sharp[(yy * n + xx) as usize];
            }
        }
        Luma([(s / 9.0).round() as u8])
    })
}

fn dist(a: [f32; 2], b: [f64; 2]) -> f64 {
    ((a[0] as f64 - b[0]).powi(2) + (a[1] as f64 - b[1]).powi(2)).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A blurred synthetic corner is found to a small fraction of a pixel, from up to 1.5 px away.
    #[test]
    fn blurred_corner_is_refined_towards_truth(
        cx in 18.0f64..30.0, cy in 18.0f64..30.0,
        ox in -1.5f64..1.5, oy in -1.5f64..1.5,
        dark in 10.0f64..80.0, contrast in 80.0f64..170.0,
    ) {
        let img = blurred_corner(cx, cy, dark, dark + contrast);
        let start = [(cx + ox) as f32, (cy + oy) as f32];
        let mut p = [start];
        corner_sub_pix(&img, &mut p, (5, 5), (-1, -1), TermCriteria::new(100, 0.001)).unwrap();
        let before = dist(start, [cx, cy]);
        let after = dist(p[0], [cx, cy]);
        // cornerSubPix is biased towards the bright side of a blurred corner by a fraction of the
        // blur width (measured up to ~0.25 px for this 3x3 blur), not more.
        prop_assert!(after < 0.3, "refined {:?}, truth ({cx}, {cy}), error {after}", p[0]);
        if before >= 0.5 {
            prop_assert!(after < before - 0.2, "not towards the corner: {before} -> {after}");
        }
    }

    /// Whatever the image: the result stays within the half window of the start (or is the start),
    /// inside the image, and the number of steps respects the criteria.
    #[test]
    fn refined_corner_stays_in_window(
        seed in any::<u64>(), w in 12u32..80, h in 12u32..80,
        win in 1i32..=4, max_iter in -3i32..130, eps in 0.0f64..0.5, kind in 1i32..=3,
        fx in 0.0f64..1.0, fy in 0.0f64..1.0,
    ) {
        prop_assume!(w >= 2 * win as u32 + 5 && h >= 2 * win as u32 + 5);
        let mut state = seed;
        let img = GrayImage::from_fn(w, h, |_, _| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            Luma([(state >> 56) as u8])
        });
        let start = [((fx * w as f64) as f32).min(w as f32 - 0.01), ((fy * h as f64) as f32).min(h as f32 - 0.01)];
        let mut p = [start];
        let crit = TermCriteria { kind, max_iter, epsilon: eps };
        let steps = corner_sub_pix_counted(&img, &mut p, (win, win), (-1, -1), crit).unwrap();
        let q = p[0];
        prop_assert!((q[0] - start[0]).abs() <= win as f32 && (q[1] - start[1]).abs() <= win as f32);
        prop_assert!(q[0] >= 0.0 && q[0] < w as f32 && q[1] >= 0.0 && q[1] < h as f32);
        let bound = if kind & TermCriteria::MAX_ITER != 0 { max_iter.clamp(1, 100) } else { 100 };
        prop_assert!(steps[0] as i32 <= bound, "{} steps, bound {bound}", steps[0]);
    }

    /// Resizing a constant image gives the same constant, at any size.
    #[test]
    fn resize_of_constant_is_constant(
        v in any::<u8>(), w in 1u32..90, h in 1u32..90, nw in 1u32..200, nh in 1u32..200,
    ) {
        let img = GrayImage::from_pixel(w, h, Luma([v]));
        let out = resize_linear(&img, nw, nh).unwrap();
        prop_assert_eq!((out.width(), out.height()), (nw, nh));
        prop_assert!(out.as_raw().iter().all(|&p| p == v));
    }

    /// pyrDown halves sizes rounding up, keeps constants, and never panics on thin images.
    #[test]
    fn pyr_down_size_and_constant(v in any::<u8>(), w in 1u32..70, h in 1u32..70) {
        let img = GrayImage::from_pixel(w, h, Luma([v]));
        let out = pyr_down(&img).unwrap();
        prop_assert_eq!((out.width(), out.height()), (w.div_ceil(2), h.div_ceil(2)));
        prop_assert!(out.as_raw().iter().all(|&p| p == v));
        let levels = build_pyramid(&img, 3).unwrap();
        prop_assert_eq!(levels.len(), 4);
    }

    /// The contour refinement and line fit never panic: any contour and corners give Ok or Err.
    #[test]
    fn contour_refinement_never_panics(
        pts in proptest::collection::vec((-50i32..50, -50i32..50), 0..60),
        picks in proptest::collection::vec(0usize..60, 4),
    ) {
        let contour: Vec<[i32; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        let mut corners = [[0f32; 2]; 4];
        for (c, &k) in corners.iter_mut().zip(&picks) {
            if let Some(p) = contour.get(k) {
                *c = [p[0] as f32, p[1] as f32];
            }
        }
        let _ = refine_candidate_lines(&contour, &mut corners);
        let fpts: Vec<[f32; 2]> = contour.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
        if fpts.len() >= 2 {
            let l = fit_line(&fpts).unwrap();
            let _ = line_intersection(l, [l[1], -l[0], 3.0]);
        } else {
            prop_assert!(fit_line(&fpts).is_err());
        }
    }
}

#[test]
fn degenerate_sizes_do_not_panic() {
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2), (1, 64), (64, 1)] {
        let img = GrayImage::from_fn(w, h, |x, y| Luma([(x * 31 + y * 17) as u8]));
        for (nw, nh) in [(1, 1), (1, 5), (5, 1), (3, 3), (w * 2, h * 2)] {
            let out = resize_linear(&img, nw, nh).unwrap();
            assert_eq!((out.width(), out.height()), (nw, nh));
        }
        let d = pyr_down(&img).unwrap();
        assert_eq!((d.width(), d.height()), (w.div_ceil(2), h.div_ceil(2)));
        let mut p = [[0.0f32, 0.0]];
        assert!(corner_sub_pix(&img, &mut p, (1, 1), (-1, -1), TermCriteria::default()).is_err());
    }
    let empty = GrayImage::new(0, 0);
    assert!(resize_linear(&empty, 3, 3).is_err());
    assert!(pyr_down(&empty).is_err());
    assert!(build_pyramid(&empty, 2).is_err());
    assert!(build_pyramid(&GrayImage::new(4, 4), usize::MAX).is_err());
    assert_eq!(build_pyramid(&GrayImage::new(4, 4), 40).unwrap().len(), 41);
    let img = GrayImage::new(20, 20);
    assert!(resize_linear(&img, 0, 3).is_err());
    let mut p = [[5.0f32, 5.0]];
    assert!(corner_sub_pix(&img, &mut p, (0, 2), (-1, -1), TermCriteria::default()).is_err());
    assert!(corner_sub_pix(&img, &mut p, (8, 8), (-1, -1), TermCriteria::default()).is_err());
    let mut outside = [[20.0f32, 5.0]];
    assert!(
        corner_sub_pix(
            &img,
            &mut outside,
            (2, 2),
            (-1, -1),
            TermCriteria::default()
        )
        .is_err()
    );
    let mut nan = [[f32::NAN, 5.0]];
    assert!(corner_sub_pix(&img, &mut nan, (2, 2), (-1, -1), TermCriteria::default()).is_err());
    // a flat image: the system is singular, the corner stays
    let mut flat = [[9.25f32, 10.5]];
    corner_sub_pix(&img, &mut flat, (3, 3), (-1, -1), TermCriteria::default()).unwrap();
    assert_eq!(flat, [[9.25, 10.5]]);
    let mut none: [[f32; 2]; 0] = [];
    assert!(corner_sub_pix(&empty, &mut none, (0, 0), (-1, -1), TermCriteria::default()).is_ok());
}
