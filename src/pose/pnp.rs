//! `SOLVEPNP_ITERATIVE`: OpenCV 4.14's `cv::findExtrinsicCameraParams2`
//! (`modules/calib3d/src/calibration_base.cpp`), the default method of `cv::solvePnP`.
//!
//! 1. The image points are normalised with `cv::undistortPoints`.
//! 2. Without an initial pose: for coplanar object points (the smallest singular value of their
//!    scatter matrix below 1e-3 of the middle one) the pose comes from the homography between the
//!    plane and the normalised points (`cv::findHomography`, method 0: normalised DLT, refined by
//!    `LMSolver` when there are more than 4 points), otherwise from the DLT of the 3×4 projection
//!    matrix (at least 6 points).
//! 3. The pose is refined by OpenCV's `LevMarq` (6 parameters: rvec, tvec) on the pixel
//!    reprojection error with distortion: at most 20 iterations, stopping when the relative
//!    parameter change is below `FLT_EPSILON`, damping `10^λ` starting at λ = −3.

// Numeric code: indices follow the formulas (and OpenCV's code) it implements.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector};

use crate::Error;
use crate::math;

use super::camera::{Camera, ImagePoint};
use super::rotation::{
    Mat3, determinant, mat_mul, mat_vec, matrix_to_rodrigues, rodrigues_to_matrix,
};
use super::{Pose, PoseSolution};

/// `findExtrinsicCameraParams2`'s `max_iter`.
pub const MAX_ITERATIONS: usize = 20;
/// Its termination threshold on the relative parameter change, `FLT_EPSILON`.
pub const EPSILON: f64 = f32::EPSILON as f64;

/// `cv::solvePnP(object_points, image_points, K, dist, rvec, tvec, false, SOLVEPNP_ITERATIVE)`:
/// the pose of a rigid set of points (at least 4 coplanar ones, or at least 6 in general
/// position) from their images, with its RMS reprojection error.
pub fn solve_pnp_iterative<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image_points: &[P],
) -> Result<PoseSolution, Error> {
    find_extrinsic(camera, object_points, image_points, None)
}

/// `cv::solvePnP(..., rvec, tvec, useExtrinsicGuess = true, SOLVEPNP_ITERATIVE)`: OpenCV's
/// Levenberg–Marquardt refinement started from `initial` (3 points suffice).
pub fn solve_pnp_refine<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image_points: &[P],
    initial: &Pose,
) -> Result<PoseSolution, Error> {
    find_extrinsic(camera, object_points, image_points, Some(initial))
}

fn find_extrinsic<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image_points: &[P],
    guess: Option<&Pose>,
) -> Result<PoseSolution, Error> {
    let n = object_points.len();
    let min = if guess.is_some() { 3 } else { 4 };
    if n < min || n != image_points.len() {
        return Err(Error::InvalidArgument(format!(
            "SOLVEPNP_ITERATIVE needs at least {min} point pairs; got {n} object and {} image points",
            image_points.len()
        )));
    }
    let image: Vec<[f64; 2]> = image_points.iter().map(|p| p.xy()).collect();
    if image
        .iter()
        .flatten()
        .chain(object_points.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err(Error::InvalidArgument("points must be finite".into()));
    }
    let (mut rvec, mut tvec) = match guess {
        Some(g) => {
            if g.rvec.iter().chain(&g.tvec).any(|v| !v.is_finite()) {
                return Err(Error::InvalidArgument(
                    "the initial pose must be finite".into(),
                ));
            }
            (g.rvec, g.tvec)
        }
        None => {
            let normalized = camera.undistort_points(&image);
            initial_pose(object_points, &normalized)?
        }
    };
    levmarq_refine(camera, object_points, &image, &mut rvec, &mut tvec);
    if rvec.iter().chain(&tvec).any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument(
            "degenerate points: SOLVEPNP_ITERATIVE produced no finite pose".into(),
        ));
    }
    let pose = Pose::from_rvec_tvec(rvec, tvec);
    let reprojection_error =
        camera.rms_reprojection_error(object_points, image_points, &pose.rotation, pose.tvec);
    Ok(PoseSolution {
        pose,
        reprojection_error,
    })
}

