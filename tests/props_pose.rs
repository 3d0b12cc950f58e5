//! Property tests of the pose module (proptest): random cameras, marker lengths and poses in
//! front of the camera.
//!
//! What is tested, precisely:
//! 1. Noise-free corners give back the pose to 1e-9 (rotation entries absolute, translation
//!    relative to |t|): IPPE_SQUARE (best solution) on cameras without distortion; ITERATIVE on
//!    cameras with and without distortion to 1e-5 as OpenCV stops it (relative step below
//!    FLT_EPSILON), and to 1e-9 after `refine_gauss_newton`. IPPE's reported reprojection error is
//!    at most what its measured pose error explains (`pixel_motion_bound`), not a fixed 1e-9 px:
//!    rounding leaves up to ~1e-9 px at 4000×3000. (With distortion IPPE inherits the
//!    residual of OpenCV's 5-iteration `undistortPoints`, so it is not exact there.) The views are
//!    tilted by at least 0.1 rad; face-on, IPPE's tilt is only determined to O(√ε).
//! 2. Corner noise bounded by σ per coordinate (|δu| ≤ σ√8 over the 8 coordinates): to first
//!    order the error of an estimator `p(u)` is `Dp·δu`, so
//!    - Least squares (OpenCV's LM, `solve_pnp_refine` from the true pose): `δp = −J⁺δu` with `J`
//!      the 8×6 Jacobian of the corner pixels with respect to (rotation ω, translation t) at the
//!      true pose, hence `‖δp‖ ≤ ‖δu‖ / σ_min(J) ≤ σ√8 / σ_min(J)`; and its RMS reprojection
//!      error is at most the RMS of the noise (the true pose has exactly that residual, the
//!      optimum no more). `solve_pnp_iterative` from scratch obeys the same bound, or else its
//!      fit is worse than that optimum's (OpenCV's homography initialisation does start in the
//!      flipped basin at times, where IPPE's best solution is right, and its LM can stop early in
//!      weak-perspective views), or the view is ambiguous (IPPE's `ambiguity > 0.5`) and the
//!      noise made the flipped pose the better fit.
//!    - IPPE (not a least-squares estimator): `‖δp‖ ≤ ‖D_ippe‖₂ · σ√8` about its noise-free
//!      result, with `D_ippe` the Jacobian of the IPPE map itself at the noise-free corners
//!      (central differences), for the solution nearer that result; that one is the best solution unless the view is ambiguous
//!      (`ambiguity > 0.5`), when noise can make the flipped pose reproject better.
//!
//!    Both bounds get a factor 1.5 for the second-order remainder and 1e-9 absolute. They are
//!    asserted in the linear regime, where `σ√8 / σ_min(J) < 0.02` (σ ≤ 0.5 px, markers of
//!    ≥ 100 px tilted ≥ 0.5 rad, other draws rejected); beyond it the noise makes the view
//!    ambiguous and the error is dominated by a possible flip, which `ambiguity` reports.
//! 3. The two IPPE_SQUARE solutions are each other's mirror about the viewing ray through the
//!    marker centre: with `v̂` the unit ray through the intersection of the diagonals of the
//!    undistorted corners (the homography's image of the centre), the in-plane axes satisfy
//!    `c₂ = (I − 2v̂v̂ᵀ)c₁` and the normals `n₂ = 2(v̂·n₁)v̂ − n₁`, to 1e-9, with noise and distortion.
//! 4. Rodrigues ↔ matrix ↔ quaternion round trips, and every rotation returned is orthonormal
//!    with determinant +1 (to 1e-12).

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use seamark::pose::rotation::{
    Mat3, determinant, mat_mul, mat_vec, matrix_from_quaternion, matrix_to_rodrigues,
    orthonormal_to_rodrigues, orthonormality_error, quaternion_from_matrix,
    quaternion_from_rodrigues, rodrigues_from_quaternion, rodrigues_to_matrix, transpose,
};
use seamark::pose::{
    Camera, Distortion, IppeSolution, Pose, refine_gauss_newton, solve_ippe_square,
    solve_pnp_iterative, solve_pnp_refine, square_object_points,
};

