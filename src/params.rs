//! `DetectorParameters`: every field of OpenCV 4.14's `cv::aruco::DetectorParameters`, with
//! OpenCV's defaults and OpenCV's C++ types (several are `float` in C++ and are kept as `f32`
//! so that comparisons and products round exactly as OpenCV's do).
//!
//! Fields can be set by OpenCV's own (camelCase) names with [`DetectorParameters::set`], and read
//! from the YAML / JSON that `DetectorParameters::writeDetectorParameters` writes with
//! [`DetectorParameters::read_opencv_file`].

use crate::Error;
use crate::filestorage::{self, Node};

/// Corner refinement method (`cv::aruco::CornerRefineMethod`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CornerRefineMethod {
    /// `CORNER_REFINE_NONE` (0): the integer contour corners.
    #[default]
    None,
    /// `CORNER_REFINE_SUBPIX` (1): `cornerSubPix` on the gray image.
    Subpix,
    /// `CORNER_REFINE_CONTOUR` (2): lines fitted to the contour's sides, intersected.
    Contour,
}

impl CornerRefineMethod {
    /// OpenCV's integer value.
    pub fn opencv_value(self) -> i32 {
        match self {
            CornerRefineMethod::None => 0,
            CornerRefineMethod::Subpix => 1,
            CornerRefineMethod::Contour => 2,
        }
    }

    /// From OpenCV's integer value; `CORNER_REFINE_APRILTAG` (3) is not supported.
    pub fn from_opencv_value(v: i64) -> Result<Self, Error> {
        match v {
            0 => Ok(CornerRefineMethod::None),
            1 => Ok(CornerRefineMethod::Subpix),
            2 => Ok(CornerRefineMethod::Contour),
            3 => Err(Error::InvalidArgument(
                "cornerRefinementMethod 3 (CORNER_REFINE_APRILTAG) is not supported; use 0 (none), 1 (subpix) or 2 (contour)".into(),
            )),
            _ => Err(Error::InvalidArgument(format!(
                "cornerRefinementMethod must be 0 (none), 1 (subpix) or 2 (contour), got {v}"
            ))),
        }
    }

    /// From a name (`none`, `subpix`, `contour`, or OpenCV's `CORNER_REFINE_*`), or a number.
    pub fn parse(s: &str) -> Result<Self, Error> {
        let l = s.trim().to_ascii_lowercase();
        let l = l.strip_prefix("corner_refine_").unwrap_or(&l);
        match l {
            "none" => Ok(CornerRefineMethod::None),
            "subpix" => Ok(CornerRefineMethod::Subpix),
            "contour" => Ok(CornerRefineMethod::Contour),
            _ => match l.parse::<i64>() {
                Ok(v) => Self::from_opencv_value(v),
                Err(_) => Err(Error::InvalidArgument(format!(
                    "unknown corner refinement `{s}`: expected none, subpix or contour"
                ))),
            },
        }
    }
}