/// The initial pose of `findExtrinsicCameraParams2` without a guess.
fn initial_pose(
    object_points: &[[f64; 3]],
    normalized: &[[f64; 2]],
) -> Result<([f64; 3], [f64; 3]), Error> {
    let n = object_points.len();
    let mut mc = [0.0; 3];
    for p in object_points {
        for k in 0..3 {
            mc[k] += p[k];
        }
    }
    for v in &mut mc {
        *v /= n as f64;
    }
    let mut mm = SMatrix::<f64, 3, 3>::zeros();
    for p in object_points {
        let d = nalgebra::Vector3::new(p[0] - mc[0], p[1] - mc[1], p[2] - mc[2]);
        mm += d * d.transpose();
    }
    let svd = mm.svd(false, true);
    let v_t = svd
        .v_t
        .ok_or_else(|| Error::InvalidArgument("SVD failed".into()))?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let w: [f64; 3] = std::array::from_fn(|i| svd.singular_values[order[i]]);
    // Rows of Vᵀ sorted by decreasing singular value, as cv::SVDecomp returns them.
    let v: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| v_t[(order[i], j)]));

    if w[2] / w[1] < 1e-3 {
        planar_initial_pose(object_points, normalized, &v, mc)
    } else {
        dlt_initial_pose(object_points, normalized)
    }
}

/// The planar branch: homography between the object plane and the normalised image.
fn planar_initial_pose(
    object_points: &[[f64; 3]],
    normalized: &[[f64; 2]],
    v: &Mat3,
    mc: [f64; 3],
) -> Result<([f64; 3], [f64; 3]), Error> {
    let mut r_transform = *v;
    if v[0][2] * v[0][2] + v[1][2] * v[1][2] < 1e-10 {
        r_transform = super::rotation::IDENTITY;
    }
    if determinant(&r_transform) < 0.0 {
        for row in &mut r_transform {
            for x in row {
                *x = -*x;
            }
        }
    }
    let tm = mat_vec(&r_transform, mc);
    let t_transform = [-tm[0], -tm[1], -tm[2]];
    // cv::findHomography converts both point sets to float.
    let src: Vec<[f32; 2]> = object_points
        .iter()
        .map(|p| {
            let q = mat_vec(&r_transform, *p);
            [
                (q[0] + t_transform[0]) as f32,
                (q[1] + t_transform[1]) as f32,
            ]
        })
        .collect();
    let dst: Vec<[f32; 2]> = normalized
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32])
        .collect();
    let h = find_homography(&src, &dst).ok_or_else(|| {
        Error::InvalidArgument(
            "degenerate points: no homography between the object plane and the image".into(),
        )
    })?;
    let (matr, t) = if h.iter().flatten().all(|x| x.is_finite()) {
        let mut h = h;
        let h1n = (h[0][0] * h[0][0] + h[1][0] * h[1][0] + h[2][0] * h[2][0]).sqrt();
        let h2n = (h[0][1] * h[0][1] + h[1][1] * h[1][1] + h[2][1] * h[2][1]).sqrt();
        let s1 = 1.0 / h1n.max(f64::EPSILON);
        let s2 = 1.0 / h2n.max(f64::EPSILON);
        for row in &mut h {
            row[0] *= s1;
            row[1] *= s2;
        }
        let st = 2.0 / (h1n + h2n).max(f64::EPSILON);
        let mut t = [h[0][2] * st, h[1][2] * st, h[2][2] * st];
        let c0 = [h[0][0], h[1][0], h[2][0]];
        let c1 = [h[0][1], h[1][1], h[2][1]];
        let c2 = [
            c0[1] * c1[2] - c0[2] * c1[1],
            c0[2] * c1[0] - c0[0] * c1[2],
            c0[0] * c1[1] - c0[1] * c1[0],
        ];
        for (i, row) in h.iter_mut().enumerate() {
            row[2] = c2[i];
        }
        // Rodrigues twice: the nearest rotation to [h1 h2 h1×h2].
        let hr = rodrigues_to_matrix(matrix_to_rodrigues(&h));
        let tt = mat_vec(&hr, t_transform);
        for k in 0..3 {
            t[k] += tt[k];
        }
        (mat_mul(&hr, &r_transform), t)
    } else {
        (super::rotation::IDENTITY, [0.0; 3])
    };
    Ok((matrix_to_rodrigues(&matr), t))
}

