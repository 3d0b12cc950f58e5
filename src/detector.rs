//! The marker detector: composes the pipeline stages exactly as OpenCV 4.14's
//! `cv::aruco::ArucoDetector::detectMarkers` (objdetect/src/aruco/aruco_detector.cpp) does, and
//! applies the seed paper's pre-processing [`Method`]s before it.
//!
//! Stages: adaptive threshold at each window size → contours → quadrilateral candidates
//! ([`candidates`]) → grouping across scales → bit extraction and identification ([`bits`]) →
//! corner refinement ([`refine`]); with `useAruco3Detection` the candidates are searched on a
//! downscaled image and decoded and refined on an image pyramid ([`pyramid`]).

use crate::bits::{self, BitParams};
use crate::candidates::{self, Candidate, GroupParams, QuadFilter, SelectedCandidate};
use crate::contours::ContourFinder;
use crate::detection::{Detection, Marker};
use crate::geometry::Point;
use crate::method::{self, Method, Select};
use crate::params::{CornerRefineMethod, DetectorParameters};
use crate::preprocess::{self, AdaptiveThresholdParams};
use crate::pyramid;
use crate::refine::{self, SubpixParams};
use crate::underwater::{self, UnderwaterParams, View, ViewMarker};
use crate::{Dictionary, Error};
use image::GrayImage;
use std::sync::atomic::AtomicU64;
use std::sync::{Mutex, PoisonError};

/// Names the image of each candidate search (the adaptive threshold's `source`): one number
/// per call, never reused, so that a name can never stand for other pixels.
static NEXT_SOURCE_ID: AtomicU64 = AtomicU64::new(0);

/// Maps `f` over `items`, in parallel with the `parallel` feature; results keep input order.
/// With one item, or one thread in the pool, it runs on the calling thread (handing work to a
/// one-thread pool only adds a wake-up and a context switch per call).
fn par_map<T: Send, R: Send>(items: Vec<T>, f: impl Fn(T) -> R + Sync + Send) -> Vec<R> {
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        if items.len() > 1 && rayon::current_num_threads() > 1 {
            return items.into_par_iter().map(f).collect();
        }
    }
    items.into_iter().map(f).collect()
}

/// Working memory of one candidate search (one threshold scale): reused across scales,
/// thresholds and calls, so that a detection allocates no image-sized buffer once the detector
/// has seen an image of that size (fresh pages cost more than the thresholding itself).
#[derive(Debug, Default)]
struct Scratch {
    adaptive: preprocess::AdaptiveScratch,
    finder: ContourFinder,
    /// `approxPolyDP`'s output for the contour being tested.
    approx: Vec<Point>,
}

/// Buffers kept by a [`Detector`] for reuse, one per concurrently running task. (A `Mutex` only
/// to share the detector between threads; each task takes a buffer out and puts it back.)
#[derive(Default)]
struct Pool<T>(Mutex<Vec<T>>);

impl<T: Default> Pool<T> {
    /// A buffer from the pool, or a new one if none is free.
    fn take(&self) -> T {
        let free = self.0.lock().unwrap_or_else(PoisonError::into_inner).pop();
        free.unwrap_or_default()
    }

    /// Gives a buffer back for reuse.
    fn put(&self, item: T) {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(item);
    }

    /// Runs `f` with a buffer from the pool and gives it back after.
    fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> R {
        let mut item = self.take();
        let r = f(&mut item);
        self.put(item);
        r
    }
}

/// A clone starts with no buffers of its own.
impl<T> Clone for Pool<T> {
    fn clone(&self) -> Self {
        Pool(Mutex::new(Vec::new()))
    }
}

impl<T> std::fmt::Debug for Pool<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pool")
    }
}

/// A marker detector for one dictionary and parameter set.
///
/// It keeps the working memory of its last detections (a few image-sized buffers per thread
/// that ran it) for the next ones; a clone starts without.
#[derive(Debug, Clone)]
pub struct Detector {
    dictionary: Dictionary,
    params: DetectorParameters,
    method: Method,
    select: Select,
    underwater: UnderwaterParams,
    scratch: Pool<Scratch>,
    images: Pool<Vec<u8>>,
}

impl Detector {
    /// A detector with OpenCV's `DetectorParameters` `params`; they are validated here (OpenCV
    /// asserts the same conditions when it detects).
    pub fn new(dictionary: &Dictionary, params: DetectorParameters) -> Result<Self, Error> {
        params.validate()?;
        Ok(Detector {
            dictionary: dictionary.clone(),
            params,
            method: Method::None,
            select: Select::First,
            underwater: UnderwaterParams::default(),
            scratch: Pool::default(),
            images: Pool::default(),
        })
    }

