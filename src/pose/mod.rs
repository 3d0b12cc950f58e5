//! Camera pose from a marker: OpenCV 4.14's `solvePnP` methods that matter for fiducials, its
//! camera model, and camera files.
//!
//! - [`ippe`]: IPPE (Collins & Bartoli 2014, "Infinitesimal Plane-Based Pose Estimation", IJCV
//!   109(3)), for squares (`SOLVEPNP_IPPE_SQUARE`) and for any ≥ 4 coplanar points
//!   (`SOLVEPNP_IPPE`), always returning **both** solutions with their reprojection errors and
//!   the ratio of the two errors, so an ambiguous (flip-prone) view is visible to the caller.
//! - [`pnp`]: `SOLVEPNP_ITERATIVE` (OpenCV's initialisation and Levenberg–Marquardt refinement),
//!   from scratch or from an initial pose.
//! - [`camera`]: the pinhole camera with OpenCV's distortion, `projectPoints`, `undistortPoints`.
//! - [`rotation`]: Rodrigues vectors, matrices, quaternions, and the axis conventions (with a
//!   diagram).
//! - [`rig`]: the pose of a structure carrying several markers (`Board::matchImagePoints` +
//!   `SOLVEPNP_ITERATIVE`), grid boards and rig files.
//! - [`camera_file`]: OpenCV `FileStorage` YAML / JSON and ROS `camera_info` files, and intrinsics
//!   from EXIF.
//!
//! Everything takes data, not paths: parsers take the text and a display name for messages.

pub mod camera;
pub mod camera_file;
pub mod ippe;
pub mod marker;
pub mod pnp;
pub mod rig;
pub mod rotation;

pub use camera::{Camera, Distortion, ImagePoint, ImageSizeCheck, IntrinsicsSource};
pub use camera_file::{ExifIntrinsics, intrinsics_from_exif, parse_camera_file};
pub use ippe::{IppeSolution, solve_ippe, solve_ippe_square, square_object_points};
pub use marker::{MarkerPose, PoseMethod, axes_points, marker_pose};
pub use pnp::{refine_gauss_newton, solve_pnp_iterative, solve_pnp_refine};
pub use rig::{Rig, RigMarker, RigPose, parse_rig_file, rig_pose};

use rotation::{Mat3, mat_vec, quaternion_from_matrix, rodrigues_to_matrix, transpose};

/// A rigid transform from marker (object) coordinates to camera coordinates:
/// `X_cam = rotation · X_marker + tvec`. `rvec` is the Rodrigues vector of `rotation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The rotation matrix (row-major).
    pub rotation: Mat3,
    /// The rotation as a Rodrigues vector (axis × angle in radians), as OpenCV's `rvec`.
    pub rvec: [f64; 3],
    /// The translation, OpenCV's `tvec`: the marker origin in camera coordinates.
    pub tvec: [f64; 3],
}

impl Pose {
    /// From OpenCV's `rvec` and `tvec`.
    pub fn from_rvec_tvec(rvec: [f64; 3], tvec: [f64; 3]) -> Pose {
        Pose {
            rotation: rodrigues_to_matrix(rvec),
            rvec,
            tvec,
        }
    }

    /// From a rotation matrix (assumed orthonormal) and a translation.
    pub fn from_rotation_tvec(rotation: Mat3, tvec: [f64; 3]) -> Pose {
        Pose {
            rotation,
            rvec: rotation::orthonormal_to_rodrigues(&rotation),
            tvec,
        }
    }

    /// The rotation as a unit quaternion `[w, x, y, z]` with `w ≥ 0`.
    pub fn quaternion(&self) -> [f64; 4] {
        quaternion_from_matrix(&self.rotation)
    }

    /// The distance from the camera centre to the marker origin, `|tvec|`.
    pub fn distance(&self) -> f64 {
        let t = self.tvec;
        (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
    }

    /// Maps a marker-frame point to camera coordinates.
    pub fn transform(&self, p: [f64; 3]) -> [f64; 3] {
        let q = mat_vec(&self.rotation, p);
        [
            q[0] + self.tvec[0],
            q[1] + self.tvec[1],
            q[2] + self.tvec[2],
        ]
    }

    /// The inverse transform (camera coordinates to marker coordinates): the camera's pose in
    /// the marker frame.
    pub fn inverse(&self) -> Pose {
        let rt = transpose(&self.rotation);
        let t = mat_vec(&rt, self.tvec);
        Pose {
            rotation: rt,
            rvec: [-self.rvec[0], -self.rvec[1], -self.rvec[2]],
            tvec: [-t[0], -t[1], -t[2]],
        }
    }
}

/// A pose with its RMS reprojection error in pixels, as `cv::solvePnPGeneric` reports it
/// (`‖projectPoints(object) − image‖₂ / √(2n)`, with the camera's distortion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSolution {
    /// The pose.
    pub pose: Pose,
    /// RMS reprojection error in pixels.
    pub reprojection_error: f64,
}