/// OpenCV 4.14's `cv::aruco::DetectorParameters`. Field names are OpenCV's in snake case; the
/// doc of each field gives OpenCV's name and default.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorParameters {
    /// `adaptiveThreshWinSizeMin` = 3: smallest adaptive-threshold window.
    pub adaptive_thresh_win_size_min: i32,
    /// `adaptiveThreshWinSizeMax` = 23: largest adaptive-threshold window.
    pub adaptive_thresh_win_size_max: i32,
    /// `adaptiveThreshWinSizeStep` = 10: window size step.
    pub adaptive_thresh_win_size_step: i32,
    /// `adaptiveThreshConstant` = 7: constant subtracted from the local mean.
    pub adaptive_thresh_constant: f64,
    /// `minMarkerPerimeterRate` = 0.03: minimum contour length, relative to the image's larger side.
    pub min_marker_perimeter_rate: f64,
    /// `maxMarkerPerimeterRate` = 4: maximum contour length, relative to the larger side.
    pub max_marker_perimeter_rate: f64,
    /// `polygonalApproxAccuracyRate` = 0.03: `approxPolyDP` epsilon relative to the contour length.
    pub polygonal_approx_accuracy_rate: f64,
    /// `minCornerDistanceRate` = 0.05: minimum side, relative to the contour length.
    pub min_corner_distance_rate: f64,
    /// `minDistanceToBorder` = 3: minimum distance of any corner to the image border (pixels).
    pub min_distance_to_border: i32,
    /// `minMarkerDistanceRate` = 0.125: candidates closer than this (relative to the perimeter)
    /// are grouped.
    pub min_marker_distance_rate: f64,
    /// `minGroupDistance` = 0.21 (float): within a group, outlines farther apart than this many
    /// module sizes are kept as alternatives.
    pub min_group_distance: f32,
    /// `cornerRefinementMethod` = NONE.
    pub corner_refinement_method: CornerRefineMethod,
    /// `cornerRefinementWinSize` = 5: maximum window half-size for SUBPIX.
    pub corner_refinement_win_size: i32,
    /// `relativeCornerRefinmentWinSize` = 0.3 (float; OpenCV's spelling): SUBPIX window relative
    /// to the module size.
    pub relative_corner_refinment_win_size: f32,
    /// `cornerRefinementMaxIterations` = 30.
    pub corner_refinement_max_iterations: i32,
    /// `cornerRefinementMinAccuracy` = 0.1.
    pub corner_refinement_min_accuracy: f64,
    /// `markerBorderBits` = 1: width of the marker border in cells.
    pub marker_border_bits: i32,
    /// `perspectiveRemovePixelPerCell` = 4: pixels per cell of the canonical marker image.
    pub perspective_remove_pixel_per_cell: i32,
    /// `perspectiveRemoveIgnoredMarginPerCell` = 0.13: margin of each cell that is not counted.
    pub perspective_remove_ignored_margin_per_cell: f64,
    /// `maxErroneousBitsInBorderRate` = 0.35: tolerated wrong border cells, relative to n².
    pub max_erroneous_bits_in_border_rate: f64,
    /// `minOtsuStdDev` = 5: below this standard deviation the canonical image is all one colour.
    pub min_otsu_std_dev: f64,
    /// `errorCorrectionRate` = 0.6: share of `maxCorrectionBits` used.
    pub error_correction_rate: f64,
    /// `aprilTagQuadDecimate` = 0 (only for CORNER_REFINE_APRILTAG, which seamark does not offer).
    pub april_tag_quad_decimate: f32,
    /// `aprilTagQuadSigma` = 0 (APRILTAG only).
    pub april_tag_quad_sigma: f32,
    /// `aprilTagMinClusterPixels` = 5 (APRILTAG only).
    pub april_tag_min_cluster_pixels: i32,
    /// `aprilTagMaxNmaxima` = 10 (APRILTAG only).
    pub april_tag_max_nmaxima: i32,
    /// `aprilTagCriticalRad` = 10° in radians (APRILTAG only).
    pub april_tag_critical_rad: f32,
    /// `aprilTagMaxLineFitMse` = 10 (APRILTAG only).
    pub april_tag_max_line_fit_mse: f32,
    /// `aprilTagMinWhiteBlackDiff` = 5 (APRILTAG only).
    pub april_tag_min_white_black_diff: i32,
    /// `aprilTagDeglitch` = 0 (APRILTAG only).
    pub april_tag_deglitch: i32,
    /// `detectInvertedMarker` = false: also accept white-bordered (inverted) markers.
    pub detect_inverted_marker: bool,
    /// `useAruco3Detection` = false: search candidates on a downscaled image (Aruco3).
    pub use_aruco3_detection: bool,
    /// `minSideLengthCanonicalImg` = 32 (Aruco3).
    pub min_side_length_canonical_img: i32,
    /// `minMarkerLengthRatioOriginalImg` = 0 (float; Aruco3).
    pub min_marker_length_ratio_original_img: f32,
    /// `validBitIdThreshold` = 0.49 (float): a cell is white above this share of white pixels.
    pub valid_bit_id_threshold: f32,
}

