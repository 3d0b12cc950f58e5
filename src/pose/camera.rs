//! The pinhole camera with OpenCV's radial–tangential ("plumb bob" / rational) distortion.
//!
//! A point `(x, y, z)` in camera coordinates (see [`super::rotation`] for the axes) is imaged at
//!
//! ```text
//!   x' = x/z, y' = y/z, r² = x'² + y'²
//!   radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)
//!   x'' = x' · radial + 2 p1 x'y' + p2 (r² + 2x'²)
//!   y'' = y' · radial + p1 (r² + 2y'²) + 2 p2 x'y'
//!   u = fx · x'' + cx,  v = fy · y'' + cy
//! ```
//!
//! exactly as `cv::projectPoints` evaluates it (OpenCV 4.14, `calibration_base.cpp`), with the
//! coefficients in OpenCV's order `k1, k2, p1, p2[, k3[, k4, k5, k6]]` (4, 5 or 8 of them; the
//! thin-prism and tilted models with 12 or 14 are not supported). The camera matrix has no skew,
//! like the `K` that OpenCV's calibration produces (`projectPoints` ignores `K[0][1]` anyway).

// Numeric code: indices follow the formulas (and OpenCV's code) it implements.
#![allow(clippy::needless_range_loop)]

use crate::Error;

use super::rotation::{Mat3, mat_vec, rodrigues_to_matrix_with_jacobian};

/// An image point given to the pose solvers: `[f32; 2]` / `(f32, f32)` (the precision of OpenCV's
/// `Point2f` corners, which the ArUco detector outputs) or `[f64; 2]` / `(f64, f64)`.
///
/// The precision matters for parity: `cv::solvePnP` with IPPE undistorts `float` corners into
/// `float` normalised coordinates, so the solvers round those to `f32` too when the input is
/// single precision.
pub trait ImagePoint: Copy + private::Sealed {
    /// Whether the point came in single precision.
    const SINGLE_PRECISION: bool;
    /// The coordinates as `f64` (exact).
    fn xy(self) -> [f64; 2];
}

mod private {
    pub trait Sealed {}
    impl Sealed for [f32; 2] {}
    impl Sealed for [f64; 2] {}
    impl Sealed for (f32, f32) {}
    impl Sealed for (f64, f64) {}
}

impl ImagePoint for [f32; 2] {
    const SINGLE_PRECISION: bool = true;
    fn xy(self) -> [f64; 2] {
        [f64::from(self[0]), f64::from(self[1])]
    }
}
impl ImagePoint for [f64; 2] {
    const SINGLE_PRECISION: bool = false;
    fn xy(self) -> [f64; 2] {
        self
    }
}
impl ImagePoint for (f32, f32) {
    const SINGLE_PRECISION: bool = true;
    fn xy(self) -> [f64; 2] {
        [f64::from(self.0), f64::from(self.1)]
    }
}
impl ImagePoint for (f64, f64) {
    const SINGLE_PRECISION: bool = false;
    fn xy(self) -> [f64; 2] {
        [self.0, self.1]
    }
}

/// OpenCV's distortion coefficients `k1, k2, p1, p2[, k3[, k4, k5, k6]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distortion {
    /// `k1, k2, p1, p2, k3, k4, k5, k6`; the ones not given are 0.
    k: [f64; 8],
    /// How many were given: 0, 4, 5 or 8.
    len: usize,
}

impl Distortion {
    /// No distortion.
    pub const NONE: Distortion = Distortion {
        k: [0.0; 8],
        len: 0,
    };

