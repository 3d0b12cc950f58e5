//! Properties of the pre-processing operations that hold whatever the input (proptest).

use image::GrayImage;
use proptest::prelude::*;
use seamark::preprocess::*;

fn image_strategy(max_w: u32, max_h: u32) -> impl Strategy<Value = GrayImage> {
    (0..=max_w, 0..=max_h).prop_flat_map(|(w, h)| {
        proptest::collection::vec(any::<u8>(), (w * h) as usize)
            .prop_map(move |px| GrayImage::from_raw(w, h, px).unwrap())
    })
}

fn nonempty(max_w: u32, max_h: u32) -> impl Strategy<Value = GrayImage> {
    image_strategy(max_w, max_h).prop_filter("non-empty", |g| g.width() > 0 && g.height() > 0)
}

/// A non-empty image with values in a random range `lo..=hi`.
fn ranged(max_w: u32, max_h: u32) -> impl Strategy<Value = GrayImage> {
    (1..=max_w, 1..=max_h, any::<u8>(), any::<u8>()).prop_flat_map(|(w, h, a, b)| {
        let (lo, hi) = (a.min(b), a.max(b));
        proptest::collection::vec(lo..=hi, (w * h) as usize)
            .prop_map(move |px| GrayImage::from_raw(w, h, px).unwrap())
    })
}

fn constant(w: u32, h: u32, c: u8) -> GrayImage {
    GrayImage::from_pixel(w, h, image::Luma([c]))
}