    /// The same detector with a pre-processing method (and, for [`Method::Iterative`], the
    /// threshold selection rule).
    pub fn with_method(mut self, method: Method, select: Select) -> Self {
        self.method = method;
        self.select = select;
        self
    }

    /// The same detector with other settings for [`Method::Underwater`].
    pub fn with_underwater_params(mut self, params: UnderwaterParams) -> Self {
        self.underwater = params;
        self
    }

    /// The dictionary.
    pub fn dictionary(&self) -> &Dictionary {
        &self.dictionary
    }

    /// The parameters.
    pub fn params(&self) -> &DetectorParameters {
        &self.params
    }

    /// The pre-processing method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Applies the pre-processing method, then detects markers.
    pub fn detect(&self, gray: &GrayImage) -> Result<Detection, Error> {
        match self.method {
            Method::None => self.detect_markers(gray),
            // These two replace the image: on a copy (small beside the detection), so that one
            // place spells out each method.
            Method::Clahe | Method::Normalize => self.detect_owned(gray.clone()),
            Method::Iterative => Ok(self.detect_iterative(gray)?.detection),
            Method::Underwater => Ok(self.detect_underwater(gray)?.detection),
        }
    }

    /// [`detect`](Self::detect) on an image the caller no longer needs. The same result; the
    /// `clahe` method drops the image once CLAHE has read it and `normalize` works in place, so
    /// a frame buffer less is alive at the peak (the other methods read `gray` to the end).
    pub fn detect_owned(&self, gray: GrayImage) -> Result<Detection, Error> {
        match self.method {
            Method::Clahe => {
                let pre = preprocess::method_clahe_owned(
                    gray,
                    &preprocess::MethodClaheParams::default(),
                )?;
                self.detect_markers(&pre)
            }
            Method::Normalize => {
                let mut gray = gray;
                preprocess::method_normalize_in_place(&mut gray);
                self.detect_markers(&gray)
            }
            Method::None | Method::Iterative | Method::Underwater => self.detect(&gray),
        }
    }