/// The non-planar branch: DLT of the 3×4 matrix `[R | t]` from ≥ 6 points.
fn dlt_initial_pose(
    object_points: &[[f64; 3]],
    normalized: &[[f64; 2]],
) -> Result<([f64; 3], [f64; 3]), Error> {
    let n = object_points.len();
    if n < 6 {
        return Err(Error::InvalidArgument(format!(
            "the object points are not coplanar and SOLVEPNP_ITERATIVE's DLT needs at least 6 of \
             them; got {n}"
        )));
    }
    let mut ll = SMatrix::<f64, 12, 12>::zeros();
    for (m, p) in object_points.iter().zip(normalized) {
        let (x, y) = (-p[0], -p[1]);
        let r1 = [
            m[0],
            m[1],
            m[2],
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            x * m[0],
            x * m[1],
            x * m[2],
            x,
        ];
        let r2 = [
            0.0,
            0.0,
            0.0,
            0.0,
            m[0],
            m[1],
            m[2],
            1.0,
            y * m[0],
            y * m[1],
            y * m[2],
            y,
        ];
        for i in 0..12 {
            for j in 0..12 {
                ll[(i, j)] += r1[i] * r1[j] + r2[i] * r2[j];
            }
        }
    }
    let eig = nalgebra::SymmetricEigen::new(ll);
    let imin = (0..12)
        .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap_or(11);
    let mut rrt = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..4 {
            rrt[i][j] = eig.eigenvectors[(4 * i + j, imin)];
        }
    }
    let rr: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| rrt[i][j]));
    if determinant(&rr) < 0.0 {
        for row in &mut rrt {
            for x in row {
                *x = -*x;
            }
        }
    }
    let rr = SMatrix::<f64, 3, 3>::from_fn(|i, j| rrt[i][j]);
    let sc = rr.norm();
    if sc.is_nan() || sc.abs() <= f64::EPSILON {
        return Err(Error::InvalidArgument(
            "degenerate points: DLT failed".into(),
        ));
    }
    let svd = rr.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v)) => (u, v),
        _ => {
            return Err(Error::InvalidArgument(
                "degenerate points: DLT failed".into(),
            ));
        }
    };
    let r = u * v_t;
    let scale = r.norm() / sc;
    let matr: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
    let t = [rrt[0][3] * scale, rrt[1][3] * scale, rrt[2][3] * scale];
    Ok((matrix_to_rodrigues(&matr), t))
}

/// `cv::findHomography(src, dst)` with method 0 on `float` points: the normalised DLT
/// (`HomographyEstimatorCallback::runKernel`), refined with `LMSolver` (10 iterations) when there
/// are more than 4 points. `None` when the points are degenerate (OpenCV returns an empty matrix).
pub(crate) fn find_homography(src: &[[f32; 2]], dst: &[[f32; 2]]) -> Option<Mat3> {
    let mut h = homography_dlt(src, dst)?;
    if src.len() > 4 {
        let mut x = SVector::<f64, 9>::from_fn(|i, _| h[i / 3][i % 3]);
        lm_solver(&mut x, 10, |p, r, j| {
            homography_residuals(src, dst, p, r, j)
        });
        let s = scale_for(x[8]);
        h = std::array::from_fn(|i| std::array::from_fn(|k| x[3 * i + k] * s));
    }
    Some(h)
}

fn scale_for(x: f64) -> f64 {
    if x.abs() > f64::from(f32::EPSILON) {
        1.0 / x
    } else {
        1.0
    }
}

