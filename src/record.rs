//! The JSON records of detections, shared by the command line (`seamark detect`'s JSON lines)
//! and the bindings (the browser demo's results), so both print a marker, a pose and a rig pose
//! with the same fields, in the same order and with the same digits: corners are `f32` and
//! printed as the shortest decimal that reads back as the same `f32` (serde_json uses Ryu), poses
//! are `f64` likewise.

use crate::annotate::AxesPoints;
use crate::detection::Marker;
use crate::pose::{MarkerPose, RigPose};
use serde::Serialize;

/// The second solution of an ambiguous pose (IPPE).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlternativePose {
    /// Rodrigues rotation vector (camera ← marker).
    pub rvec: [f64; 3],
    /// Translation in the marker length's unit.
    pub tvec: [f64; 3],
    /// RMS reprojection error in pixels.
    pub reprojection_error: f64,
}

/// A marker's pose (issue 5), as the pose module computes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseRecord {
    /// Rodrigues rotation vector (camera ← marker), OpenCV's convention.
    pub rvec: [f64; 3],
    /// Translation of the marker centre in camera coordinates.
    pub tvec: [f64; 3],
    /// The rotation as a unit quaternion `[w, x, y, z]`.
    pub quaternion: [f64; 4],
    /// `|tvec|`.
    pub distance: f64,
    /// RMS reprojection error in pixels.
    pub reprojection_error: f64,
    /// IPPE's other solution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alternative: Option<AlternativePose>,
    /// `reprojection_error / alternative.reprojection_error` (IPPE).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ambiguity: Option<f64>,
}

/// The pose of a rig (`--rig`) from all its detected markers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigRecord {
    /// Rodrigues rotation vector (camera ← rig), OpenCV's convention.
    pub rvec: [f64; 3],
    /// The rig origin in camera coordinates (the rig file's unit).
    pub tvec: [f64; 3],
    /// The rotation as a unit quaternion `[w, x, y, z]`.
    pub quaternion: [f64; 4],
    /// `|tvec|`.
    pub distance: f64,
    /// The ids of the detections used, in detection order.
    pub markers: Vec<u32>,
    /// RMS reprojection error over every used corner, in pixels.
    pub reprojection_error: f64,
}

/// One detected marker in the output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkerRecord {
    /// Dictionary id.
    pub id: u32,
    /// Corners in OpenCV's order and convention.
    pub corners: [[f32; 2]; 4],
    /// Pose, when a camera is given and the pose was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pose: Option<PoseRecord>,
    /// The pose's axes projected into the image, for `--annotate` (not written to the output).
    #[serde(skip)]
    pub axes: Option<AxesPoints>,
}

impl From<&Marker> for MarkerRecord {
    fn from(m: &Marker) -> Self {
        MarkerRecord {
            id: m.id,
            corners: m.corners,
            pose: None,
            axes: None,
        }
    }
}

impl PoseRecord {
    /// The record of a marker's pose: its best solution, and IPPE's alternative and ambiguity.
    pub fn from_marker_pose(p: &MarkerPose) -> Self {
        let best = p.solution.pose;
        PoseRecord {
            rvec: best.rvec,
            tvec: best.tvec,
            quaternion: best.quaternion(),
            distance: best.distance(),
            reprojection_error: p.solution.reprojection_error,
            alternative: p.alternative.map(|a| AlternativePose {
                rvec: a.pose.rvec,
                tvec: a.pose.tvec,
                reprojection_error: a.reprojection_error,
            }),
            ambiguity: p.ambiguity,
        }
    }
}

impl RigRecord {
    /// The record of a rig's pose.
    pub fn from_rig_pose(p: &RigPose) -> Self {
        let best = p.solution.pose;
        RigRecord {
            rvec: best.rvec,
            tvec: best.tvec,
            quaternion: best.quaternion(),
            distance: best.distance(),
            markers: p.markers.clone(),
            reprojection_error: p.solution.reprojection_error,
        }
    }
}
