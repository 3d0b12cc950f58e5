//! Image bytes → the 8-bit gray image OpenCV 4.14 works on, as one of its two reads of a file
//! ([`Read`]):
//!
//! * [`Read::Grayscale`]: `cv::imread(path, IMREAD_GRAYSCALE)`. Each of OpenCV's decoders makes
//!   the gray image itself: JPEG through libjpeg-turbo's `JCS_GRAYSCALE` output (the luminance
//!   as decoded, [`jpeg`](crate::io::jpeg)); PNG through libpng's `png_set_rgb_to_gray(1, 0.299,
//!   0.587)` ([`png_gray`](crate::io::png_gray)); BMP, TIFF and PNM through OpenCV's own
//!   `icvCvt_BGR2Gray` (`(1868·B + 9617·G + 4899·R + 2¹³) >> 14`, imgcodecs/src/utils.cpp).
//! * [`Read::Color`]: `cv::cvtColor(cv::imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`: the BGR image
//!   (JPEG: libjpeg-turbo's fancy upsampling and YCbCr → RGB; 16-bit samples reduced to their
//!   high byte, alpha dropped) through `cvtColor`'s fixed-point BT.601 weights
//!   ([`preprocess::gray`](crate::preprocess::gray)).
//!
//! Without a choice ([`DecodeParams::read`] `None`) JPEG files are read as `Grayscale` and every
//! other format as `Color`: the reads seamark has always made. Every read is byte-identical to
//! OpenCV's (the parity tests compare both reads of every fixture).
//!
//! EXIF is read with `kamadak-exif`. As `imread` does, the EXIF Orientation of JPEG and PNG files
//! is applied (OpenCV's `ExifTransform`: flips, transpose and rotations); the orientation found
//! is reported in [`Decoded::orientation`]. The parsed EXIF stays available in
//! [`Decoded::exif`], with helpers for the capture time and focal lengths.

use crate::Error;
pub use crate::io::Read;
use crate::preprocess::gray::to_gray;
use image::GrayImage;
use std::fmt;

/// Container formats [`decode`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// PNG (1–16 bit, gray, gray+alpha, RGB, RGBA, palette).
    Png,
    /// Baseline or progressive JPEG.
    Jpeg,
    /// TIFF.
    Tiff,
    /// Windows bitmap.
    Bmp,
    /// PBM / PGM / PPM / PAM.
    Pnm,
}

impl Format {
    /// The format's usual name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Jpeg => "JPEG",
            Format::Tiff => "TIFF",
            Format::Bmp => "BMP",
            Format::Pnm => "PNM",
        }
    }
}

/// EXIF `DateTimeOriginal`: when the photograph was taken (camera local time; EXIF stores no
/// zone unless `OffsetTimeOriginal` is set, which is reported when present).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaptureTime {
    /// Year, e.g. 2026.
    pub year: u16,
    /// Month 1–12.
    pub month: u8,
    /// Day 1–31.
    pub day: u8,
    /// Hour 0–23.
    pub hour: u8,
    /// Minute 0–59.
    pub minute: u8,
    /// Second 0–60.
    pub second: u8,
    /// UTC offset in minutes, from `OffsetTimeOriginal`, if present.
    pub offset_minutes: Option<i16>,
}

impl fmt::Display for CaptureTime {
    /// ISO 8601, e.g. `2026-06-14T09:31:27` (or `…+02:00` with an offset).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )?;
        if let Some(o) = self.offset_minutes {
            let sign = if o < 0 { '-' } else { '+' };
            let o = o.unsigned_abs();
            write!(f, "{sign}{:02}:{:02}", o / 60, o % 60)?;
        }
        Ok(())
    }
}

/// The result of [`decode`].
pub struct Decoded {
    /// The gray image OpenCV works on, EXIF orientation applied.
    pub image: GrayImage,
    /// The container format.
    pub format: Format,
    /// The EXIF Orientation (1–8) that was applied; 1 when there is none (or it was not applied:
    /// TIFF, BMP, PNM, or [`DecodeParams::apply_orientation`] off).
    pub orientation: u16,
    /// Everything EXIF holds, as parsed by `kamadak-exif`, if the file has a readable EXIF block.
    pub exif: Option<exif::Exif>,
}

