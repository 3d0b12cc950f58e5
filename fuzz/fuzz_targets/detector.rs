//! The whole detector on an arbitrary small image (up to 64×64; 20×20 for the methods that sweep
//! 52 thresholds) with arbitrary valid parameters, any dictionary, every method: markers or an
//! error, never a crash or a hang.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use seamark::{
    CornerRefineMethod, Detector, DetectorParameters, Method, PredefinedDictionary, Select,
};

/// Parameters over their valid ranges (`DetectorParameters::validate` passes), bounded where
/// a value only multiplies the work (window sizes, pixels per cell).
fn params(u: &mut Unstructured) -> Result<DetectorParameters> {
    let mut p = DetectorParameters::default();
    if u.arbitrary()? {
        p.detect_inverted_marker = u.arbitrary()?;
        return Ok(p);
    }
    // One to three threshold windows (each one a whole pass of the pipeline: more only repeat
    // the same code), with any step and any remainder between the last window and the maximum.
    let windows: i32 = u.int_in_range(1..=3)?;
    p.adaptive_thresh_win_size_min = u.int_in_range(3..=40)?;
    p.adaptive_thresh_win_size_step = u.int_in_range(1..=25)?;
    p.adaptive_thresh_win_size_max = p.adaptive_thresh_win_size_min
        + (windows - 1) * p.adaptive_thresh_win_size_step
        + u.int_in_range(0..=p.adaptive_thresh_win_size_step - 1)?;
    p.adaptive_thresh_constant = f64::from(u.int_in_range(-400..=400)?) / 10.0;
    p.min_marker_perimeter_rate = f64::from(u.int_in_range(1..=2000)?) / 1000.0;
    p.max_marker_perimeter_rate = f64::from(u.int_in_range(1..=8000)?) / 1000.0;
    p.polygonal_approx_accuracy_rate = f64::from(u.int_in_range(1..=500)?) / 1000.0;
    p.min_corner_distance_rate = f64::from(u.int_in_range(0..=1000)?) / 1000.0;
    p.min_distance_to_border = u.int_in_range(0..=40)?;
    p.min_marker_distance_rate = f64::from(u.int_in_range(0..=1000)?) / 1000.0;
    p.min_group_distance = f32::from(u.int_in_range(0u16..=1000)?) / 1000.0;
    p.corner_refinement_method = *u.choose(&[
        CornerRefineMethod::None,
        CornerRefineMethod::Subpix,
        CornerRefineMethod::Contour,
    ])?;
    p.corner_refinement_win_size = u.int_in_range(1..=12)?;
    p.corner_refinement_max_iterations = u.int_in_range(1..=60)?;
    p.corner_refinement_min_accuracy = f64::from(u.int_in_range(1..=1000)?) / 1000.0;
    p.relative_corner_refinment_win_size = f32::from(u.int_in_range(0u16..=1000)?) / 1000.0;
    p.marker_border_bits = u.int_in_range(1..=3)?;
    // The canonical image of each candidate has ((n + 2·border)·pixels per cell)² pixels: up to
    // 8 (twice the default) keeps every rounding case of the cell sampling at 44 % of the work
    // of 12.
    p.perspective_remove_pixel_per_cell = u.int_in_range(1..=8)?;
    p.perspective_remove_ignored_margin_per_cell = f64::from(u.int_in_range(0..=500)?) / 1000.0;
    p.max_erroneous_bits_in_border_rate = f64::from(u.int_in_range(0..=1000)?) / 1000.0;
    p.min_otsu_std_dev = f64::from(u.int_in_range(0..=200)?) / 10.0;
    p.error_correction_rate = f64::from(u.int_in_range(0..=1000)?) / 1000.0;
    p.detect_inverted_marker = u.arbitrary()?;
    p.use_aruco3_detection = u.ratio(1, 4)?;
    p.min_side_length_canonical_img = u.int_in_range(1..=64)?;
    p.min_marker_length_ratio_original_img = f32::from(u.int_in_range(0u16..=300)?) / 1000.0;
    Ok(p)
}

fn run(u: &mut Unstructured) -> Result<()> {
    let params = params(u)?;
    assert!(params.validate().is_ok(), "{params:?}");
    let dictionary = *u.choose(&PredefinedDictionary::ALL)?;
    // The sweeping methods run the pipeline once per threshold (52 of them): chosen less often,
    // on smaller images, they keep the executions per second up without leaving any of their
    // code out: 20 pixels still hold a 4×4 code with its border at over 3 pixels per cell, and
    // the stages after the threshold see larger images in the other methods. (At 32×32 and 12
    // pixels per cell they took 98 % of a first run's time, most of it warping and identifying
    // candidates: 2.6 ms per input of its corpus, 1.1 ms at 24×24, 0.3 ms at 20×20,
    // uninstrumented.)
    let method = *u.choose(&[
        Method::None,
        Method::None,
        Method::None,
        Method::Clahe,
        Method::Clahe,
        Method::Clahe,
        Method::Normalize,
        Method::Normalize,
        Method::Normalize,
        Method::Iterative,
        Method::Underwater,
    ])?;
    let select = *u.choose(&[Select::First, Select::Middle])?;
    let side = if matches!(method, Method::Iterative | Method::Underwater) {
        20
    } else {
        64
    };
    let (w, h): (u32, u32) = (u.int_in_range(0..=side)?, u.int_in_range(0..=side)?);
    let pixels = (0..w * h)
        .map(|_| u.arbitrary::<u8>())
        .collect::<Result<Vec<u8>>>()?;
    let image = image::GrayImage::from_raw(w, h, pixels).expect("w·h pixels");
    let detector = Detector::new(dictionary.get(), params)
        .expect("valid parameters")
        .with_method(method, select);
    if let Ok(d) = detector.detect(&image) {
        for m in &d.markers {
            assert!(m.corners.iter().flatten().all(|c| c.is_finite()));
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
