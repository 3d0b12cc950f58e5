//! IPPE: Infinitesimal Plane-Based Pose Estimation (T. Collins and A. Bartoli, "Infinitesimal
//! Plane-Based Pose Estimation", IJCV 109(3):252–286, 2014), as OpenCV 4.14 implements it in
//! `modules/calib3d/src/ippe.cpp` (`IPPE::PoseSolver`) for `SOLVEPNP_IPPE_SQUARE` and
//! `SOLVEPNP_IPPE`.
//!
//! IPPE takes the homography `H` from the model plane to the normalised image, and its Jacobian
//! `J` at the model origin. The rotations whose first two columns, seen through the projection at
//! the image `v` of the origin, reproduce `J` are exactly two: mirror images of each other about
//! the viewing ray through `v` (precisely: the in-plane axes of one are the reflection of the
//! other's through the plane orthogonal to the unit ray `v̂`, and the plane normals satisfy
//! `n₂ = 2(v̂·n₁)v̂ − n₁`). Each rotation gets its least-squares translation. When the marker is
//! small or seen nearly face-on the two reproject almost equally well: that is the well-known
//! pose "flip", and why both are returned with their errors.
//!
//! Differences from OpenCV, both where OpenCV's output is wrong:
//! - OpenCV converts IPPE's rotation matrices to rotation vectors with its own `rot2vec`
//!   (`acos` of the trace), which loses all accuracy close to a rotation of π, i.e. for a marker
//!   seen exactly face-on: it then returns the identity rotation (a marker facing away from the
//!   camera, reprojection error of tens of pixels). Here rotation vectors come from the rotation
//!   matrix by `cv::Rodrigues`' formulas (with its π branch), so the two agree everywhere except
//!   within ~1e-4 rad of π, where OpenCV's are wrong.
//! - Where rounding makes `1 − r̃₀₀² − r̃₁₀²` slightly negative (again the face-on case), OpenCV
//!   takes the square root of a negative number (NaN); here it is clamped at 0.

// Numeric code: indices follow the formulas (and OpenCV's code) it implements.
#![allow(clippy::needless_range_loop)]

use crate::Error;

use super::camera::{Camera, ImagePoint};
use super::rotation::{Mat3, mat_mul, rodrigues_to_matrix};
use super::{Pose, PoseSolution};

/// OpenCV's `IPPE_SMALL` (1e-3): the tolerance for "on the plane z = 0" and for degenerate
/// model points.
const IPPE_SMALL: f64 = 1e-3;

/// Both IPPE solutions, in OpenCV's order (best first), and how ambiguous the view is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IppeSolution {
    /// The two poses with their RMS reprojection errors in pixels. The order is OpenCV's: by the
    /// reprojection error that IPPE computes internally (in normalised coordinates, without
    /// distortion, in `float`), which in all but contrived cases is also the order of the
    /// reported pixel errors.
    pub solutions: [PoseSolution; 2],
    /// `solutions[0].reprojection_error / solutions[1].reprojection_error`: near 0 the best pose
    /// is clearly better; near 1 the two explain the corners equally well and the choice between
    /// them (the "flip") is a guess. Both errors 0 gives 1.
    pub ambiguity: f64,
}

impl IppeSolution {
    /// The best solution (OpenCV's `solvePnP(..., SOLVEPNP_IPPE_SQUARE)` result).
    pub fn best(&self) -> &PoseSolution {
        &self.solutions[0]
    }
    /// The other solution.
    pub fn alternative(&self) -> &PoseSolution {
        &self.solutions[1]
    }
}

/// The marker corners in the marker frame as `SOLVEPNP_IPPE_SQUARE` requires them, in OpenCV's
/// order: `(−s/2, s/2, 0), (s/2, s/2, 0), (s/2, −s/2, 0), (−s/2, −s/2, 0)` (top-left, top-right,
/// bottom-right, bottom-left as the ArUco detector returns the image corners).
pub fn square_object_points(marker_length: f64) -> [[f64; 3]; 4] {
    let h = marker_length / 2.0;
    [[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]]
}

