//! Making the markers seamark detects, from the same dictionaries: marker images byte-identical
//! to OpenCV's `generateImageMarker`, and exact vector versions for printing.
//!
//! Depends on the detector's data (dictionaries), never the reverse.

pub mod marker;

pub use marker::{SvgSide, marker_image, marker_svg};
