//! The pose of one detected marker: what `seamark detect --camera` reports per marker.

use super::camera::Camera;
use super::ippe::{solve_ippe_square, square_object_points};
use super::pnp::solve_pnp_iterative;
use super::{Pose, PoseSolution};
use crate::Error;

/// Which solver gives a marker's reported pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseMethod {
    /// `SOLVEPNP_IPPE_SQUARE`: both solutions, best first, with the ambiguity ratio.
    #[default]
    Ippe,
    /// `SOLVEPNP_ITERATIVE` (Levenberg–Marquardt) from the same corners, as OpenCV computes it.
    Iterative,
}

/// A marker's pose with its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerPose {
    /// The reported pose (marker frame → camera frame) and its RMS reprojection error (px).
    pub solution: PoseSolution,
    /// IPPE's other solution (the "flip"); `None` for the iterative method.
    pub alternative: Option<PoseSolution>,
    /// IPPE's best error / other error: near 1 the two poses fit equally well and the reported
    /// one may be the flipped pose. `None` for the iterative method.
    pub ambiguity: Option<f64>,
}

/// The pose of a square marker of side `marker_length` (any unit; the translation comes out in
/// it) from its four image corners in OpenCV's order (top-left, top-right, bottom-right,
/// bottom-left), with the object points of [`square_object_points`].
pub fn marker_pose(
    camera: &Camera,
    marker_length: f64,
    corners: &[[f32; 2]; 4],
    method: PoseMethod,
) -> Result<MarkerPose, Error> {
    if !(marker_length.is_finite() && marker_length > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "marker length must be positive, got {marker_length}"
        )));
    }
    match method {
        PoseMethod::Ippe => {
            let s = solve_ippe_square(camera, marker_length, corners)?;
            Ok(MarkerPose {
                solution: *s.best(),
                alternative: Some(*s.alternative()),
                ambiguity: Some(s.ambiguity),
            })
        }
        PoseMethod::Iterative => {
            let object = square_object_points(marker_length);
            let solution = solve_pnp_iterative(camera, &object, corners)?;
            Ok(MarkerPose {
                solution,
                alternative: None,
                ambiguity: None,
            })
        }
    }
}

/// The image points of a pose's axes of length `length` (`cv::drawFrameAxes`): the origin and
/// the ends of x, y and z.
pub fn axes_points(camera: &Camera, pose: &Pose, length: f64) -> [[f64; 2]; 4] {
    let pts = [
        [0.0, 0.0, 0.0],
        [length, 0.0, 0.0],
        [0.0, length, 0.0],
        [0.0, 0.0, length],
    ];
    let p = camera.project_points_with_matrix(&pts, &pose.rotation, pose.tvec);
    [p[0], p[1], p[2], p[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_projected_marker() {
        let camera = Camera::new(800.0, 800.0, 320.0, 240.0).unwrap();
        let truth = Pose::from_rvec_tvec([0.3, -0.2, 0.1], [0.05, -0.02, 1.5]);
        let object = square_object_points(0.1);
        let img = camera.project_points_with_matrix(&object, &truth.rotation, truth.tvec);
        let corners: [[f32; 2]; 4] = std::array::from_fn(|i| [img[i][0] as f32, img[i][1] as f32]);
        for method in [PoseMethod::Ippe, PoseMethod::Iterative] {
            let m = marker_pose(&camera, 0.1, &corners, method).unwrap();
            for k in 0..3 {
                assert!(
                    (m.solution.pose.tvec[k] - truth.tvec[k]).abs() < 1e-4,
                    "{method:?}"
                );
            }
            assert!(m.solution.reprojection_error < 1e-3);
            assert_eq!(m.alternative.is_some(), method == PoseMethod::Ippe);
        }
        let axes = axes_points(&camera, &truth, 0.05);
        assert!((axes[0][0] - img.iter().map(|p| p[0]).sum::<f64>() / 4.0).abs() < 1.0);
        assert!(marker_pose(&camera, 0.0, &corners, PoseMethod::Ippe).is_err());
    }
}