/// `cv::solvePnPGeneric(square_object_points(marker_length), corners, K, dist, ...,
/// SOLVEPNP_IPPE_SQUARE)`: both poses of a square marker of side `marker_length` from its four
/// image corners (in the order of [`square_object_points`]), with `cv::undistortPoints` applied
/// to the corners first as OpenCV does.
///
/// Errors: a non-positive or non-finite length, non-finite corners, or degenerate corners
/// (OpenCV's "Determinant is zero!" / "gamma is zero." cases, where it returns no solution).
pub fn solve_ippe_square<P: ImagePoint>(
    camera: &Camera,
    marker_length: f64,
    corners: &[P; 4],
) -> Result<IppeSolution, Error> {
    if !(marker_length.is_finite() && marker_length > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "marker length {marker_length}; it must be positive"
        )));
    }
    check_finite(corners)?;
    let normalized: [[f64; 2]; 4] = std::array::from_fn(|i| undistort::<P>(camera, corners[i]));
    let half = marker_length / 2.0;
    let object2d = [[-half, half], [half, half], [half, -half], [-half, -half]];
    let object3d = square_object_points(marker_length);
    let h = homography_from_square_points(&normalized, half)?;
    let (ma, mb) = solve_canonical_form(&object2d, &normalized, &h)?;
    let ma = Pose::from_rotation_tvec(orthonormalize(&ma.0), ma.1);
    let mb = Pose::from_rotation_tvec(orthonormalize(&mb.0), mb.1);
    finish(camera, &object3d, &normalized, corners, ma, mb)
}

/// `cv::solvePnPGeneric(object_points, image_points, K, dist, ..., SOLVEPNP_IPPE)`: both IPPE
/// poses for four or more coplanar object points (any plane; OpenCV's canonical transform moves
/// them to `z = 0`), image points undistorted first.
///
/// Errors: fewer than 4 points, different counts, non-finite values, points that are not
/// coplanar (to OpenCV's 1e-3 tolerance, in object units) or degenerate.
pub fn solve_ippe<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image_points: &[P],
) -> Result<IppeSolution, Error> {
    let n = object_points.len();
    if n < 4 || n != image_points.len() {
        return Err(Error::InvalidArgument(format!(
            "IPPE needs at least 4 point pairs; got {n} object and {} image points",
            image_points.len()
        )));
    }
    check_finite(image_points)?;
    if object_points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument(
            "object points must be finite".into(),
        ));
    }
    let normalized: Vec<[f64; 2]> = image_points
        .iter()
        .map(|&p| undistort::<P>(camera, p))
        .collect();
    let (canonical, m2c) = make_canonical_object_points(object_points)?;
    let h = homography_ho(&canonical, &normalized)?;
    let (ma, mb) = solve_canonical_form(&canonical, &normalized, &h)?;
    // Back from the canonical frame: M = M_canon · M_model→canon.
    let compose = |(r, t): (Mat3, [f64; 3])| {
        let rot = orthonormalize(&mat_mul(&r, &m2c.0));
        let tt = super::rotation::mat_vec(&r, m2c.1);
        Pose::from_rotation_tvec(rot, [tt[0] + t[0], tt[1] + t[1], tt[2] + t[2]])
    };
    let ma = compose(ma);
    let mb = compose(mb);
    finish(camera, object_points, &normalized, image_points, ma, mb)
}

/// One Björck–Bowie step `R ← R (3I − RᵀR)/2` towards the nearest rotation. IPPE's rotations
/// are orthonormal up to the conditioning of `√(1 − r̃₀₀² − r̃₁₀²)` (1e-12 and worse when an
/// in-plane axis is nearly perpendicular to the viewing ray); the step squares that error and
/// moves the matrix by no more than it.
fn orthonormalize(r: &Mat3) -> Mat3 {
    let rtr = mat_mul(&super::rotation::transpose(r), r);
    let k: Mat3 = std::array::from_fn(|i| {
        std::array::from_fn(|j| 0.5 * (if i == j { 3.0 } else { 0.0 } - rtr[i][j]))
    });
    mat_mul(r, &k)
}