#[derive(Debug, Clone)]
struct Scene {
    camera: Camera,
    length: f64,
    pose: Pose,
}

fn camera_strategy(distortion: bool) -> impl Strategy<Value = Camera> {
    (
        prop::sample::select(vec![
            (640u32, 480u32),
            (1280, 720),
            (1920, 1080),
            (4000, 3000),
        ]),
        0.5f64..1.6,
        0.95f64..1.05,
        -0.03f64..0.03,
        -0.03f64..0.03,
        prop::array::uniform5(-1.0f64..1.0),
        prop::sample::select(vec![4usize, 5, 8]),
    )
        .prop_map(move |((w, h), f, aspect, ox, oy, k, n)| {
            let (w, h) = (f64::from(w), f64::from(h));
            let fx = f * w;
            let cam = Camera::new(fx, fx * aspect, w / 2.0 + ox * w, h / 2.0 + oy * h)
                .unwrap()
                .with_image_size(w as u32, h as u32);
            if !distortion {
                return cam;
            }
            // Mild lens distortion: k1 ±0.2, k2 ±0.05, p ±1e-3, k3 ±0.01, k4..k6 ±0.05.
            let all = [
                0.2 * k[0],
                0.05 * k[1],
                1e-3 * k[2],
                1e-3 * k[3],
                0.01 * k[4],
                0.05 * k[0],
                0.02 * k[1],
                0.01 * k[4],
            ];
            cam.with_distortion(Distortion::new(&all[..n]).unwrap())
        })
        .prop_filter(
            "radial distortion monotonic over the image, as a calibrated lens is",
            |cam| {
                let (w, h) = cam.image_size().unwrap();
                let rx = (f64::from(w) / cam.fx()).max(1.0);
                let ry = (f64::from(h) / cam.fy()).max(1.0);
                let rmax = 1.2 * rx.hypot(ry);
                let k = cam.distortion().all();
                let g = |r: f64| {
                    let r2 = r * r;
                    r * (1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4])))
                        / (1.0 + r2 * (k[5] + r2 * (k[6] + r2 * k[7])))
                };
                (0..100).all(|i| {
                    let r = rmax * f64::from(i) / 100.0;
                    (g(r + 1e-4) - g(r)) / 1e-4 > 0.5
                })
            },
        )
}

/// A marker in front of the camera: face-on `Rx(π)`, tilted by `tilt` about an in-plane axis at
/// angle `phi`, rotated in-plane by `gamma`; its centre at a fraction (a, b) of the image, at the
/// distance where it spans `side` pixels.
fn scene_strategy(distortion: bool, min_tilt: f64, min_side: f64) -> impl Strategy<Value = Scene> {
    (
        camera_strategy(distortion),
        0.02f64..0.5,
        min_tilt..1.1,
        -3.1f64..3.1,
        -3.1f64..3.1,
        0.25f64..0.75,
        0.25f64..0.75,
        min_side..300.0,
    )
        .prop_map(|(camera, length, tilt, phi, gamma, a, b, side)| {
            let base = rodrigues_to_matrix([std::f64::consts::PI, 0.0, 0.0]);
            let tilt_r = rodrigues_to_matrix([phi.cos() * tilt, phi.sin() * tilt, 0.0]);
            let spin = rodrigues_to_matrix([0.0, 0.0, gamma]);
            let r = mat_mul(&mat_mul(&base, &tilt_r), &spin);
            let z = camera.fx() * length / side;
            let (w, h) = camera.image_size().unwrap();
            let u = a * f64::from(w);
            let v = b * f64::from(h);
            let t = [
                (u - camera.cx()) / camera.fx() * z,
                (v - camera.cy()) / camera.fy() * z,
                z,
            ];
            Scene {
                camera,
                length,
                pose: Pose::from_rotation_tvec(r, t),
            }
        })
        .prop_filter("all corners inside the image", |s| {
            let (w, h) = s.camera.image_size().unwrap();
            corners(s).iter().all(|p| {
                p[0] >= 0.0
                    && p[1] >= 0.0
                    && p[0] <= f64::from(w) - 1.0
                    && p[1] <= f64::from(h) - 1.0
            })
        })
}