fn min_max(g: &GrayImage) -> (u8, u8) {
    let p = g.as_raw();
    (
        p.iter().copied().min().unwrap(),
        p.iter().copied().max().unwrap(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// On a non-constant image, normalize maps the darkest pixel to min(alpha, beta) and the
    /// brightest to max(alpha, beta) exactly (integer ends in 0..=255).
    #[test]
    fn normalize_spans_exactly_alpha_beta(g in nonempty(40, 30), a in 0u8..=255, b in 0u8..=255) {
        let (lo, hi) = min_max(&g);
        prop_assume!(lo < hi && a != b);
        let n = min_max_normalize(&g, &NormalizeParams { alpha: f64::from(a), beta: f64::from(b) }).unwrap();
        prop_assert_eq!(min_max(&n), (a.min(b), a.max(b)));
    }

    /// A constant image normalises to round(min(alpha, beta)) everywhere (OpenCV: scale 0,
    /// shift = min(alpha, beta)).
    #[test]
    fn normalize_of_constant_is_lower_end(w in 1u32..20, h in 1u32..20, c: u8, a in -100.0f64..400.0, b in -100.0f64..400.0) {
        let n = min_max_normalize(&constant(w, h, c), &NormalizeParams { alpha: a, beta: b }).unwrap();
        let want = (a.min(b) as f32).round_ties_even().clamp(0.0, 255.0) as u8;
        prop_assert!(n.as_raw().iter().all(|&v| v == want));
    }

    #[test]
    fn invert_is_an_involution(g in image_strategy(40, 30)) {
        let i = invert(&g);
        prop_assert!(i.as_raw().iter().zip(g.as_raw()).all(|(a, b)| *a == 255 - *b));
        prop_assert_eq!(invert(&i), g);
    }

    /// OpenCV's box filter maps a constant image to itself for every kernel except the
    /// two-pixel ones (the 16-bit fixed-point division and the float/double paths all give c
    /// back from c·d). A 2×1 or 1×2 kernel computes ⌊s/2⌋ + 1 in OpenCV: c becomes c + 1, and
    /// 255 becomes 255 in the first ⌊W/16⌋·16 pixels of a row and 0 in the others.
    #[test]
    fn blur_of_constant(w in 1u32..40, h in 1u32..30, c: u8, kw in 1u32..60, kh in 1u32..60) {
        let b = box_blur(&constant(w, h, c), &BlurParams { kernel_width: kw, kernel_height: kh }).unwrap();
        for (i, &v) in b.as_raw().iter().enumerate() {
            let x = i as u32 % w;
            let want = if kw * kh != 2 {
                c
            } else if c < 255 {
                c + 1
            } else if x < w / 16 * 16 {
                255
            } else {
                0
            };
            prop_assert_eq!(v, want, "x = {}", x);
        }
    }

    /// CLAHE of a constant image c is constant. Every tile's histogram is one bin of `area`
    /// pixels at c; without clipping (limit 0) the CDF at c is the whole tile, so the image
    /// becomes 255. With a limit, the bin is cut to L = max(⌊clip·area/256⌋, 1), the excess
    /// is spread as OpenCV does (⌊excess/256⌋ to every bin, the rest one each to bins 0, s,
    /// 2s, … with s = max(⌊256/rest⌋, 1)), and the value is round(255·CDF(c)/area).
    #[test]
    fn clahe_of_constant(w in 1u32..40, h in 1u32..40, c: u8, clip in 0.0f64..50.0, tx in 1u32..10, ty in 1u32..10) {
        let out = clahe(&constant(w, h, c), &ClaheParams { clip_limit: clip, tiles_x: tx, tiles_y: ty }).unwrap();
        let v = out.as_raw()[0];
        prop_assert!(out.as_raw().iter().all(|&p| p == v), "not constant");
        // OpenCV's tile size (it pads to a multiple of the grid, by a whole tile if one side divides).
        let (tw, th) = if w % tx == 0 && h % ty == 0 {
            (w / tx, h / ty)
        } else {
            ((w + tx - w % tx) / tx, (h + ty - h % ty) / ty)
        };
        let area = u64::from(tw * th);
        let cdf = if clip == 0.0 {
            area
        } else {
            let l = ((clip * area as f64 / 256.0) as u64).max(1);
            if area <= l {
                area
            } else {
                let excess = area - l;
                let (batch, rest) = (excess / 256, excess % 256);
                let step = 256u64.checked_div(rest).unwrap_or(1).max(1);
                let extra = (0..rest).filter(|k| k * step <= u64::from(c)).count() as u64;
                l + (u64::from(c) + 1) * batch + extra
            }
        };
        let want = (cdf as f32 * (255.0f32 / area as f32)).round_ties_even().min(255.0) as u8;
        if clip == 0.0 {
            prop_assert_eq!(v, 255);
        }
        prop_assert_eq!(v, want);
    }

    /// Raising T never turns a pixel on (binary) or off (inverse).
    #[test]
    fn thresholds_are_monotone_in_t(g in nonempty(30, 30), t1 in -5i32..260, t2 in -5i32..260, frac in 0.0f64..1.0) {
        let (lo, hi) = (t1.min(t2), t1.max(t2));
        for inverse in [false, true] {
            let a = threshold(&g, &ThresholdParams { thresh: f64::from(lo) + frac, inverse }).unwrap();
            let b = threshold(&g, &ThresholdParams { thresh: f64::from(hi) + frac, inverse }).unwrap();
            for (x, y) in a.as_raw().iter().zip(b.as_raw()) {
                prop_assert!(*x == 0 || *x == 255);
                if inverse { prop_assert!(x <= y) } else { prop_assert!(x >= y) }
            }
        }
    }

    /// Raising C lowers the local threshold mean − C: never turns a pixel off (binary) or on
    /// (inverse).
    #[test]
    fn adaptive_threshold_is_monotone_in_c(g in nonempty(30, 30), c1 in -20.0f64..20.0, c2 in -20.0f64..20.0, half in 1u32..8) {
        let (lo, hi) = (c1.min(c2), c1.max(c2));
        let block_size = 2 * half + 1;
        for inverse in [false, true] {
            let a = adaptive_threshold(&g, &AdaptiveThresholdParams { block_size, c: lo, inverse }).unwrap();
            let b = adaptive_threshold(&g, &AdaptiveThresholdParams { block_size, c: hi, inverse }).unwrap();
            for (x, y) in a.as_raw().iter().zip(b.as_raw()) {
                if inverse { prop_assert!(x >= y) } else { prop_assert!(x <= y) }
            }
        }
    }

    /// Otsu's level splits the image: with inverse the output is the complement.
    #[test]
    fn otsu_inverse_is_complement(g in image_strategy(30, 30)) {
        let (l1, a) = otsu(&g, &OtsuParams { inverse: false });
        let (l2, b) = otsu(&g, &OtsuParams { inverse: true });
        prop_assert_eq!(l1, l2);
        prop_assert_eq!(invert(&a), b);
    }

    /// The in-place and consuming forms of the paper's methods give their definitions'
    /// bytes: `255 − normalize(g)` and `blur(normalize(255 − clahe(g)))`, on images of any
    /// value range (which decides the form the look-up table is applied in).
    #[test]
    fn in_place_methods_equal_their_definitions(
        g in ranged(40, 30), clip in 0.0f64..8.0, tx in 1u32..6, ty in 1u32..6,
    ) {
        let norm = NormalizeParams { alpha: 0.0, beta: 255.0 };
        let mut n = g.clone();
        method_normalize_in_place(&mut n);
        prop_assert_eq!(&n, &invert(&min_max_normalize(&g, &norm).unwrap()));
        prop_assert_eq!(&n, &method_normalize(&g));
        let params = MethodClaheParams { clahe: ClaheParams { clip_limit: clip, tiles_x: tx, tiles_y: ty } };
        let c = clahe(&g, &params.clahe).unwrap();
        let want = box_blur(&min_max_normalize(&invert(&c), &norm).unwrap(), &BlurParams::default()).unwrap();
        prop_assert_eq!(&method_clahe_owned(g.clone(), &params).unwrap(), &want);
        prop_assert_eq!(&method_clahe(&g, &params).unwrap(), &want);
    }

    /// No operation panics or changes the size, on any size (empty, 1×1, 1×N, N×1 included),
    /// with kernels and tile grids larger than the image.
    #[test]
    fn no_operation_panics_on_any_size(
        g in image_strategy(24, 24),
        clip in 0.0f64..100.0, tx in 1u32..40, ty in 1u32..40,
        kw in 1u32..80, kh in 1u32..80, half in 1u32..40,
        t in -300.0f64..600.0, c in -300.0f64..300.0,
        alpha in -1000.0f64..1000.0, beta in -1000.0f64..1000.0,
    ) {
        let dims = g.dimensions();
        let outs = vec![
            clahe(&g, &ClaheParams { clip_limit: clip, tiles_x: tx, tiles_y: ty }).unwrap(),
            min_max_normalize(&g, &NormalizeParams { alpha, beta }).unwrap(),
            invert(&g),
            box_blur(&g, &BlurParams { kernel_width: kw, kernel_height: kh }).unwrap(),
            threshold(&g, &ThresholdParams { thresh: t, inverse: false }).unwrap(),
            threshold(&g, &ThresholdParams { thresh: t, inverse: true }).unwrap(),
            otsu(&g, &OtsuParams { inverse: false }).1,
            adaptive_threshold(&g, &AdaptiveThresholdParams { block_size: 2 * half + 1, c, inverse: true }).unwrap(),
            adaptive_threshold(&g, &AdaptiveThresholdParams { block_size: 2 * half + 1, c, inverse: false }).unwrap(),
            method_clahe(&g, &MethodClaheParams { clahe: ClaheParams { clip_limit: clip, tiles_x: tx, tiles_y: ty } }).unwrap(),
            method_normalize(&g),
        ];
        for o in &outs {
            prop_assert_eq!(o.dimensions(), dims);
        }
        let sweep: Vec<(u8, GrayImage)> = iterative_threshold(&g, &IterativeThresholdParams::default()).unwrap().collect();
        prop_assert_eq!(sweep.len(), 52);
        prop_assert!(sweep.iter().all(|(_, s)| s.dimensions() == dims));
    }
}

#[test]
fn invalid_parameters_are_errors() {
    let g = constant(5, 4, 9);
    let inv =
        |r: Result<GrayImage, seamark::Error>| matches!(r, Err(seamark::Error::InvalidArgument(_)));
    assert!(inv(clahe(
        &g,
        &ClaheParams {
            clip_limit: -0.5,
            ..Default::default()
        }
    )));
    assert!(inv(clahe(
        &g,
        &ClaheParams {
            clip_limit: f64::NAN,
            ..Default::default()
        }
    )));
    assert!(inv(clahe(
        &g,
        &ClaheParams {
            clip_limit: f64::INFINITY,
            ..Default::default()
        }
    )));
    assert!(inv(clahe(
        &g,
        &ClaheParams {
            tiles_x: 0,
            ..Default::default()
        }
    )));
    assert!(inv(clahe(
        &g,
        &ClaheParams {
            tiles_x: 1000,
            tiles_y: 1000,
            ..Default::default()
        }
    )));
    assert!(inv(box_blur(
        &g,
        &BlurParams {
            kernel_width: 3,
            kernel_height: 0
        }
    )));
    assert!(inv(threshold(
        &g,
        &ThresholdParams {
            thresh: f64::NAN,
            inverse: false
        }
    )));
    assert!(inv(threshold(
        &g,
        &ThresholdParams {
            thresh: 1e10,
            inverse: false
        }
    )));
    for b in [0, 1, 2, 4, 22] {
        assert!(
            inv(adaptive_threshold(
                &g,
                &AdaptiveThresholdParams {
                    block_size: b,
                    ..Default::default()
                }
            )),
            "block {b}"
        );
    }
    assert!(inv(adaptive_threshold(
        &g,
        &AdaptiveThresholdParams {
            c: f64::INFINITY,
            ..Default::default()
        }
    )));
    assert!(inv(min_max_normalize(
        &g,
        &NormalizeParams {
            alpha: f64::NAN,
            beta: 1.0
        }
    )));
    assert!(
        iterative_threshold(
            &g,
            &IterativeThresholdParams {
                step: 0,
                ..Default::default()
            }
        )
        .is_err()
    );
}

#[test]
fn sweep_is_the_papers() {
    let g = GrayImage::from_fn(9, 7, |x, y| image::Luma([(x * 29 + y * 7) as u8]));
    let it = iterative_threshold(&g, &IterativeThresholdParams::default()).unwrap();
    assert_eq!(it.len(), 52);
    for (t, img) in it {
        let b = threshold(
            &g,
            &ThresholdParams {
                thresh: f64::from(t),
                inverse: true,
            },
        )
        .unwrap();
        assert_eq!(
            img,
            box_blur(&b, &BlurParams::square(3)).unwrap(),
            "t = {t}"
        );
    }
}