    /// From 0, 4, 5 or 8 coefficients in OpenCV's order. Other counts (including OpenCV's 12 and
    /// 14 of the thin-prism and tilted models) and non-finite values are an error.
    pub fn new(coefficients: &[f64]) -> Result<Distortion, Error> {
        let len = coefficients.len();
        if !matches!(len, 0 | 4 | 5 | 8) {
            return Err(Error::InvalidArgument(format!(
                "{len} distortion coefficients; expected 4 (k1 k2 p1 p2), 5 (… k3) or 8 (… k4 k5 k6){}",
                if len == 12 || len == 14 {
                    " (the thin-prism and tilted models are not supported)"
                } else {
                    ""
                }
            )));
        }
        if let Some(i) = coefficients.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "distortion coefficient {} is {}",
                i + 1,
                coefficients[i]
            )));
        }
        let mut k = [0.0; 8];
        k[..len].copy_from_slice(coefficients);
        Ok(Distortion { k, len })
    }

    /// The coefficients as given (0, 4, 5 or 8 of them).
    pub fn coefficients(&self) -> &[f64] {
        &self.k[..self.len]
    }

    /// All eight, `k1, k2, p1, p2, k3, k4, k5, k6`, the missing ones 0.
    pub fn all(&self) -> [f64; 8] {
        self.k
    }

    /// True when every coefficient is 0 (the model is then the plain pinhole).
    pub fn is_zero(&self) -> bool {
        self.k.iter().all(|&v| v == 0.0)
    }
}

impl Default for Distortion {
    fn default() -> Self {
        Distortion::NONE
    }
}

/// Where a camera's intrinsics came from.
#[derive(Debug, Clone, PartialEq)]
pub enum IntrinsicsSource {
    /// Given in code.
    Given,
    /// Read from a camera file (the name given to the parser).
    File(String),
    /// Estimated from an image's EXIF tags (see [`super::camera_file::intrinsics_from_exif`]).
    Exif(String),
}

/// A pinhole camera: focal lengths and principal point in pixels (OpenCV's
/// `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`), distortion, and optionally the image size it
/// was calibrated for.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    distortion: Distortion,
    image_size: Option<(u32, u32)>,
    source: IntrinsicsSource,
}

/// The result of comparing a camera's calibrated image size with an input image
/// ([`Camera::check_image_size`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageSizeCheck {
    /// The sizes are equal.
    Matches,
    /// The camera does not say which image size it was calibrated for; the caller should say so.
    Unknown,
}

