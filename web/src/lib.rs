//! The browser demo's binding: seamark's detector exposed to JavaScript with `wasm-bindgen`.
//! No algorithm lives here — images are decoded, detected and posed by the `seamark` library,
//! and results are printed with its shared records (`seamark::record`), so the page shows what
//! `seamark detect` prints for the same file.
//!
//! ```js
//! import init, { Frame, detect, preprocessed } from './pkg/seamark_web.js';
//! await init();
//! const frame = Frame.fromBytes(new Uint8Array(await file.arrayBuffer()));  // or Frame.fromRgba
//! const json = detect(frame, JSON.stringify({dict: '4x4_50', method: 'iterative', inverted: true}));
//! ```
//!
//! Options (JSON, every field optional except `dict`): `dict` (a dictionary name),
//! `method` (`none`, `clahe`, `normalize`, `iterative`, `underwater`), `select` (`first`,
//! `middle`), `inverted` (bool), `refine` (`none`, `subpix`, `contour`), `camera`
//! (`{fx, fy, cx, cy, dist: [k1, k2, p1, p2, k3, …]}`) with `marker_length` (metres) for
//! poses (IPPE, as `seamark detect --marker-length`).
//!
//! `forbid(unsafe_code)` holds here, macro expansions included; the FFI's `unsafe` lives in the
//! `wasm-bindgen` crate.
#![forbid(unsafe_code)]

use seamark::pose::{self, Camera, Distortion, PoseMethod};
use seamark::preprocess::methods::{
    MethodClaheParams, inverse_threshold_blur, method_clahe, method_normalize,
};
use seamark::record::{MarkerRecord, PoseRecord};
use seamark::{
    CornerRefineMethod, Detector, DetectorParameters, Method, PredefinedDictionary, Select,
};
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

/// A decoded gray frame (OpenCV's gray image of the file or of the canvas pixels).
#[wasm_bindgen]
pub struct Frame {
    image: image::GrayImage,
}