fn corners(scene: &Scene) -> [[f64; 2]; 4] {
    let p = scene.camera.project_points_with_matrix(
        &square_object_points(scene.length),
        &scene.pose.rotation,
        scene.pose.tvec,
    );
    [p[0], p[1], p[2], p[3]]
}

fn rot_diff(a: &Mat3, b: &Mat3) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn rel_t(a: [f64; 3], b: [f64; 3]) -> f64 {
    let n = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt() / n
}

/// The error of `est` relative to `truth` as a 6-vector (ω of `R_est R_trueᵀ`, Δt).
fn pose_error(est: &Pose, truth: &Pose) -> SVector<f64, 6> {
    let w = orthonormal_to_rodrigues(&mat_mul(&est.rotation, &transpose(&truth.rotation)));
    SVector::<f64, 6>::from_column_slice(&[
        w[0],
        w[1],
        w[2],
        est.tvec[0] - truth.tvec[0],
        est.tvec[1] - truth.tvec[1],
        est.tvec[2] - truth.tvec[2],
    ])
}

/// Perturbs a pose by (ω, δt): `R' = exp(ω)·R`, `t' = t + δt`.
fn perturb(p: &Pose, d: &[f64; 6]) -> Pose {
    let r = mat_mul(&rodrigues_to_matrix([d[0], d[1], d[2]]), &p.rotation);
    Pose::from_rotation_tvec(r, [p.tvec[0] + d[3], p.tvec[1] + d[4], p.tvec[2] + d[5]])
}

/// The 8×6 Jacobian of the corner pixels with respect to (ω, t), central differences.
fn projection_jacobian(scene: &Scene) -> SMatrix<f64, 8, 6> {
    let obj = square_object_points(scene.length);
    let mut j = SMatrix::<f64, 8, 6>::zeros();
    let tn = scene.pose.distance();
    for k in 0..6 {
        let h = if k < 3 { 1e-6 } else { 1e-6 * tn };
        let mut d = [0.0; 6];
        d[k] = h;
        let plus = perturb(&scene.pose, &d);
        d[k] = -h;
        let minus = perturb(&scene.pose, &d);
        let a = scene
            .camera
            .project_points_with_matrix(&obj, &plus.rotation, plus.tvec);
        let b = scene
            .camera
            .project_points_with_matrix(&obj, &minus.rotation, minus.tvec);
        for i in 0..4 {
            j[(2 * i, k)] = (a[i][0] - b[i][0]) / (2.0 * h);
            j[(2 * i + 1, k)] = (a[i][1] - b[i][1]) / (2.0 * h);
        }
    }
    j
}

/// The 6×8 Jacobian of the IPPE map (best solution's pose, as an error relative to `reference`)
/// at the given corners.
fn ippe_jacobian(scene: &Scene, c: &[[f64; 2]; 4], reference: &Pose) -> Option<SMatrix<f64, 6, 8>> {
    let mut d = SMatrix::<f64, 6, 8>::zeros();
    let h = 1e-5;
    for k in 0..8 {
        let mut plus = *c;
        let mut minus = *c;
        plus[k / 2][k % 2] += h;
        minus[k / 2][k % 2] -= h;
        let a = solve_ippe_square(&scene.camera, scene.length, &plus).ok()?;
        let b = solve_ippe_square(&scene.camera, scene.length, &minus).ok()?;
        let ea = pose_error(&a.best().pose, reference);
        let eb = pose_error(&b.best().pose, reference);
        d.set_column(k, &((ea - eb) / (2.0 * h)));
    }
    Some(d)
}

