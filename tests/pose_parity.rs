//! Parity of seamark's pose module with OpenCV 4.14 on the goldens of tools/oracle (stage `pose`):
//! `solvePnPGeneric` with SOLVEPNP_IPPE_SQUARE, SOLVEPNP_IPPE and SOLVEPNP_ITERATIVE,
//! `projectPoints`, `undistortPoints` and `Rodrigues`.
//!
//! Tolerances (issue 5): IPPE rotation matrices within 1e-6 (absolute, per entry), translations
//! within 1e-6 relative to |t|, reprojection errors within 1e-6 px; ITERATIVE within 1e-5 (the
//! same measures); projected and undistorted points within 1e-6 px. Every case is checked; the
//! worst differences are printed (`cargo test --test pose_parity -- --nocapture`).

use crate::common;

use seamark::pose::rotation::{
    Mat3, matrix_to_rodrigues, rodrigues_to_matrix, rodrigues_to_matrix_with_jacobian,
};
use seamark::pose::{
    IppeSolution, Pose, PoseSolution, solve_ippe, solve_ippe_square, solve_pnp_iterative,
    solve_pnp_refine,
};
use serde::Deserialize;

use common::OracleCamera as Cam;

#[derive(Deserialize, Clone)]
struct Sol {
    rvec: [f64; 3],
    rotation: Mat3,
    tvec: [f64; 3],
    reprojection_error: f64,
}

#[derive(Deserialize)]
struct Guess {
    rvec: [f64; 3],
    tvec: [f64; 3],
}

#[derive(Deserialize)]
struct Truth {
    rvec: [f64; 3],
    tvec: [f64; 3],
}

#[derive(Deserialize)]
struct MarkerCase {
    name: String,
    camera: Cam,
    marker_length: f64,
    corners: Vec<[f64; 2]>,
    ippe_square: Vec<Sol>,
    ippe: Vec<Sol>,
    iterative: Vec<Sol>,
    guess: Option<Guess>,
    iterative_guess: Option<Vec<Sol>>,
    truth: Truth,
}

/// A marker OpenCV's detector found in a fixture (golden/pose/detections.json).
#[derive(Deserialize)]
struct DetectionCase {
    name: String,
    camera: Cam,
    marker_length: f64,
    corners: Vec<[f64; 2]>,
    ippe_square: Vec<Sol>,
    iterative: Vec<Sol>,
}

#[derive(Deserialize)]
struct PointsCase {
    name: String,
    camera: Cam,
    object_points: Vec<[f64; 3]>,
    image_points: Vec<[f64; 2]>,
    ippe: Option<Vec<Sol>>,
    iterative: Vec<Sol>,
}

