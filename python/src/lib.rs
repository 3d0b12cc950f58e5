//! `seamark._seamark`: the extension module under the `seamark` Python package (python/seamark/).
//!
//! A binding only: arrays in, the `seamark` library's calls, arrays and records out. The
//! OpenCV-shaped API (`seamark.aruco`) and the Dask integration are thin Python on top of these
//! functions. Every call that works on pixels releases the GIL (`Python::detach`), so Python
//! threads run detections in parallel; `detect_files` also runs its own thread pool.
//!
//! `forbid(unsafe_code)` holds here, PyO3's and numpy's macro expansions included; the C API's
//! `unsafe` lives in the `pyo3` and `numpy` crates.
#![forbid(unsafe_code)]

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArrayDyn, PyReadwriteArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyAttributeError, PyOSError, PyStopIteration, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use seamark::generate::GridBoard;
use seamark::io::y4m::{Y4mHeader, Y4mReader};
use seamark::pose::{Camera, Distortion, PoseMethod};
use seamark::preprocess::methods::{MethodClaheParams, inverse_threshold_blur, method_clahe};
use seamark::record::{MarkerRecord, PoseRecord};
use seamark::{
    Detection, Detector, DetectorParameters, Dictionary, Method, ParamValue, PredefinedDictionary,
    Select,
};
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use image::GrayImage;

create_exception!(
    _seamark,
    SeamarkError,
    PyValueError,
    "An error reported by seamark (bad parameters, an undecodable image, a malformed file); the message is seamark's."
);

fn err(e: impl std::fmt::Display) -> PyErr {
    SeamarkError::new_err(e.to_string())
}

// ---------------------------------------------------------------------------------------------
// Arrays

/// A `uint8` array of shape (H, W) or (H, W, 3) (BGR, converted as `cvtColor(BGR2GRAY)`), copied
/// into a gray image. The Python layer has already checked dtype and shape and made the array
/// C-contiguous; this checks again so that the module is safe to call directly.
fn gray_of(array: &PyReadonlyArrayDyn<'_, u8>) -> PyResult<GrayImage> {
    let shape = array.shape().to_vec();
    let data: Vec<u8> = match array.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    };
    let dims = |h: usize, w: usize| -> PyResult<(u32, u32)> {
        match (u32::try_from(w), u32::try_from(h)) {
            (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
            _ => Err(PyValueError::new_err(format!(
                "image of shape {shape:?}: expected a non-empty image"
            ))),
        }
    };
    match shape.as_slice() {
        [h, w] => {
            let (w, h) = dims(*h, *w)?;
            GrayImage::from_raw(w, h, data).ok_or_else(|| PyValueError::new_err("bad image buffer"))
        }
        [h, w, 1] => {
            let (w, h) = dims(*h, *w)?;
            GrayImage::from_raw(w, h, data).ok_or_else(|| PyValueError::new_err("bad image buffer"))
        }
        [h, w, 3] => {
            let (w, h) = dims(*h, *w)?;
            seamark::preprocess::bgr_to_gray(w, h, &data)
                .ok_or_else(|| PyValueError::new_err("bad image buffer"))
        }
        _ => Err(PyValueError::new_err(format!(
            "image of shape {shape:?}: expected (H, W) gray or (H, W, 3) BGR, as OpenCV"
        ))),
    }
}

fn gray_to_array<'py>(py: Python<'py>, gray: GrayImage) -> Bound<'py, PyArray2<u8>> {
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    Array2::from_shape_vec((h, w), gray.into_raw())
        .expect("a gray image holds width × height bytes")
        .into_pyarray(py)
}

fn quads_to_array<'py>(py: Python<'py>, quads: &[[[f32; 2]; 4]]) -> Bound<'py, PyArray3<f32>> {
    let flat: Vec<f32> = quads.iter().flatten().flatten().copied().collect();
    Array3::from_shape_vec((quads.len(), 4, 2), flat)
        .expect("four corners of two coordinates per quad")
        .into_pyarray(py)
}

// ---------------------------------------------------------------------------------------------
// Dictionaries

/// One marker dictionary (`cv2.aruco.Dictionary`): a predefined one or one read from a file.
#[pyclass(name = "Dictionary", module = "seamark._seamark", frozen)]
struct PyDictionary {
    inner: Arc<Dictionary>,
    /// How to make it again (pickling, for worker processes): a predefined one's name, or the
    /// text it was parsed from.
    origin: DictionaryOrigin,
}