    /// The `underwater` method ([`crate::underwater`]): the candidate search and decoding of
    /// [`detect_markers`](Self::detect_markers) on every view of [`UnderwaterParams::views`] in
    /// both polarities (OpenCV's inverted mode is not used: each polarity keeps its own outer
    /// outline), then fusion, votes and verification on `gray`.
    ///
    /// Corners: the median of the views' outlines, refitted to the edges of `gray`
    /// ([`underwater::edges`]); with `CORNER_REFINE_SUBPIX` cornerSubPix on `gray` follows (the
    /// views are then searched without refinement), with `CORNER_REFINE_CONTOUR` the views refine
    /// their own outlines before the median.
    pub fn detect_underwater(&self, gray: &GrayImage) -> Result<UnderwaterResult, Error> {
        if gray.width() == 0 || gray.height() == 0 {
            return Err(Error::InvalidArgument("the image is empty".into()));
        }
        let uw = &self.underwater;
        let mut p = self.params.clone();
        p.detect_inverted_marker = false;
        let subpix = p.corner_refinement_method == CornerRefineMethod::Subpix;
        if subpix {
            p.corner_refinement_method = CornerRefineMethod::None;
        }
        // The parameters of the k-th view when it is a threshold view.
        let threshold_params = |k: usize| {
            let mut pt = p.clone();
            if !uw.threshold_windows.is_empty() {
                let w = uw.threshold_windows[k % uw.threshold_windows.len()];
                pt.adaptive_thresh_win_size_min = w;
                pt.adaptive_thresh_win_size_max = w;
            }
            pt
        };
        /// Pixels `≤ t` for every t, and the extent, of an image the threshold views cut.
        struct Cut {
            below: Vec<usize>,
            extent: Extent,
        }
        let cut = |img: &GrayImage| {
            let mut histogram = [0usize; 256];
            for &v in img.as_raw() {
                histogram[usize::from(v)] += 1;
            }
            let below = histogram
                .iter()
                .scan(0, |acc, &h| {
                    *acc += h;
                    Some(*acc)
                })
                .collect();
            Cut {
                below,
                extent: Extent::of(img),
            }
        };
        let full = cut(gray);
        let half = if uw.views.iter().any(|v| matches!(v, View::HalfThreshold(_))) {
            underwater::half_size(gray).map(|h| {
                let c = cut(&h);
                (h, c)
            })
        } else {
            None
        };
        // (view, light_border) pairs; thresholds that give the binary image of an earlier one
        // are left out (same detections, one vote).
        let mut jobs: Vec<(usize, bool)> = Vec::new();
        let (mut seen_full, mut seen_half): (Vec<usize>, Vec<usize>) = (Vec::new(), Vec::new());
        for (k, v) in uw.views.iter().enumerate() {
            let (t, img, c, seen) = match *v {
                View::Threshold(t) => (t, gray, &full, &mut seen_full),
                View::HalfThreshold(t) => match &half {
                    Some((h, c)) => (t, h, c, &mut seen_half),
                    None => continue,
                },
                _ => {
                    jobs.push((k, false));
                    jobs.push((k, true));
                    continue;
                }
            };
            let n = c.below[usize::from(t)];
            if n == 0 || n == img.as_raw().len() || seen.contains(&n) {
                continue;
            }
            seen.push(n);
            jobs.push((k, false));
            jobs.push((k, true));
        }
        let clahe = if uw.views.contains(&View::Clahe) {
            let c = preprocess::clahe(gray, &preprocess::ClaheParams::default())?;
            Some(preprocess::box_blur(
                &c,
                &preprocess::BlurParams::default(),
            )?)
        } else {
            None
        };
        let per_view = par_map(jobs, |(k, light)| -> Result<Vec<ViewMarker>, Error> {
            let detection = match uw.views[k] {
                View::Gray | View::Clahe => {
                    let base = if uw.views[k] == View::Gray {
                        gray
                    } else {
                        clahe.as_ref().unwrap_or(gray)
                    };
                    if light {
                        self.detect_markers_in(&preprocess::invert(base), None, &p)?
                    } else {
                        self.detect_markers_in(base, None, &p)?
                    }
                }
                // The inverse threshold makes light-bordered markers dark-bordered.
                View::Threshold(t) => {
                    let pt = threshold_params(k);
                    self.detect_at_threshold(gray, t, false, &full.extent, !light, &pt)?
                }
                View::HalfThreshold(t) => {
                    let pt = threshold_params(k);
                    let Some((h, c)) = &half else {
                        return Ok(Vec::new());
                    };
                    let mut d = self.detect_at_threshold(h, t, false, &c.extent, !light, &pt)?;
                    // Half-size pixel centres: x_full = 2·x_half + 0.5.
                    for m in &mut d.markers {
                        for q in &mut m.corners {
                            q[0] = 2.0 * q[0] + 0.5;
                            q[1] = 2.0 * q[1] + 0.5;
                        }
                    }
                    d
                }
            };
            Ok(detection
                .markers
                .into_iter()
                .map(|marker| ViewMarker {
                    view: k,
                    light_border: light,
                    marker,
                })
                .collect())
        });
        let mut detections = Vec::new();
        for v in per_view {
            detections.extend(v?);
        }
        let places = underwater::fuse::fuse(&detections, &uw.fuse);
        let (mut accepted, rejected) = underwater::accept(gray, &self.dictionary, places, uw);
        if subpix {
            let sp = subpix_params(&self.params);
            let n = self.dictionary.marker_size() as i32;
            for a in &mut accepted {
                refine::refine_marker_subpix(gray, &mut a.place.corners, n, &sp)?;
            }
        }
        Ok(UnderwaterResult {
            detection: Detection {
                markers: underwater::markers(&accepted),
                rejected: Vec::new(),
                threshold: None,
            },
            detections,
            accepted,
            rejected,
        })
    }