fn check_finite<P: ImagePoint>(points: &[P]) -> Result<(), Error> {
    if points.iter().any(|p| p.xy().iter().any(|v| !v.is_finite())) {
        return Err(Error::InvalidArgument("image points must be finite".into()));
    }
    Ok(())
}

/// `cv::undistortPoints` of one image point, rounded to `float` when the input was `float` (the
/// output array of `undistortPoints` has the input's depth).
fn undistort<P: ImagePoint>(camera: &Camera, p: P) -> [f64; 2] {
    let [x, y] = camera.undistort_point(p.xy());
    if P::SINGLE_PRECISION {
        [f64::from(x as f32), f64::from(y as f32)]
    } else {
        [x, y]
    }
}

/// Orders the two poses as OpenCV does and attaches the pixel reprojection errors.
fn finish<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    normalized: &[[f64; 2]],
    image_points: &[P],
    ma: Pose,
    mb: Pose,
) -> Result<IppeSolution, Error> {
    // IPPE::PoseSolver::sortPosesByReprojError puts Mb first unless err(Ma) < err(Mb);
    // solvePnPGeneric then swaps the pair unless err1 < err2: Ma comes first iff erra <= errb.
    let erra = eval_reproj_error_f32(object_points, normalized, &ma);
    let errb = eval_reproj_error_f32(object_points, normalized, &mb);
    let (first, second) = if erra <= errb || (erra.is_nan() && !errb.is_nan()) {
        // The NaN case: OpenCV's comparisons are all false, which also selects Ma first.
        (ma, mb)
    } else {
        (mb, ma)
    };
    let solution = |pose: Pose| PoseSolution {
        reprojection_error: camera.rms_reprojection_error(
            object_points,
            image_points,
            &pose.rotation,
            pose.tvec,
        ),
        pose,
    };
    let s0 = solution(first);
    let s1 = solution(second);
    let finite = |s: &PoseSolution| {
        s.pose
            .rotation
            .iter()
            .flatten()
            .chain(&s.pose.tvec)
            .chain(&s.pose.rvec)
            .all(|v| v.is_finite())
    };
    if !finite(&s0) || !finite(&s1) {
        return Err(Error::InvalidArgument(
            "degenerate points: IPPE produced no finite pose".into(),
        ));
    }
    let ambiguity = if s1.reprojection_error > 0.0 {
        s0.reprojection_error / s1.reprojection_error
    } else {
        1.0
    };
    Ok(IppeSolution {
        solutions: [s0, s1],
        ambiguity,
    })
}

/// `IPPE::PoseSolver::evalReprojError`: RMS error in normalised coordinates, accumulated in
/// `float` as OpenCV does (it decides the order of the two solutions).
fn eval_reproj_error_f32(object_points: &[[f64; 3]], normalized: &[[f64; 2]], pose: &Pose) -> f32 {
    // OpenCV projects with the rotation vector (through cv::Rodrigues), not the matrix.
    let r = rodrigues_to_matrix(pose.rvec);
    let t = pose.tvec;
    let mut err = 0.0f32;
    for (o, m) in object_points.iter().zip(normalized) {
        let x = r[0][0] * o[0] + r[0][1] * o[1] + r[0][2] * o[2] + t[0];
        let y = r[1][0] * o[0] + r[1][1] * o[1] + r[1][2] * o[2] + t[1];
        let z = r[2][0] * o[0] + r[2][1] * o[1] + r[2][2] * o[2] + t[2];
        let iz = if z != 0.0 { 1.0 / z } else { 1.0 };
        let dx = (x * iz - m[0]) as f32;
        let dy = (y * iz - m[1]) as f32;
        err += dx * dx + dy * dy;
    }
    (err / (2.0f32 * object_points.len() as f32)).sqrt()
}