enum DictionaryOrigin {
    Predefined(&'static str),
    Text(String),
}

#[pymethods]
impl PyDictionary {
    /// Reads a dictionary file in seamark's text format (`dictionaries/*.txt`).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
        Self::from_text(text)
    }

    /// Parses a dictionary in seamark's text format.
    #[staticmethod]
    fn from_text(text: String) -> PyResult<Self> {
        let inner = Dictionary::parse(&text).map_err(err)?;
        Ok(PyDictionary {
            inner: Arc::new(inner),
            origin: DictionaryOrigin::Text(text),
        })
    }

    /// Pickles as the call that makes it again (so that Dask can send it to workers).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let module = py.import("seamark._seamark")?;
        Ok(match &self.origin {
            DictionaryOrigin::Predefined(name) => (
                module.getattr("predefined_dictionary")?,
                ((*name).to_string(),),
            ),
            DictionaryOrigin::Text(text) => (
                module.getattr("Dictionary")?.getattr("from_text")?,
                (text.clone(),),
            ),
        })
    }

    /// The dictionary's name (OpenCV's, e.g. `DICT_4X4_50`).
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Cells per side of the data area (OpenCV's `markerSize`).
    #[getter(markerSize)]
    fn marker_size(&self) -> usize {
        self.inner.marker_size()
    }

    /// OpenCV's `maxCorrectionBits`.
    #[getter(maxCorrectionBits)]
    fn max_correction_bits(&self) -> u32 {
        self.inner.max_correction_bits()
    }

    /// OpenCV's `bytesList`: shape (markers, bytes per rotation, 4), `uint8`, OpenCV's memory.
    #[getter(bytesList)]
    fn bytes_list<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<u8>> {
        let d = &self.inner;
        let (n, b) = (d.len(), d.bytes_per_rotation());
        let mut flat = Vec::with_capacity(n * b * 4);
        // OpenCV's row is CV_8UC4 of `b` "pixels", but in memory rotation r fills bytes
        // r·b .. (r + 1)·b (Dictionary's constructor writes it so): the same memory here.
        for id in 0..n {
            for rotation in 0..4 {
                flat.extend_from_slice(d.rotation_bytes(id, rotation));
            }
        }
        Array3::from_shape_vec((n, b, 4), flat)
            .expect("bytes per marker")
            .into_pyarray(py)
    }

    /// The marker's cells (rotation 0), shape (markerSize, markerSize), 1 = white.
    fn marker_bits<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let n = self.inner.marker_size();
        if id >= self.inner.len() {
            return Err(err(format!(
                "marker id {id} is not in {} ({} markers)",
                self.inner.name(),
                self.inner.len()
            )));
        }
        let bits = self.inner.marker_bits(id, 0);
        Ok(Array2::from_shape_vec((n, n), bits)
            .expect("n × n cells")
            .into_pyarray(py))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Dictionary({}, markerSize={}, markers={})",
            self.inner.name(),
            self.inner.marker_size(),
            self.inner.len()
        )
    }
}

/// A predefined dictionary by OpenCV's number (`DICT_4X4_50` = 0) or name (`"DICT_4X4_50"`,
/// `"4x4_50"`).
#[pyfunction]
fn predefined_dictionary(which: &Bound<'_, PyAny>) -> PyResult<PyDictionary> {
    let predefined = if let Ok(id) = which.extract::<i64>() {
        PredefinedDictionary::ALL
            .into_iter()
            .find(|d| i64::from(d.opencv_id()) == id)
            .ok_or_else(|| {
                err(format!(
                    "unknown predefined dictionary {id}: OpenCV's numbers run from 0 (DICT_4X4_50) to 21 (DICT_ARUCO_MIP_36h12)"
                ))
            })?
    } else if let Ok(name) = which.extract::<String>() {
        PredefinedDictionary::from_name(&name).map_err(err)?
    } else {
        return Err(PyTypeError::new_err(
            "a predefined dictionary is named by OpenCV's number (aruco.DICT_4X4_50) or by name (\"4x4_50\")",
        ));
    };
    Ok(PyDictionary {
        inner: Arc::new(predefined.get().clone()),
        origin: DictionaryOrigin::Predefined(predefined.name()),
    })
}

