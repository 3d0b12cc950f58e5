//! The integration tests, one module per file of this folder, built as one test binary: one
//! crate to compile and link instead of one per file (the shared `common` module, serde's
//! derives and the library's generics were compiled and linked again for each of ~45 binaries,
//! for each of the three targets CI builds the suite for). `cargo test --test integration NAME`
//! runs the tests whose path contains NAME (e.g. `detect_parity::`).

mod common;
mod refine_common;

mod bits_parity;
mod camera_files;
mod cli_detect;
mod cli_generate;
mod cli_preprocess;
mod cli_simulate;
mod contours_parity;
mod corpus;
mod decode_parity;
mod detect_parity;
mod detector_params;
mod dictionaries;
mod fuzz_regressions;
mod generate_enclosure;
mod generate_parity;
mod generate_sheet;
mod iterative_window;
mod jpeg_parity;
mod limits;
mod polygon_parity;
mod pose_parity;
mod preprocess_parity;
mod props_bits;
mod props_contours;
mod props_detect;
mod props_detector_never_panics;
mod props_jpeg;
mod props_pose;
mod props_preprocess;
mod props_refine;
mod props_report;
mod pyramid_parity;
mod refine_parity;
mod report;
mod rig_parity;
mod simulate;
mod underwater;
mod y4m;