/// `IPPE::PoseSolver::homographyFromSquarePoints`: the analytic homography from the canonical
/// square `(∓h, ±h)` to four normalised image points.
fn homography_from_square_points(pts: &[[f64; 2]; 4], half: f64) -> Result<Mat3, Error> {
    let (p1x, p1y) = (-pts[0][0], -pts[0][1]);
    let (p2x, p2y) = (-pts[1][0], -pts[1][1]);
    let (p3x, p3y) = (-pts[2][0], -pts[2][1]);
    let (p4x, p4y) = (-pts[3][0], -pts[3][1]);
    let det = half
        * (p1x * p2y - p2x * p1y - p1x * p4y + p2x * p3y - p3x * p2y + p4x * p1y + p3x * p4y
            - p4x * p3y);
    if det.abs() < 1e-9 {
        return Err(Error::InvalidArgument(
            "degenerate marker corners: the homography determinant is zero (OpenCV: \
             \"Determinant is zero!\")"
                .into(),
        ));
    }
    let di = -1.0 / det;
    let mut h = [[0.0; 3]; 3];
    h[0][0] = di
        * (p1x * p3x * p2y - p2x * p3x * p1y - p1x * p4x * p2y + p2x * p4x * p1y - p1x * p3x * p4y
            + p1x * p4x * p3y
            + p2x * p3x * p4y
            - p2x * p4x * p3y);
    h[0][1] = di
        * (p1x * p2x * p3y - p1x * p3x * p2y - p1x * p2x * p4y + p2x * p4x * p1y + p1x * p3x * p4y
            - p3x * p4x * p1y
            - p2x * p4x * p3y
            + p3x * p4x * p2y);
    h[0][2] = di
        * half
        * (p1x * p2x * p3y - p2x * p3x * p1y - p1x * p2x * p4y + p1x * p4x * p2y - p1x * p4x * p3y
            + p3x * p4x * p1y
            + p2x * p3x * p4y
            - p3x * p4x * p2y);
    h[1][0] = di
        * (p1x * p2y * p3y - p2x * p1y * p3y - p1x * p2y * p4y + p2x * p1y * p4y - p3x * p1y * p4y
            + p4x * p1y * p3y
            + p3x * p2y * p4y
            - p4x * p2y * p3y);
    h[1][1] = di
        * (p2x * p1y * p3y - p3x * p1y * p2y - p1x * p2y * p4y + p4x * p1y * p2y + p1x * p3y * p4y
            - p4x * p1y * p3y
            - p2x * p3y * p4y
            + p3x * p2y * p4y);
    h[1][2] = di
        * half
        * (p1x * p2y * p3y - p3x * p1y * p2y - p2x * p1y * p4y + p4x * p1y * p2y - p1x * p3y * p4y
            + p3x * p1y * p4y
            + p2x * p3y * p4y
            - p4x * p2y * p3y);
    h[2][0] = -di
        * (p1x * p3y - p3x * p1y - p1x * p4y - p2x * p3y + p3x * p2y + p4x * p1y + p2x * p4y
            - p4x * p2y);
    h[2][1] = di
        * (p1x * p2y - p2x * p1y - p1x * p3y + p3x * p1y + p2x * p4y - p4x * p2y - p3x * p4y
            + p4x * p3y);
    h[2][2] = 1.0;
    Ok(h)
}

/// `IPPE::PoseSolver::rotateVec2ZAxis`: a rotation taking the direction of `a` to the z axis.
fn rotate_vec_to_z_axis(a: [f64; 3]) -> Mat3 {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let (ax, ay, az) = (a[0] / n, a[1] / n, a[2] / n);
    let c = az;
    if (1.0 + c).abs() < f64::from(f32::EPSILON) {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    }
    let d = 1.0 / (1.0 + c);
    let (ax2, ay2, axay) = (ax * ax, ay * ay, ax * ay);
    [
        [-ax2 * d + 1.0, -axay * d, -ax],
        [-axay * d, -ay2 * d + 1.0, -ay],
        [ax, ay, 1.0 - (ax2 + ay2) * d],
    ]
}