impl fmt::Debug for Decoded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Decoded")
            .field("width", &self.image.width())
            .field("height", &self.image.height())
            .field("format", &self.format)
            .field("orientation", &self.orientation)
            .field("exif_fields", &self.exif.as_ref().map(|e| e.fields().len()))
            .finish()
    }
}

impl Decoded {
    fn field(&self, tag: exif::Tag) -> Option<&exif::Field> {
        self.exif.as_ref()?.get_field(tag, exif::In::PRIMARY)
    }

    fn ascii(&self, tag: exif::Tag) -> Option<&[u8]> {
        match &self.field(tag)?.value {
            exif::Value::Ascii(v) => v.first().map(|s| s.as_slice()),
            _ => None,
        }
    }

    /// EXIF `DateTimeOriginal` (with `OffsetTimeOriginal` when present), if present and valid.
    pub fn capture_time(&self) -> Option<CaptureTime> {
        let dt = exif::DateTime::from_ascii(self.ascii(exif::Tag::DateTimeOriginal)?).ok()?;
        let offset_minutes = self.ascii(exif::Tag::OffsetTimeOriginal).and_then(|o| {
            let mut d = exif::DateTime::from_ascii(b"2000:01:01 00:00:00").ok()?;
            d.parse_offset(o).ok()?;
            d.offset
        });
        Some(CaptureTime {
            year: dt.year,
            month: dt.month,
            day: dt.day,
            hour: dt.hour,
            minute: dt.minute,
            second: dt.second,
            offset_minutes,
        })
    }

    fn rational(&self, tag: exif::Tag) -> Option<f64> {
        match &self.field(tag)?.value {
            exif::Value::Rational(v) => v.first().map(|r| r.to_f64()),
            exif::Value::Short(v) => v.first().map(|&s| f64::from(s)),
            exif::Value::Long(v) => v.first().map(|&s| f64::from(s)),
            _ => None,
        }
        .filter(|v| v.is_finite() && *v > 0.0)
    }

    /// EXIF `FocalLength` in millimetres, if present and positive.
    pub fn focal_length_mm(&self) -> Option<f64> {
        self.rational(exif::Tag::FocalLength)
    }

    /// EXIF `FocalLengthIn35mmFilm` in millimetres, if present and positive.
    pub fn focal_length_35mm(&self) -> Option<f64> {
        self.rational(exif::Tag::FocalLengthIn35mmFilm)
    }
}

/// Options of [`decode_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeParams {
    /// Apply the EXIF Orientation as `imread` does (default `true`; `false` is
    /// `IMREAD_IGNORE_ORIENTATION`).
    pub apply_orientation: bool,
    /// Which OpenCV read to reproduce; `None` (the default): [`Read::Grayscale`] for JPEG,
    /// [`Read::Color`] for every other format.
    pub read: Option<Read>,
    /// Largest image accepted, in pixels (default
    /// [`DEFAULT_MAX_PIXELS`](crate::io::limits::DEFAULT_MAX_PIXELS)): checked against the
    /// header's dimensions before any pixel is decoded, so a decompression bomb is an error,
    /// not an allocation.
    pub max_pixels: u64,
}

impl Default for DecodeParams {
    fn default() -> Self {
        DecodeParams {
            apply_orientation: true,
            read: None,
            max_pixels: crate::io::limits::DEFAULT_MAX_PIXELS,
        }
    }
}

impl DecodeParams {
    /// The read made of a file of `format`.
    pub fn read_for(&self, format: Format) -> Read {
        self.read.unwrap_or(match format {
            Format::Jpeg => Read::Grayscale,
            _ => Read::Color,
        })
    }
}

/// Decodes `bytes` as OpenCV's `imread` would, to gray, EXIF orientation applied (see the module
/// docs). Empty, truncated, corrupt or unsupported input gives [`Error::Decode`], never a panic.
pub fn decode(bytes: &[u8]) -> Result<Decoded, Error> {
    decode_with(bytes, &DecodeParams::default())
}