    /// The iterative method with every threshold's result: for t = 0, 5, …, 255, inverse binary
    /// threshold at t, 3×3 box blur, detect; the chosen t per [`Select`].
    ///
    /// Thresholds that give the same binary image (no pixel value in `(t', t]`) share one
    /// detection, and one that gives a constant image (every pixel `≤ t` or every pixel `> t`)
    /// none when that result is known to be empty (see `detect_at_threshold`).
    pub fn detect_iterative(&self, gray: &GrayImage) -> Result<IterativeResult, Error> {
        let thresholds: Vec<u8> = method::ITERATIVE_THRESHOLDS.to_vec();
        let mut histogram = [0usize; 256];
        for &v in gray.as_raw() {
            histogram[usize::from(v)] += 1;
        }
        // The binary image at t is {v ≤ t}: it changes from one threshold to the next only if
        // some pixel lies in between.
        let below = |t: u8| histogram[..=usize::from(t)].iter().sum::<usize>();
        let total = gray.as_raw().len();
        let mut first_of_class: Vec<usize> = Vec::with_capacity(thresholds.len());
        let mut class_of: Vec<usize> = Vec::with_capacity(thresholds.len());
        for (i, &t) in thresholds.iter().enumerate() {
            let same_as_previous = i > 0 && below(t) == below(thresholds[i - 1]);
            if !same_as_previous {
                first_of_class.push(i);
            }
            class_of.push(first_of_class.len() - 1);
        }
        let extent = Extent::of(gray);
        let results = par_map(first_of_class.clone(), |i| {
            let t = thresholds[i];
            let n = below(t);
            self.detect_at_threshold(gray, t, n == 0 || n == total, &extent, false, &self.params)
        });
        let results: Vec<Detection> = results.into_iter().collect::<Result<_, _>>()?;
        let runs: Vec<Detection> = class_of.iter().map(|&c| results[c].clone()).collect();
        let counts: Vec<usize> = runs.iter().map(|d| d.markers.len()).collect();
        let index = method::select_index(&counts, self.select).unwrap_or(0);
        let mut detection = runs[index].clone();
        detection.threshold = Some(thresholds[index]);
        Ok(IterativeResult {
            thresholds,
            counts,
            runs,
            index,
            detection,
        })
    }

    /// The detection on `blur(threshold(gray, t, BINARY_INV), 3×3)`; `binary_constant` says that
    /// the thresholded image has one value.
    ///
    /// A constant image (a constant thresholded image blurs to one): every adaptive-threshold
    /// mean equals the pixel, so with C >= 1 (`src - mean > -C` never holds for BINARY_INV) no
    /// pixel is foreground, no contour, no candidate: exactly OpenCV's (empty) result without
    /// running the pipeline.
    ///
    /// Only the part of the image where the thresholded image is not constant is searched for
    /// candidates (see [`Extent::search_window`]); the result is the same.
    ///
    /// With `complement`, the image searched is `255 −` that image (`blur(threshold(gray, t,
    /// BINARY))`: the box blur's rounding is symmetric, since a sum of nine values never ends in
    /// a half), the other polarity; the same reasoning holds for it.
    fn detect_at_threshold(
        &self,
        gray: &GrayImage,
        t: u8,
        binary_constant: bool,
        extent: &Extent,
        complement: bool,
        params: &DetectorParameters,
    ) -> Result<Detection, Error> {
        let empty_if_constant =
            params.adaptive_thresh_constant >= 1.0 && !params.use_aruco3_detection;
        if binary_constant && empty_if_constant {
            return Ok(Detection::default());
        }
        let mut bytes = self.images.take();
        preprocess::inverse_threshold_blur_into(gray, t, &mut bytes);
        if complement {
            for v in &mut bytes {
                *v = 255 - *v;
            }
        }
        let blurred = preprocess::image_from_vec(gray.width(), gray.height(), bytes);
        let result = if empty_if_constant && is_constant(&blurred) {
            Ok(Detection::default())
        } else {
            let window = if empty_if_constant {
                extent.search_window(t, largest_window(params))
            } else {
                None
            };
            self.detect_markers_in(&blurred, window, params)
        };
        let bytes = blurred.into_raw();
        self.images.put(bytes);
        result
    }

    /// `ArucoDetector::detectMarkers` on `gray` as it is (no pre-processing method).
    pub fn detect_markers(&self, gray: &GrayImage) -> Result<Detection, Error> {
        self.detect_markers_in(gray, None, &self.params)
    }

