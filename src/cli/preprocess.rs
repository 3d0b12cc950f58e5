//! `seamark preprocess OP [OPTIONS] INPUT OUTPUT`: one pre-processing operation on one image.

use super::CliError;
use clap::{Args as ClapArgs, Subcommand};
use image::GrayImage;
use seamark::preprocess as pp;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Input and output, shared by every operation.
#[derive(ClapArgs, Debug)]
pub struct Io {
    /// Input image: PNG, JPEG, TIFF, BMP or PNM. It is decoded to the 8-bit gray image OpenCV
    /// works on (EXIF orientation applied).
    input: PathBuf,
    /// Output: an 8-bit gray PNG, written atomically (temporary file, then rename).
    output: PathBuf,
    /// Which of OpenCV's reads of the input to reproduce: `grayscale` (`imread(path,
    /// IMREAD_GRAYSCALE)`) or `color` (`cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`)
    /// [default: grayscale for JPEG, color for every other format].
    #[arg(long, value_enum, value_name = "READ")]
    read: Option<super::inputs::ReadArg>,
    /// Largest image accepted, in pixels, checked against the file's header before decoding (a
    /// decompression bomb is an error, not an allocation).
    #[arg(long, value_name = "N", default_value_t = seamark::io::limits::DEFAULT_MAX_PIXELS,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
}

#[derive(ClapArgs, Debug)]
#[command(
    subcommand_value_name = "OP",
    subcommand_help_heading = "Operations (OP)"
)]
pub struct Args {
    #[command(subcommand)]
    op: Op,
}

/// A tile grid or kernel size `WxH` (or `N` for `NxN` where allowed).
#[derive(Debug, Clone, Copy)]
struct Size2(u32, u32);

fn parse_wxh(s: &str, allow_square: bool) -> Result<Size2, String> {
    let num = |t: &str| -> Result<u32, String> {
        match t.trim().parse::<u32>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!("'{t}' is not a positive integer")),
        }
    };
    let lower = s.to_ascii_lowercase();
    match lower.split_once('x') {
        Some((w, h)) => Ok(Size2(num(w)?, num(h)?)),
        None if allow_square => {
            let n = num(&lower)?;
            Ok(Size2(n, n))
        }
        None => Err(format!("expected COLSxROWS such as 8x8, got '{s}'")),
    }
}

fn parse_tiles(s: &str) -> Result<Size2, String> {
    parse_wxh(s, false)
}

fn parse_ksize(s: &str) -> Result<Size2, String> {
    parse_wxh(s, true).map_err(|e| format!("{e} (expected N or WxH such as 3 or 3x5)"))
}

#[derive(ClapArgs, Debug)]
struct ClaheArgs {
    /// Contrast limit (≥ 0; 0 = no clipping), as cv::createCLAHE's clipLimit
    /// [default: 40 for clahe (OpenCV's default), 2 for method-clahe (the paper's)].
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    clip_limit: Option<f64>,
    /// Tile grid COLSxROWS, as cv::createCLAHE's tileGridSize (Size(cols, rows)).
    #[arg(long, value_name = "COLSxROWS", value_parser = parse_tiles, default_value = "8x8")]
    tiles: Size2,
}

#[derive(Subcommand, Debug)]
enum Op {
    /// Decode only: the gray image OpenCV works on (BGR→gray with OpenCV's BT.601 weights,
    /// 16-bit to 8-bit, alpha dropped, EXIF orientation applied).
    Gray(Io),
    /// CLAHE, as cv::createCLAHE(clip, Size(cols, rows))->apply (default clip 40, 8x8 tiles).
    Clahe {
        #[command(flatten)]
        clahe: ClaheArgs,
        #[command(flatten)]
        io: Io,
    },
    /// Min/max normalisation to [alpha, beta], as cv::normalize(NORM_MINMAX).
    Normalize {
        /// One end of the output range.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        alpha: f64,
        /// The other end of the output range.
        #[arg(long, default_value_t = 255.0, allow_negative_numbers = true)]
        beta: f64,
        #[command(flatten)]
        io: Io,
    },
    /// Inversion, 255 − v.
    Invert(Io),
    /// Normalised box filter, as cv::blur (BORDER_REFLECT_101).
    Blur {
        /// Kernel size: N for NxN, or WxH.
        #[arg(long, value_name = "N|WxH", value_parser = parse_ksize, default_value = "3")]
        ksize: Size2,
        #[command(flatten)]
        io: Io,
    },
    /// Fixed threshold with maxval 255, as cv::threshold(THRESH_BINARY): v > T → 255, else 0.
    Threshold {
        /// The threshold T (OpenCV uses floor(T)).
        #[arg(long, value_name = "T", allow_negative_numbers = true)]
        value: f64,
        /// THRESH_BINARY_INV: v > T → 0, else 255.
        #[arg(long)]
        inverse: bool,
        #[command(flatten)]
        io: Io,
    },
    /// Otsu's threshold, as cv::threshold(THRESH_BINARY | THRESH_OTSU); prints the level.
    Otsu {
        /// THRESH_BINARY_INV | THRESH_OTSU.
        #[arg(long)]
        inverse: bool,
        #[command(flatten)]
        io: Io,
    },
    /// Adaptive mean threshold, as cv::adaptiveThreshold(ADAPTIVE_THRESH_MEAN_C) with maxval 255.
    AdaptiveThreshold {
        /// Side of the window the mean is taken over: odd, ≥ 3.
        #[arg(long, value_name = "N", default_value_t = 3)]
        block: u32,
        /// Constant subtracted from the mean.
        #[arg(
            long,
            value_name = "C",
            default_value_t = 7.0,
            allow_negative_numbers = true
        )]
        c: f64,
        /// THRESH_BINARY_INV (what the ArUco detector uses).
        #[arg(long)]
        inverse: bool,
        #[command(flatten)]
        io: Io,
    },
    /// The seed paper's CLAHE method: clahe (clip 2.0, 8x8) → invert → normalize 0..255 → blur 3x3.
    MethodClahe {
        #[command(flatten)]
        clahe: ClaheArgs,
        #[command(flatten)]
        io: Io,
    },
    /// The seed paper's normalisation method: normalize 0..255 → invert.
    MethodNormalize(Io),
}

