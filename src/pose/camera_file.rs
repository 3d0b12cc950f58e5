//! Camera files and EXIF intrinsics.
//!
//! Supported formats (auto-detected by [`parse_camera_file`]):
//! - OpenCV `FileStorage` YAML, as `cv::FileStorage` / `cv2.FileStorage` and OpenCV's calibration
//!   samples write it: the `%YAML:1.0` header (which generic YAML 1.2 parsers reject), `---`, and
//!   matrices as `!!opencv-matrix` nodes `{rows, cols, dt, data}` whose `data` sequence may span
//!   lines. Fields: `camera_matrix` (3×3), `distortion_coefficients` (4, 5 or 8 values as 1×N or
//!   N×1), and optionally `image_width`, `image_height`. Other fields are ignored.
//! - OpenCV `FileStorage` JSON: the same fields, matrices as
//!   `{"type_id": "opencv-matrix", "rows": .., "cols": .., "dt": .., "data": [..]}`.
//! - ROS `camera_info` YAML (`camera_calibration_parsers`): `image_width`, `image_height`,
//!   `camera_matrix: {rows, cols, data}`, `distortion_model` (`plumb_bob`, 5 coefficients, or
//!   `rational_polynomial`, 8), `distortion_coefficients: {rows, cols, data}`; and the
//!   `sensor_msgs/CameraInfo` message form with `K` / `D` (or ROS 2's `k` / `d`) as flat lists and
//!   `width` / `height`.
//!
//! The parsers take the file's text and a display name (usually the path) that every error
//! message starts with, followed by the field and what is wrong with it; they never touch the
//! file system. XML `FileStorage` files are recognised and rejected with a message.
//!
//! Without a camera file, [`intrinsics_from_exif`] estimates a distortion-free camera from an
//! image's EXIF tags.

use crate::Error;
use crate::filestorage::{self, Ctx, Node, integer, matrix};

use super::camera::{Camera, Distortion, IntrinsicsSource};