    /// [`detect_markers`](Self::detect_markers), with the candidate search (adaptive threshold
    /// and contours) limited to `window` when the caller knows that every adaptive-threshold
    /// window centred outside it, and every window touching its edge, is constant: then the
    /// thresholded images are zero outside it and identical inside it, and so are the contours
    /// (translated) and everything after them.
    fn detect_markers_in(
        &self,
        gray: &GrayImage,
        window: Option<Rect>,
        params: &DetectorParameters,
    ) -> Result<Detection, Error> {
        if gray.width() == 0 || gray.height() == 0 {
            return Err(Error::InvalidArgument("the image is empty".into()));
        }
        let mut p = params.clone();
        // detectMarkers' own adjustments of its parameters.
        if !p.use_aruco3_detection {
            p.min_marker_length_ratio_original_img = 0.0;
            p.min_side_length_canonical_img = 0;
        } else {
            // Aruco3 always refines with cornerSubPix on the pyramid.
            p.corner_refinement_method = CornerRefineMethod::Subpix;
        }
        let n = self.dictionary.marker_size();

        // Aruco3: segmentation image and pyramid.
        let (segmentation, pyramid, plan) = if p.use_aruco3_detection {
            let plan = pyramid::aruco3_plan(
                gray.width(),
                gray.height(),
                p.min_side_length_canonical_img,
                p.min_marker_length_ratio_original_img,
            )?;
            if plan.num_levels < 0 {
                return Err(Error::InvalidArgument(format!(
                    "Aruco3 needs an image of at least (minSideLengthCanonicalImg/2)² pixels to build its pyramid ({}x{} gives {} levels)",
                    gray.width(),
                    gray.height(),
                    plan.num_levels
                )));
            }
            let levels = pyramid::build_pyramid(gray, plan.num_levels as usize)?;
            let seg = if plan.fxfy != 1.0 {
                let (w, h) = plan.segmentation_size;
                Some(pyramid::resize_linear(gray, w, h)?)
            } else {
                None
            };
            (seg, levels, Some(plan))
        } else {
            (None, Vec::new(), None)
        };
        let grey = segmentation.as_ref().unwrap_or(gray);

        // Candidates at each adaptive-threshold scale, joined in scale order.
        let n_scales = ((p.adaptive_thresh_win_size_max - p.adaptive_thresh_win_size_min)
            / p.adaptive_thresh_win_size_step
            + 1) as usize;
        let filter = QuadFilter {
            min_perimeter_rate: p.min_marker_perimeter_rate,
            max_perimeter_rate: p.max_marker_perimeter_rate,
            accuracy_rate: p.polygonal_approx_accuracy_rate,
            min_corner_distance_rate: p.min_corner_distance_rate,
            min_size: p.min_side_length_canonical_img,
        };
        let scales: Vec<i32> = (0..n_scales)
            .map(|i| p.adaptive_thresh_win_size_min + i as i32 * p.adaptive_thresh_win_size_step)
            .collect();
        let (gw, gh) = grey.dimensions();
        let (min_len, max_len) = filter.length_limits(gw, gh);
        // The searched part of the image (Aruco3 searches a resized image: never limited),
        // read in place (no copy of the window).
        let window = window.filter(|_| segmentation.is_none() && !p.use_aruco3_detection);
        let (search, (ox, oy)) = match window
            .and_then(|r| preprocess::GrayView::window(grey, r.x, r.y, r.w, r.h).map(|v| (v, r)))
        {
            Some((v, r)) => (v, (r.x as i32, r.y as i32)),
            None => (preprocess::GrayView::of(grey), (0, 0)),
        };
        let (sw, sh) = (search.width() as u32, search.height() as u32);
        let source_id = NEXT_SOURCE_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let per_scale = par_map(scales, |win| -> Result<Vec<Candidate>, Error> {
            // _threshold: an even window is made odd.
            let win = if win % 2 == 0 { win + 1 } else { win };
            let params = AdaptiveThresholdParams {
                block_size: win as u32,
                c: p.adaptive_thresh_constant,
                inverse: true,
            };
            self.scratch.with(|s| {
                // The thresholded image goes straight into the contour finder's label buffer.
                let labels = s.finder.padded_buffer(sw, sh)?;
                let stride = sw as usize + 2;
                preprocess::adaptive_threshold_into(
                    search,
                    &params,
                    &mut labels[stride + 1..],
                    stride,
                    &mut s.adaptive,
                    // Every scale thresholds the same `search` pixels: they share its row classes.
                    Some(source_id),
                )?;
                // Each kept contour is tested as soon as it is traced (no stored contour list:
                // less memory, and its points are still in cache); tracing order is the
                // reverse of OpenCV's, so the quads are reversed afterwards. Every test on a
                // quad depends on coordinate differences and the full image's size only, so
                // quads found in the window are translated afterwards.
                let mut quads = Vec::new();
                let mut failed = None;
                let approx = &mut s.approx;
                s.finder.visit_written(min_len, max_len, |points| {
                    if failed.is_none()
                        && let Err(e) = candidates::quad_from_contour(
                            points,
                            (gw, gh),
                            &filter,
                            approx,
                            &mut quads,
                        )
                    {
                        failed = Some(e);
                    }
                })?;
                if let Some(e) = failed {
                    return Err(e);
                }
                quads.reverse();
                if (ox, oy) != (0, 0) {
                    for q in &mut quads {
                        q.translate(ox, oy);
                    }
                }
                Ok(quads)
            })
        });
        let mut all = Vec::new();
        for c in per_scale {
            all.extend(c?);
        }
        for c in &mut all {
            candidates::reorder_corners(&mut c.corners);
        }

        // Grouping (filterTooCloseCandidates) on the segmentation image's size.
        let group = GroupParams {
            min_marker_distance_rate: p.min_marker_distance_rate,
            min_distance_to_border: p.min_distance_to_border,
            min_group_distance: p.min_group_distance,
            marker_border_bits: p.marker_border_bits,
            detect_inverted_marker: p.detect_inverted_marker,
        };
        let mut selected =
            candidates::group_candidates(all, (grey.width(), grey.height()), n, &group);

        // Identification.
        let bit_params = BitParams {
            marker_border_bits: p.marker_border_bits as u32,
            perspective_remove_pixel_per_cell: p.perspective_remove_pixel_per_cell as u32,
            perspective_remove_ignored_margin_per_cell: p
                .perspective_remove_ignored_margin_per_cell,
            min_otsu_std_dev: p.min_otsu_std_dev,
            max_erroneous_bits_in_border_rate: p.max_erroneous_bits_in_border_rate,
            valid_bit_id_threshold: p.valid_bit_id_threshold,
            error_correction_rate: p.error_correction_rate,
            detect_inverted_marker: p.detect_inverted_marker,
        };
        let level_widths: Vec<u32> = pyramid.iter().map(|l| l.width()).collect();
        let identified = identify_candidates(&mut selected, |corners, contour_len| {
            let (img, scale) = if p.use_aruco3_detection {
                let level = pyramid::optimal_pyramid_level(
                    &level_widths,
                    grey.width(),
                    contour_len as i32,
                    p.min_side_length_canonical_img * 4,
                );
                let img = &pyramid[level];
                (img, img.width() as f32 / grey.width() as f32)
            } else {
                (grey, 1.0f32)
            };
            bits::identify_candidate(img, corners, &self.dictionary, &bit_params, scale)
        })?;

        let mut markers: Vec<(u32, [[f32; 2]; 4], usize)> = Vec::new();
        let mut rejected = Vec::new();
        for (i, result) in identified.into_iter().enumerate() {
            match result {
                Some(id) => markers.push((id.id as u32, id.corners, i)),
                None => rejected.push(selected[i].candidate.corners),
            }
        }

        // Corner refinement.
        match p.corner_refinement_method {
            CornerRefineMethod::Subpix => {
                let sp = subpix_params(&p);
                let refined = par_map(
                    markers.iter().map(|m| m.1).collect(),
                    |mut c| -> Result<_, Error> {
                        if let Some(plan) = &plan {
                            let closest = plan.closest_level.max(0) as usize;
                            let scale_init = pyramid[closest.min(pyramid.len() - 1)].width() as f32
                                / grey.width() as f32;
                            refine::refine_marker_subpix_pyramid(
                                &pyramid, closest, scale_init, &mut c, &sp,
                            )?;
                        } else {
                            refine::refine_marker_subpix(grey, &mut c, n as i32, &sp)?;
                        }
                        Ok(c)
                    },
                );
                for (m, c) in markers.iter_mut().zip(refined) {
                    m.1 = c?;
                }
            }
            CornerRefineMethod::Contour => {
                let refined = par_map(
                    markers.iter().map(|m| (m.1, m.2)).collect(),
                    |(mut c, i)| -> Result<_, Error> {
                        refine::refine_candidate_lines(&selected[i].candidate.contour, &mut c)?;
                        Ok(c)
                    },
                );
                for (m, c) in markers.iter_mut().zip(refined) {
                    m.1 = c?;
                }
            }
            CornerRefineMethod::None => {}
        }
        Ok(Detection {
            markers: markers
                .into_iter()
                .map(|(id, corners, _)| Marker { id, corners })
                .collect(),
            rejected,
            threshold: None,
        })
    }
}