/// OpenCV's names and numbers of the predefined dictionaries, in OpenCV's order.
#[pyfunction]
fn predefined_dictionaries() -> Vec<(String, u8)> {
    PredefinedDictionary::ALL
        .iter()
        .map(|d| (d.name().to_string(), d.opencv_id()))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Detector parameters

/// `cv2.aruco.DetectorParameters`: OpenCV's attribute names, types and defaults.
#[pyclass(name = "DetectorParameters", module = "seamark._seamark")]
#[derive(Clone, Default)]
struct PyDetectorParameters {
    inner: DetectorParameters,
}

fn param_to_py<'py>(py: Python<'py>, v: ParamValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        ParamValue::Int(i) => i.into_pyobject(py)?.into_any(),
        ParamValue::Float(f) => f.into_pyobject(py)?.into_any(),
        ParamValue::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
    })
}

fn param_from_py(name: &str, value: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    // bool before int: Python's bool is an int.
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        return Ok(ParamValue::Bool(b.is_true()));
    }
    if let Ok(i) = value.extract::<i64>() {
        return i32::try_from(i)
            .map(ParamValue::Int)
            .map_err(|_| err(format!("{name}: {i} does not fit a 32-bit integer")));
    }
    if let Ok(f) = value.extract::<f64>() {
        return Ok(ParamValue::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "{name}: expected a number or a bool, got {}",
        value.get_type().name()?
    )))
}

#[pymethods]
impl PyDetectorParameters {
    /// OpenCV's defaults; keyword arguments set fields by OpenCV's names.
    #[new]
    #[pyo3(signature = (**fields))]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = PyDetectorParameters::default();
        if let Some(fields) = fields {
            for (k, v) in fields.iter() {
                let name: String = k.extract()?;
                p.set(&name, &v)?;
            }
        }
        Ok(p)
    }

    /// Reads OpenCV's `writeDetectorParameters` YAML/JSON (fields absent keep their value).
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
        let mut inner = DetectorParameters::default();
        inner
            .read_opencv_file(&text, &path.display().to_string())
            .map_err(err)?;
        Ok(PyDetectorParameters { inner })
    }

    /// OpenCV's field names in declaration order.
    #[staticmethod]
    fn fields() -> Vec<&'static str> {
        DetectorParameters::FIELDS.to_vec()
    }

    /// Checks the ranges OpenCV asserts; raises `SeamarkError` with the reason.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(err)
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.inner.get_value(name) {
            Some(v) => param_to_py(py, v),
            None => Err(PyAttributeError::new_err(format!(
                "DetectorParameters has no field `{name}`; fields: {}",
                DetectorParameters::FIELDS.join(", ")
            ))),
        }
    }

    fn __setattr__(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(name, value)
    }

    /// Every field by OpenCV's name (pickling, `copy`).
    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in DetectorParameters::FIELDS {
            if let Some(v) = self.inner.get_value(name) {
                d.set_item(name, param_to_py(py, v)?)?;
            }
        }
        Ok(d)
    }

    fn __setstate__(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
        for (k, v) in state.iter() {
            let name: String = k.extract()?;
            self.set(&name, &v)?;
        }
        Ok(())
    }

    fn __dir__(&self) -> Vec<&'static str> {
        let mut v = DetectorParameters::FIELDS.to_vec();
        v.extend(["fields", "read", "validate"]);
        v
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, PyDetectorParameters>>()
            .is_ok_and(|o| o.inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let changed: Vec<String> = DetectorParameters::FIELDS
            .iter()
            .filter(|f| self.inner.get(f) != DetectorParameters::default().get(f))
            .map(|f| format!("{f}={}", self.inner.get(f).unwrap_or_default()))
            .collect();
        format!("DetectorParameters({})", changed.join(", "))
    }
}

impl PyDetectorParameters {
    fn set(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        if self.inner.get_value(name).is_none() {
            return Err(PyAttributeError::new_err(format!(
                "DetectorParameters has no field `{name}`; fields: {}",
                DetectorParameters::FIELDS.join(", ")
            )));
        }
        let v = param_from_py(name, value)?;
        self.inner.set_value(name, v).map_err(err)
    }
}

// ---------------------------------------------------------------------------------------------
// Detection

fn detector(
    dictionary: &PyDictionary,
    parameters: Option<&PyDetectorParameters>,
    method: &str,
    select: &str,
) -> PyResult<(Detector, Method)> {
    let params = parameters.map(|p| p.inner.clone()).unwrap_or_default();
    let method = Method::parse(method).map_err(err)?;
    let select = Select::parse(select).map_err(err)?;
    let detector = Detector::new(&dictionary.inner, params)
        .map_err(err)?
        .with_method(method, select);
    Ok((detector, method))
}

type DetectOutput<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray1<i32>>,
    Bound<'py, PyArray3<f32>>,
    Option<u8>,
);

