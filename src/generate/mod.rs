//! Making the markers seamark detects, from the same dictionaries: marker images byte-identical
//! to OpenCV's `generateImageMarker`, grid boards identical to `GridBoard::generateImage` with
//! their rig files, and exact vector versions of both for printing.
//!
//! Depends on the detector's data (dictionaries, rigs), never the reverse.

pub mod board;
pub mod marker;

pub use board::{
    GridBoard, board_image, board_rig_json, board_size_at_scale, board_svg, min_board_height,
};
pub use marker::{SvgSide, marker_image, marker_svg};