/// The cornerSubPix settings of `p`.
fn subpix_params(p: &DetectorParameters) -> SubpixParams {
    SubpixParams {
        corner_refinement_win_size: p.corner_refinement_win_size,
        relative_corner_refinment_win_size: p.relative_corner_refinment_win_size,
        corner_refinement_max_iterations: p.corner_refinement_max_iterations,
        corner_refinement_min_accuracy: p.corner_refinement_min_accuracy,
        marker_border_bits: p.marker_border_bits,
    }
}

/// The `underwater` method's result with what led to it.
#[derive(Debug, Clone)]
pub struct UnderwaterResult {
    /// The accepted markers (`rejected` is empty, `threshold` `None`).
    pub detection: Detection,
    /// Every marker every view decoded.
    pub detections: Vec<ViewMarker>,
    /// The accepted places with their votes and evidence.
    pub accepted: Vec<underwater::Accepted>,
    /// The places dropped, with the reason.
    pub rejected: Vec<underwater::Rejected>,
}

/// The largest (odd) adaptive-threshold window the parameters give.
fn largest_window(p: &DetectorParameters) -> u32 {
    let steps = (p.adaptive_thresh_win_size_max - p.adaptive_thresh_win_size_min)
        / p.adaptive_thresh_win_size_step;
    let win = p.adaptive_thresh_win_size_min + steps * p.adaptive_thresh_win_size_step;
    (win | 1).max(1) as u32
}