/// `IPPE::PoseSolver::solveCanonicalForm`: the two poses (rotation, translation) in the
/// canonical frame, from the homography `h` of the canonical model points.
#[allow(clippy::type_complexity)]
fn solve_canonical_form(
    object2d: &[[f64; 2]],
    normalized: &[[f64; 2]],
    h: &Mat3,
) -> Result<((Mat3, [f64; 3]), (Mat3, [f64; 3])), Error> {
    // The Jacobian of the homography at (0, 0) and the image of (0, 0).
    let j00 = h[0][0] - h[2][0] * h[0][2];
    let j01 = h[0][1] - h[2][1] * h[0][2];
    let j10 = h[1][0] - h[2][0] * h[1][2];
    let j11 = h[1][1] - h[2][1] * h[1][2];
    let (v0, v1) = (h[0][2], h[1][2]);
    let (ra, rb) = compute_rotations(j00, j01, j10, j11, v0, v1)?;
    let ta = compute_translation(object2d, normalized, &ra);
    let tb = compute_translation(object2d, normalized, &rb);
    Ok(((ra, ta), (rb, tb)))
}

/// `IPPE::PoseSolver::computeRotations`: the two rotations consistent with the Jacobian `J` of
/// the homography at the point whose image is `(p, q)` (Collins & Bartoli, section 4).
fn compute_rotations(
    j00: f64,
    j01: f64,
    j10: f64,
    j11: f64,
    p: f64,
    q: f64,
) -> Result<(Mat3, Mat3), Error> {
    // Rv takes the z axis to the viewing ray (p, q, 1).
    let rv = super::rotation::transpose(&rotate_vec_to_z_axis([p, q, 1.0]));
    let [[rv00, rv01, _], [rv10, rv11, _], [rv20, rv21, _]] = rv;

    // B: the 2×2 Jacobian of the projection in the rotated frame; A = B⁻¹ J.
    let b00 = rv00 - p * rv20;
    let b01 = rv01 - p * rv21;
    let b10 = rv10 - q * rv20;
    let b11 = rv11 - q * rv21;
    let dtinv = 1.0 / (b00 * b11 - b01 * b10);
    let binv00 = dtinv * b11;
    let binv01 = -dtinv * b01;
    let binv10 = -dtinv * b10;
    let binv11 = dtinv * b00;
    let a00 = binv00 * j00 + binv01 * j10;
    let a01 = binv00 * j01 + binv01 * j11;
    let a10 = binv10 * j00 + binv11 * j10;
    let a11 = binv10 * j01 + binv11 * j11;

    // The largest singular value γ of A.
    let ata00 = a00 * a00 + a01 * a01;
    let ata01 = a00 * a10 + a01 * a11;
    let ata11 = a10 * a10 + a11 * a11;
    let gamma2 =
        0.5 * (ata00 + ata11 + ((ata00 - ata11) * (ata00 - ata11) + 4.0 * ata01 * ata01).sqrt());
    // (OpenCV also rejects a negative gamma2, which the formula cannot produce.)
    let gamma = gamma2.sqrt();
    if gamma.is_nan() || gamma.abs() < f64::from(f32::EPSILON) {
        return Err(Error::InvalidArgument(
            "degenerate marker corners: the homography's Jacobian vanishes (OpenCV: \"gamma is \
             zero.\")"
                .into(),
        ));
    }

    // The 2×2 block of the rotation, then its completion: b (third row of the first two
    // columns) with the sign making the columns orthogonal, ± for the two solutions.
    let rt00 = a00 / gamma;
    let rt01 = a01 / gamma;
    let rt10 = a10 / gamma;
    let rt11 = a11 / gamma;
    let b0 = (1.0 - rt00 * rt00 - rt10 * rt10).max(0.0).sqrt();
    let mut b1 = (1.0 - rt01 * rt01 - rt11 * rt11).max(0.0).sqrt();
    let sp = -rt00 * rt01 - rt10 * rt11;
    if sp < 0.0 {
        b1 = -b1;
    }
    let det2 = rt00 * rt11 - rt01 * rt10;
    // Columns in the rotated frame: c0 = (rt00, rt10, ±b0), c1 = (rt01, rt11, ±b1), c2 = c0 × c1.
    let build = |s: f64| -> Mat3 {
        let c0 = [rt00, rt10, s * b0];
        let c1 = [rt01, rt11, s * b1];
        let c2 = [
            s * (b1 * rt10 - b0 * rt11),
            s * (b0 * rt01 - b1 * rt00),
            det2,
        ];
        let mut r = [[0.0; 3]; 3];
        for (i, row) in rv.iter().enumerate() {
            r[i][0] = row[0] * c0[0] + row[1] * c0[1] + row[2] * c0[2];
            r[i][1] = row[0] * c1[0] + row[1] * c1[1] + row[2] * c1[2];
            r[i][2] = row[0] * c2[0] + row[1] * c2[1] + row[2] * c2[2];
        }
        r
    };
    Ok((build(1.0), build(-1.0)))
}

