//! Making the markers seamark detects, from the same dictionaries: marker images byte-identical
//! to OpenCV's `generateImageMarker`, grid boards identical to `GridBoard::generateImage` with
//! their rig files, exact vector versions of both, and print sheets (SVG or PDF) of markers at
//! true size.
//!
//! Depends on the detector's data (dictionaries, rigs), never the reverse.

pub mod board;
pub mod draw;
pub mod marker;
pub mod sheet;

pub use board::{
    GridBoard, board_image, board_rig_json, board_size_at_scale, board_svg, min_board_height,
};
pub use draw::{Page, Shape, page_svg, pages_pdf};
pub use marker::{SvgSide, marker_image, marker_svg};
pub use sheet::{Paper, Sheet, SheetSpec, parse_ids, sheet};