/// Detects markers: `(corners (N, 4, 2) float32, ids (N,) int32, rejected (M, 4, 2) float32,
/// threshold)` in the detector's order (OpenCV's for `method="none"`). `threshold` is the
/// iterative method's chosen threshold, else `None`.
#[pyfunction]
#[pyo3(signature = (image, dictionary, parameters=None, method="none", select="first"))]
fn detect<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
    dictionary: &PyDictionary,
    parameters: Option<PyRef<'py, PyDetectorParameters>>,
    method: &str,
    select: &str,
) -> PyResult<DetectOutput<'py>> {
    let gray = gray_of(&image)?;
    drop(image);
    let (detector, _) = detector(dictionary, parameters.as_deref(), method, select)?;
    let detection: Detection = py.detach(|| detector.detect_owned(gray)).map_err(err)?;
    let quads: Vec<[[f32; 2]; 4]> = detection.markers.iter().map(|m| m.corners).collect();
    let ids: Vec<i32> = detection
        .markers
        .iter()
        .map(|m| i32::try_from(m.id).unwrap_or(i32::MAX))
        .collect();
    Ok((
        quads_to_array(py, &quads),
        Array1::from_vec(ids).into_pyarray(py),
        quads_to_array(py, &detection.rejected),
        detection.threshold,
    ))
}

/// The gray image a file decodes to, exactly as `seamark detect` reads it (OpenCV's `imread`
/// then `cvtColor(BGR2GRAY)`; JPEG as `IMREAD_GRAYSCALE`; EXIF orientation applied).
#[pyfunction]
fn imread_gray<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let gray = py.detach(|| read_still(&path))?;
    Ok(gray_to_array(py, gray))
}

fn read_still(path: &Path) -> PyResult<GrayImage> {
    let params = seamark::decode::DecodeParams::default();
    let bytes = seamark::io::limits::read_file_limited(
        path,
        seamark::io::limits::max_image_file_bytes(params.max_pixels),
    )
    .map_err(|e| PyOSError::new_err(format!("{}: cannot read: {e}", path.display())))?;
    seamark::decode::decode_with(&bytes, &params)
        .map(|d| d.image)
        .map_err(|e| err(format!("{}: {e}", path.display())))
}

// ---------------------------------------------------------------------------------------------
// Pre-processing

/// Reads `image` as a gray image, runs `operation` on it with the GIL released, and returns the
/// result as a new array: the shape of every pre-processing call.
fn gray_operation<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
    operation: impl Send + FnOnce(GrayImage) -> PyResult<GrayImage>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let gray = gray_of(&image)?;
    drop(image);
    let out = py.detach(|| operation(gray))?;
    Ok(gray_to_array(py, out))
}

/// `cv2.createCLAHE(clipLimit, tileGridSize).apply(image)`.
#[pyfunction]
#[pyo3(signature = (image, clip_limit=40.0, tile_grid_size=(8, 8)))]
fn clahe<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
    clip_limit: f64,
    tile_grid_size: (u32, u32),
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let params = seamark::preprocess::ClaheParams {
        clip_limit,
        tiles_x: tile_grid_size.0,
        tiles_y: tile_grid_size.1,
    };
    gray_operation(py, image, |gray| {
        seamark::preprocess::clahe(&gray, &params).map_err(err)
    })
}

/// The CLAHE method's image: CLAHE (clip 2, 8×8 tiles), invert, min/max normalise, 3×3 box blur.
#[pyfunction]
fn preprocess_clahe<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    gray_operation(py, image, |gray| {
        method_clahe(&gray, &MethodClaheParams::default()).map_err(err)
    })
}

/// The normalisation method's image: min/max normalise to 0..255, invert.
#[pyfunction]
fn preprocess_normalize<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    gray_operation(py, image, |mut gray| {
        seamark::preprocess::methods::method_normalize_in_place(&mut gray);
        Ok(gray)
    })
}

/// One image of the iterative method: inverse binary threshold at `t`, 3×3 box blur.
#[pyfunction]
fn preprocess_threshold<'py>(
    py: Python<'py>,
    image: PyReadonlyArrayDyn<'py, u8>,
    t: u8,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    gray_operation(py, image, |gray| Ok(inverse_threshold_blur(&gray, t)))
}

// ---------------------------------------------------------------------------------------------
// Generation and drawing