/// [`decode`] with options.
pub fn decode_with(bytes: &[u8], params: &DecodeParams) -> Result<Decoded, Error> {
    if bytes.is_empty() {
        return Err(Error::Decode("empty input".into()));
    }
    let format = match image::guess_format(bytes) {
        Ok(image::ImageFormat::Png) => Format::Png,
        Ok(image::ImageFormat::Jpeg) => Format::Jpeg,
        Ok(image::ImageFormat::Tiff) => Format::Tiff,
        Ok(image::ImageFormat::Bmp) => Format::Bmp,
        Ok(image::ImageFormat::Pnm) => Format::Pnm,
        Ok(other) => {
            return Err(Error::Decode(format!(
                "unsupported image format {other:?} (supported: PNG, JPEG, TIFF, BMP, PNM)"
            )));
        }
        Err(_) => {
            return Err(Error::Decode(
                "not an image (no PNG, JPEG, TIFF, BMP or PNM signature)".into(),
            ));
        }
    };
    if format == Format::Tiff && !cfg!(feature = "tiff") {
        return Err(Error::Decode(
            "TIFF decoding is not built into this seamark (the browser demo leaves it out for \
             size; the command line has it)"
                .into(),
        ));
    }
    let (width, height) = dimensions(bytes, format)?;
    let pixels = width as u64 * height as u64;
    if pixels > params.max_pixels {
        return Err(Error::Decode(format!(
            "{}: {width}x{height} is {pixels} pixels, over the limit of {} pixels (raise it with \
             --max-pixels if the image is genuine)",
            format.name(),
            params.max_pixels
        )));
    }
    // The decoders are not expected to panic; should one do so on hostile input, it is reported
    // as a decoding error rather than taking the caller down.
    let read = params.read_for(format);
    let decoded = std::panic::catch_unwind(|| decode_pixels(bytes, format, read))
        .map_err(|_| Error::Decode(format!("{} decoder failed", format.name())))??;
    let exif = exif::Reader::new()
        .read_from_container(&mut std::io::Cursor::new(bytes))
        .ok();
    let mut orientation = 1;
    let mut image = decoded;
    if params.apply_orientation
        && matches!(format, Format::Jpeg | Format::Png)
        && let Some(o) = exif.as_ref().and_then(exif_orientation)
    {
        orientation = o;
        image = apply_orientation(&image, o);
    }
    Ok(Decoded {
        image,
        format,
        orientation,
        exif,
    })
}

fn exif_orientation(exif: &exif::Exif) -> Option<u16> {
    let v = exif
        .get_field(exif::Tag::Orientation, exif::In::PRIMARY)?
        .value
        .get_uint(0)?;
    (1..=8).contains(&v).then_some(v as u16)
}

/// The image's width and height from its header alone (nothing decoded or allocated).
fn dimensions(bytes: &[u8], format: Format) -> Result<(u32, u32), Error> {
    if format == Format::Jpeg {
        return crate::io::jpeg::dimensions(bytes).map_err(|e| Error::Decode(format!("JPEG: {e}")));
    }
    // PNG: the IHDR chunk must come first (signature, length, "IHDR", width, height). Read here
    // rather than through the png crate, which on 32-bit targets refuses a frame whose buffer
    // would not fit in usize before saying its size.
    if format == Format::Png {
        return match bytes.get(12..24) {
            Some([b'I', b'H', b'D', b'R', w @ ..]) if w.len() == 8 => Ok((
                u32::from_be_bytes([w[0], w[1], w[2], w[3]]),
                u32::from_be_bytes([w[4], w[5], w[6], w[7]]),
            )),
            _ => Err(Error::Decode("PNG: no IHDR chunk first".into())),
        };
    }
    // BMP and PNM headers are read here too, for the same reason (the image crate's decoders
    // refuse on 32-bit targets what they could not allocate, without a size).
    if format == Format::Bmp {
        return bmp_dimensions(bytes).ok_or_else(|| Error::Decode("BMP: truncated header".into()));
    }
    if format == Format::Pnm
        && let Some(d) = pnm_dimensions(bytes)
    {
        return Ok(d);
    }
    let f = if format == Format::Tiff {
        image::ImageFormat::Tiff
    } else {
        image::ImageFormat::Pnm
    };
    image::ImageReader::with_format(std::io::Cursor::new(bytes), f)
        .into_dimensions()
        .map_err(|e| Error::Decode(format!("{}: {e}", format.name())))
}

