//! # seamark
//!
//! A pure-Rust fiducial-marker detector for underwater robots: ArUco / AprilTag markers, including
//! the inverted (white-on-black) 3D binary markers used on offshore structures, with the
//! underwater pre-processing methods of the field literature, bit-for-bit with OpenCV 4.14.
//!
//! The library is a pipeline; data flows one way through one module per stage:
//! image → decode → preprocess → binarize → contours → candidates → decode bits → refine → pose.
//! No stage touches files or threads (rayon is used only behind the `parallel` feature), so the
//! library runs unchanged in WebAssembly.
//!
//! ```no_run
//! use seamark::{decode, Detector, DetectorParameters, Method, PredefinedDictionary, Select};
//!
//! let bytes = std::fs::read("frame.jpg")?;
//! let gray = decode::decode(&bytes)?.image; // OpenCV's gray image of the file
//! let dict = PredefinedDictionary::from_name("4x4_50")?.get();
//! let params = DetectorParameters { detect_inverted_marker: true, ..Default::default() };
//! let detector = Detector::new(dict, params)?.with_method(Method::Iterative, Select::Middle);
//! for m in detector.detect(&gray)?.markers {
//!     println!("{} {:?}", m.id, m.corners);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bits;
pub mod candidates;
pub mod contours;
pub mod detection;
pub mod detector;
pub mod dictionary;
mod error;
pub mod generate;
pub mod geometry;
pub mod io;
mod math;
pub mod method;
pub mod params;
pub mod polygon;
pub mod pose;
pub mod preprocess;
pub mod pyramid;
#[cfg(feature = "records")]
pub mod record;
pub mod refine;
#[cfg(feature = "report")]
pub mod report;
mod simd;
pub mod simulate;
pub mod underwater;
pub mod warp;

pub use detection::{Detection, Marker};
pub use detector::{Detector, IterativeResult, UnderwaterResult};
pub use dictionary::{Dictionary, PredefinedDictionary};
pub use error::Error;
pub use geometry::{Point, Point2f};
pub use io::{annotate, decode, filestorage, y4m};
pub use method::{Method, Select};
pub use params::{CornerRefineMethod, DetectorParameters, ParamValue};