/// `IPPE::PoseSolver::computeTranslation`: the least-squares translation for a rotation, from
/// the normal equations of `[I₂ | −m] t = m·(R X)_z − (R X)_xy` (model points on z = 0).
fn compute_translation(object2d: &[[f64; 2]], normalized: &[[f64; 2]], r: &Mat3) -> [f64; 3] {
    let n = object2d.len() as f64;
    let (ata00, ata11) = (n, n);
    let (mut ata02, mut ata12, mut ata20, mut ata21, mut ata22) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut atb0, mut atb1, mut atb2) = (0.0, 0.0, 0.0);
    for (o, m) in object2d.iter().zip(normalized) {
        let rx = r[0][0] * o[0] + r[0][1] * o[1];
        let ry = r[1][0] * o[0] + r[1][1] * o[1];
        let rz = r[2][0] * o[0] + r[2][1] * o[1];
        let a2 = -m[0];
        let b2 = -m[1];
        ata02 += a2;
        ata12 += b2;
        ata20 += a2;
        ata21 += b2;
        ata22 += a2 * a2 + b2 * b2;
        let bx = -a2 * rz - rx;
        let by = -b2 * rz - ry;
        atb0 += bx;
        atb1 += by;
        atb2 += a2 * bx + b2 * by;
    }
    let det_inv = 1.0 / (ata00 * ata11 * ata22 - ata00 * ata12 * ata21 - ata02 * ata11 * ata20);
    let s00 = ata11 * ata22 - ata12 * ata21;
    let s01 = ata02 * ata21;
    let s02 = -ata02 * ata11;
    let s10 = ata12 * ata20;
    let s11 = ata00 * ata22 - ata02 * ata20;
    let s12 = -ata00 * ata12;
    let s20 = -ata11 * ata20;
    let s21 = -ata00 * ata21;
    let s22 = ata00 * ata11;
    [
        det_inv * (s00 * atb0 + s01 * atb1 + s02 * atb2),
        det_inv * (s10 * atb0 + s11 * atb1 + s12 * atb2),
        det_inv * (s20 * atb0 + s21 * atb1 + s22 * atb2),
    ]
}

