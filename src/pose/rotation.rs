//! Rotations: Rodrigues vectors, rotation matrices and unit quaternions, with OpenCV's conventions.
//!
//! # Axis conventions (OpenCV's)
//!
//! A pose `(R, t)` maps a point `X_m` given in the **marker frame** to the **camera frame**:
//! `X_c = R · X_m + t`. The rotation vector `rvec` is the Rodrigues (axis–angle) form of `R`:
//! its direction is the rotation axis, its length the angle in radians, and `t` (`tvec`) is the
//! marker origin in camera coordinates, in the unit of the marker length.
//!
//! ```text
//!   camera frame (OpenCV)                   marker frame (ArUco, IPPE_SQUARE)
//!
//!          z (forward, into the scene)             y (up)
//!         ↗                                        ↑
//!        /                                 0 ┌─────┼─────┐ 1      corners in OpenCV's order:
//!       /                                    │     │     │        0 = (-s/2,  s/2, 0)
//!      o──────→ x (right)                    │     o─────┼──→ x   1 = ( s/2,  s/2, 0)
//!      │  optical centre                     │   z (out) │        2 = ( s/2, -s/2, 0)
//!      │                                     │           │        3 = (-s/2, -s/2, 0)
//!      ↓                                   3 └───────────┘ 2
//!      y (down)                            z points out of the marker, towards the camera
//!
//!   image: u = fx · x/z + cx (to the right), v = fy · y/z + cy (down), pixel (0, 0) is the
//!   centre of the top-left pixel.
//! ```
//!
//! A marker seen face-on, upright in the image, therefore has `R ≈ diag(1, −1, −1)` (a rotation
//! of π about the camera's x axis) and `t ≈ (0, 0, distance)`. Rotations close to π are the normal
//! case for markers, which is why the π branch of [`matrix_to_rodrigues`] matters.
//!
//! Quaternions are `[w, x, y, z]` (scalar first), unit length, and [`quaternion_from_matrix`]
//! returns the one with `w ≥ 0`.
//!
//! Matrices are `[[f64; 3]; 3]` in row-major order: `m[row][col]`.

// Numeric code: indices follow the formulas (and OpenCV's code) it implements.
#![allow(clippy::needless_range_loop)]

use crate::math;
use nalgebra::Matrix3;

/// A 3×3 matrix, row-major: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// The derivative of a rotation matrix with respect to its rotation vector, as
/// `cv::Rodrigues(rvec, R, jacobian)` returns it: `jacobian[i][k]` = ∂R_k / ∂r_i, with `k`
/// indexing the matrix row-major (`k = 3·row + col`).
pub type RodriguesJacobian = [[f64; 9]; 3];

/// The identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The rotation matrix of a rotation vector, computed as `cv::Rodrigues` does (OpenCV 4.14,
/// `calibration_base.cpp`): `R = cos θ · I + (1 − cos θ) · r rᵀ + sin θ · [r]ₓ` with `θ = |rvec|`
/// and `r = rvec / θ`; a vector shorter than `f64::EPSILON` gives the identity.
pub fn rodrigues_to_matrix(rvec: [f64; 3]) -> Mat3 {
    rodrigues_to_matrix_impl(rvec, false).0
}

/// [`rodrigues_to_matrix`] together with its Jacobian, as `cv::Rodrigues(rvec, R, jacobian)`.
pub fn rodrigues_to_matrix_with_jacobian(rvec: [f64; 3]) -> (Mat3, RodriguesJacobian) {
    rodrigues_to_matrix_impl(rvec, true)
}

