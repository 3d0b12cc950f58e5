//! Making the markers seamark detects, from the same dictionaries: marker images byte-identical
//! to OpenCV's `generateImageMarker`, grid boards identical to `GridBoard::generateImage` with
//! their rig files, exact vector versions of both, and print sheets (SVG or PDF) of markers at
//! true size, and the 3D binary marker (pattern plate and enclosure) as printable meshes.
//!
//! Depends on the detector's data (dictionaries, rigs), never the reverse.

pub mod board;
pub mod draw;
pub mod enclosure;
pub mod marker;
pub mod mesh;
pub mod preview;
pub mod sheet;

pub use board::{
    GridBoard, board_image, board_image_with_ids, board_rig_json, board_rig_json_with_ids,
    board_size_at_scale, board_svg, board_svg_with_ids, describe_ids, min_board_height,
};
pub use draw::{Page, Shape, page_svg, pages_pdf};
pub use enclosure::{BackPattern, Enclosure, EnclosureShape, EnclosureSpec, enclosure};
pub use marker::{SvgSide, marker_image, marker_svg};
pub use sheet::{Paper, Sheet, SheetSpec, parse_ids, sheet};