fn read_gray(
    path: &Path,
    read: Option<super::inputs::ReadArg>,
    max_pixels: u64,
) -> Result<GrayImage, CliError> {
    let bytes = super::inputs::read_image_file(path, max_pixels)
        .map_err(|e| CliError::Message(format!("cannot read {}: {e}", path.display())))?;
    let d = seamark::decode::decode_with(&bytes, &super::inputs::decode_params(read, max_pixels))
        .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    Ok(d.image)
}

/// Writes `image` as an 8-bit gray PNG: to a temporary file next to `path`, then renamed over it,
/// so a reader never sees a partial file.
fn write_png_atomically(image: &GrayImage, path: &Path) -> Result<(), CliError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| CliError::Message(format!("{}: not a file name", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(file);
        image
            .write_to(&mut w, image::ImageFormat::Png)
            .map_err(|e| e.to_string())?;
        let file = w.into_inner().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        CliError::Message(format!("cannot write {}: {e}", path.display()))
    })
}

fn clahe_params(a: &ClaheArgs, default_clip: f64) -> pp::ClaheParams {
    pp::ClaheParams {
        clip_limit: a.clip_limit.unwrap_or(default_clip),
        tiles_x: a.tiles.0,
        tiles_y: a.tiles.1,
    }
}

/// One configured operation on a gray image.
type Operation = Box<dyn Fn(&GrayImage) -> Result<GrayImage, seamark::Error>>;

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let (io, result): (&Io, Operation) = match &args.op {
        Op::Gray(io) => (io, Box::new(|g| Ok(g.clone()))),
        Op::Clahe { clahe, io } => {
            let p = clahe_params(clahe, pp::ClaheParams::default().clip_limit);
            (io, Box::new(move |g| pp::clahe(g, &p)))
        }
        Op::Normalize { alpha, beta, io } => {
            let p = pp::NormalizeParams {
                alpha: *alpha,
                beta: *beta,
            };
            (io, Box::new(move |g| pp::min_max_normalize(g, &p)))
        }
        Op::Invert(io) => (io, Box::new(|g| Ok(pp::invert(g)))),
        Op::Blur { ksize, io } => {
            let p = pp::BlurParams {
                kernel_width: ksize.0,
                kernel_height: ksize.1,
            };
            (io, Box::new(move |g| pp::box_blur(g, &p)))
        }
        Op::Threshold { value, inverse, io } => {
            let p = pp::ThresholdParams {
                thresh: *value,
                inverse: *inverse,
            };
            (io, Box::new(move |g| pp::threshold(g, &p)))
        }
        Op::Otsu { inverse, io } => {
            let p = pp::OtsuParams { inverse: *inverse };
            (io, Box::new(move |g| Ok(pp::otsu(g, &p).1)))
        }
        Op::AdaptiveThreshold {
            block,
            c,
            inverse,
            io,
        } => {
            let p = pp::AdaptiveThresholdParams {
                block_size: *block,
                c: *c,
                inverse: *inverse,
            };
            (io, Box::new(move |g| pp::adaptive_threshold(g, &p)))
        }
        Op::MethodClahe { clahe, io } => {
            let p = pp::MethodClaheParams {
                clahe: clahe_params(clahe, pp::MethodClaheParams::default().clahe.clip_limit),
            };
            (io, Box::new(move |g| pp::method_clahe(g, &p)))
        }
        Op::MethodNormalize(io) => (io, Box::new(|g| Ok(pp::method_normalize(g)))),
    };
    // Check the parameters on a 1×1 image first, so that bad parameters are reported before the
    // input is read (and whatever the input).
    result(&GrayImage::new(1, 1))?;
    let gray = read_gray(&io.input, io.read, io.max_pixels)?;
    let out = result(&gray)?;
    if let Op::Otsu { .. } = args.op {
        println!("otsu level {}", pp::otsu_level(&gray));
    }
    write_png_atomically(&out, &io.output)?;
    Ok(ExitCode::SUCCESS)
}