/// `cv2.aruco.generateImageMarker(dictionary, id, sidePixels, borderBits)`.
#[pyfunction]
#[pyo3(signature = (dictionary, id, side_pixels, border_bits=1))]
fn generate_image_marker<'py>(
    py: Python<'py>,
    dictionary: &PyDictionary,
    id: usize,
    side_pixels: u32,
    border_bits: u32,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let img = seamark::generate::marker_image(&dictionary.inner, id, side_pixels, border_bits)
        .map_err(err)?;
    Ok(gray_to_array(py, img))
}

/// `cv2.aruco.GridBoard(size, markerLength, markerSeparation, dictionary, ids)
/// .generateImage((width, height), marginSize, borderBits)`: `ids` row by row from the top-left,
/// any ids (repeats too, as OpenCV); each must be in the dictionary, checked here as OpenCV checks
/// them when it draws.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn grid_board_image<'py>(
    py: Python<'py>,
    dictionary: &PyDictionary,
    markers_x: u32,
    markers_y: u32,
    marker_length: f64,
    separation: f64,
    ids: Vec<i64>,
    size: (u32, u32),
    margin: u32,
    border_bits: u32,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let dict = Arc::clone(&dictionary.inner);
    // Negative ids (OpenCV's are int) here; the library checks the rest against the dictionary.
    let ids = ids
        .iter()
        .map(|&id| {
            u32::try_from(id).map_err(|_| err(format!("marker id {id}: ids are not negative")))
        })
        .collect::<PyResult<Vec<u32>>>()?;
    let board = GridBoard {
        markers_x,
        markers_y,
        marker_length,
        separation,
        first_id: 0,
    };
    let img = py
        .detach(|| {
            seamark::generate::board::board_image_with_ids(
                &dict,
                &board,
                &ids,
                size.0,
                size.1,
                margin,
                border_bits,
            )
        })
        .map_err(err)?;
    Ok(gray_to_array(py, img))
}

/// The board's rig: each marker's id and its four corners in board coordinates (z = 0),
/// `cv2.aruco.GridBoard.getObjPoints()` order. As OpenCV's `GridBoard`, the ids are not checked
/// against a dictionary here (drawing the board checks them).
#[pyfunction]
fn grid_board_object_points(
    markers_x: u32,
    markers_y: u32,
    marker_length: f64,
    separation: f64,
    first_id: u32,
) -> PyResult<Vec<(u32, [[f64; 3]; 4])>> {
    let board = GridBoard {
        markers_x,
        markers_y,
        marker_length,
        separation,
        first_id,
    };
    let rig = board.rig().map_err(err)?;
    Ok(rig.markers().iter().map(|m| (m.id, m.corners)).collect())
}