fn check_rotation(r: &Mat3) -> Result<(), TestCaseError> {
    prop_assert!(
        orthonormality_error(r) < 1e-12,
        "not orthonormal ({:e}): {r:?}",
        orthonormality_error(r)
    );
    prop_assert!(
        (determinant(r) - 1.0).abs() < 1e-12,
        "det {}",
        determinant(r)
    );
    Ok(())
}

fn check_ippe_rotations(s: &IppeSolution) -> Result<(), TestCaseError> {
    for sol in &s.solutions {
        check_rotation(&sol.pose.rotation)?;
        check_rotation(&rodrigues_to_matrix(sol.pose.rvec))?;
        prop_assert!(rot_diff(&rodrigues_to_matrix(sol.pose.rvec), &sol.pose.rotation) < 1e-9);
    }
    Ok(())
}

/// The pixel distance by which a corner may move when the rotation's entries change by at most
/// `dr` and the translation by at most `dt` (metres), to first order: a camera point `X_c` moves
/// by `|δX_c| ≤ ‖δR‖_F·|X| + |δt| ≤ 3·dr·|X| + dt`, and its pixel `(f·x/z + c)` by at most
/// `max(fx, fy)/z · √(1 + (x/z)² + (y/z)²) · |δX_c|`; the largest over the corners bounds the RMS
/// reprojection error of the moved pose.
fn pixel_motion_bound(scene: &Scene, dr: f64, dt: f64) -> f64 {
    let f = scene.camera.fx().max(scene.camera.fy());
    square_object_points(scene.length)
        .iter()
        .map(|o| {
            let [x, y, z] = scene.pose.transform(*o);
            let r = o.iter().map(|v| v * v).sum::<f64>().sqrt();
            f / z * (1.0 + (x / z).powi(2) + (y / z).powi(2)).sqrt() * (3.0 * dr * r + dt)
        })
        .fold(0.0, f64::max)
}

/// IPPE_SQUARE on the exact corners of `scene` (no distortion): the best solution is the pose to
/// 1e-9, the view is unambiguous, and the reported reprojection error is no more than the pose's
/// own error explains ([`pixel_motion_bound`] of the measured ΔR and Δt, ×1.5 for the
/// second-order remainder, plus 1e-11 px for rounding in the projection: a few ulps of 4000,
/// 9.1e-13 each). The error is not compared with a fixed number of pixels: at 4000×3000,
/// f ≈ 2950 and 1.1 m, a rotation off by 1.6e-11 (rounding through IPPE's homography) already
/// reprojects 1.2e-9 px off.
fn check_ippe_noise_free(scene: &Scene) -> Result<(), TestCaseError> {
    let c = corners(scene);
    let s = solve_ippe_square(&scene.camera, scene.length, &c).unwrap();
    check_ippe_rotations(&s)?;
    let best = s.best();
    let dr = rot_diff(&best.pose.rotation, &scene.pose.rotation);
    let dt = rel_t(best.pose.tvec, scene.pose.tvec);
    prop_assert!(dr < 1e-9, "ΔR {dr:e}");
    prop_assert!(dt < 1e-9, "Δt {dt:e}");
    let bound = 1.5 * pixel_motion_bound(scene, dr, dt * scene.pose.distance()) + 1e-11;
    prop_assert!(
        best.reprojection_error <= bound,
        "reprojection error {:e} px > {bound:e} px (ΔR {dr:e}, Δt {dt:e})",
        best.reprojection_error
    );
    prop_assert!(s.ambiguity < 1e-3, "ambiguity {}", s.ambiguity);
    Ok(())
}