/// Width and height of a BMP: the info header's size at byte 14 says its kind; the 12-byte
/// OS/2 core header has 16-bit sizes, every later one signed 32-bit (negative height: top-down).
fn bmp_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let u16_at = |i: usize| Some(u16::from_le_bytes(bytes.get(i..i + 2)?.try_into().ok()?));
    let i32_at = |i: usize| Some(i32::from_le_bytes(bytes.get(i..i + 4)?.try_into().ok()?));
    if i32_at(14)? == 12 {
        Some((u32::from(u16_at(18)?), u32::from(u16_at(20)?)))
    } else {
        Some((i32_at(18)?.unsigned_abs(), i32_at(22)?.unsigned_abs()))
    }
}

/// Width and height of a PBM/PGM/PPM (`P1`–`P6`: magic, then width and height as decimal
/// tokens, `#` comments to the end of the line); `None` for PAM (`P7`) or anything unusual,
/// which the image crate's header reader handles.
fn pnm_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    if !matches!(bytes.get(..2)?, [b'P', b'1'..=b'6']) {
        return None;
    }
    let mut tokens = Vec::with_capacity(2);
    let mut i = 2;
    while tokens.len() < 2 {
        match *bytes.get(i)? {
            b'#' => {
                while *bytes.get(i)? != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_whitespace() => i += 1,
            c if c.is_ascii_digit() => {
                let start = i;
                while bytes.get(i).is_some_and(u8::is_ascii_digit) {
                    i += 1;
                }
                tokens.push(
                    std::str::from_utf8(&bytes[start..i])
                        .ok()?
                        .parse::<u32>()
                        .ok()?,
                );
            }
            _ => return None,
        }
    }
    Some((tokens[0], tokens[1]))
}

fn decode_pixels(bytes: &[u8], format: Format, read: Read) -> Result<GrayImage, Error> {
    if format == Format::Jpeg {
        let g = crate::io::jpeg::decode_gray(bytes, read)
            .map_err(|e| Error::Decode(format!("JPEG: {e}")))?;
        return GrayImage::from_raw(g.width as u32, g.height as u32, g.pixels)
            .ok_or_else(|| Error::Decode("JPEG: image too large".into()));
    }
    if format == Format::Png {
        // A plain 8-bit gray file (what OpenCV's imwrite makes of a gray frame, or another
        // writer with ancillary chunks that change no pixel) is the same image in both reads,
        // read directly (`png_gray8`); anything else goes to the crate.
        if let Some(g) = crate::io::png_gray8::decode(bytes) {
            return Ok(g);
        }
        if read == Read::Grayscale {
            return crate::io::png_gray::decode(bytes);
        }
    }
    let f = match format {
        Format::Png => image::ImageFormat::Png,
        Format::Tiff => image::ImageFormat::Tiff,
        Format::Bmp => image::ImageFormat::Bmp,
        _ => image::ImageFormat::Pnm,
    };
    // Binary PGM/PPM: OpenCV's samples as stored (`io::pnm`), not the crate's scaled ones.
    let pnm = (format == Format::Pnm)
        .then(|| crate::io::pnm::decode(bytes))
        .flatten();
    let img = match pnm {
        Some(read) => read.map_err(Error::Decode)?,
        None if format == Format::Png => crate::io::png_benign::load_png(bytes)
            .map_err(|e| Error::Decode(format!("{}: {e}", format.name())))?,
        None => image::load_from_memory_with_format(bytes, f)
            .map_err(|e| Error::Decode(format!("{}: {e}", format.name())))?,
    };
    let mut img = img;
    if format == Format::Bmp {
        // 16-bit samples as OpenCV expands them (`io::bmp16`), not scaled.
        crate::io::bmp16::to_opencv_samples(bytes, &mut img);
    }
    if format == Format::Bmp
        && read == Read::Grayscale
        && let image::DynamicImage::ImageRgba8(bgra) = &img
    {
        return Ok(bmp_alpha_gray(bgra));
    }
    Ok(match (read, img) {
        // Gray stays gray in both reads: the decoded buffer is the result (no frame-sized copy).
        (_, image::DynamicImage::ImageLuma8(g)) => g,
        (Read::Color, img) => to_gray(&img),
        (Read::Grayscale, img) => icv_gray(&img),
    })
}