impl Default for DetectorParameters {
    fn default() -> Self {
        DetectorParameters {
            adaptive_thresh_win_size_min: 3,
            adaptive_thresh_win_size_max: 23,
            adaptive_thresh_win_size_step: 10,
            adaptive_thresh_constant: 7.0,
            min_marker_perimeter_rate: 0.03,
            max_marker_perimeter_rate: 4.0,
            polygonal_approx_accuracy_rate: 0.03,
            min_corner_distance_rate: 0.05,
            min_distance_to_border: 3,
            min_marker_distance_rate: 0.125,
            min_group_distance: 0.21,
            corner_refinement_method: CornerRefineMethod::None,
            corner_refinement_win_size: 5,
            relative_corner_refinment_win_size: 0.3,
            corner_refinement_max_iterations: 30,
            corner_refinement_min_accuracy: 0.1,
            marker_border_bits: 1,
            perspective_remove_pixel_per_cell: 4,
            perspective_remove_ignored_margin_per_cell: 0.13,
            max_erroneous_bits_in_border_rate: 0.35,
            min_otsu_std_dev: 5.0,
            error_correction_rate: 0.6,
            april_tag_quad_decimate: 0.0,
            april_tag_quad_sigma: 0.0,
            april_tag_min_cluster_pixels: 5,
            april_tag_max_nmaxima: 10,
            april_tag_critical_rad: (10.0 * std::f64::consts::PI / 180.0) as f32,
            april_tag_max_line_fit_mse: 10.0,
            april_tag_min_white_black_diff: 5,
            april_tag_deglitch: 0,
            detect_inverted_marker: false,
            use_aruco3_detection: false,
            min_side_length_canonical_img: 32,
            min_marker_length_ratio_original_img: 0.0,
            valid_bit_id_threshold: 0.49,
        }
    }
}

/// A field's value as text, parsed with the field's C++ type.
fn parse_i32(name: &str, v: &str) -> Result<i32, Error> {
    let t = v.trim();
    t.parse::<i32>()
        .or_else(|_| {
            // OpenCV writes integers as integers, but accept 3.0 (exactly integral) too.
            t.parse::<f64>()
                .ok()
                .filter(|f| f.fract() == 0.0 && f.abs() <= i32::MAX as f64)
                .map(|f| f as i32)
                .ok_or(())
        })
        .map_err(|_| Error::InvalidArgument(format!("{name}: expected an integer, got `{v}`")))
}

fn parse_f64(name: &str, v: &str) -> Result<f64, Error> {
    let t = v.trim();
    let f: f64 = t
        .parse()
        .map_err(|_| Error::InvalidArgument(format!("{name}: expected a number, got `{v}`")))?;
    if !f.is_finite() {
        return Err(Error::InvalidArgument(format!(
            "{name}: expected a finite number, got `{v}`"
        )));
    }
    Ok(f)
}

fn parse_bool(name: &str, v: &str) -> Result<bool, Error> {
    match v.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "yes" | "on" => Ok(true),
        "0" | "false" | "no" | "off" => Ok(false),
        _ => Err(Error::InvalidArgument(format!(
            "{name}: expected true/false or 1/0, got `{v}`"
        ))),
    }
}

/// A parameter's value with its C++ type ([`DetectorParameters::get_value`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// `int` fields and `cornerRefinementMethod` (OpenCV's enum value).
    Int(i32),
    /// `double` and `float` fields.
    Float(f64),
    /// `bool` fields.
    Bool(bool),
}

impl ParamValue {
    fn to_i32(self, name: &str) -> Result<i32, Error> {
        match self {
            ParamValue::Int(v) => Ok(v),
            ParamValue::Bool(b) => Ok(i32::from(b)),
            ParamValue::Float(f) => Err(Error::InvalidArgument(format!(
                "{name}: expected an integer, got {f}"
            ))),
        }
    }

    fn to_f64(self, name: &str) -> Result<f64, Error> {
        let f = match self {
            ParamValue::Int(v) => f64::from(v),
            ParamValue::Bool(b) => f64::from(u8::from(b)),
            ParamValue::Float(f) => f,
        };
        if f.is_finite() {
            Ok(f)
        } else {
            Err(Error::InvalidArgument(format!(
                "{name}: expected a finite number, got {f}"
            )))
        }
    }