fn homography_dlt(src: &[[f32; 2]], dst: &[[f32; 2]]) -> Option<Mat3> {
    let count = src.len() as f64;
    let (mut cm, mut cmm) = ([0.0f64; 2], [0.0f64; 2]);
    for (m_big, m) in src.iter().zip(dst) {
        cm[0] += f64::from(m[0]);
        cm[1] += f64::from(m[1]);
        cmm[0] += f64::from(m_big[0]);
        cmm[1] += f64::from(m_big[1]);
    }
    for k in 0..2 {
        cm[k] /= count;
        cmm[k] /= count;
    }
    let (mut sm, mut smm) = ([0.0f64; 2], [0.0f64; 2]);
    for (m_big, m) in src.iter().zip(dst) {
        for k in 0..2 {
            sm[k] += (f64::from(m[k]) - cm[k]).abs();
            smm[k] += (f64::from(m_big[k]) - cmm[k]).abs();
        }
    }
    if sm.iter().chain(&smm).any(|v| v.abs() < f64::EPSILON) {
        return None;
    }
    for k in 0..2 {
        sm[k] = count / sm[k];
        smm[k] = count / smm[k];
    }
    let mut ltl = SMatrix::<f64, 9, 9>::zeros();
    for (m_big, m) in src.iter().zip(dst) {
        let x = (f64::from(m[0]) - cm[0]) * sm[0];
        let y = (f64::from(m[1]) - cm[1]) * sm[1];
        let xx = (f64::from(m_big[0]) - cmm[0]) * smm[0];
        let yy = (f64::from(m_big[1]) - cmm[1]) * smm[1];
        let lx = [xx, yy, 1.0, 0.0, 0.0, 0.0, -x * xx, -x * yy, -x];
        let ly = [0.0, 0.0, 0.0, xx, yy, 1.0, -y * xx, -y * yy, -y];
        for j in 0..9 {
            for k in j..9 {
                ltl[(j, k)] += lx[j] * lx[k] + ly[j] * ly[k];
            }
        }
    }
    for j in 0..9 {
        for k in 0..j {
            ltl[(j, k)] = ltl[(k, j)];
        }
    }
    let eig = nalgebra::SymmetricEigen::new(ltl);
    let imin = (0..9)
        .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap_or(8);
    let h0: Mat3 =
        std::array::from_fn(|i| std::array::from_fn(|j| eig.eigenvectors[(3 * i + j, imin)]));
    let inv_hnorm = [
        [1.0 / sm[0], 0.0, cm[0]],
        [0.0, 1.0 / sm[1], cm[1]],
        [0.0, 0.0, 1.0],
    ];
    let hnorm2 = [
        [smm[0], 0.0, -cmm[0] * smm[0]],
        [0.0, smm[1], -cmm[1] * smm[1]],
        [0.0, 0.0, 1.0],
    ];
    let h = mat_mul(&mat_mul(&inv_hnorm, &h0), &hnorm2);
    let s = scale_for(h[2][2]);
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| h[i][j] * s)
    }))
}

/// `HomographyRefineCallback::compute`: residuals (and the 2n×9 Jacobian) of `dst − H·src`.
fn homography_residuals(
    src: &[[f32; 2]],
    dst: &[[f32; 2]],
    h: &SVector<f64, 9>,
    r: &mut Vec<f64>,
    jac: Option<&mut Vec<[f64; 9]>>,
) {
    r.clear();
    let mut jrows = jac;
    if let Some(j) = jrows.as_deref_mut() {
        j.clear();
    }
    for (m_big, m) in src.iter().zip(dst) {
        let (mx, my) = (f64::from(m_big[0]), f64::from(m_big[1]));
        let ww = h[6] * mx + h[7] * my + h[8];
        let ww = if ww.abs() > f64::EPSILON {
            1.0 / ww
        } else {
            0.0
        };
        let xi = (h[0] * mx + h[1] * my + h[2]) * ww;
        let yi = (h[3] * mx + h[4] * my + h[5]) * ww;
        r.push(xi - f64::from(m[0]));
        r.push(yi - f64::from(m[1]));
        if let Some(j) = jrows.as_deref_mut() {
            j.push([
                mx * ww,
                my * ww,
                ww,
                0.0,
                0.0,
                0.0,
                -mx * ww * xi,
                -my * ww * xi,
                -ww * xi,
            ]);
            j.push([
                0.0,
                0.0,
                0.0,
                mx * ww,
                my * ww,
                ww,
                -mx * ww * yi,
                -my * ww * yi,
                -ww * yi,
            ]);
        }
    }
}

