//! The detector's result as plain data, shared by the detector (which fills it) and the consumers
//! (command-line outputs, annotation). No serialisation here: the library stays dependency-light;
//! the CLI maps these into its own output records.
//!
//! Coordinates follow OpenCV's convention: pixel centres sit at integer coordinates, `(0, 0)` is
//! the centre of the top-left pixel, x grows to the right and y downwards.

/// One identified marker, as `cv::aruco::ArucoDetector::detectMarkers` returns it.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// The marker's id in the dictionary.
    pub id: u32,
    /// The four corners in OpenCV's order: the marker's own top-left, top-right, bottom-right,
    /// bottom-left (clockwise in the image for a marker seen from the front).
    pub corners: [[f32; 2]; 4],
}

/// Everything one detection run produces.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detection {
    /// Identified markers, in OpenCV's output order.
    pub markers: Vec<Marker>,
    /// Candidate quadrilaterals that were not identified (OpenCV's `rejectedImgPoints`), corners in
    /// the same convention and order as OpenCV returns them.
    pub rejected: Vec<[[f32; 2]; 4]>,
    /// The global threshold the iterative method chose; `None` for the other methods.
    pub threshold: Option<u8>,
}