    fn to_bool(self, name: &str) -> Result<bool, Error> {
        match self {
            ParamValue::Bool(b) => Ok(b),
            ParamValue::Int(0) => Ok(false),
            ParamValue::Int(1) => Ok(true),
            other => Err(Error::InvalidArgument(format!(
                "{name}: expected true/false or 1/0, got {other:?}"
            ))),
        }
    }
}

macro_rules! fields {
    ($($opencv:literal => $field:ident : $kind:ident),* $(,)?) => {
        impl DetectorParameters {
            /// OpenCV's names of every field, in OpenCV's declaration order.
            pub const FIELDS: &'static [&'static str] = &[$($opencv),*];

            /// Sets a field by OpenCV's name (`adaptiveThreshConstant`, `detectInvertedMarker`,
            /// ...) from text. Unknown names and values that do not parse as the field's type
            /// are errors; ranges are checked by [`DetectorParameters::validate`].
            pub fn set(&mut self, name: &str, value: &str) -> Result<(), Error> {
                match name.trim() {
                    $($opencv => { self.$field = fields!(@parse $kind, $opencv, value); Ok(()) })*
                    other => Err(Error::InvalidArgument(format!(
                        "unknown DetectorParameters field `{other}`; fields: {}",
                        Self::FIELDS.join(", ")
                    ))),
                }
            }

            /// The field's current value with its C++ type, for bindings that expose OpenCV's
            /// typed attributes (`cornerRefinementMethod` is OpenCV's integer; `float` fields
            /// widen exactly to `f64`).
            pub fn get_value(&self, name: &str) -> Option<ParamValue> {
                match name {
                    $($opencv => Some(fields!(@value $kind, self.$field)),)*
                    _ => None,
                }
            }

            /// Sets a field by OpenCV's name from a typed value, converting as OpenCV's Python
            /// binding does: an integer or a boolean where a number is expected, a boolean or 0/1
            /// where a boolean is; a number with a fraction where an integer is expected is an
            /// error; `float` fields round to `f32`. Ranges are checked by
            /// [`DetectorParameters::validate`].
            pub fn set_value(&mut self, name: &str, value: ParamValue) -> Result<(), Error> {
                match name {
                    $($opencv => { self.$field = fields!(@from $kind, $opencv, value); Ok(()) })*
                    other => Err(Error::InvalidArgument(format!(
                        "unknown DetectorParameters field `{other}`; fields: {}",
                        Self::FIELDS.join(", ")
                    ))),
                }
            }

            /// The field's current value as text (round-trips through [`DetectorParameters::set`]).
            pub fn get(&self, name: &str) -> Option<String> {
                match name {
                    $($opencv => Some(fields!(@show $kind, self.$field)),)*
                    _ => None,
                }
            }
        }
    };
    (@parse i32, $n:literal, $v:ident) => { parse_i32($n, $v)? };
    (@parse f64, $n:literal, $v:ident) => { parse_f64($n, $v)? };
    (@parse f32, $n:literal, $v:ident) => { parse_f64($n, $v)? as f32 };
    (@parse bool, $n:literal, $v:ident) => { parse_bool($n, $v)? };
    (@parse refine, $n:literal, $v:ident) => { CornerRefineMethod::parse($v)? };
    (@value i32, $e:expr) => { ParamValue::Int($e) };
    (@value f64, $e:expr) => { ParamValue::Float($e) };
    (@value f32, $e:expr) => { ParamValue::Float(f64::from($e)) };
    (@value bool, $e:expr) => { ParamValue::Bool($e) };
    (@value refine, $e:expr) => { ParamValue::Int($e.opencv_value()) };
    (@from i32, $n:literal, $v:ident) => { $v.to_i32($n)? };
    (@from f64, $n:literal, $v:ident) => { $v.to_f64($n)? };
    (@from f32, $n:literal, $v:ident) => { $v.to_f64($n)? as f32 };
    (@from bool, $n:literal, $v:ident) => { $v.to_bool($n)? };
    (@from refine, $n:literal, $v:ident) => {
        CornerRefineMethod::from_opencv_value(i64::from($v.to_i32($n)?))?
    };
    (@show refine, $e:expr) => { $e.opencv_value().to_string() };
    (@show bool, $e:expr) => { ($e as i32).to_string() };
    (@show $k:ident, $e:expr) => { $e.to_string() };
}