fn rodrigues_to_matrix_impl(rvec: [f64; 3], want_jacobian: bool) -> (Mat3, RodriguesJacobian) {
    let mut jac = [[0.0; 9]; 3];
    let theta = (rvec[0] * rvec[0] + rvec[1] * rvec[1] + rvec[2] * rvec[2]).sqrt();
    if theta < f64::EPSILON {
        if want_jacobian {
            // d[r]ₓ/dr at 0: the generators of so(3).
            jac[0][5] = -1.0;
            jac[1][6] = -1.0;
            jac[2][1] = -1.0;
            jac[0][7] = 1.0;
            jac[1][2] = 1.0;
            jac[2][3] = 1.0;
        }
        return (IDENTITY, jac);
    }
    let (s, c) = math::sin_cos(theta);
    let c1 = 1.0 - c;
    let itheta = 1.0 / theta;
    let (x, y, z) = (rvec[0] * itheta, rvec[1] * itheta, rvec[2] * itheta);
    let rrt = [
        x * x,
        x * y,
        x * z,
        x * y,
        y * y,
        y * z,
        x * z,
        y * z,
        z * z,
    ];
    let r_x = [0.0, -z, y, z, 0.0, -x, -y, x, 0.0];
    let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut r = [[0.0; 3]; 3];
    for k in 0..9 {
        r[k / 3][k % 3] = c * eye[k] + c1 * rrt[k] + s * r_x[k];
    }
    if want_jacobian {
        let drrt = [
            [x + x, y, z, y, 0.0, 0.0, z, 0.0, 0.0],
            [0.0, x, 0.0, x, y + y, z, 0.0, z, 0.0],
            [0.0, 0.0, x, 0.0, 0.0, y, x, y, z + z],
        ];
        let d_r_x = [
            [0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let comps = [x, y, z];
        for i in 0..3 {
            let ri = comps[i];
            let a0 = -s * ri;
            let a1 = (s - 2.0 * c1 * itheta) * ri;
            let a2 = c1 * itheta;
            let a3 = (c - s * itheta) * ri;
            let a4 = s * itheta;
            for k in 0..9 {
                jac[i][k] =
                    a0 * eye[k] + a1 * rrt[k] + a2 * drrt[i][k] + a3 * r_x[k] + a4 * d_r_x[i][k];
            }
        }
    }
    (r, jac)
}

/// The rotation vector of a 3×3 matrix, computed as `cv::Rodrigues` does (OpenCV 4.14): the
/// matrix is first replaced by the nearest rotation (`U·Vᵀ` of its SVD), then the angle is
/// `acos((trace − 1)/2)` and the axis comes from the antisymmetric part, except near 0 and π
/// (`sin θ < 1e-5`), where OpenCV's special branches are followed (the axis from the diagonal
/// near π). A matrix with an entry outside `[-100, 100]` or not finite gives `[0, 0, 0]`, as in
/// OpenCV.
pub fn matrix_to_rodrigues(m: &Mat3) -> [f64; 3] {
    if m.iter()
        .flatten()
        .any(|v| !v.is_finite() || v.abs() > 100.0)
    {
        return [0.0; 3];
    }
    let a = Matrix3::from_fn(|i, j| m[i][j]);
    let svd = a.svd(true, true);
    let r = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => u * v_t,
        _ => return [0.0; 3],
    };
    let r: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
    orthonormal_to_rodrigues_opencv(&r)
}

/// The rotation vector of a matrix that is already a rotation (orthonormal to rounding), by the
/// formulas of `cv::Rodrigues` without its SVD re-orthonormalisation (so exactly OpenCV's values
/// for an orthonormal input, including its rounding of rotations below 1e-5 rad to 0).
pub fn orthonormal_to_rodrigues_opencv(r: &Mat3) -> [f64; 3] {
    let mut v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let s = ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * 0.25).sqrt();
    let c = ((r[0][0] + r[1][1] + r[2][2] - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = math::acos(c);
    if s < 1e-5 {
        if c > 0.0 {
            return [0.0; 3];
        }
        let t = (r[0][0] + 1.0) * 0.5;
        v[0] = t.max(0.0).sqrt();
        let t = (r[1][1] + 1.0) * 0.5;
        v[1] = t.max(0.0).sqrt() * if r[0][1] < 0.0 { -1.0 } else { 1.0 };
        let t = (r[2][2] + 1.0) * 0.5;
        v[2] = t.max(0.0).sqrt() * if r[0][2] < 0.0 { -1.0 } else { 1.0 };
        if v[0].abs() < v[1].abs()
            && v[0].abs() < v[2].abs()
            && (r[1][2] > 0.0) != (v[1] * v[2] > 0.0)
        {
            v[2] = -v[2];
        }
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let scale = theta / n;
        return [v[0] * scale, v[1] * scale, v[2] * scale];
    }
    let vth = theta / (2.0 * s);
    [v[0] * vth, v[1] * vth, v[2] * vth]
}

/// The rotation vector of a rotation matrix (orthonormal to rounding), accurate at every angle:
/// the angle is `atan2(sin θ, cos θ)` from the antisymmetric part and the trace; below 2π/3 the
/// axis comes from the antisymmetric part, above from the symmetric part `(R + Rᵀ)/2 − cos θ·I =
/// (1 − cos θ)·n nᵀ` (with the sign of the antisymmetric part), so there is no loss of precision
/// near π (markers seen face-on) or near 0. It agrees with `cv::Rodrigues` to ~1e-8 near π and to
/// rounding elsewhere, except that OpenCV returns 0 for rotations below 1e-5 rad.
pub fn orthonormal_to_rodrigues(r: &Mat3) -> [f64; 3] {
    let v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let s = 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let c = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0);
    let theta = math::atan2(s, c);
    if c > -0.5 {
        // θ < 2π/3: rvec = v/2 · θ/sin θ; θ/sin θ → 1 as θ → 0 (1 + θ²/6 + …).
        let k = if s < 1e-8 {
            0.5 * (1.0 + theta * theta / 6.0)
        } else {
            0.5 * theta / s
        };
        return [v[0] * k, v[1] * k, v[2] * k];
    }
    // Symmetric part: B = (R + Rᵀ)/2 − c·I = (1 − c) n nᵀ; take its largest column.
    let b: Mat3 = std::array::from_fn(|i| {
        std::array::from_fn(|j| 0.5 * (r[i][j] + r[j][i]) - if i == j { c } else { 0.0 })
    });
    let i = if b[0][0] >= b[1][1] && b[0][0] >= b[2][2] {
        0
    } else if b[1][1] >= b[2][2] {
        1
    } else {
        2
    };
    let mut n = [b[0][i], b[1][i], b[2][i]];
    let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if nn.is_nan() || nn <= 0.0 {
        return [0.0; 3];
    }
    // v = 2 sin θ · n: orient n along v (at exactly π either sign is the same rotation).
    let sign = if n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0.0 {
        -1.0
    } else {
        1.0
    };
    for x in &mut n {
        *x *= sign * theta / nn;
    }
    n
}

/// The unit quaternion `[w, x, y, z]` (with `w ≥ 0`) of a rotation matrix (Shepperd's method:
/// the largest of the four squared components is computed first, so it is accurate for all
/// angles, including π). The matrix is assumed orthonormal.
pub fn quaternion_from_matrix(r: &Mat3) -> [f64; 4] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr >= r[0][0].max(r[1][1]).max(r[2][2]) {
        let w = 0.5 * (1.0 + tr).max(0.0).sqrt();
        let f = 0.25 / w;
        [
            w,
            (r[2][1] - r[1][2]) * f,
            (r[0][2] - r[2][0]) * f,
            (r[1][0] - r[0][1]) * f,
        ]
    } else if r[0][0] >= r[1][1] && r[0][0] >= r[2][2] {
        let x = 0.5 * (1.0 + r[0][0] - r[1][1] - r[2][2]).max(0.0).sqrt();
        let f = 0.25 / x;
        [
            (r[2][1] - r[1][2]) * f,
            x,
            (r[0][1] + r[1][0]) * f,
            (r[0][2] + r[2][0]) * f,
        ]
    } else if r[1][1] >= r[2][2] {
        let y = 0.5 * (1.0 - r[0][0] + r[1][1] - r[2][2]).max(0.0).sqrt();
        let f = 0.25 / y;
        [
            (r[0][2] - r[2][0]) * f,
            (r[0][1] + r[1][0]) * f,
            y,
            (r[1][2] + r[2][1]) * f,
        ]
    } else {
        let z = 0.5 * (1.0 - r[0][0] - r[1][1] + r[2][2]).max(0.0).sqrt();
        let f = 0.25 / z;
        [
            (r[1][0] - r[0][1]) * f,
            (r[0][2] + r[2][0]) * f,
            (r[1][2] + r[2][1]) * f,
            z,
        ]
    };
    canonical_quaternion(q)
}