/// OpenCV's `LMSolverImpl::run` (`levmarq.cpp`) for 9 parameters, `epsx = epsf = FLT_EPSILON`.
fn lm_solver<F>(x: &mut SVector<f64, 9>, max_iters: usize, mut compute: F)
where
    F: FnMut(&SVector<f64, 9>, &mut Vec<f64>, Option<&mut Vec<[f64; 9]>>),
{
    type M9 = SMatrix<f64, 9, 9>;
    type V9 = SVector<f64, 9>;
    let eps = EPSILON;
    let mut r = Vec::new();
    let mut rd = Vec::new();
    let mut j = Vec::new();
    let normal = |r: &[f64], j: &[[f64; 9]]| -> (M9, V9) {
        let mut a = M9::zeros();
        let mut v = V9::zeros();
        for (row, &ri) in j.iter().zip(r) {
            for p in 0..9 {
                v[p] += row[p] * ri;
                for q in 0..9 {
                    a[(p, q)] += row[p] * row[q];
                }
            }
        }
        (a, v)
    };
    compute(x, &mut r, Some(&mut j));
    let mut s: f64 = r.iter().map(|v| v * v).sum();
    let (mut a, mut v) = normal(&r, &j);
    let d_diag: V9 = a.diagonal();
    let (rlo, rhi) = (0.25, 0.75);
    let mut lambda = 1.0;
    let mut lc = 0.75;
    let mut iter = 0;
    loop {
        let mut ap = a;
        for i in 0..9 {
            ap[(i, i)] += lambda * d_diag[i];
        }
        let d = solve_pinv9(&ap, &v);
        let xd = *x - d;
        compute(&xd, &mut rd, None);
        let sd: f64 = rd.iter().map(|v| v * v).sum();
        let temp_d = v * 2.0 - a * d;
        let ds = d.dot(&temp_d);
        let rr = (s - sd) / if ds.abs() > f64::EPSILON { ds } else { 1.0 };
        if rr > rhi {
            lambda *= 0.5;
            if lambda < lc {
                lambda = 0.0;
            }
        } else if rr < rlo {
            let t = d.dot(&v);
            let mut nu = (sd - s) / if t.abs() > f64::EPSILON { t } else { 1.0 } + 2.0;
            nu = nu.clamp(2.0, 10.0);
            if lambda == 0.0 {
                let ai = pinv9(&a);
                let mut maxval = f64::EPSILON;
                for i in 0..9 {
                    maxval = maxval.max(ai[(i, i)].abs());
                }
                lambda = 1.0 / maxval;
                lc = lambda;
                nu *= 0.5;
            }
            lambda *= nu;
        }
        if sd < s {
            s = sd;
            *x = xd;
            compute(x, &mut r, Some(&mut j));
            let (a2, v2) = normal(&r, &j);
            a = a2;
            v = v2;
        }
        iter += 1;
        let dn = d.amax();
        let rn = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(iter < max_iters && dn >= eps && rn >= eps) {
            break;
        }
    }
}

macro_rules! symmetric_pinv {
    ($solve:ident, $inv:ident, $n:literal) => {
        /// The pseudo-inverse solve of `cv::solve(..., DECOMP_EIG)` (and of `DECOMP_SVD` on a
        /// symmetric positive semi-definite matrix): eigenvalues at most `2·ε·Σw` are dropped.
        fn $solve(a: &SMatrix<f64, $n, $n>, b: &SVector<f64, $n>) -> SVector<f64, $n> {
            let eig = nalgebra::SymmetricEigen::new(*a);
            let threshold: f64 = eig.eigenvalues.iter().sum::<f64>() * 2.0 * f64::EPSILON;
            let mut x = SVector::<f64, $n>::zeros();
            for i in 0..$n {
                let wi = eig.eigenvalues[i];
                if wi.abs() <= threshold {
                    continue;
                }
                let u = eig.eigenvectors.column(i);
                let s = u.dot(b) / wi;
                x += u * s;
            }
            x
        }

        /// `cv::invert(..., DECOMP_EIG)`: the pseudo-inverse with the same threshold.
        #[allow(dead_code)]
        fn $inv(a: &SMatrix<f64, $n, $n>) -> SMatrix<f64, $n, $n> {
            let eig = nalgebra::SymmetricEigen::new(*a);
            let threshold: f64 = eig.eigenvalues.iter().sum::<f64>() * 2.0 * f64::EPSILON;
            let mut x = SMatrix::<f64, $n, $n>::zeros();
            for i in 0..$n {
                let wi = eig.eigenvalues[i];
                if wi.abs() <= threshold {
                    continue;
                }
                let u = eig.eigenvectors.column(i);
                x += u * u.transpose() / wi;
            }
            x
        }
    };
}