fields! {
    "adaptiveThreshWinSizeMin" => adaptive_thresh_win_size_min: i32,
    "adaptiveThreshWinSizeMax" => adaptive_thresh_win_size_max: i32,
    "adaptiveThreshWinSizeStep" => adaptive_thresh_win_size_step: i32,
    "adaptiveThreshConstant" => adaptive_thresh_constant: f64,
    "minMarkerPerimeterRate" => min_marker_perimeter_rate: f64,
    "maxMarkerPerimeterRate" => max_marker_perimeter_rate: f64,
    "polygonalApproxAccuracyRate" => polygonal_approx_accuracy_rate: f64,
    "minCornerDistanceRate" => min_corner_distance_rate: f64,
    "minDistanceToBorder" => min_distance_to_border: i32,
    "minMarkerDistanceRate" => min_marker_distance_rate: f64,
    "minGroupDistance" => min_group_distance: f32,
    "cornerRefinementMethod" => corner_refinement_method: refine,
    "cornerRefinementWinSize" => corner_refinement_win_size: i32,
    "relativeCornerRefinmentWinSize" => relative_corner_refinment_win_size: f32,
    "cornerRefinementMaxIterations" => corner_refinement_max_iterations: i32,
    "cornerRefinementMinAccuracy" => corner_refinement_min_accuracy: f64,
    "markerBorderBits" => marker_border_bits: i32,
    "perspectiveRemovePixelPerCell" => perspective_remove_pixel_per_cell: i32,
    "perspectiveRemoveIgnoredMarginPerCell" => perspective_remove_ignored_margin_per_cell: f64,
    "maxErroneousBitsInBorderRate" => max_erroneous_bits_in_border_rate: f64,
    "minOtsuStdDev" => min_otsu_std_dev: f64,
    "errorCorrectionRate" => error_correction_rate: f64,
    "aprilTagQuadDecimate" => april_tag_quad_decimate: f32,
    "aprilTagQuadSigma" => april_tag_quad_sigma: f32,
    "aprilTagMinClusterPixels" => april_tag_min_cluster_pixels: i32,
    "aprilTagMaxNmaxima" => april_tag_max_nmaxima: i32,
    "aprilTagCriticalRad" => april_tag_critical_rad: f32,
    "aprilTagMaxLineFitMse" => april_tag_max_line_fit_mse: f32,
    "aprilTagMinWhiteBlackDiff" => april_tag_min_white_black_diff: i32,
    "aprilTagDeglitch" => april_tag_deglitch: i32,
    "detectInvertedMarker" => detect_inverted_marker: bool,
    "useAruco3Detection" => use_aruco3_detection: bool,
    "minSideLengthCanonicalImg" => min_side_length_canonical_img: i32,
    "minMarkerLengthRatioOriginalImg" => min_marker_length_ratio_original_img: f32,
    "validBitIdThreshold" => valid_bit_id_threshold: f32,
}

impl DetectorParameters {
    /// Sets a field from a `NAME=VALUE` string (the CLI's `--param`).
    pub fn set_assignment(&mut self, assignment: &str) -> Result<(), Error> {
        let (name, value) = assignment.split_once('=').ok_or_else(|| {
            Error::InvalidArgument(format!("expected NAME=VALUE, got `{assignment}`"))
        })?;
        self.set(name, value)
    }