/// OpenCV 4.14's gray read of a BMP with an alpha channel (a `BI_BITFIELDS` header with an
/// alpha mask): the weights of [`icv_gray`] without its rounding, `(b·cB + g·cG + r·cR) >> 14`
/// (found with the oracle's reads: every pixel of `bmp_read/bgra32_v4_13x5.bmp` is the truncated
/// sum, where the same pixels without the alpha mask are rounded).
fn bmp_alpha_gray(img: &image::RgbaImage) -> GrayImage {
    GrayImage::from_fn(img.width(), img.height(), |x, y| {
        let [r, g, b, _] = img.get_pixel(x, y).0.map(u32::from);
        image::Luma([((b * CB + g * CG + r * CR) >> 14) as u8])
    })
}

/// The weights of OpenCV's own decoders' colour → gray ([`icv_gray`], [`bmp_alpha_gray`]).
const CR: u32 = 4899;
const CG: u32 = 9617;
const CB: u32 = (1 << 14) - CR - CG;

/// OpenCV's own decoders' colour → gray (`icvCvt_BGR2Gray_8u_C3C1R` and its BGRA / 16-bit
/// siblings, imgcodecs/src/utils.cpp): weights `cR = round(0.299·2¹⁴) = 4899`, `cG = 9617`,
/// `cB = 2¹⁴ − cR − cG = 1868`, rounded; 16-bit samples are reduced to their high byte first and
/// gray images pass unchanged.
fn icv_gray(img: &image::DynamicImage) -> GrayImage {
    let weigh = |r: u32, g: u32, b: u32| ((b * CB + g * CG + r * CR + (1 << 13)) >> 14) as u8;
    let (w, h) = (img.width(), img.height());
    use image::DynamicImage as D;
    match img {
        D::ImageLuma8(g) => g.clone(),
        D::ImageLumaA8(_) | D::ImageLuma16(_) | D::ImageLumaA16(_) => {
            let l16 = img.to_luma16();
            GrayImage::from_fn(w, h, |x, y| {
                image::Luma([(l16.get_pixel(x, y)[0] >> 8) as u8])
            })
        }
        D::ImageRgb8(_) | D::ImageRgba8(_) => {
            let rgb = img.to_rgb8();
            GrayImage::from_fn(w, h, |x, y| {
                let p = rgb.get_pixel(x, y);
                image::Luma([weigh(p[0].into(), p[1].into(), p[2].into())])
            })
        }
        _ => {
            let rgb = img.to_rgb16();
            GrayImage::from_fn(w, h, |x, y| {
                let p = rgb.get_pixel(x, y);
                let hi = |v: u16| u32::from(v >> 8);
                image::Luma([weigh(hi(p[0]), hi(p[1]), hi(p[2]))])
            })
        }
    }
}

/// Applies an EXIF orientation (1–8) the way OpenCV's `ExifTransform` (imgcodecs/src/loadsave.cpp)
/// does: 2 flip left–right, 3 rotate 180°, 4 flip top–bottom, 5 transpose, 6 rotate 90° clockwise,
/// 7 transverse (transpose + rotate 180°), 8 rotate 90° counter-clockwise. Other values leave the
/// image unchanged.
pub fn apply_orientation(image: &GrayImage, orientation: u16) -> GrayImage {
    let (w, h) = (image.width(), image.height());
    let src = image.as_raw();
    let (wu, hu) = (w as usize, h as usize);
    let at = |x: usize, y: usize| src[y * wu + x];
    match orientation {
        2 => GrayImage::from_fn(w, h, |x, y| {
            image::Luma([at(wu - 1 - x as usize, y as usize)])
        }),
        3 => GrayImage::from_fn(w, h, |x, y| {
            image::Luma([at(wu - 1 - x as usize, hu - 1 - y as usize)])
        }),
        4 => GrayImage::from_fn(w, h, |x, y| {
            image::Luma([at(x as usize, hu - 1 - y as usize)])
        }),
        // Output is h × w; output (x, y) comes from the transposed source (y, x) …
        5 => GrayImage::from_fn(h, w, |x, y| image::Luma([at(y as usize, x as usize)])),
        // … then flipped left–right (6), both ways (7), or top–bottom (8).
        6 => GrayImage::from_fn(h, w, |x, y| {
            image::Luma([at(y as usize, hu - 1 - x as usize)])
        }),
        7 => GrayImage::from_fn(h, w, |x, y| {
            image::Luma([at(wu - 1 - y as usize, hu - 1 - x as usize)])
        }),
        8 => GrayImage::from_fn(h, w, |x, y| {
            image::Luma([at(wu - 1 - y as usize, x as usize)])
        }),
        _ => image.clone(),
    }
}