#[derive(Deserialize)]
struct ProjectionCase {
    name: String,
    camera: Cam,
    rvec: [f64; 3],
    tvec: [f64; 3],
    object_points: Vec<[f64; 3]>,
    image_points: Vec<[f64; 2]>,
    pixels: Vec<[f64; 2]>,
    undistorted: Vec<[f64; 2]>,
    pixels_f32: Vec<[f64; 2]>,
    undistorted_f32: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct ToMatrix {
    rvec: [f64; 3],
    matrix: Mat3,
    jacobian: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct ToVector {
    matrix: Mat3,
    rvec: [f64; 3],
}

#[derive(Deserialize)]
struct Rodrigues {
    to_matrix: Vec<ToMatrix>,
    to_vector: Vec<ToVector>,
}

fn load<T: for<'de> Deserialize<'de>>(name: &str) -> T {
    let path = format!(
        "{}/tests/fixtures/golden/pose/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn f32_points(p: &[[f64; 2]]) -> Vec<[f32; 2]> {
    // The goldens hold the exact doubles of the float32 corners given to OpenCV.
    p.iter()
        .map(|&[x, y]| {
            let q = [x as f32, y as f32];
            assert_eq!(
                (f64::from(q[0]), f64::from(q[1])),
                (x, y),
                "corner not a float32"
            );
            q
        })
        .collect()
}

/// Largest differences seen, for the report.
#[derive(Default, Debug)]
struct Worst {
    rotation: f64,
    translation_rel: f64,
    error: f64,
}

impl Worst {
    fn compare(
        &mut self,
        what: &str,
        got: &PoseSolution,
        want: &Sol,
        tol: f64,
    ) -> Result<(), String> {
        let dr = got
            .pose
            .rotation
            .iter()
            .flatten()
            .zip(want.rotation.iter().flatten())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let tn = want.tvec.iter().map(|v| v * v).sum::<f64>().sqrt();
        let dt = (0..3)
            .map(|k| (got.pose.tvec[k] - want.tvec[k]).powi(2))
            .sum::<f64>()
            .sqrt()
            / tn;
        let de = (got.reprojection_error - want.reprojection_error).abs();
        self.rotation = self.rotation.max(dr);
        self.translation_rel = self.translation_rel.max(dt);
        self.error = self.error.max(de);
        if dr > tol || dt > tol || de > tol {
            return Err(format!(
                "{what}: |ΔR| {dr:.3e}, |Δt|/|t| {dt:.3e}, Δerr {de:.3e} px (tolerance {tol:e})\n  \
                 seamark rvec {:?} t {:?} err {}\n  opencv  rvec {:?} t {:?} err {}",
                got.pose.rvec,
                got.pose.tvec,
                got.reprojection_error,
                want.rvec,
                want.tvec,
                want.reprojection_error
            ));
        }
        Ok(())
    }

    fn compare_ippe(
        &mut self,
        what: &str,
        got: &IppeSolution,
        want: &[Sol],
        tol: f64,
    ) -> Vec<String> {
        let mut failures = Vec::new();
        if want.len() != 2 {
            failures.push(format!("{what}: OpenCV returned {} solutions", want.len()));
            return failures;
        }
        for (i, (g, w)) in got.solutions.iter().zip(want).enumerate() {
            if let Err(e) = self.compare(&format!("{what} solution {i}"), g, w, tol) {
                failures.push(e);
            }
        }
        let ratio = want[0].reprojection_error / want[1].reprojection_error;
        if want[1].reprojection_error > 0.0 && (got.ambiguity - ratio).abs() > 1e-6 {
            failures.push(format!("{what}: ambiguity {} vs {ratio}", got.ambiguity));
        }
        failures
    }
}

fn report(name: &str, checked: usize, worst: &Worst, failures: &[String]) {
    println!("{name}: {checked} cases, worst {worst:?}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn ippe_square_matches_opencv() {
    let cases: Vec<MarkerCase> = load("markers.json");
    let (mut worst, mut failures) = (Worst::default(), Vec::new());
    for c in &cases {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let corners: [[f32; 2]; 4] = [corners[0], corners[1], corners[2], corners[3]];
        match solve_ippe_square(&camera, c.marker_length, &corners) {
            Ok(s) => failures.extend(worst.compare_ippe(&c.name, &s, &c.ippe_square, 1e-6)),
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    report("IPPE_SQUARE", cases.len(), &worst, &failures);
}

/// The poses `seamark detect --camera ... --marker-length ...` reports, for every marker OpenCV
/// detected in the fixtures: `pose::marker_pose` against solvePnPGeneric on the same corners.
#[test]
fn poses_of_fixture_detections_match_opencv() {
    let cases: Vec<DetectionCase> = load("detections.json");
    assert!(cases.len() >= 400, "only {} detected markers", cases.len());
    let (mut worst_ippe, mut worst_it, mut failures) =
        (Worst::default(), Worst::default(), Vec::new());
    for c in &cases {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let corners: [[f32; 2]; 4] = [corners[0], corners[1], corners[2], corners[3]];
        match seamark::pose::marker_pose(
            &camera,
            c.marker_length,
            &corners,
            seamark::pose::PoseMethod::Ippe,
        ) {
            Ok(p) => {
                let s = seamark::pose::IppeSolution {
                    solutions: [
                        p.solution,
                        p.alternative.expect("IPPE gives both solutions"),
                    ],
                    ambiguity: p.ambiguity.expect("IPPE gives the ambiguity"),
                };
                failures.extend(worst_ippe.compare_ippe(&c.name, &s, &c.ippe_square, 1e-6));
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
        match seamark::pose::marker_pose(
            &camera,
            c.marker_length,
            &corners,
            seamark::pose::PoseMethod::Iterative,
        ) {
            Ok(p) => {
                if let Err(e) = worst_it.compare(&c.name, &p.solution, &c.iterative[0], 1e-5) {
                    failures.push(e);
                }
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    report(
        "IPPE_SQUARE on fixture detections",
        cases.len(),
        &worst_ippe,
        &failures,
    );
    report(
        "ITERATIVE on fixture detections",
        cases.len(),
        &worst_it,
        &[],
    );
}

#[test]
fn ippe_generic_on_squares_matches_opencv() {
    let cases: Vec<MarkerCase> = load("markers.json");
    let (mut worst, mut failures) = (Worst::default(), Vec::new());
    for c in &cases {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let obj = seamark::pose::square_object_points(c.marker_length);
        match solve_ippe(&camera, &obj, &corners) {
            Ok(s) => failures.extend(worst.compare_ippe(&c.name, &s, &c.ippe, 1e-6)),
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    report("IPPE (squares)", cases.len(), &worst, &failures);
}

#[test]
fn ippe_generic_on_planar_point_sets_matches_opencv() {
    let cases: Vec<PointsCase> = load("planar.json");
    let (mut worst, mut failures) = (Worst::default(), Vec::new());
    for c in &cases {
        let camera = c.camera.camera();
        let img = f32_points(&c.image_points);
        match solve_ippe(&camera, &c.object_points, &img) {
            Ok(s) => {
                failures.extend(worst.compare_ippe(&c.name, &s, c.ippe.as_ref().unwrap(), 1e-6))
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    report("IPPE (planar sets)", cases.len(), &worst, &failures);
}

#[test]
fn iterative_matches_opencv() {
    let (mut worst, mut failures, mut checked) = (Worst::default(), Vec::new(), 0);
    let mut markers: Vec<MarkerCase> = load("markers.json");
    markers.extend(load::<Vec<MarkerCase>>("faceon.json"));
    for c in &markers {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let obj = seamark::pose::square_object_points(c.marker_length);
        match solve_pnp_iterative(&camera, &obj, &corners) {
            Ok(s) => {
                if let Err(e) = worst.compare(&c.name, &s, &c.iterative[0], 1e-5) {
                    failures.push(e);
                }
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
        checked += 1;
    }
    for file in ["planar.json", "nonplanar.json"] {
        let cases: Vec<PointsCase> = load(file);
        for c in &cases {
            let camera = c.camera.camera();
            let img = f32_points(&c.image_points);
            match solve_pnp_iterative(&camera, &c.object_points, &img) {
                Ok(s) => {
                    if let Err(e) = worst.compare(&c.name, &s, &c.iterative[0], 1e-5) {
                        failures.push(e);
                    }
                }
                Err(e) => failures.push(format!("{}: {e}", c.name)),
            }
            checked += 1;
        }
    }
    report("ITERATIVE", checked, &worst, &failures);
}

#[test]
fn iterative_from_a_guess_matches_opencv() {
    let cases: Vec<MarkerCase> = load("markers.json");
    let (mut worst, mut failures) = (Worst::default(), Vec::new());
    for c in &cases {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let obj = seamark::pose::square_object_points(c.marker_length);
        let g = c.guess.as_ref().unwrap();
        let guess = Pose::from_rvec_tvec(g.rvec, g.tvec);
        match solve_pnp_refine(&camera, &obj, &corners, &guess) {
            Ok(s) => {
                if let Err(e) =
                    worst.compare(&c.name, &s, &c.iterative_guess.as_ref().unwrap()[0], 1e-5)
                {
                    failures.push(e);
                }
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    report("ITERATIVE with guess", cases.len(), &worst, &failures);
}

/// Exactly face-on, noise-free markers: OpenCV 4.14's IPPE converts its rotation with `rot2vec`,
/// which returns the identity there (a marker facing away, tens of pixels of error). seamark
/// returns the true pose; this test documents the difference and fails if either side changes.
#[test]
fn ippe_square_face_on_is_exact_where_opencv_breaks() {
    let cases: Vec<MarkerCase> = load("faceon.json");
    for c in &cases {
        let camera = c.camera.camera();
        let corners = f32_points(&c.corners);
        let corners: [[f32; 2]; 4] = [corners[0], corners[1], corners[2], corners[3]];
        let s = solve_ippe_square(&camera, c.marker_length, &corners).unwrap();
        let truth = rodrigues_to_matrix(c.truth.rvec);
        let best = s.best();
        let dr = best
            .pose
            .rotation
            .iter()
            .flatten()
            .zip(truth.iter().flatten())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let dt = (0..3)
            .map(|k| (best.pose.tvec[k] - c.truth.tvec[k]).abs())
            .fold(0.0, f64::max);
        println!(
            "{}: seamark err {:.2e} px, |ΔR| {dr:.1e}, |Δt| {dt:.1e}; OpenCV err {:.3} px, rvec {:?}",
            c.name,
            best.reprojection_error,
            c.ippe_square[0].reprojection_error,
            c.ippe_square[0].rvec
        );
        // Face-on, IPPE's two solutions coincide and the tilt comes from √(1 − |r̃|²): a rounding
        // error ε of the float32 corners gives a tilt error of order √ε (~1e-3 rad here), not ε.
        assert!(
            best.reprojection_error < 1e-2,
            "{}: {}",
            c.name,
            best.reprojection_error
        );
        assert!(
            dr < 1e-2 && dt < 1e-4 * c.truth.tvec[2],
            "{}: ΔR {dr} Δt {dt}",
            c.name
        );
        // On the optical axis the rotation is exactly π and OpenCV's rot2vec returns garbage
        // (e.g. rvec ≈ [4.8e7, 0, 3e4]); off the axis it copes.
        if c.truth.tvec[0] == 0.0 && c.truth.tvec[1] == 0.0 {
            assert!(
                c.ippe_square[0].reprojection_error > 1.0,
                "{}: OpenCV's IPPE_SQUARE no longer fails face-on on the axis (error {})",
                c.name,
                c.ippe_square[0].reprojection_error
            );
        }
    }
}

#[test]
fn project_and_undistort_points_match_opencv() {
    let cases: Vec<ProjectionCase> = load("projection.json");
    let (mut wp, mut wu, mut wu32) = (0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for c in &cases {
        let camera = c.camera.camera();
        let proj = camera.project_points(&c.object_points, c.rvec, c.tvec);
        for (i, (p, q)) in proj.iter().zip(&c.image_points).enumerate() {
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            wp = wp.max(d);
            if d > 1e-6 {
                failures.push(format!("{} projectPoints point {i}: {d:e} px", c.name));
            }
        }
        for (pix, und, worst, tag) in [
            (&c.pixels, &c.undistorted, &mut wu, "f64"),
            (&c.pixels_f32, &c.undistorted_f32, &mut wu32, "f32"),
        ] {
            for (i, (p, q)) in pix.iter().zip(und).enumerate() {
                let mut u = camera.undistort_point(*p);
                if tag == "f32" {
                    u = [f64::from(u[0] as f32), f64::from(u[1] as f32)];
                }
                // In pixels of the undistorted camera.
                let d = ((u[0] - q[0]) * camera.fx()).hypot((u[1] - q[1]) * camera.fy());
                *worst = worst.max(d);
                if d > 1e-6 {
                    failures.push(format!(
                        "{} undistortPoints ({tag}) point {i}: {d:e} px",
                        c.name
                    ));
                }
            }
        }
    }
    println!(
        "projectPoints worst {wp:e} px, undistortPoints worst {wu:e} px (f64), {wu32:e} px (f32)"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rodrigues_matches_opencv() {
    let r: Rodrigues = load("rodrigues.json");
    let (mut wm, mut wj, mut wv) = (0.0f64, 0.0f64, 0.0f64);
    for c in &r.to_matrix {
        let (m, j) = rodrigues_to_matrix_with_jacobian(c.rvec);
        for (a, b) in m.iter().flatten().zip(c.matrix.iter().flatten()) {
            wm = wm.max((a - b).abs());
        }
        for (i, row) in c.jacobian.iter().enumerate() {
            for (k, v) in row.iter().enumerate() {
                wj = wj.max((j[i][k] - v).abs());
            }
        }
    }
    for c in &r.to_vector {
        let v = matrix_to_rodrigues(&c.matrix);
        let d = (0..3).map(|k| (v[k] - c.rvec[k]).abs()).fold(0.0, f64::max);
        assert!(
            d < 1e-7,
            "matrix {:?}: seamark {v:?}, OpenCV {:?}",
            c.matrix,
            c.rvec
        );
        wv = wv.max(d);
    }
    println!("Rodrigues worst: matrix {wm:e}, jacobian {wj:e}, vector {wv:e}");
    assert!(wm < 1e-14 && wj < 1e-13, "matrix {wm:e} jacobian {wj:e}");
}