    /// Reads the YAML or JSON that OpenCV's `DetectorParameters::writeDetectorParameters`
    /// writes (`cv::FileStorage`), with or without an enclosing named mapping. Fields absent from
    /// the file keep their current value (as OpenCV's `readDetectorParameters`); unknown keys are
    /// errors (a misspelt field would otherwise be ignored silently). `source` names the file in
    /// error messages.
    pub fn read_opencv_file(&mut self, text: &str, source: &str) -> Result<(), Error> {
        let root = filestorage::parse(text, source)?;
        let ctx = filestorage::Ctx { file: source };
        let mut map = root
            .as_map()
            .ok_or_else(|| ctx.err("", "expected a mapping of DetectorParameters fields"))?;
        // `writeDetectorParameters(fs, "name")` nests the fields in one named mapping.
        if let [(_, inner)] = map
            && let Some(inner) = inner.as_map()
        {
            map = inner;
        }
        for (key, node) in map {
            let value = match node {
                Node::Scalar { text, .. } => text.clone(),
                other => {
                    return Err(ctx.err(
                        key,
                        format!("expected a single value, found {}", other.kind()),
                    ));
                }
            };
            self.set(key, &value)
                .map_err(|e| ctx.err(key, message(&e)))?;
        }
        Ok(())
    }

    /// Checks the ranges OpenCV asserts (`CV_Assert`) on the detection path; OpenCV throws
    /// where this returns an error.
    pub fn validate(&self) -> Result<(), Error> {
        let fail = |m: &str| Err(Error::InvalidArgument(m.to_string()));
        if self.adaptive_thresh_win_size_min < 3 || self.adaptive_thresh_win_size_max < 3 {
            return fail(
                "adaptiveThreshWinSizeMin and adaptiveThreshWinSizeMax must be at least 3",
            );
        }
        if self.adaptive_thresh_win_size_max < self.adaptive_thresh_win_size_min {
            return fail(
                "adaptiveThreshWinSizeMax must not be smaller than adaptiveThreshWinSizeMin",
            );
        }
        if self.adaptive_thresh_win_size_step <= 0 {
            return fail("adaptiveThreshWinSizeStep must be positive");
        }
        if !(self.min_marker_perimeter_rate > 0.0
            && self.max_marker_perimeter_rate > 0.0
            && self.polygonal_approx_accuracy_rate > 0.0)
        {
            return fail(
                "minMarkerPerimeterRate, maxMarkerPerimeterRate and polygonalApproxAccuracyRate must be positive",
            );
        }
        if self.min_corner_distance_rate < 0.0 {
            return fail("minCornerDistanceRate must not be negative");
        }
        if self.min_marker_distance_rate < 0.0 || self.min_distance_to_border < 0 {
            return fail("minMarkerDistanceRate and minDistanceToBorder must not be negative");
        }
        if self.marker_border_bits <= 0 {
            return fail("markerBorderBits must be positive");
        }
        if self.perspective_remove_pixel_per_cell <= 0 {
            return fail("perspectiveRemovePixelPerCell must be positive");
        }
        if !(0.0..=0.5).contains(&self.perspective_remove_ignored_margin_per_cell) {
            return fail("perspectiveRemoveIgnoredMarginPerCell must be within [0, 0.5]");
        }
        if self.min_otsu_std_dev < 0.0 {
            return fail("minOtsuStdDev must not be negative");
        }
        if self.use_aruco3_detection
            && self.min_side_length_canonical_img == 0
            && self.min_marker_length_ratio_original_img == 0.0
        {
            return fail(
                "useAruco3Detection needs minSideLengthCanonicalImg or minMarkerLengthRatioOriginalImg to be non-zero",
            );
        }
        let subpix = self.corner_refinement_method == CornerRefineMethod::Subpix
            || self.use_aruco3_detection;
        if subpix
            && (self.corner_refinement_win_size <= 0
                || self.corner_refinement_max_iterations <= 0
                || self.corner_refinement_min_accuracy <= 0.0)
        {
            return fail(
                "cornerRefinementWinSize, cornerRefinementMaxIterations and cornerRefinementMinAccuracy must be positive for subpixel refinement",
            );
        }
        Ok(())
    }
}