/// The scene proptest drew on wasm32 (CI at 3a9b525) where the old fixed bound of 1e-9 px on the
/// reprojection error failed (1.17e-9 px, on x86-64 too). A fixed test because proptest's saved
/// seeds replay through `cos`/`sin`/`hypot` of each target's libm, so they are not the same scene
/// on every target.
#[test]
fn ippe_square_noise_free_4000x3000_scene() {
    let camera = Camera::new(
        2953.7781825654815,
        2933.66947185683,
        2109.5863142764697,
        1523.3397028504141,
    )
    .unwrap()
    .with_image_size(4000, 3000);
    let rotation = [
        [0.5122053959715093, -0.18612187290301926, 0.8384535054281435],
        [
            0.012464181932934915,
            -0.9745229583308579,
            -0.22394117052211646,
        ],
        [
            0.8587725406103831,
            0.12515451295556734,
            -0.49683606086962195,
        ],
    ];
    let tvec = [0.04652365121819723, 0.13534474359068965, 1.123082900025018];
    let scene = Scene {
        camera,
        length: 0.09988762948161728,
        pose: Pose::from_rotation_tvec(rotation, tvec),
    };
    check_ippe_noise_free(&scene).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        max_global_rejects: 1 << 20,
        max_local_rejects: 1 << 20,
        ..ProptestConfig::default()
    })]

    #[test]
    fn ippe_square_recovers_noise_free_pose(scene in scene_strategy(false, 0.1, 20.0)) {
        check_ippe_noise_free(&scene)?;
    }

    #[test]
    fn iterative_recovers_noise_free_pose(
        scene in prop_oneof![scene_strategy(false, 0.1, 20.0), scene_strategy(true, 0.1, 20.0)]
    ) {
        let c = corners(&scene);
        let obj = square_object_points(scene.length);
        let s = solve_pnp_iterative(&scene.camera, &obj, &c).unwrap();
        check_rotation(&s.pose.rotation)?;
        // OpenCV's stopping rule (relative step < FLT_EPSILON after a damped step) leaves up to
        // ~1e-6 on noise-free corners of ill-conditioned views (long focal lengths, small
        // markers); the Gauss–Newton polish takes it to 1e-9.
        prop_assert!(rot_diff(&s.pose.rotation, &scene.pose.rotation) < 1e-5,
            "ΔR {:e}", rot_diff(&s.pose.rotation, &scene.pose.rotation));
        prop_assert!(rel_t(s.pose.tvec, scene.pose.tvec) < 1e-5,
            "Δt {:e}", rel_t(s.pose.tvec, scene.pose.tvec));
        let p = refine_gauss_newton(&scene.camera, &obj, &c, &s.pose).unwrap();
        check_rotation(&p.pose.rotation)?;
        prop_assert!(rot_diff(&p.pose.rotation, &scene.pose.rotation) < 1e-9,
            "ΔR {:e}", rot_diff(&p.pose.rotation, &scene.pose.rotation));
        prop_assert!(rel_t(p.pose.tvec, scene.pose.tvec) < 1e-9,
            "Δt {:e}", rel_t(p.pose.tvec, scene.pose.tvec));
    }

    #[test]
    fn noise_stays_within_the_first_order_bound(
        scene in prop_oneof![scene_strategy(false, 0.5, 100.0), scene_strategy(true, 0.5, 100.0)],
        sigma in 0.01f64..0.5,
        unit_noise in prop::array::uniform8(-1.0f64..1.0),
    ) {
        let clean = corners(&scene);
        let mut noisy = clean;
        for k in 0..8 {
            noisy[k / 2][k % 2] += sigma * unit_noise[k];
        }
        let du = SVector::<f64, 8>::from_column_slice(&unit_noise) * sigma;
        let noise_bound = sigma * 8f64.sqrt();
        let rms_noise = du.norm() / 8f64.sqrt();

        // ITERATIVE: least squares. `solve_pnp_refine` from the true pose finds the optimum of the
        // true pose's basin, which obeys the bound.
        let obj = square_object_points(scene.length);
        let j = projection_jacobian(&scene);
        let smin = j.svd(false, false).singular_values.min();
        // The linear regime: first-order uncertainty below 0.02 (rad, or units of t). Beyond it
        // the view is ambiguous at this noise level (a flip is possible: see `ambiguity`).
        prop_assume!(noise_bound / smin < 0.02);
        let bound = 1.5 * noise_bound / smin + 1e-9;
        let opt = solve_pnp_refine(&scene.camera, &obj, &noisy, &scene.pose).unwrap();
        check_rotation(&opt.pose.rotation)?;
        let e = pose_error(&opt.pose, &scene.pose).norm();
        prop_assert!(e <= bound, "LM from the truth: pose error {e:e} > bound {bound:e}");
        prop_assert!(opt.reprojection_error <= rms_noise + 1e-6,
            "LM RMS {} > noise RMS {rms_noise}", opt.reprojection_error);
        // From scratch, OpenCV's homography initialisation can start in the other (flipped)
        // basin, and its LM can stop early in weak-perspective views: such a result fits the
        // corners worse than the least-squares optimum of the true basin, or else the noise has
        // made the flipped pose the better fit, which happens only in views that IPPE reports as
        // ambiguous.
        let it = solve_pnp_iterative(&scene.camera, &obj, &noisy).unwrap();
        check_rotation(&it.pose.rotation)?;
        let ippe = solve_ippe_square(&scene.camera, scene.length, &noisy).unwrap();
        let e = pose_error(&it.pose, &scene.pose).norm();
        prop_assert!(e <= bound || it.reprojection_error > opt.reprojection_error || ippe.ambiguity > 0.5,
            "ITERATIVE pose error {e:e} > bound {bound:e} with RMS {} ≤ the optimum's {}, \
             ambiguity {}", it.reprojection_error, opt.reprojection_error, ippe.ambiguity);

        // IPPE: its own first-order error propagation, about its noise-free result (with
        // distortion that differs from the truth by the residual of OpenCV's 5-iteration
        // undistortPoints, which IPPE inherits).
        check_ippe_rotations(&ippe)?;
        let clean_best = solve_ippe_square(&scene.camera, scene.length, &clean).unwrap().best().pose;
        let d = ippe_jacobian(&scene, &clean, &clean_best).unwrap();
        let dnorm = d.svd(false, false).singular_values.max();
        let bound = 1.5 * dnorm * noise_bound + 1e-9;
        let e = pose_error(&ippe.best().pose, &clean_best).norm();
        let e_alt = pose_error(&ippe.alternative().pose, &clean_best).norm();
        prop_assert!(e.min(e_alt) <= bound,
            "IPPE pose errors {e:e} / {e_alt:e} > bound {bound:e}");
        // The best solution is the flipped one only when the view is ambiguous.
        if e > bound {
            prop_assert!(ippe.ambiguity > 0.5,
                "IPPE chose the flipped pose (error {e:e}, the other {e_alt:e}) with ambiguity {}",
                ippe.ambiguity);
        }
    }

    #[test]
    fn ippe_solutions_mirror_about_the_viewing_ray(
        scene in prop_oneof![scene_strategy(false, 0.0, 20.0), scene_strategy(true, 0.0, 20.0)],
        sigma in 0.0f64..1.0,
        unit_noise in prop::array::uniform8(-1.0f64..1.0),
    ) {
        let mut c = corners(&scene);
        for k in 0..8 {
            c[k / 2][k % 2] += sigma * unit_noise[k];
        }
        let Ok(s) = solve_ippe_square(&scene.camera, scene.length, &c) else {
            return Err(TestCaseError::fail("no IPPE solution"));
        };
        // The image of the marker centre: intersection of the diagonals 0–2 and 1–3 of the
        // undistorted corners (a homography maps the square's centre there).
        let n: Vec<[f64; 2]> = c.iter().map(|&p| scene.camera.undistort_point(p)).collect();
        let l1 = cross([n[0][0], n[0][1], 1.0], [n[2][0], n[2][1], 1.0]);
        let l2 = cross([n[1][0], n[1][1], 1.0], [n[3][0], n[3][1], 1.0]);
        let x = cross(l1, l2);
        let v = normalize([x[0] / x[2], x[1] / x[2], 1.0]);
        let (r1, r2) = (&s.solutions[0].pose.rotation, &s.solutions[1].pose.rotation);
        let col = |r: &Mat3, j: usize| [r[0][j], r[1][j], r[2][j]];
        for j in 0..2 {
            let a = col(r1, j);
            let d = dot(a, v);
            let reflected = [a[0] - 2.0 * d * v[0], a[1] - 2.0 * d * v[1], a[2] - 2.0 * d * v[2]];
            let b = col(r2, j);
            let err = (0..3).map(|k| (reflected[k] - b[k]).abs()).fold(0.0, f64::max);
            prop_assert!(err < 1e-9, "column {j}: {err:e}");
        }
        let n1 = col(r1, 2);
        let d = dot(n1, v);
        let n2 = [2.0 * d * v[0] - n1[0], 2.0 * d * v[1] - n1[1], 2.0 * d * v[2] - n1[2]];
        let err = (0..3).map(|k| (n2[k] - col(r2, 2)[k]).abs()).fold(0.0, f64::max);
        prop_assert!(err < 1e-9, "normal: {err:e}");
    }

    #[test]
    fn rodrigues_matrix_quaternion_round_trips(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in prop_oneof![0.0f64..3.1, 3.1f64..std::f64::consts::PI, 0.0f64..1e-6],
    ) {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        prop_assume!(n > 1e-3);
        let r = [axis[0] / n * angle, axis[1] / n * angle, axis[2] / n * angle];
        let m = rodrigues_to_matrix(r);
        check_rotation(&m)?;
        // vector → matrix → vector, accurate conversion: to rounding at every angle (at exactly
        // π, r and −r are the same rotation).
        let back = orthonormal_to_rodrigues(&m);
        let d = (0..3).map(|k| (back[k] - r[k]).abs()).fold(0.0, f64::max);
        let d_neg = (0..3).map(|k| (back[k] + r[k]).abs()).fold(0.0, f64::max);
        let near_pi = angle > std::f64::consts::PI - 1e-9;
        prop_assert!(d < 1e-12 || (near_pi && d_neg < 1e-12), "rvec {r:?} → {back:?}");
        // cv::Rodrigues (matrix_to_rodrigues): within 1e-10 for 1e-5 ≤ θ ≤ 3.1, ~1e-8 near π
        // (acos of the trace), exactly 0 below 1e-5 rad (its small-angle branch), and O(π − θ)
        // within 1e-5 of π (its π branch).
        let cv = matrix_to_rodrigues(&m);
        let dcv = (0..3).map(|k| (cv[k] - r[k]).abs()).fold(0.0, f64::max);
        let dcv_neg = (0..3).map(|k| (cv[k] + r[k]).abs()).fold(0.0, f64::max);
        if angle < 1e-5 {
            prop_assert!(cv == [0.0; 3] || dcv < 1e-12, "{r:?} → {cv:?}");
        } else if angle <= 3.1 {
            prop_assert!(dcv < 1e-10, "rvec {r:?} → {cv:?}");
        } else if angle <= std::f64::consts::PI - 1e-5 {
            prop_assert!(dcv.min(dcv_neg) < 1e-7, "rvec {r:?} → {cv:?}");
        } else {
            // Within 1e-5 of π OpenCV takes the axis from the diagonal as if θ were π: the
            // error is of the order of π − θ.
            prop_assert!(dcv.min(dcv_neg) < 3e-5, "rvec {r:?} → {cv:?}");
        }
        let slack = if (1e-5..=std::f64::consts::PI - 1e-5).contains(&angle) { 0.0 } else { 3e-5 };
        prop_assert!(rot_diff(&rodrigues_to_matrix(cv), &m) < 1e-7 + slack);
        // quaternions
        let q = quaternion_from_matrix(&m);
        let q2 = quaternion_from_rodrigues(r);
        prop_assert!(q[0] >= 0.0 && q2[0] >= 0.0);
        let qn = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        prop_assert!((qn - 1.0).abs() < 1e-12);
        let dq = (0..4).map(|k| (q[k] - q2[k]).abs()).fold(0.0, f64::max);
        // At exactly π, w = 0 and the sign of (x, y, z) is free.
        let dq_neg = (0..4).map(|k| (q[k] + q2[k]).abs()).fold(0.0, f64::max);
        prop_assert!(dq.min(if q[0] < 1e-6 { dq_neg } else { dq }) < 1e-12, "{q:?} vs {q2:?}");
        let mq = matrix_from_quaternion(q);
        check_rotation(&mq)?;
        prop_assert!(rot_diff(&mq, &m) < 1e-12);
        let rq = rodrigues_from_quaternion(q2);
        let dr = (0..3).map(|k| (rq[k] - r[k]).abs()).fold(0.0, f64::max);
        prop_assert!(dr < 1e-12, "{r:?} → {q2:?} → {rq:?}");
        // The quaternion of a pose and the matrix transform points alike.
        let p = [0.3, -1.2, 2.5];
        let a = mat_vec(&m, p);
        let b = mat_vec(&matrix_from_quaternion(q2), p);
        prop_assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12));
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