impl Camera {
    /// A camera without distortion. `fx`, `fy` must be positive and finite, `cx`, `cy` finite.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Camera, Error> {
        for (name, v) in [("fx", fx), ("fy", fy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "focal length {name} = {v}; it must be a positive number of pixels"
                )));
            }
        }
        for (name, v) in [("cx", cx), ("cy", cy)] {
            if !v.is_finite() {
                return Err(Error::InvalidArgument(format!(
                    "principal point {name} = {v}"
                )));
            }
        }
        Ok(Camera {
            fx,
            fy,
            cx,
            cy,
            distortion: Distortion::NONE,
            image_size: None,
            source: IntrinsicsSource::Given,
        })
    }

    /// From OpenCV's 3×3 camera matrix (row-major). The matrix must be
    /// `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`: skew or a last row other than `[0, 0, 1]` is an
    /// error rather than silently ignored as `cv::projectPoints` does.
    pub fn from_matrix(k: &Mat3) -> Result<Camera, Error> {
        if k.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "camera matrix {k:?} is not finite"
            )));
        }
        if k[0][1] != 0.0 {
            return Err(Error::InvalidArgument(format!(
                "camera matrix has skew K[0][1] = {}; only skew-free cameras are supported",
                k[0][1]
            )));
        }
        if k[1][0] != 0.0 || k[2][0] != 0.0 || k[2][1] != 0.0 || (k[2][2] - 1.0).abs() > 1e-12 {
            return Err(Error::InvalidArgument(format!(
                "camera matrix {k:?} is not of the form [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"
            )));
        }
        Camera::new(k[0][0], k[1][1], k[0][2], k[1][2])
    }

    /// The same camera with distortion.
    pub fn with_distortion(mut self, distortion: Distortion) -> Camera {
        self.distortion = distortion;
        self
    }

    /// The same camera with the image size (width, height) in pixels it was calibrated for.
    pub fn with_image_size(mut self, width: u32, height: u32) -> Camera {
        self.image_size = Some((width, height));
        self
    }

    /// The same camera with its provenance set.
    pub fn with_source(mut self, source: IntrinsicsSource) -> Camera {
        self.source = source;
        self
    }

    /// `fx` in pixels.
    pub fn fx(&self) -> f64 {
        self.fx
    }
    /// `fy` in pixels.
    pub fn fy(&self) -> f64 {
        self.fy
    }
    /// `cx` in pixels.
    pub fn cx(&self) -> f64 {
        self.cx
    }
    /// `cy` in pixels.
    pub fn cy(&self) -> f64 {
        self.cy
    }
    /// OpenCV's camera matrix `K`.
    pub fn matrix(&self) -> Mat3 {
        [
            [self.fx, 0.0, self.cx],
            [0.0, self.fy, self.cy],
            [0.0, 0.0, 1.0],
        ]
    }
    /// The distortion coefficients.
    pub fn distortion(&self) -> &Distortion {
        &self.distortion
    }
    /// The calibrated image size (width, height), when known.
    pub fn image_size(&self) -> Option<(u32, u32)> {
        self.image_size
    }
    /// Where the intrinsics came from.
    pub fn source(&self) -> &IntrinsicsSource {
        &self.source
    }

    /// Checks the camera's calibrated image size against the size of the image it is about to be
    /// used on. Equal sizes give [`ImageSizeCheck::Matches`], an unknown calibrated size gives
    /// [`ImageSizeCheck::Unknown`] (a warning to pass on), and different sizes are an error: the
    /// intrinsics of another resolution are wrong for this image. When the image is a pure resize
    /// of the calibrated one, [`Camera::scaled`] gives the right intrinsics explicitly.
    pub fn check_image_size(&self, width: u32, height: u32) -> Result<ImageSizeCheck, Error> {
        match self.image_size {
            None => Ok(ImageSizeCheck::Unknown),
            Some((w, h)) if (w, h) == (width, height) => Ok(ImageSizeCheck::Matches),
            Some((w, h)) => {
                let hint = if u64::from(w) * u64::from(height) == u64::from(h) * u64::from(width) {
                    format!(
                        "; the aspect ratio is the same, so if the image was only resized the \
                         intrinsics can be scaled by {}",
                        f64::from(width) / f64::from(w)
                    )
                } else {
                    String::new()
                };
                Err(Error::InvalidArgument(format!(
                    "{}the camera was calibrated for {w}×{h} images but the image is {width}×{height}{hint}",
                    match &self.source {
                        IntrinsicsSource::File(name) => format!("{name}: "),
                        _ => String::new(),
                    }
                )))
            }
        }
    }

    /// The camera for images resized by `(sx, sy)` from the calibrated ones (pixel coordinates
    /// scaled about the top-left pixel centre as `cv::resize` maps them: `u' = sx·(u + ½) − ½`).
    /// The distortion coefficients act on normalised coordinates and do not change.
    pub fn scaled(&self, sx: f64, sy: f64) -> Result<Camera, Error> {
        if !(sx.is_finite() && sx > 0.0 && sy.is_finite() && sy > 0.0) {
            return Err(Error::InvalidArgument(format!("scale factors {sx}, {sy}")));
        }
        let mut c = Camera::new(
            self.fx * sx,
            self.fy * sy,
            sx * (self.cx + 0.5) - 0.5,
            sy * (self.cy + 0.5) - 0.5,
        )?
        .with_distortion(self.distortion)
        .with_source(self.source.clone());
        c.image_size = self.image_size.map(|(w, h)| {
            (
                (f64::from(w) * sx).round() as u32,
                (f64::from(h) * sy).round() as u32,
            )
        });
        Ok(c)
    }

    /// Applies distortion and the camera matrix to a normalised point `(x/z, y/z)`, as
    /// `cv::projectPoints` does.
    pub fn distort_normalized(&self, p: [f64; 2]) -> [f64; 2] {
        let [x, y] = p;
        let k = &self.distortion.k;
        let r2 = x * x + y * y;
        let r4 = r2 * r2;
        let r6 = r4 * r2;
        let a1 = 2.0 * x * y;
        let a2 = r2 + 2.0 * x * x;
        let a3 = r2 + 2.0 * y * y;
        let cdist = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
        let icdist2 = 1.0 / (1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6);
        let xd = x * cdist * icdist2 + k[2] * a1 + k[3] * a2;
        let yd = y * cdist * icdist2 + k[2] * a3 + k[3] * a1;
        [xd * self.fx + self.cx, yd * self.fy + self.cy]
    }

    /// Projects a point given in camera coordinates (`z = 0` is treated as `z = 1`, as OpenCV
    /// does; points behind the camera are projected through the centre like any other).
    pub fn project_camera_point(&self, p: [f64; 3]) -> [f64; 2] {
        let iz = if p[2] != 0.0 { 1.0 / p[2] } else { 1.0 };
        self.distort_normalized([p[0] * iz, p[1] * iz])
    }

    /// `cv::projectPoints(object_points, rvec, tvec, K, dist)`: the image of marker-frame points
    /// under the pose `(rvec, tvec)`.
    pub fn project_points(
        &self,
        object_points: &[[f64; 3]],
        rvec: [f64; 3],
        tvec: [f64; 3],
    ) -> Vec<[f64; 2]> {
        let (r, _) = rodrigues_to_matrix_with_jacobian(rvec);
        self.project_points_with_matrix(object_points, &r, tvec)
    }

    /// As [`Camera::project_points`] with the rotation given as a matrix.
    pub fn project_points_with_matrix(
        &self,
        object_points: &[[f64; 3]],
        r: &Mat3,
        tvec: [f64; 3],
    ) -> Vec<[f64; 2]> {
        object_points
            .iter()
            .map(|&p| {
                let q = mat_vec(r, p);
                self.project_camera_point([q[0] + tvec[0], q[1] + tvec[1], q[2] + tvec[2]])
            })
            .collect()
    }

    /// `cv::projectPoints` with the derivatives `dpdr` and `dpdt`: for each point its image and
    /// the 2×6 Jacobian `[∂(u, v)/∂rvec | ∂(u, v)/∂tvec]` (rows u, v).
    pub fn project_points_with_jacobian(
        &self,
        object_points: &[[f64; 3]],
        rvec: [f64; 3],
        tvec: [f64; 3],
        image_points: &mut Vec<[f64; 2]>,
        jacobian: &mut Vec<[[f64; 6]; 2]>,
    ) {
        let (r, drdr) = rodrigues_to_matrix_with_jacobian(rvec);
        let k = &self.distortion.k;
        let (fx, fy) = (self.fx, self.fy);
        image_points.clear();
        jacobian.clear();
        for &[mx, my, mz] in object_points {
            let x0 = r[0][0] * mx + r[0][1] * my + r[0][2] * mz + tvec[0];
            let y0 = r[1][0] * mx + r[1][1] * my + r[1][2] * mz + tvec[1];
            let z0 = r[2][0] * mx + r[2][1] * my + r[2][2] * mz + tvec[2];
            let z = if z0 != 0.0 { 1.0 / z0 } else { 1.0 };
            let x = x0 * z;
            let y = y0 * z;
            let r2 = x * x + y * y;
            let r4 = r2 * r2;
            let r6 = r4 * r2;
            let a1 = 2.0 * x * y;
            let a2 = r2 + 2.0 * x * x;
            let a3 = r2 + 2.0 * y * y;
            let cdist = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
            let icdist2 = 1.0 / (1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6);
            let xd = x * cdist * icdist2 + k[2] * a1 + k[3] * a2;
            let yd = y * cdist * icdist2 + k[2] * a3 + k[3] * a1;
            image_points.push([xd * fx + self.cx, yd * fy + self.cy]);

            // The chain rule through the distortion model, as OpenCV's projectPoints writes it.
            let d_dist = |dxd: f64, dyd: f64| -> (f64, f64) {
                let dr2 = 2.0 * x * dxd + 2.0 * y * dyd;
                let dcdist = k[0] * dr2 + 2.0 * k[1] * r2 * dr2 + 3.0 * k[4] * r4 * dr2;
                let dicdist2 = -icdist2
                    * icdist2
                    * (k[5] * dr2 + 2.0 * k[6] * r2 * dr2 + 3.0 * k[7] * r4 * dr2);
                let da1 = 2.0 * (x * dyd + y * dxd);
                let dmx = dxd * cdist * icdist2
                    + x * dcdist * icdist2
                    + x * cdist * dicdist2
                    + k[2] * da1
                    + k[3] * (dr2 + 4.0 * x * dxd);
                let dmy = dyd * cdist * icdist2
                    + y * dcdist * icdist2
                    + y * cdist * dicdist2
                    + k[2] * (dr2 + 4.0 * y * dyd)
                    + k[3] * da1;
                (fx * dmx, fy * dmy)
            };
            let mut jrow = [[0.0; 6]; 2];
            // d/dt
            let dxdt = [z, 0.0, -x * z];
            let dydt = [0.0, z, -y * z];
            for j in 0..3 {
                let (du, dv) = d_dist(dxdt[j], dydt[j]);
                jrow[0][3 + j] = du;
                jrow[1][3 + j] = dv;
            }
            // d/dr
            for j in 0..3 {
                let d = &drdr[j];
                let dx0 = mx * d[0] + my * d[1] + mz * d[2];
                let dy0 = mx * d[3] + my * d[4] + mz * d[5];
                let dz0 = mx * d[6] + my * d[7] + mz * d[8];
                let dxdr = z * (dx0 - x * dz0);
                let dydr = z * (dy0 - y * dz0);
                // OpenCV groups the radial terms as (k1 + 2 k2 r² + 3 k3 r⁴)·dr2; the same value.
                let (du, dv) = d_dist(dxdr, dydr);
                jrow[0][j] = du;
                jrow[1][j] = dv;
            }
            jacobian.push(jrow);
        }
    }

    /// `cv::undistortPoints(src, dst, K, dist)` for one point: the normalised coordinates
    /// `(x/z, y/z)` of the ray through pixel `p`. With distortion this is OpenCV's fixed-point
    /// iteration with its default criteria (exactly 5 iterations, no tolerance test), so the result
    /// matches OpenCV's rather than the exact inverse of [`Camera::distort_normalized`]; if the
    /// radial factor becomes negative OpenCV's fallback (the undistorted-by-K point) is returned.
    pub fn undistort_point(&self, p: [f64; 2]) -> [f64; 2] {
        let ifx = 1.0 / self.fx;
        let ify = 1.0 / self.fy;
        let x0 = (p[0] - self.cx) * ifx;
        let y0 = (p[1] - self.cy) * ify;
        if self.distortion.len == 0 || self.distortion.is_zero() {
            return [x0, y0];
        }
        let k = &self.distortion.k;
        let (mut x, mut y) = (x0, y0);
        for _ in 0..UNDISTORT_ITERATIONS {
            let r2 = x * x + y * y;
            let icdist = (1.0 + ((k[7] * r2 + k[6]) * r2 + k[5]) * r2)
                / (1.0 + ((k[4] * r2 + k[1]) * r2 + k[0]) * r2);
            if icdist < 0.0 {
                return [x0, y0];
            }
            let delta_x = 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x);
            let delta_y = k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y;
            // OpenCV's damped iteration with alpha = 1 (never damped without its EPS criterion).
            x = (x0 - delta_x) * icdist;
            y = (y0 - delta_y) * icdist;
        }
        [x, y]
    }

    /// `cv::undistortPoints` for many points (normalised coordinates).
    pub fn undistort_points(&self, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        points.iter().map(|&p| self.undistort_point(p)).collect()
    }

    /// `cv::undistortPoints(src, dst, K, dist, noArray(), K)`: undistorted points in pixels of
    /// the same camera without distortion.
    pub fn undistort_points_to_pixels(&self, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        points
            .iter()
            .map(|&p| {
                let [x, y] = self.undistort_point(p);
                [x * self.fx + self.cx, y * self.fy + self.cy]
            })
            .collect()
    }

    /// The RMS reprojection error of a pose, as `cv::solvePnPGeneric` reports it:
    /// `‖project(object) − image‖₂ / √(2n)`.
    pub fn rms_reprojection_error<P: ImagePoint>(
        &self,
        object_points: &[[f64; 3]],
        image_points: &[P],
        r: &Mat3,
        tvec: [f64; 3],
    ) -> f64 {
        let n = object_points.len().min(image_points.len());
        if n == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for (o, i) in object_points.iter().zip(image_points) {
            let q = mat_vec(r, *o);
            let p = self.project_camera_point([q[0] + tvec[0], q[1] + tvec[1], q[2] + tvec[2]]);
            let [u, v] = i.xy();
            sum += (p[0] - u) * (p[0] - u) + (p[1] - v) * (p[1] - v);
        }
        sum.sqrt() / ((2 * n) as f64).sqrt()
    }
}

/// `cv::undistortPoints`' default `TermCriteria(MAX_ITER, 5, 0.01)`: five iterations.
pub const UNDISTORT_ITERATIONS: usize = 5;