fn message(e: &Error) -> String {
    match e {
        Error::InvalidArgument(m) | Error::Decode(m) | Error::Format(m) => m.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_round_trips_by_opencv_name() {
        let d = DetectorParameters::default();
        for name in DetectorParameters::FIELDS {
            let v = d.get(name).unwrap();
            let mut p = DetectorParameters::default();
            p.set(name, &v).unwrap();
            assert_eq!(p, d, "{name}");
        }
        assert_eq!(DetectorParameters::FIELDS.len(), 35);
    }

    #[test]
    fn typed_values_round_trip_and_convert_as_opencv_python() {
        let d = DetectorParameters::default();
        for name in DetectorParameters::FIELDS {
            let v = d.get_value(name).unwrap();
            let mut p = DetectorParameters::default();
            p.set_value(name, v).unwrap();
            assert_eq!(p, d, "{name}");
        }
        // float fields widen exactly: minGroupDistance is the f32 nearest 0.21.
        assert_eq!(
            d.get_value("minGroupDistance"),
            Some(ParamValue::Float(f64::from(0.21f32)))
        );
        assert_eq!(
            d.get_value("detectInvertedMarker"),
            Some(ParamValue::Bool(false))
        );
        assert_eq!(
            d.get_value("cornerRefinementMethod"),
            Some(ParamValue::Int(0))
        );
        let mut p = DetectorParameters::default();
        p.set_value("adaptiveThreshConstant", ParamValue::Int(9))
            .unwrap();
        assert_eq!(p.adaptive_thresh_constant, 9.0);
        p.set_value("detectInvertedMarker", ParamValue::Int(1))
            .unwrap();
        assert!(p.detect_inverted_marker);
        p.set_value("cornerRefinementMethod", ParamValue::Int(2))
            .unwrap();
        assert_eq!(p.corner_refinement_method, CornerRefineMethod::Contour);
        p.set_value("minGroupDistance", ParamValue::Float(0.1))
            .unwrap();
        assert_eq!(p.min_group_distance, 0.1f32);
        assert!(
            p.set_value("markerBorderBits", ParamValue::Float(1.5))
                .is_err()
        );
        assert!(
            p.set_value("detectInvertedMarker", ParamValue::Int(2))
                .is_err()
        );
        assert!(
            p.set_value("cornerRefinementMethod", ParamValue::Int(3))
                .is_err()
        );
        assert!(
            p.set_value("minOtsuStdDev", ParamValue::Float(f64::NAN))
                .is_err()
        );
        assert!(p.set_value("noSuchField", ParamValue::Int(1)).is_err());
    }

    #[test]
    fn set_parses_with_the_field_type() {
        let mut p = DetectorParameters::default();
        p.set_assignment("adaptiveThreshWinSizeMin=5").unwrap();
        p.set_assignment("minGroupDistance=0.5").unwrap();
        p.set_assignment("detectInvertedMarker=true").unwrap();
        p.set_assignment("cornerRefinementMethod=2").unwrap();
        assert_eq!(p.adaptive_thresh_win_size_min, 5);
        assert_eq!(p.min_group_distance, 0.5f32);
        assert!(p.detect_inverted_marker);
        assert_eq!(p.corner_refinement_method, CornerRefineMethod::Contour);
        let e = p
            .set_assignment("adaptiveThreshWinSizeMin=abc")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("adaptiveThreshWinSizeMin") && e.contains("abc"),
            "{e}"
        );
        let e = p.set_assignment("noSuchField=1").unwrap_err().to_string();
        assert!(
            e.contains("noSuchField") && e.contains("minOtsuStdDev"),
            "{e}"
        );
        assert!(p.set_assignment("cornerRefinementMethod=3").is_err());
        assert!(p.set_assignment("minOtsuStdDev=nan").is_err());
        assert!(p.set_assignment("novalue").is_err());
    }

    #[test]
    fn validate_mirrors_opencv_asserts() {
        assert!(DetectorParameters::default().validate().is_ok());
        let p = DetectorParameters {
            adaptive_thresh_win_size_min: 2,
            ..Default::default()
        };
        assert!(p.validate().is_err());
        let mut p = DetectorParameters {
            use_aruco3_detection: true,
            min_side_length_canonical_img: 0,
            ..Default::default()
        };
        assert!(p.validate().is_err());
        p.min_marker_length_ratio_original_img = 0.02;
        assert!(p.validate().is_ok());
    }
}
