//! `seamark generate`: the markers seamark detects, made from the same dictionaries (the
//! library's `generate` module does the work; this writes the files).

use super::CliError;
use super::atomic::write_atomic_bytes;
use clap::{Args as ClapArgs, Subcommand};
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, GrayImage, ImageEncoder};
use seamark::PredefinedDictionary;
use seamark::generate::{SvgSide, marker_image, marker_svg};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// One marker as an image (PNG or PGM, the pixels of OpenCV's
    /// `cv2.aruco.generateImageMarker`) or as SVG (exact vector cells):
    /// seamark generate marker --dict NAME --id N --size PX [--border-bits B] [--invert] OUT.
    Marker(MarkerArgs),
}

#[derive(ClapArgs, Debug)]
#[command(after_help = "\
The format follows OUT's extension: .png (8-bit gray), .pgm (binary P5) or .svg. The PNG and
PGM hold exactly the pixels of cv2.aruco.generateImageMarker(dictionary, id, PX, borderBits=B)
(OpenCV 4.14), or 255 minus them with --invert. The SVG draws one unit per cell, PX pixels
wide or --mm millimetres for printing at true size, the white cells as one path (no hairline
gaps between neighbouring cells).

Examples:
  seamark generate marker --dict 4x4_50 --id 7 --size 600 marker7.png
  seamark generate marker --dict 4x4_50 --id 7 --mm 100 --invert marker7_3d.svg")]
struct MarkerArgs {
    /// Dictionary (a name from `seamark dictionaries`: DICT_4X4_50 or 4x4_50).
    #[arg(long)]
    dict: String,
    /// Marker id in the dictionary.
    #[arg(long)]
    id: usize,
    /// Side in pixels (at least the marker's cell count, n + 2 × border bits). Required for PNG
    /// and PGM; for SVG the drawing's width in CSS pixels unless --mm is given.
    #[arg(long, value_name = "PX")]
    size: Option<u32>,
    /// SVG only: the printed side in millimetres.
    #[arg(long, value_name = "MM")]
    mm: Option<f64>,
    /// Width of the black border, in cells.
    #[arg(long, default_value_t = 1, value_name = "B")]
    border_bits: u32,
    /// White on black: 255 minus OpenCV's image (the pattern plate of a 3D binary marker).
    #[arg(long)]
    invert: bool,
    /// Output file: .png, .pgm or .svg.
    out: PathBuf,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    match args.what {
        What::Marker(a) => marker(a),
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Png,
    Pgm,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("pgm") => Ok(Format::Pgm),
        Some("svg") => Ok(Format::Svg),
        _ => Err(format!(
            "{}: the output's extension chooses the format: .png, .pgm or .svg",
            path.display()
        )
        .into()),
    }
}

fn marker(a: MarkerArgs) -> Result<ExitCode, CliError> {
    let format = format_of(&a.out)?;
    let dict = PredefinedDictionary::from_name(&a.dict)?.get();
    let bytes = match format {
        Format::Png | Format::Pgm => {
            if a.mm.is_some() {
                return Err(
                    "--mm sets an SVG's printed size; a PNG or PGM has --size pixels".into(),
                );
            }
            let side = a
                .size
                .ok_or("--size PX is required for a PNG or PGM marker")?;
            let mut img = marker_image(dict, a.id, side, a.border_bits)?;
            if a.invert {
                img.pixels_mut().for_each(|p| p[0] = 255 - p[0]);
            }
            if format == Format::Png {
                png_bytes(&img)?
            } else {
                pgm_bytes(&img)
            }
        }
        Format::Svg => {
            let side = match (a.size, a.mm) {
                (_, Some(mm)) => SvgSide::Millimetres(mm),
                (Some(px), None) => SvgSide::Pixels(px),
                (None, None) => {
                    return Err("an SVG marker needs --mm (printed side) or --size (pixels)".into());
                }
            };
            marker_svg(dict, a.id, a.border_bits, side, a.invert)?.into_bytes()
        }
    };
    write_atomic_bytes(&a.out, &bytes)
        .map_err(|e| CliError::Message(format!("{}: {e}", a.out.display())))?;
    Ok(ExitCode::SUCCESS)
}

fn png_bytes(img: &GrayImage) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            ExtendedColorType::L8,
        )
        .map_err(|e| CliError::Message(format!("PNG encoding: {e}")))?;
    Ok(out)
}

/// Binary PGM (P5), 8 bits.
fn pgm_bytes(img: &GrayImage) -> Vec<u8> {
    let mut out = format!("P5\n{} {}\n255\n", img.width(), img.height()).into_bytes();
    out.extend_from_slice(img.as_raw());
    out
}