/// The rotation matrix of a quaternion `[w, x, y, z]`; the quaternion is normalised first (a zero
/// or non-finite quaternion gives the identity).
pub fn matrix_from_quaternion(q: [f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return IDENTITY;
    }
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// The unit quaternion `[w, x, y, z]` (`w ≥ 0`) of a rotation vector:
/// `[cos(θ/2), sin(θ/2) · rvec/θ]`, with the series of `sin(θ/2)/θ` for tiny angles.
pub fn quaternion_from_rodrigues(rvec: [f64; 3]) -> [f64; 4] {
    let theta2 = rvec[0] * rvec[0] + rvec[1] * rvec[1] + rvec[2] * rvec[2];
    let theta = theta2.sqrt();
    let (w, k) = if theta < 1e-4 {
        // sin(θ/2)/θ = 1/2 − θ²/48 + O(θ⁴); cos(θ/2) = 1 − θ²/8 + O(θ⁴).
        (
            1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0,
            0.5 - theta2 / 48.0,
        )
    } else {
        let (s, c) = math::sin_cos(0.5 * theta);
        (c, s / theta)
    };
    canonical_quaternion([w, rvec[0] * k, rvec[1] * k, rvec[2] * k])
}

/// The rotation vector of a quaternion `[w, x, y, z]` (normalised first): angle
/// `2·atan2(|v|, w)` in `[0, π]`, axis `v/|v|`.
pub fn rodrigues_from_quaternion(q: [f64; 4]) -> [f64; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return [0.0; 3];
    }
    let q = canonical_quaternion([q[0] / n, q[1] / n, q[2] / n, q[3] / n]);
    let vn = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if vn < 1e-300 {
        return [0.0; 3];
    }
    let theta = 2.0 * math::atan2(vn, q[0]);
    let k = theta / vn;
    [q[1] * k, q[2] * k, q[3] * k]
}

fn canonical_quaternion(q: [f64; 4]) -> [f64; 4] {
    if q[0] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

/// `a · b` for 3×3 matrices.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

/// `aᵀ`.
pub fn transpose(a: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

/// `m · v`.
pub fn mat_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// The angle in radians of the rotation `aᵀ·b` (how far apart two rotations are), computed with
/// `atan2` so that it is accurate near 0 and π.
pub fn rotation_angle_between(a: &Mat3, b: &Mat3) -> f64 {
    let d = mat_mul(&transpose(a), b);
    let v = [d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]];
    let s = 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let c = 0.5 * (d[0][0] + d[1][1] + d[2][2] - 1.0);
    math::atan2(s, c)
}

/// The largest deviation of `rᵀ·r` from the identity (0 for an exact rotation).
pub fn orthonormality_error(r: &Mat3) -> f64 {
    let p = mat_mul(&transpose(r), r);
    let mut e: f64 = 0.0;
    for (i, row) in p.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            e = e.max((v - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    e
}

/// The determinant of a 3×3 matrix.
pub fn determinant(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}