symmetric_pinv!(solve_pinv9, pinv9, 9);
symmetric_pinv!(solve_pinv6, pinv6, 6);

/// Solves the damped 6×6 normal equations. Cholesky when the matrix is comfortably positive
/// definite (then it equals OpenCV's SVD solve up to rounding), otherwise the SVD pseudo-inverse
/// with OpenCV's threshold.
fn solve_normal6(a: &SMatrix<f64, 6, 6>, b: &SVector<f64, 6>) -> SVector<f64, 6> {
    if let Some(ch) = a.cholesky() {
        let l = ch.l_dirty();
        let mut dmin = f64::INFINITY;
        let mut dmax: f64 = 0.0;
        for i in 0..6 {
            let d = l[(i, i)] * l[(i, i)];
            dmin = dmin.min(d);
            dmax = dmax.max(d);
        }
        if dmin > 1e-10 * dmax {
            return ch.solve(b);
        }
    }
    solve_pinv6(a, b)
}

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// `JᵀJ`, `Jᵀe` and `‖e‖` of the pixel residuals `e = project(param) − image`.
fn normal_equations(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image: &[[f64; 2]],
    param: &V6,
    proj: &mut Vec<[f64; 2]>,
    jac: &mut Vec<[[f64; 6]; 2]>,
) -> (M6, V6, f64) {
    camera.project_points_with_jacobian(
        object_points,
        [param[0], param[1], param[2]],
        [param[3], param[4], param[5]],
        proj,
        jac,
    );
    let mut jtj = M6::zeros();
    let mut jte = V6::zeros();
    let mut norm2 = 0.0;
    for ((p, m), jr) in proj.iter().zip(image).zip(jac.iter()) {
        for (c, row) in jr.iter().enumerate() {
            let e = p[c] - m[c];
            norm2 += e * e;
            for a in 0..6 {
                jte[a] += row[a] * e;
                for b in a..6 {
                    jtj[(a, b)] += row[a] * row[b];
                }
            }
        }
    }
    for a in 0..6 {
        for b in 0..a {
            jtj[(a, b)] = jtj[(b, a)];
        }
    }
    (jtj, jte, norm2.sqrt())
}

/// `‖project(param) − image‖₂`.
fn residual_norm(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image: &[[f64; 2]],
    param: &V6,
) -> f64 {
    let r = rodrigues_to_matrix([param[0], param[1], param[2]]);
    let mut s = 0.0;
    for (o, m) in object_points.iter().zip(image) {
        let q = mat_vec(&r, *o);
        let p = camera.project_camera_point([q[0] + param[3], q[1] + param[4], q[2] + param[5]]);
        s += (p[0] - m[0]) * (p[0] - m[0]) + (p[1] - m[1]) * (p[1] - m[1]);
    }
    s.sqrt()
}