/// Draws markers as `cv2.aruco.drawDetectedMarkers` does, in place, on a (H, W, 3) BGR or
/// (H, W) gray `uint8` array: each outline in `border_color` (BGR), the first corner's square
/// and the id text in OpenCV's derived colours. The outlines are OpenCV's pixel for pixel; the
/// square is drawn without OpenCV's anti-aliasing and the id text in seamark's bitmap font.
#[pyfunction]
#[pyo3(signature = (image, corners, ids=None, border_color=(0, 255, 0)))]
fn draw_detected_markers(
    mut image: PyReadwriteArrayDyn<'_, u8>,
    corners: Vec<[[f32; 2]; 4]>,
    ids: Option<Vec<i64>>,
    border_color: (u8, u8, u8),
) -> PyResult<()> {
    use seamark::annotate::{MarkerStyle, draw_marker};
    if let Some(ids) = &ids
        && ids.len() != corners.len()
    {
        return Err(PyValueError::new_err(format!(
            "{} ids for {} markers",
            ids.len(),
            corners.len()
        )));
    }
    let shape = image.shape().to_vec();
    let (h, w, channels) = match shape.as_slice() {
        [h, w] => (*h, *w, 1usize),
        [h, w, 3] => (*h, *w, 3usize),
        _ => {
            return Err(PyValueError::new_err(format!(
                "image of shape {shape:?}: expected (H, W) gray or (H, W, 3) BGR, as OpenCV"
            )));
        }
    };
    let (wu, hu) = match (u32::try_from(w), u32::try_from(h)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(PyValueError::new_err("image too large")),
    };
    let mut view = image.as_array_mut();
    // To RGB (annotate's order), draw, and back: OpenCV derives the corner and text colours
    // by swapping channels of the BGR scalar, which annotate reproduces in RGB order.
    let mut rgb = image::RgbImage::new(wu, hu);
    for (i, p) in rgb.pixels_mut().enumerate() {
        let (y, x) = (i / w, i % w);
        *p = if channels == 3 {
            image::Rgb([view[[y, x, 2]], view[[y, x, 1]], view[[y, x, 0]]])
        } else {
            let v = view[[y, x]];
            image::Rgb([v, v, v])
        };
    }
    let (b, g, r) = border_color;
    let style = MarkerStyle::from_border(image::Rgb([r, g, b]));
    for (k, c) in corners.iter().enumerate() {
        let id = ids
            .as_ref()
            .map(|ids| ids[k])
            .and_then(|i| u32::try_from(i).ok());
        draw_marker(&mut rgb, c, id, &style);
    }
    for (i, p) in rgb.pixels().enumerate() {
        let (y, x) = (i / w, i % w);
        if channels == 3 {
            view[[y, x, 0]] = p[2];
            view[[y, x, 1]] = p[1];
            view[[y, x, 2]] = p[0];
        } else {
            // A one-channel image takes the scalar's first (blue) value, as OpenCV draws it; an
            // undrawn pixel is (v, v, v) and gets v back.
            view[[y, x]] = p[2];
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Pose and cameras

fn camera_of(k: [[f64; 3]; 3], d: Option<Vec<f64>>) -> PyResult<Camera> {
    let camera = Camera::from_matrix(&k).map_err(err)?;
    Ok(match d {
        Some(d) if !d.is_empty() => camera.with_distortion(Distortion::new(&d).map_err(err)?),
        _ => camera,
    })
}

/// A marker's pose from its four corners (OpenCV's order), as the JSON record `seamark detect
/// --camera` writes (`rvec`, `tvec`, `quaternion`, `distance`, `reprojection_error`, and for
/// IPPE the `alternative` solution and the `ambiguity`).
#[pyfunction]
#[pyo3(signature = (corners, marker_length, camera_matrix, dist_coeffs=None, method="ippe"))]
fn estimate_pose_json(
    corners: [[f32; 2]; 4],
    marker_length: f64,
    camera_matrix: [[f64; 3]; 3],
    dist_coeffs: Option<Vec<f64>>,
    method: &str,
) -> PyResult<String> {
    let method = match method.to_ascii_lowercase().as_str() {
        "ippe" | "ippe_square" => PoseMethod::Ippe,
        "iterative" => PoseMethod::Iterative,
        other => {
            return Err(err(format!(
                "unknown pose method `{other}`: expected ippe or iterative"
            )));
        }
    };
    let camera = camera_of(camera_matrix, dist_coeffs)?;
    let pose = seamark::pose::marker_pose(&camera, marker_length, &corners, method).map_err(err)?;
    serde_json::to_string(&PoseRecord::from_marker_pose(&pose)).map_err(err)
}

/// `(camera_matrix, dist_coeffs, image_size)`.
type CameraTuple = ([[f64; 3]; 3], Vec<f64>, Option<(u32, u32)>);

/// Reads a camera file (OpenCV FileStorage YAML/JSON, ROS camera_info YAML):
/// `(camera_matrix 3×3, dist_coeffs, image_size (w, h) or None)`.
#[pyfunction]
fn read_camera(path: PathBuf) -> PyResult<CameraTuple> {
    let text = seamark::io::limits::read_text_file(&path)
        .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
    let camera =
        seamark::pose::parse_camera_file(&text, &path.display().to_string()).map_err(err)?;
    Ok((
        camera.matrix(),
        camera.distortion().coefficients().to_vec(),
        camera.image_size(),
    ))
}

// ---------------------------------------------------------------------------------------------
// Files, videos and records

/// Frames of a y4m video: iterating gives `(index, time_s, luma (H, W) uint8)`.
#[pyclass(name = "Y4mReader", module = "seamark._seamark")]
struct PyY4mReader {
    reader: Y4mReader<BufReader<File>>,
}

#[pymethods]
impl PyY4mReader {
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let file = File::open(&path)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
        let reader = Y4mReader::new(BufReader::new(file))
            .map_err(|e| err(format!("{}: {e}", path.display())))?;
        Ok(PyY4mReader { reader })
    }

    /// Frame width.
    #[getter]
    fn width(&self) -> u32 {
        self.reader.header().width
    }

    /// Frame height.
    #[getter]
    fn height(&self) -> u32 {
        self.reader.header().height
    }

    /// Frames per second from the header's `F` tag, if given.
    #[getter]
    fn fps(&self) -> Option<f64> {
        let h: &Y4mHeader = self.reader.header();
        h.frame_time(1).filter(|t| *t > 0.0).map(|t| 1.0 / t)
    }

    /// Skips `n` frames without decoding them (seeking over them when the frame headers allow
    /// it); returns how many were skipped (fewer at the end of the video).
    fn skip(&mut self, n: u64) -> PyResult<u64> {
        let start = self.reader.next_index();
        if self
            .reader
            .seek_to_frame(start.saturating_add(n))
            .map_err(err)?
        {
            return Ok(n);
        }
        let mut k = 0;
        while k < n {
            match self.reader.skip_frame().map_err(err)? {
                Some(_) => k += 1,
                None => break,
            }
        }
        Ok(k)
    }

    /// The number of frames if every frame header is a bare `FRAME` (as ffmpeg writes them):
    /// from the file's size, without reading it; never below the true count.
    fn frame_count_estimate(&mut self) -> PyResult<u64> {
        self.reader.frame_count_estimate().map_err(err)
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(u64, Option<f64>, Bound<'py, PyArray2<u8>>)> {
        match self.reader.read_frame().map_err(err)? {
            Some(f) => Ok((f.index, f.time_s, gray_to_array(py, f.luma))),
            None => Err(PyStopIteration::new_err(())),
        }
    }
}

fn is_y4m(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("y4m"))
}

/// One record as `seamark detect` writes it (JSON, same keys, order and number formatting:
/// corners are written as `f32`, so they read back as the CLI's do).
fn record_json(
    path: &Path,
    frame: Option<u64>,
    time_s: Option<f64>,
    result: Result<(u32, u32, Detection), String>,
    method: Method,
    dictionary: &str,
    elapsed_ms: f64,
) -> String {
    fn js<T: serde::Serialize + ?Sized>(v: &T) -> String {
        serde_json::to_string(v).unwrap_or_else(|_| "null".into())
    }
    let head = format!(
        "{{\"path\":{},\"frame\":{},\"time_s\":{}",
        js(&path.display().to_string()),
        js(&frame),
        js(&time_s)
    );
    match result {
        Err(e) => format!("{head},\"error\":{}}}", js(&e)),
        Ok((w, h, d)) => {
            let markers: Vec<MarkerRecord> = d.markers.iter().map(MarkerRecord::from).collect();
            format!(
                "{head},\"width\":{w},\"height\":{h},\"method\":{},\"dictionary\":{},\"threshold\":{},\"markers\":{},\"elapsed_ms\":{}}}",
                js(method.name()),
                js(dictionary),
                js(&d.threshold),
                js(&markers),
                js(&((elapsed_ms * 1000.0).round() / 1000.0))
            )
        }
    }
}

fn detect_gray(detector: &Detector, gray: GrayImage) -> Result<(u32, u32, Detection), String> {
    let (w, h) = (gray.width(), gray.height());
    detector
        .detect_owned(gray)
        .map(|d| (w, h, d))
        .map_err(|e| e.to_string())
}

/// Detects markers in image files and y4m videos (`.y4m`) on `jobs` threads (default: one per
/// core) and returns `seamark detect`'s JSON records, in input order (a video's frames in
/// order). `frames=(a, b)` keeps frames a ≤ i < b of videos (`seamark detect --frames a..b`).
/// A file that cannot be read or decoded gives an error record, as in the CLI.
#[pyfunction]
#[pyo3(signature = (paths, dictionary, parameters=None, method="none", select="first", jobs=None, frames=None))]
#[allow(clippy::too_many_arguments)]
fn detect_files_json(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    dictionary: &PyDictionary,
    parameters: Option<PyRef<'_, PyDetectorParameters>>,
    method: &str,
    select: &str,
    jobs: Option<usize>,
    frames: Option<(u64, Option<u64>)>,
) -> PyResult<Vec<String>> {
    let (detector, method) = detector(dictionary, parameters.as_deref(), method, select)?;
    let dict_name = dictionary.inner.name().to_string();
    let (first, end) = frames.unwrap_or((0, None));
    if end.is_some_and(|e| e < first) {
        return Err(err(format!(
            "frames: the range {first}..{} is reversed",
            end.unwrap_or_default()
        )));
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        if j == 0 {
            return Err(err("jobs must be at least 1"));
        }
        builder = builder.num_threads(j);
    }
    let pool = builder.build().map_err(err)?;
    py.detach(|| {
        pool.install(|| {
            use rayon::prelude::*;
            let mut out = Vec::new();
            // Stills in parallel, in runs between videos; a video's frames in parallel batches.
            let mut i = 0;
            while i < paths.len() {
                if is_y4m(&paths[i]) {
                    out.extend(video_records(
                        &paths[i], &detector, method, &dict_name, first, end,
                    ));
                    i += 1;
                    continue;
                }
                let j = (i..paths.len())
                    .find(|&k| is_y4m(&paths[k]))
                    .unwrap_or(paths.len());
                let batch: Vec<String> = paths[i..j]
                    .par_iter()
                    .map(|p| {
                        let start = Instant::now();
                        let result = read_still(p)
                            .map_err(|e| still_error(p, e))
                            .and_then(|g| detect_gray(&detector, g));
                        let ms = start.elapsed().as_secs_f64() * 1e3;
                        record_json(p, None, None, result, method, &dict_name, ms)
                    })
                    .collect();
                out.extend(batch);
                i = j;
            }
            Ok(out)
        })
    })
}

fn still_error(path: &Path, e: PyErr) -> String {
    // The message without the path prefix (the record names the path).
    let text = Python::attach(|py| e.value(py).to_string());
    let prefix = format!("{}: ", path.display());
    text.strip_prefix(&prefix).unwrap_or(&text).to_string()
}

fn video_records(
    path: &Path,
    detector: &Detector,
    method: Method,
    dict_name: &str,
    first: u64,
    end: Option<u64>,
) -> Vec<String> {
    use rayon::prelude::*;
    let fail = |e: String| {
        vec![record_json(
            path,
            None,
            None,
            Err(e),
            method,
            dict_name,
            0.0,
        )]
    };
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) => return fail(format!("cannot read: {e}")),
    };
    let mut reader = match Y4mReader::new(BufReader::new(file)) {
        Ok(r) => r,
        Err(e) => return fail(e.to_string()),
    };
    let mut out = Vec::new();
    // Straight to the first frame when the frame headers allow it; else by reading.
    if first > 0
        && let Err(e) = reader.seek_to_frame(first)
    {
        return fail(e.to_string());
    }
    while reader.next_index() < first {
        match reader.skip_frame() {
            Ok(Some(_)) => {}
            Ok(None) => return out,
            Err(e) => {
                let k = reader.next_index();
                out.push(record_json(
                    path,
                    Some(k),
                    None,
                    Err(e.to_string()),
                    method,
                    dict_name,
                    0.0,
                ));
                return out;
            }
        }
    }
    let batch_len = 2 * rayon::current_num_threads().max(1);
    loop {
        let mut batch = Vec::with_capacity(batch_len);
        let mut failure = None;
        while batch.len() < batch_len && end.is_none_or(|e| reader.next_index() < e) {
            match reader.read_frame() {
                Ok(Some(f)) => batch.push(f),
                Ok(None) => break,
                Err(e) => {
                    failure = Some((reader.next_index(), e.to_string()));
                    break;
                }
            }
        }
        let done = batch.len() < batch_len || failure.is_some();
        let records: Vec<String> = batch
            .into_par_iter()
            .map(|f| {
                let start = Instant::now();
                let result = detect_gray(detector, f.luma);
                let ms = start.elapsed().as_secs_f64() * 1e3;
                record_json(path, Some(f.index), f.time_s, result, method, dict_name, ms)
            })
            .collect();
        out.extend(records);
        if let Some((k, e)) = failure {
            out.push(record_json(
                path,
                Some(k),
                None,
                Err(e),
                method,
                dict_name,
                0.0,
            ));
        }
        if done {
            return out;
        }
    }
}

/// The seamark library version this module was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _seamark(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SeamarkError", m.py().get_type::<SeamarkError>())?;
    m.add_class::<PyDictionary>()?;
    m.add_class::<PyDetectorParameters>()?;
    m.add_class::<PyY4mReader>()?;
    m.add_function(wrap_pyfunction!(predefined_dictionary, m)?)?;
    m.add_function(wrap_pyfunction!(predefined_dictionaries, m)?)?;
    m.add_function(wrap_pyfunction!(detect, m)?)?;
    m.add_function(wrap_pyfunction!(imread_gray, m)?)?;
    m.add_function(wrap_pyfunction!(clahe, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess_clahe, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess_normalize, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess_threshold, m)?)?;
    m.add_function(wrap_pyfunction!(generate_image_marker, m)?)?;
    m.add_function(wrap_pyfunction!(grid_board_image, m)?)?;
    m.add_function(wrap_pyfunction!(grid_board_object_points, m)?)?;
    m.add_function(wrap_pyfunction!(draw_detected_markers, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_pose_json, m)?)?;
    m.add_function(wrap_pyfunction!(read_camera, m)?)?;
    m.add_function(wrap_pyfunction!(detect_files_json, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