fn build_camera(ctx: &Ctx, root: &Node) -> Result<Camera, Error> {
    if !matches!(root, Node::Map { .. }) {
        return Err(ctx.err(
            "",
            format!("expected a mapping at the top level, found {}", root.kind()),
        ));
    }
    let keys = || match root {
        Node::Map { entries, .. } => entries
            .iter()
            .map(|(k, _)| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", "),
        _ => String::new(),
    };
    // Camera matrix: camera_matrix (OpenCV, ROS) or K / k (CameraInfo message).
    let (kname, knode) = ["camera_matrix", "K", "k"]
        .iter()
        .find_map(|k| root.get(k).map(|n| (*k, n)))
        .ok_or_else(|| {
            ctx.err(
                "camera_matrix",
                format!("missing (the file has {})", keys()),
            )
        })?;
    let (rows, cols, k) = matrix(ctx, kname, knode)?;
    let flat = matches!(knode, Node::Seq(_));
    if (flat && k.len() != 9) || (!flat && (rows, cols) != (3, 3)) {
        return Err(ctx.err(
            kname,
            if flat {
                format!("expected 9 values (3×3), found {}", k.len())
            } else {
                format!("expected a 3×3 matrix, found {rows}×{cols}")
            },
        ));
    }
    let km = [[k[0], k[1], k[2]], [k[3], k[4], k[5]], [k[6], k[7], k[8]]];
    let camera = Camera::from_matrix(&km).map_err(|e| ctx.err(kname, strip_kind(&e)))?;

    // Distortion.
    let (dname, dnode) = ["distortion_coefficients", "D", "d"]
        .iter()
        .find_map(|k| root.get(k).map(|n| (*k, n)))
        .ok_or_else(|| {
            ctx.err(
                "distortion_coefficients",
                format!(
                    "missing (the file has {}; write 4 or 5 zeros for a camera without distortion)",
                    keys()
                ),
            )
        })?;
    let (rows, cols, d) = matrix(ctx, dname, dnode)?;
    if !d.is_empty() && rows != 1 && cols != 1 {
        return Err(ctx.err(dname, format!("expected 1×N or N×1, found {rows}×{cols}")));
    }
    if let Some(model) = root.get("distortion_model") {
        let Node::Scalar { text: model, .. } = model else {
            return Err(ctx.err(
                "distortion_model",
                format!("expected a name, found {}", model.kind()),
            ));
        };
        let ok = match model.as_str() {
            "plumb_bob" => d.is_empty() || d.len() == 4 || d.len() == 5,
            "rational_polynomial" => d.is_empty() || d.len() == 8,
            "equidistant" | "fisheye" | "kannala_brandt" => {
                return Err(ctx.err(
                    "distortion_model",
                    format!("`{model}` (fisheye) is not supported; only plumb_bob and rational_polynomial"),
                ));
            }
            other => {
                return Err(ctx.err(
                    "distortion_model",
                    format!("unknown model `{other}`; expected plumb_bob or rational_polynomial"),
                ));
            }
        };
        if !ok {
            return Err(ctx.err(
                dname,
                format!(
                    "{} coefficients do not fit distortion_model `{model}`",
                    d.len()
                ),
            ));
        }
    }
    let dist = Distortion::new(&d).map_err(|e| ctx.err(dname, strip_kind(&e)))?;
    let mut camera = camera
        .with_distortion(dist)
        .with_source(IntrinsicsSource::File(ctx.file.to_string()));

    // Image size.
    let size_field =
        |names: &[&'static str]| names.iter().find_map(|k| root.get(k).map(|n| (*k, n)));
    let w = size_field(&["image_width", "width"]);
    let h = size_field(&["image_height", "height"]);
    match (w, h) {
        (Some((wn, w)), Some((hn, h))) => {
            let w = integer(ctx, wn, w)?;
            let h = integer(ctx, hn, h)?;
            if w == 0 || h == 0 {
                return Err(ctx.err(if w == 0 { wn } else { hn }, "must be positive"));
            }
            camera = camera.with_image_size(w, h);
        }
        (Some((wn, _)), None) => {
            return Err(ctx.err("image_height", format!("missing (`{wn}` is given)")));
        }
        (None, Some((hn, _))) => {
            return Err(ctx.err("image_width", format!("missing (`{hn}` is given)")));
        }
        (None, None) => {}
    }
    Ok(camera)
}

fn strip_kind(e: &Error) -> String {
    match e {
        Error::InvalidArgument(m) | Error::Decode(m) | Error::Format(m) => m.clone(),
    }
}

/// Parses any supported camera file: OpenCV `FileStorage` YAML or JSON, or ROS `camera_info`
/// YAML (see the module docs). `name` (usually the path) starts every error message.
pub fn parse_camera_file(text: &str, name: &str) -> Result<Camera, Error> {
    let root = filestorage::parse(text, name)?;
    build_camera(&Ctx { file: name }, &root)
}

// ---------------------------------------------------------------------------------------------
// EXIF

/// The outcome of [`intrinsics_from_exif`].
#[derive(Debug, Clone, PartialEq)]
pub enum ExifIntrinsics {
    /// A distortion-free camera estimated from EXIF; its [`Camera::source`] is
    /// [`IntrinsicsSource::Exif`] with a description of the tags used.
    Estimated(Camera),
    /// The image carries no usable focal length: pose cannot be computed without a camera file.
    /// The text says what was missing.
    Unavailable(String),
}

/// Estimates intrinsics for an image of `width × height` pixels from the EXIF tags in its file
/// `bytes` (JPEG, TIFF, PNG, HEIF or WebP; `kamadak-exif`). The principal point is the image
/// centre, `((w − 1)/2, (h − 1)/2)` in OpenCV's pixel-centre coordinates, there is no
/// distortion, and `fx = fy` unless the focal-plane resolutions differ. In order of preference:
///
/// 1. `FocalLength` `F` (mm) with `FocalPlaneXResolution` `Rx` (pixels per
///    `FocalPlaneResolutionUnit`: 2 = inch = 25.4 mm (the default), 3 = cm, 4 = mm, 5 = µm):
///    `fx = F · Rx / unit_mm`, and `fy` likewise from `FocalPlaneYResolution` (`fx` if absent).
///    The resolution refers to the image as the camera wrote it (`PixelXDimension` ×
///    `PixelYDimension`); a resized image scales `fx`, `fy` by `width / PixelXDimension` and
///    `height / PixelYDimension`. This is exact when the tags are right, so it goes first.
/// 2. `FocalLengthIn35mmFilm` `f35` (mm): the focal length that gives a 36 × 24 mm frame the
///    same angle of view. Camera makers match the **diagonal** (the "crop factor" is the ratio of
///    diagonals, `√(36² + 24²) = 43.27 mm`), so for an image of diagonal `d = √(w² + h²)` pixels
///    `fx = fy = f35 · d / 43.27`. For a 3:2 image this is `f35 · max(w, h) / 36`; for 4:3 it is
///    4% more than matching the long side to 36 mm would give. `f35` is a whole number of mm, so
///    expect about ±2% at phone focal lengths (26 mm), plus the maker's own rounding.
///
/// Errors only for a zero-sized image; a file without EXIF, or EXIF without these tags, gives
/// [`ExifIntrinsics::Unavailable`].
pub fn intrinsics_from_exif(
    bytes: &[u8],
    width: u32,
    height: u32,
    name: &str,
) -> Result<ExifIntrinsics, Error> {
    use exif::{In, Tag, Value};
    if width == 0 || height == 0 {
        return Err(Error::InvalidArgument(format!(
            "{name}: image size {width}×{height}"
        )));
    }
    let exif = match exif::Reader::new().read_from_container(&mut std::io::Cursor::new(bytes)) {
        Ok(e) => e,
        Err(e) => {
            return Ok(ExifIntrinsics::Unavailable(format!(
                "{name}: no camera file and no EXIF data ({e}); pose needs the camera intrinsics"
            )));
        }
    };
    let rational = |tag: Tag| -> Option<f64> {
        let f = exif.get_field(tag, In::PRIMARY)?;
        let v = match &f.value {
            Value::Rational(v) => v.first().map(|r| r.to_f64()),
            Value::SRational(v) => v.first().map(|r| r.to_f64()),
            other => other.get_uint(0).map(f64::from),
        }?;
        (v.is_finite() && v > 0.0).then_some(v)
    };
    let uint = |tag: Tag| {
        exif.get_field(tag, In::PRIMARY)
            .and_then(|f| f.value.get_uint(0))
    };
    let (w, h) = (f64::from(width), f64::from(height));
    let (cx, cy) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);

    let focal = rational(Tag::FocalLength);
    let xres = rational(Tag::FocalPlaneXResolution);
    if let (Some(f_mm), Some(xres)) = (focal, xres) {
        let unit = uint(Tag::FocalPlaneResolutionUnit).unwrap_or(2);
        let unit_mm = match unit {
            2 => Some(25.4),
            3 => Some(10.0),
            4 => Some(1.0),
            5 => Some(0.001),
            _ => None,
        };
        if let Some(unit_mm) = unit_mm {
            let yres = rational(Tag::FocalPlaneYResolution).unwrap_or(xres);
            let sx = uint(Tag::PixelXDimension)
                .filter(|&v| v > 0)
                .map_or(1.0, |v| w / f64::from(v));
            let sy = uint(Tag::PixelYDimension)
                .filter(|&v| v > 0)
                .map_or(sx, |v| h / f64::from(v));
            let fx = f_mm * xres / unit_mm * sx;
            let fy = f_mm * yres / unit_mm * sy;
            let camera = Camera::new(fx, fy, cx, cy)?
                .with_image_size(width, height)
                .with_source(IntrinsicsSource::Exif(format!(
                    "EXIF FocalLength {f_mm} mm × FocalPlaneXResolution {xres} px per {unit_mm} mm"
                )));
            return Ok(ExifIntrinsics::Estimated(camera));
        }
    }
    if let Some(f35) = uint(Tag::FocalLengthIn35mmFilm).filter(|&v| v > 0) {
        let diag_35 = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
        let f = f64::from(f35) * (w * w + h * h).sqrt() / diag_35;
        let camera = Camera::new(f, f, cx, cy)?
            .with_image_size(width, height)
            .with_source(IntrinsicsSource::Exif(format!(
                "EXIF FocalLengthIn35mmFilm {f35} mm (diagonal of 43.27 mm)"
            )));
        return Ok(ExifIntrinsics::Estimated(camera));
    }
    Ok(ExifIntrinsics::Unavailable(format!(
        "{name}: no camera file, and the EXIF data has neither FocalLengthIn35mmFilm nor FocalLength \
         with FocalPlaneXResolution; pose needs the camera intrinsics"
    )))
}