/// The iterative method's per-threshold results.
#[derive(Debug, Clone)]
pub struct IterativeResult {
    /// The thresholds tried: 0, 5, …, 255.
    pub thresholds: Vec<u8>,
    /// Markers found at each threshold.
    pub counts: Vec<usize>,
    /// The detection at each threshold.
    pub runs: Vec<Detection>,
    /// Index of the chosen threshold.
    pub index: usize,
    /// The chosen detection, with its `threshold` set.
    pub detection: Detection,
}

/// A rectangle of pixels: columns `x .. x + w`, rows `y .. y + h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    x: u32,
    y: u32,
    w: u32,
    h: u32,
}

/// Per-row and per-column minimum and maximum of a gray image: for any threshold `t` they give
/// the bounding box of the pixels `≤ t` (rows whose minimum is `≤ t`, likewise columns) and of
/// the pixels `> t`, in `O(w + h)`.
struct Extent {
    row_min: Vec<u8>,
    row_max: Vec<u8>,
    col_min: Vec<u8>,
    col_max: Vec<u8>,
}

impl Extent {
    fn of(gray: &GrayImage) -> Self {
        let (w, h) = (gray.width() as usize, gray.height() as usize);
        let mut e = Extent {
            row_min: Vec::with_capacity(h),
            row_max: Vec::with_capacity(h),
            col_min: vec![u8::MAX; w],
            col_max: vec![0; w],
        };
        if w == 0 {
            return e;
        }
        for row in gray.as_raw().chunks_exact(w) {
            let (mut lo, mut hi) = (u8::MAX, 0u8);
            for ((&v, cmin), cmax) in row.iter().zip(&mut e.col_min).zip(&mut e.col_max) {
                lo = lo.min(v);
                hi = hi.max(v);
                *cmin = (*cmin).min(v);
                *cmax = (*cmax).max(v);
            }
            e.row_min.push(lo);
            e.row_max.push(hi);
        }
        e
    }

    /// The bounding box (first, last) of the indices where `hit` holds.
    fn span(values: &[u8], hit: impl Fn(u8) -> bool) -> Option<(usize, usize)> {
        let first = values.iter().position(|&v| hit(v))?;
        let last = values.iter().rposition(|&v| hit(v))?;
        Some((first, last))
    }