/// The transform to IPPE's canonical frame (`IPPE::PoseSolver::makeCanonicalObjectPoints`):
/// model points centred on their mean and rotated onto z = 0. Returns the 2D canonical points and
/// `(R, t)` of `X_canon = R·X + t`.
#[allow(clippy::type_complexity)]
fn make_canonical_object_points(
    object_points: &[[f64; 3]],
) -> Result<(Vec<[f64; 2]>, (Mat3, [f64; 3])), Error> {
    let n = object_points.len() as f64;
    let mut mean = [0.0; 3];
    let mut on_z_plane = true;
    for p in object_points {
        if p[2].abs() > IPPE_SMALL {
            on_z_plane = false;
        }
        for k in 0..3 {
            mean[k] += p[k];
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let centred: Vec<[f64; 3]> = object_points
        .iter()
        .map(|p| [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]])
        .collect();
    if on_z_plane {
        let canon = centred.iter().map(|p| [p[0], p[1]]).collect();
        return Ok((
            canon,
            (super::rotation::IDENTITY, [-mean[0], -mean[1], -mean[2]]),
        ));
    }
    let r = match object_space_r_3pts(object_points) {
        Some(r) => r,
        None => object_space_r_svd(&centred)?,
    };
    let mut canon = Vec::with_capacity(centred.len());
    for p in &centred {
        let q = super::rotation::mat_vec(&r, *p);
        if q[2].abs() > IPPE_SMALL {
            return Err(Error::InvalidArgument(format!(
                "IPPE needs coplanar object points; a point is {} off the plane of the first three \
                 (tolerance {IPPE_SMALL})",
                q[2].abs()
            )));
        }
        canon.push([q[0], q[1]]);
    }
    let t = super::rotation::mat_vec(&r, mean);
    Ok((canon, (r, [-t[0], -t[1], -t[2]])))
}

/// `IPPE::PoseSolver::computeObjextSpaceR3Pts`: the rotation taking the normal of the first
/// three points to z, or `None` when they are (nearly) collinear.
fn object_space_r_3pts(p: &[[f64; 3]]) -> Option<Mat3> {
    let ([p1x, p1y, p1z], [p2x, p2y, p2z], [p3x, p3y, p3z]) = (p[0], p[1], p[2]);
    let nx = (p1y - p2y) * (p1z - p3z) - (p1y - p3y) * (p1z - p2z);
    let ny = (p1x - p3x) * (p1z - p2z) - (p1x - p2x) * (p1z - p3z);
    let nz = (p1x - p2x) * (p1y - p3y) - (p1x - p3x) * (p1y - p2y);
    let nrm = (nx * nx + ny * ny + nz * nz).sqrt();
    if nrm > IPPE_SMALL {
        Some(rotate_vec_to_z_axis([nx / nrm, ny / nrm, nz / nrm]))
    } else {
        None
    }
}

/// `IPPE::PoseSolver::computeObjextSpaceRSvD`: the rotation onto the principal plane of the
/// centred points.
fn object_space_r_svd(centred: &[[f64; 3]]) -> Result<Mat3, Error> {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    for p in centred {
        let v = nalgebra::Vector3::new(p[0], p[1], p[2]);
        m += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(m);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let (s2, s3) = (eig.eigenvalues[idx[1]], eig.eigenvalues[idx[2]]);
    let coplanar = s3 / s2 < IPPE_SMALL;
    if !coplanar {
        return Err(Error::InvalidArgument(
            "IPPE needs coplanar object points (the smallest principal axis is not negligible)"
                .into(),
        ));
    }
    let mut r: Mat3 =
        std::array::from_fn(|i| std::array::from_fn(|j| eig.eigenvectors[(j, idx[i])]));
    if super::rotation::determinant(&r) < 0.0 {
        for v in &mut r[2] {
            *v = -*v;
        }
    }
    Ok(r)
}

/// `HomographyHO::normalizeDataIsotropic`: centred, scaled to mean squared norm 2. Returns the
/// normalised points, the mean and the scale β.
fn normalize_isotropic(points: &[[f64; 2]]) -> (Vec<[f64; 2]>, [f64; 2], f64) {
    let n = points.len() as f64;
    let (mut xm, mut ym) = (0.0, 0.0);
    for p in points {
        xm += p[0];
        ym += p[1];
    }
    xm /= n;
    ym /= n;
    let mut kappa = 0.0;
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(points.len());
    for p in points {
        let (xh, yh) = (p[0] - xm, p[1] - ym);
        out.push([xh, yh]);
        kappa += xh * xh + yh * yh;
    }
    let beta = (2.0 * n / kappa).sqrt();
    for p in &mut out {
        p[0] *= beta;
        p[1] *= beta;
    }
    (out, [xm, ym], beta)
}

/// `HomographyHO::homographyHO`: the homography between two point sets by Harker & O'Leary's
/// method ("Computation of homographies", BMVC 2005), as IPPE uses it.
fn homography_ho(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<Mat3, Error> {
    let n = src.len();
    let (a, am, abeta) = normalize_isotropic(src);
    let (b, bm, bbeta) = normalize_isotropic(dst);
    let mut c = vec![[0.0f64; 4]; n];
    let mut mc = [0.0; 4];
    for i in 0..n {
        c[i] = [
            -b[i][0] * a[i][0],
            -b[i][0] * a[i][1],
            -b[i][1] * a[i][0],
            -b[i][1] * a[i][1],
        ];
        for k in 0..4 {
            mc[k] += c[i][k];
        }
    }
    for v in &mut mc {
        *v /= n as f64;
    }
    // Mx, My: n×3.
    let mx: Vec<[f64; 3]> = (0..n)
        .map(|i| [c[i][0] - mc[0], c[i][1] - mc[1], -b[i][0]])
        .collect();
    let my: Vec<[f64; 3]> = (0..n)
        .map(|i| [c[i][2] - mc[2], c[i][3] - mc[3], -b[i][1]])
        .collect();
    // A Aᵀ (2×2) and its inverse.
    let (mut s00, mut s01, mut s11) = (0.0, 0.0, 0.0);
    for p in &a {
        s00 += p[0] * p[0];
        s01 += p[0] * p[1];
        s11 += p[1] * p[1];
    }
    let dt = s00 * s11 - s01 * s01;
    let inv = [[s11 / dt, -s01 / dt], [-s01 / dt, s00 / dt]];
    // Pp = inv · A (2×n); Bx = Pp · Mx (2×3), By = Pp · My.
    let mut bx = [[0.0; 3]; 2];
    let mut by = [[0.0; 3]; 2];
    for i in 0..n {
        let pp = [
            inv[0][0] * a[i][0] + inv[0][1] * a[i][1],
            inv[1][0] * a[i][0] + inv[1][1] * a[i][1],
        ];
        for r in 0..2 {
            for k in 0..3 {
                bx[r][k] += pp[r] * mx[i][k];
                by[r][k] += pp[r] * my[i][k];
            }
        }
    }
    // D = [Mx − Aᵀ Bx; My − Aᵀ By] (2n×3); DᵀD.
    let mut dtd = nalgebra::Matrix3::<f64>::zeros();
    for i in 0..n {
        for (m, bb) in [(&mx[i], &bx), (&my[i], &by)] {
            let row: [f64; 3] =
                std::array::from_fn(|k| m[k] - (a[i][0] * bb[0][k] + a[i][1] * bb[1][k]));
            for r in 0..3 {
                for k in 0..3 {
                    dtd[(r, k)] += row[r] * row[k];
                }
            }
        }
    }
    let eig = nalgebra::SymmetricEigen::new(dtd);
    let imin = (0..3)
        .min_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]))
        .unwrap_or(2);
    let h789 = [
        eig.eigenvectors[(0, imin)],
        eig.eigenvectors[(1, imin)],
        eig.eigenvectors[(2, imin)],
    ];
    let h12: [f64; 2] =
        std::array::from_fn(|r| -(bx[r][0] * h789[0] + bx[r][1] * h789[1] + bx[r][2] * h789[2]));
    let h45: [f64; 2] =
        std::array::from_fn(|r| -(by[r][0] * h789[0] + by[r][1] * h789[1] + by[r][2] * h789[2]));
    let h3 = -(mc[0] * h789[0] + mc[1] * h789[1]);
    let h6 = -(mc[2] * h789[0] + mc[3] * h789[1]);
    let hn = [[h12[0], h12[1], h3], [h45[0], h45[1], h6], h789];
    // H = T_B · H · T_A⁻¹, then H /= H₂₂.
    let tb = [
        [1.0 / bbeta, 0.0, bm[0]],
        [0.0, 1.0 / bbeta, bm[1]],
        [0.0, 0.0, 1.0],
    ];
    let tai = [
        [abeta, 0.0, -abeta * am[0]],
        [0.0, abeta, -abeta * am[1]],
        [0.0, 0.0, 1.0],
    ];
    let h = mat_mul(&mat_mul(&tb, &hn), &tai);
    let s = 1.0 / h[2][2];
    let h: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| h[i][j] * s));
    if h.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument(
            "degenerate points: no homography from the model plane to the image".into(),
        ));
    }
    Ok(h)
}