fn any_coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        -5000.0f64..5000.0,
        prop::sample::select(vec![
            0.0,
            -0.0,
            1e-300,
            -1e300,
            1e300,
            f64::NAN,
            f64::INFINITY,
            320.0
        ]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// No input makes the solvers panic: arbitrary (also degenerate, duplicate, non-finite) points
    /// give a pose or an error, and a pose that is returned is finite.
    #[test]
    fn solvers_never_panic(
        pts in prop::collection::vec((any_coord(), any_coord()), 0..9),
        obj in prop::collection::vec((any_coord(), any_coord(), any_coord()), 0..9),
        length in any_coord(),
        camera in camera_strategy(true),
        dup in any::<bool>(),
    ) {
        let mut img: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        if dup && img.len() > 1 {
            img[1] = img[0];
        }
        let obj: Vec<[f64; 3]> = obj.iter().map(|&(x, y, z)| [x, y, z]).collect();
        if img.len() >= 4 {
            let c = [img[0], img[1], img[2], img[3]];
            if let Ok(s) = solve_ippe_square(&camera, length, &c) {
                for sol in &s.solutions {
                    prop_assert!(sol.pose.tvec.iter().all(|v| v.is_finite()));
                }
            }
            let c32 = c.map(|p| [p[0] as f32, p[1] as f32]);
            let _ = solve_ippe_square(&camera, length, &c32);
        }
        let n = img.len().min(obj.len());
        let _ = seamark::pose::solve_ippe(&camera, &obj[..n], &img[..n]);
        if let Ok(s) = solve_pnp_iterative(&camera, &obj[..n], &img[..n]) {
            prop_assert!(s.pose.rvec.iter().chain(&s.pose.tvec).all(|v| v.is_finite()));
        }
        let guess = Pose::from_rvec_tvec([3.0, 0.1, 0.0], [0.0, 0.0, 1.0]);
        let _ = solve_pnp_refine(&camera, &obj[..n], &img[..n], &guess);
        let _ = refine_gauss_newton(&camera, &obj[..n], &img[..n], &guess);
        let _ = camera.undistort_points(&img);
        let _ = camera.project_points(&obj, [length, 0.0, 1.0], [0.0, 0.0, length]);
    }

    /// Camera-file parsers return a camera or an error for any text.
    #[test]
    fn camera_file_parser_never_panics(
        text in prop_oneof![
            ".{0,200}",
            "[ \\[\\]{}:,#\\-\"'!a-z0-9.\\n]{0,300}",
            Just("%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 2., 0., 1., 3., 0., 0., 1. ]\ndistortion_coefficients: [0,0,0,0]\n".to_string()),
        ],
        cut in 0usize..400,
    ) {
        let mut t = text.clone();
        let mut c = cut.min(t.len());
        while !t.is_char_boundary(c) {
            c -= 1;
        }
        t.truncate(c);
        let _ = seamark::pose::parse_camera_file(&t, "fuzz");
        let _ = seamark::pose::parse_camera_file(&text, "fuzz");
        let deep = "[".repeat(cut) + &"]".repeat(cut);
        let _ = seamark::pose::parse_camera_file(&format!("camera_matrix: {deep}\n"), "deep");
    }
}