    /// The part of the image that the candidate search at threshold `t` must cover, for
    /// adaptive-threshold windows up to `largest_window` pixels wide, or `None` for all of it.
    ///
    /// The image searched is `blur₃ₓ₃(threshold(gray, t))`. Outside the bounding box `B` of
    /// one class of thresholded pixels (`≤ t` or `> t`; the smaller box is taken) the
    /// thresholded image is the other value, so the blurred image is constant outside `B`
    /// grown by 1, every adaptive-threshold window centred farther than `1 + r` from `B`
    /// (`r` = half the window) is constant and — with `adaptiveThreshConstant ≥ 1` — gives
    /// background. The window `B` grown by `2 + r` therefore holds all the foreground, and
    /// its edge pixels are constant, so replicating them (the adaptive threshold's border
    /// rule) reads the same values as the image beyond: the thresholded window is exactly the
    /// thresholded image's part, and the contours are the same (translated), found in the same
    /// raster order.
    fn search_window(&self, t: u8, largest_window: u32) -> Option<Rect> {
        let (w, h) = (self.col_min.len(), self.row_min.len());
        if w == 0 || h == 0 {
            return None;
        }
        let boxes = [
            Self::span(&self.row_min, |v| v <= t).zip(Self::span(&self.col_min, |v| v <= t)),
            Self::span(&self.row_max, |v| v > t).zip(Self::span(&self.col_max, |v| v > t)),
        ];
        let area =
            |((y0, y1), (x0, x1)): ((usize, usize), (usize, usize))| (y1 - y0 + 1) * (x1 - x0 + 1);
        let ((y0, y1), (x0, x1)) = boxes.into_iter().flatten().min_by_key(|&b| area(b))?;
        let grow = 2 + largest_window as usize / 2;
        let (x0, y0) = (x0.saturating_sub(grow), y0.saturating_sub(grow));
        let (x1, y1) = ((x1 + grow).min(w - 1), (y1 + grow).min(h - 1));
        let r = Rect {
            x: x0 as u32,
            y: y0 as u32,
            w: (x1 - x0 + 1) as u32,
            h: (y1 - y0 + 1) as u32,
        };
        // Searching a window almost as large as the image saves less than the crop costs.
        if (r.w as usize) * (r.h as usize) * 10 > w * h * 9 {
            None
        } else {
            Some(r)
        }
    }
}

fn is_constant(image: &GrayImage) -> bool {
    let raw = image.as_raw();
    raw.first().is_none_or(|&v| raw.iter().all(|&x| x == v))
}

/// `identifyCandidates`: candidates are decoded depth level by depth level (innermost first);
/// when a candidate decodes, its enclosing candidates are counted as visited, and decoding stops
/// as soon as every candidate is decoded or visited, so the outlines around a found marker are
/// usually not decoded (they are reported as rejected). A candidate that does not decode is
/// retried with its group's alternative outlines; the first that decodes replaces it.
///
/// `decode(corners, contour_len)` decodes one outline, `contour_len` being the length of the
/// selected candidate's contour (also for its alternatives). Returns per selected candidate the
/// identified marker (corners already rotated to the marker's top-left) or `None`.
fn identify_candidates(
    selected: &mut [SelectedCandidate],
    decode: impl Fn(&[[f32; 2]; 4], usize) -> Result<Option<bits::Identified>, Error> + Sync + Send,
) -> Result<Vec<Option<bits::Identified>>, Error> {
    let n = selected.len();
    let max_depth = selected.iter().map(|c| c.depth).max().unwrap_or(0);
    let mut depths: Vec<Vec<usize>> = vec![Vec::new(); max_depth + 1];
    for (i, c) in selected.iter().enumerate() {
        depths[c.depth].push(i);
    }
    let mut result: Vec<Option<bits::Identified>> = vec![None; n];
    let mut was = vec![false; n];
    let mut counter = 0usize;
    let mut depth = 0usize;
    while counter < n && depth <= max_depth {
        let level = &depths[depth];
        let decoded = {
            let sel: &[SelectedCandidate] = selected;
            par_map(
                level.clone(),
                |v| -> Result<(Option<bits::Identified>, Option<usize>), Error> {
                    let c = &sel[v];
                    // The image (Aruco3 pyramid level) is chosen from the candidate's own contour and
                    // kept for its alternatives, as OpenCV does.
                    let len = c.candidate.contour.len();
                    if let Some(found) = decode(&c.candidate.corners, len)? {
                        return Ok((Some(found), None));
                    }
                    for (k, alt) in c.close.iter().enumerate() {
                        if let Some(found) = decode(&alt.corners, len)? {
                            return Ok((Some(found), Some(k)));
                        }
                    }
                    Ok((None, None))
                },
            )
        };
        for (&v, d) in level.iter().zip(decoded) {
            let (found, alternative) = d?;
            was[v] = true;
            if let Some(k) = alternative {
                selected[v].candidate = selected[v].close[k].clone();
            }
            result[v] = found;
        }
        for &v in level {
            if result[v].is_some() {
                let mut parent = selected[v].parent;
                while let Some(p) = parent {
                    if !was[p] {
                        was[p] = true;
                        counter += 1;
                    }
                    parent = selected[p].parent;
                }
            }
            counter += 1;
        }
        depth += 1;
    }
    Ok(result)
}