/// Polishes a pose to the least-squares optimum of the pixel reprojection error by undamped
/// Gauss–Newton steps (at most 10, each kept only if it lowers the error; it stops when a step no
/// longer does). Not an OpenCV function: `SOLVEPNP_ITERATIVE` stops as soon as a step changes
/// the parameters by less than `FLT_EPSILON` (relative), which on noise-free corners leaves
/// errors of order 1e-9..1e-8; this removes them (changing OpenCV's result by that much).
pub fn refine_gauss_newton<P: ImagePoint>(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image_points: &[P],
    initial: &Pose,
) -> Result<PoseSolution, Error> {
    let n = object_points.len();
    if n < 3 || n != image_points.len() {
        return Err(Error::InvalidArgument(format!(
            "Gauss–Newton refinement needs at least 3 point pairs; got {n} object and {} image points",
            image_points.len()
        )));
    }
    let image: Vec<[f64; 2]> = image_points.iter().map(|p| p.xy()).collect();
    let mut param = V6::new(
        initial.rvec[0],
        initial.rvec[1],
        initial.rvec[2],
        initial.tvec[0],
        initial.tvec[1],
        initial.tvec[2],
    );
    if param
        .iter()
        .chain(image.iter().flatten())
        .chain(object_points.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err(Error::InvalidArgument(
            "points and the initial pose must be finite".into(),
        ));
    }
    let (mut proj, mut jac) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..10 {
        let (jtj, jte, norm) =
            normal_equations(camera, object_points, &image, &param, &mut proj, &mut jac);
        let next = param - solve_normal6(&jtj, &jte);
        let better = residual_norm(camera, object_points, &image, &next) < norm;
        if !better {
            break;
        }
        param = next;
    }
    let pose = Pose::from_rvec_tvec(
        [param[0], param[1], param[2]],
        [param[3], param[4], param[5]],
    );
    let reprojection_error =
        camera.rms_reprojection_error(object_points, image_points, &pose.rotation, pose.tvec);
    Ok(PoseSolution {
        pose,
        reprojection_error,
    })
}

/// OpenCV's `LevMarq` (C++ class in `calibration.cpp`, used by `findExtrinsicCameraParams2` with
/// `completeSymmFlag = true`, `TermCriteria(EPS + COUNT, 20, FLT_EPSILON)`), on the pixel
/// reprojection error of `(rvec, tvec)`.
fn levmarq_refine(
    camera: &Camera,
    object_points: &[[f64; 3]],
    image: &[[f64; 2]],
    rvec: &mut [f64; 3],
    tvec: &mut [f64; 3],
) {
    let mut param = V6::new(rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]);
    let mut proj = Vec::with_capacity(object_points.len());
    let mut jac = Vec::with_capacity(object_points.len());

    let eval_j = |param: &V6, proj: &mut Vec<[f64; 2]>, jac: &mut Vec<[[f64; 6]; 2]>| {
        normal_equations(camera, object_points, image, param, proj, jac)
    };
    let err_norm = |param: &V6| residual_norm(camera, object_points, image, param);
    let step = |prev: &V6, jtj: &M6, jte: &V6, lambda_lg10: i32| -> V6 {
        let lambda = math::exp(f64::from(lambda_lg10) * std::f64::consts::LN_10);
        let mut a = *jtj;
        for i in 0..6 {
            a[(i, i)] *= 1.0 + lambda;
        }
        prev - solve_normal6(&a, jte)
    };

    let mut lambda_lg10: i32 = -3;
    let mut iters = 0;
    let mut prev_err_norm = f64::MAX;
    let (mut jtj, mut jte, mut cur_norm) = eval_j(&param, &mut proj, &mut jac);
    loop {
        let prev_param = param;
        param = step(&prev_param, &jtj, &jte, lambda_lg10);
        if iters == 0 {
            prev_err_norm = cur_norm;
        }
        let mut err_norm_v;
        loop {
            err_norm_v = err_norm(&param);
            if err_norm_v > prev_err_norm {
                lambda_lg10 += 1;
                if lambda_lg10 <= 16 {
                    param = step(&prev_param, &jtj, &jte, lambda_lg10);
                    continue;
                }
            }
            break;
        }
        lambda_lg10 = (lambda_lg10 - 1).max(-16);
        iters += 1;
        let change = (param - prev_param).norm() / (prev_param.norm() + f64::EPSILON);
        if iters >= MAX_ITERATIONS || change < EPSILON {
            break;
        }
        prev_err_norm = err_norm_v;
        (jtj, jte, cur_norm) = eval_j(&param, &mut proj, &mut jac);
    }
    *rvec = [param[0], param[1], param[2]];
    *tvec = [param[3], param[4], param[5]];
}
