//! Readers and writers: image decoding as OpenCV's `imread` does it ([`decode`], with
//! the libjpeg-turbo-exact JPEG decoder [`jpeg`]),
//! y4m video ([`y4m`]), OpenCV FileStorage camera and
//! rig files ([`filestorage`]) and annotated pictures ([`annotate`]), with the [`limits`] every
//! reader checks before it allocates. The detector's stages never depend on this module; it
//! depends on them only for drawing.

pub mod annotate;
mod bmp16;
pub mod decode;
pub mod filestorage;
pub mod jpeg;
pub mod limits;
mod png_benign;
pub mod png_gray;
mod png_gray8;
mod pnm;
pub mod y4m;

/// Which of OpenCV's two reads of an image file to reproduce (see [`decode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Read {
    /// `imread(path, IMREAD_GRAYSCALE)`: each codec's own gray conversion.
    Grayscale,
    /// `cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`.
    Color,
}

impl Read {
    /// The name used on the command line and in records: `grayscale` or `color`.
    pub fn name(self) -> &'static str {
        match self {
            Read::Grayscale => "grayscale",
            Read::Color => "color",
        }
    }
}

impl std::str::FromStr for Read {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "grayscale" | "gray" => Ok(Read::Grayscale),
            "color" | "colour" => Ok(Read::Color),
            _ => Err(format!("unknown read '{s}' (grayscale or color)")),
        }
    }
}