fn js_error(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

#[wasm_bindgen]
impl Frame {
    /// Decodes image file bytes (PNG, JPEG, TIFF, BMP, PNM) exactly as `seamark detect` does:
    /// the same gray image, EXIF orientation applied.
    #[wasm_bindgen(js_name = fromBytes)]
    pub fn from_bytes(bytes: &[u8]) -> Result<Frame, JsError> {
        let decoded = seamark::decode::decode(bytes).map_err(js_error)?;
        Ok(Frame {
            image: decoded.image,
        })
    }

    /// Takes a canvas's RGBA pixels (`ImageData.data`, `width × height × 4` bytes) and converts
    /// them to gray with OpenCV's `cvtColor(RGBA2GRAY)` weights; alpha is ignored.
    #[wasm_bindgen(js_name = fromRgba)]
    pub fn from_rgba(rgba: &[u8], width: u32, height: u32) -> Result<Frame, JsError> {
        let n = (width as usize) * (height as usize);
        if width == 0 || height == 0 || rgba.len() != n * 4 {
            return Err(JsError::new(&format!(
                "RGBA data of {} bytes does not hold a {width}×{height} image ({} bytes)",
                rgba.len(),
                n * 4
            )));
        }
        let rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        let rgb = image::RgbImage::from_raw(width, height, rgb)
            .ok_or_else(|| JsError::new("bad RGBA buffer"))?;
        Ok(Frame {
            image: seamark::preprocess::gray::rgb_to_gray(&rgb),
        })
    }

    /// Width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.image.width()
    }

    /// Height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.image.height()
    }

    /// The gray pixels, row by row.
    pub fn gray(&self) -> Vec<u8> {
        self.image.as_raw().clone()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraOptions {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    #[serde(default)]
    dist: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Options {
    dict: String,
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    select: Option<String>,
    #[serde(default)]
    inverted: bool,
    #[serde(default)]
    refine: Option<String>,
    #[serde(default)]
    camera: Option<CameraOptions>,
    #[serde(default)]
    marker_length: Option<f64>,
}

/// What the page shows in `#result`: the fields of a `seamark detect` record.
#[derive(Serialize)]
struct DetectionRecord<'a> {
    width: u32,
    height: u32,
    method: &'a str,
    dictionary: &'a str,
    threshold: Option<u8>,
    markers: Vec<MarkerRecord>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<String>,
}

fn parse_options(json: &str) -> Result<Options, JsError> {
    serde_json::from_str(json).map_err(|e| JsError::new(&format!("bad options: {e}")))
}

fn detector(o: &Options) -> Result<(Detector, Method), JsError> {
    let dictionary = PredefinedDictionary::from_name(&o.dict).map_err(js_error)?;
    let method = Method::parse(o.method.as_deref().unwrap_or("none")).map_err(js_error)?;
    let select = Select::parse(o.select.as_deref().unwrap_or("first")).map_err(js_error)?;
    let mut params = DetectorParameters {
        detect_inverted_marker: o.inverted,
        ..DetectorParameters::default()
    };
    if let Some(r) = &o.refine {
        params.corner_refinement_method = CornerRefineMethod::parse(r).map_err(js_error)?;
    }
    let d = Detector::new(dictionary.get(), params)
        .map_err(js_error)?
        .with_method(method, select);
    Ok((d, method))
}

/// Detects markers: returns one JSON object `{width, height, method, dictionary, threshold,
/// markers}` with markers (and poses, when `camera` and `marker_length` are given) exactly as
/// `seamark detect` prints them.
#[wasm_bindgen]
pub fn detect(frame: &Frame, options: &str) -> Result<String, JsError> {
    let o = parse_options(options)?;
    let (detector, method) = detector(&o)?;
    let detection = detector.detect(&frame.image).map_err(js_error)?;
    let mut record = DetectionRecord {
        width: frame.image.width(),
        height: frame.image.height(),
        method: method.name(),
        dictionary: detector.dictionary().name(),
        threshold: detection.threshold,
        markers: detection.markers.iter().map(MarkerRecord::from).collect(),
        warnings: Vec::new(),
    };
    match (&o.camera, o.marker_length) {
        (Some(c), Some(length)) => {
            let camera = Camera::new(c.fx, c.fy, c.cx, c.cy)
                .and_then(|cam| Ok(cam.with_distortion(Distortion::new(&c.dist)?)))
                .map_err(js_error)?;
            for (r, m) in record.markers.iter_mut().zip(&detection.markers) {
                match pose::marker_pose(&camera, length, &m.corners, PoseMethod::Ippe) {
                    Ok(p) => r.pose = Some(PoseRecord::from_marker_pose(&p)),
                    Err(e) => record
                        .warnings
                        .push(format!("marker {}: pose failed: {e}", m.id)),
                }
            }
        }
        (Some(_), None) | (None, Some(_)) => {
            return Err(JsError::new("poses need both `camera` and `marker_length`"));
        }
        (None, None) => {}
    }
    serde_json::to_string(&record).map_err(js_error)
}

/// The image the method's detector works on, as gray pixels of the frame's size: the input for
/// `none` and `underwater` (which fuses many views of it), the CLAHE or normalised image, or
/// for `iterative` the thresholded and blurred image at `threshold` (the detection's choice).
#[wasm_bindgen]
pub fn preprocessed(
    frame: &Frame,
    method: &str,
    threshold: Option<u8>,
) -> Result<Vec<u8>, JsError> {
    let g = &frame.image;
    let out = match Method::parse(method).map_err(js_error)? {
        Method::None | Method::Underwater => g.clone(),
        Method::Clahe => method_clahe(g, &MethodClaheParams::default()).map_err(js_error)?,
        Method::Normalize => method_normalize(g),
        Method::Iterative => inverse_threshold_blur(g, threshold.unwrap_or(0)),
    };
    Ok(out.into_raw())
}

/// The image points of a pose's axes for drawing (`cv::drawFrameAxes`): origin, x, y and z
/// ends as `[u0, v0, ux, uy, …]` (8 numbers), for the `camera` of `options`, a pose's `rvec` and
/// `tvec`, and axes of `length` (metres).
#[wasm_bindgen]
pub fn pose_axes(
    options: &str,
    rvec: &[f64],
    tvec: &[f64],
    length: f64,
) -> Result<Vec<f64>, JsError> {
    let o = parse_options(options)?;
    let c = o
        .camera
        .ok_or_else(|| JsError::new("pose_axes needs `camera` in the options"))?;
    if rvec.len() != 3 || tvec.len() != 3 {
        return Err(JsError::new("rvec and tvec must hold 3 numbers each"));
    }
    let camera = Camera::new(c.fx, c.fy, c.cx, c.cy)
        .and_then(|cam| Ok(cam.with_distortion(Distortion::new(&c.dist)?)))
        .map_err(js_error)?;
    let p = pose::Pose::from_rvec_tvec([rvec[0], rvec[1], rvec[2]], [tvec[0], tvec[1], tvec[2]]);
    Ok(pose::axes_points(&camera, &p, length)
        .iter()
        .flatten()
        .copied()
        .collect())
}

/// The dictionaries as JSON: `[{"name": "DICT_4X4_50", "short": "4x4_50", "markers": 50}, …]`.
#[wasm_bindgen]
pub fn dictionaries() -> String {
    let list: Vec<serde_json::Value> = PredefinedDictionary::ALL
        .iter()
        .map(|d| {
            serde_json::json!({
                "name": d.name(),
                "short": d.short_name(),
                "markers": d.get().len(),
            })
        })
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// The seamark version.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}
