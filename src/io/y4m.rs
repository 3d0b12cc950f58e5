//! A streaming YUV4MPEG2 (`.y4m`) reader and writer: video from any source (`ffmpeg -i dive.mp4
//! -f yuv4mpegpipe -`) without a video library.
//!
//! # Format
//! A stream header line `YUV4MPEG2 W<width> H<height> [F<n>:<d>] [I<p|t|b|m|?>] [A<n>:<d>]
//! [C<colour space>] [X<anything>]...`, tags separated by spaces, ended by `\n`; then per frame a
//! line `FRAME [parameters]\n` followed by the raw planes: luma (`W·H` bytes), then the chroma
//! planes (and for `444alpha` the alpha plane). Chroma plane sizes round up, as ffmpeg's
//! yuv4mpegpipe muxer writes them (`AV_CEIL_RSHIFT`): for 4:2:0 each is `⌈W/2⌉·⌈H/2⌉` bytes.
//!
//! The 8-bit colour spaces ffmpeg writes are read: `mono`, `420jpeg` (also the default when no
//! `C` tag is given), `420mpeg2`, `420paldv`, `420`, `411`, `422`, `444` and `444alpha`.
//! High-bit-depth streams (`420p10`, `mono16`, …) are refused with a message naming the depth.
//! Without a `C` tag, ffmpeg's older `XYSCSS=` extension names the colour space.
//!
//! [`Y4mReader`] keeps only the luma plane of each frame (as a [`GrayImage`]); chroma bytes are
//! read and discarded in small chunks, never stored. Memory per frame is one luma plane; the
//! header's sizes are checked against [`Y4mLimits`] before anything is allocated.
//!
//! The reader never panics; every malformed input is an [`Error::Decode`] whose message starts
//! with `y4m:`. Pass a buffered reader (`std::io::BufReader`): header lines are read byte by byte.
//!
//! On a seekable source (a file), [`Y4mReader::frame_count_estimate`] and
//! [`Y4mReader::seek_to_frame`] let a range of frames be read without reading the frames before
//! it (`seamark detect --frames A..B`, `--shard I/N`).

use crate::Error;
use image::GrayImage;
use std::io::{self, Read, Seek, SeekFrom, Write};

/// The YUV4MPEG2 magic that starts every stream.
const MAGIC: &[u8] = b"YUV4MPEG2";
/// The marker that starts every frame header.
const FRAME_MAGIC: &[u8] = b"FRAME";

/// A frame's colour space (the stream header's `C` tag), 8-bit samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// `Cmono`: luma only.
    Mono,
    /// `C420jpeg`: 4:2:0, chroma sited at the centre (JPEG/MPEG-1); the default without a `C` tag.
    C420Jpeg,
    /// `C420mpeg2`: 4:2:0, chroma sited left (MPEG-2).
    C420Mpeg2,
    /// `C420paldv`: 4:2:0, chroma sited top-left (PAL DV).
    C420Paldv,
    /// `C420`: 4:2:0, siting unspecified (mjpegtools).
    C420,
    /// `C411`: 4:1:1 (chroma ⌈W/4⌉ × H).
    C411,
    /// `C422`: 4:2:2 (chroma ⌈W/2⌉ × H).
    C422,
    /// `C444`: 4:4:4.
    C444,
    /// `C444alpha`: 4:4:4 plus a full-size alpha plane.
    C444Alpha,
}

impl ColorSpace {
    /// Every supported colour space.
    pub const ALL: [ColorSpace; 9] = [
        ColorSpace::Mono,
        ColorSpace::C420Jpeg,
        ColorSpace::C420Mpeg2,
        ColorSpace::C420Paldv,
        ColorSpace::C420,
        ColorSpace::C411,
        ColorSpace::C422,
        ColorSpace::C444,
        ColorSpace::C444Alpha,
    ];

    /// The `C` tag's value (`"420jpeg"`, `"mono"`, …).
    pub fn tag(self) -> &'static str {
        match self {
            ColorSpace::Mono => "mono",
            ColorSpace::C420Jpeg => "420jpeg",
            ColorSpace::C420Mpeg2 => "420mpeg2",
            ColorSpace::C420Paldv => "420paldv",
            ColorSpace::C420 => "420",
            ColorSpace::C411 => "411",
            ColorSpace::C422 => "422",
            ColorSpace::C444 => "444",
            ColorSpace::C444Alpha => "444alpha",
        }
    }

    /// Parses a `C` tag's value (ASCII case-insensitive). High bit depths and unknown names are
    /// an [`Error::Decode`] naming what was found.
    pub fn from_tag(tag: &str) -> Result<Self, Error> {
        if let Some(cs) = Self::ALL.iter().find(|c| c.tag().eq_ignore_ascii_case(tag)) {
            return Ok(*cs);
        }
        if let Some(bits) = high_bit_depth(tag) {
            return Err(Error::Decode(format!(
                "y4m: unsupported colour space C{tag}: {bits}-bit samples; seamark reads 8-bit \
                 streams only (convert with ffmpeg's `-pix_fmt yuv420p` or `-pix_fmt gray`)"
            )));
        }
        Err(Error::Decode(format!(
            "y4m: unknown colour space C{tag}; supported: {}",
            Self::ALL.map(|c| c.tag()).join(", ")
        )))
    }

    /// Bytes that follow the luma plane in each frame of a `width` × `height` stream: both chroma
    /// planes (rounded up as ffmpeg writes them) and, for `444alpha`, the alpha plane.
    pub fn extra_plane_bytes(self, width: u32, height: u32) -> u64 {
        let (w, h) = (u64::from(width), u64::from(height));
        match self {
            ColorSpace::Mono => 0,
            ColorSpace::C420Jpeg
            | ColorSpace::C420Mpeg2
            | ColorSpace::C420Paldv
            | ColorSpace::C420 => 2 * w.div_ceil(2) * h.div_ceil(2),
            ColorSpace::C411 => 2 * w.div_ceil(4) * h,
            ColorSpace::C422 => 2 * w.div_ceil(2) * h,
            ColorSpace::C444 => 2 * w * h,
            ColorSpace::C444Alpha => 3 * w * h,
        }
    }

    /// The colour space an `XYSCSS=` value names (ffmpeg's older extension), if 8-bit.
    fn from_xyscss(value: &str) -> Result<Option<Self>, Error> {
        let cs = match value.to_ascii_uppercase().as_str() {
            "420JPEG" => ColorSpace::C420Jpeg,
            "420MPEG2" => ColorSpace::C420Mpeg2,
            "420PALDV" => ColorSpace::C420Paldv,
            "411" => ColorSpace::C411,
            "422" => ColorSpace::C422,
            "444" => ColorSpace::C444,
            other => {
                let lower = other.to_ascii_lowercase();
                if let Some(bits) = high_bit_depth(&lower) {
                    return Err(Error::Decode(format!(
                        "y4m: unsupported colour space XYSCSS={value}: {bits}-bit samples; seamark \
                         reads 8-bit streams only (convert with ffmpeg's `-pix_fmt yuv420p`)"
                    )));
                }
                return Ok(None);
            }
        };
        Ok(Some(cs))
    }
}

/// `Some(bits)` when `tag` names a high-bit-depth colour space (`420p10`, `444p16`, `mono12`, …).
fn high_bit_depth(tag: &str) -> Option<u32> {
    let t = tag.to_ascii_lowercase();
    let digits = ["420p", "422p", "444p", "411p", "mono"]
        .iter()
        .find_map(|p| t.strip_prefix(p))?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// A positive ratio `num:den` (frame rate in frames per second, or pixel aspect).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ratio {
    /// Numerator.
    pub num: u32,
    /// Denominator.
    pub den: u32,
}

/// The stream header's `I` tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interlace {
    /// `Ip`: progressive.
    Progressive,
    /// `It`: top field first.
    TopFirst,
    /// `Ib`: bottom field first.
    BottomFirst,
    /// `Im`: mixed, per-frame (frame parameters say which).
    Mixed,
    /// `I?`: unknown.
    Unknown,
}

impl Interlace {
    fn letter(self) -> char {
        match self {
            Interlace::Progressive => 'p',
            Interlace::TopFirst => 't',
            Interlace::BottomFirst => 'b',
            Interlace::Mixed => 'm',
            Interlace::Unknown => '?',
        }
    }
}

/// A parsed stream header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Y4mHeader {
    /// `W`: frame width in pixels (> 0).
    pub width: u32,
    /// `H`: frame height in pixels (> 0).
    pub height: u32,
    /// `F`: frames per second as `num:den`; `None` when absent or unknown (`F0:0`, or any zero).
    pub frame_rate: Option<Ratio>,
    /// `I`: interlacing; `None` when absent.
    pub interlace: Option<Interlace>,
    /// `A`: pixel aspect ratio; `None` when absent or unknown (`A0:0`).
    pub aspect: Option<Ratio>,
    /// `C`: colour space ([`ColorSpace::C420Jpeg`] when absent, as the format defines).
    pub color_space: ColorSpace,
    /// `X` tags, without the leading `X` (e.g. `"YSCSS=420JPEG"`, `"COLORRANGE=FULL"`).
    pub x_tags: Vec<String>,
}

impl Y4mHeader {
    /// A header with the given size, 4:2:0 (`420jpeg`) and no optional tags.
    pub fn new(width: u32, height: u32) -> Self {
        Y4mHeader {
            width,
            height,
            frame_rate: None,
            interlace: None,
            aspect: None,
            color_space: ColorSpace::C420Jpeg,
            x_tags: Vec::new(),
        }
    }

    /// Bytes of the luma plane of one frame (`W·H`).
    pub fn luma_bytes(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height)
    }

    /// Bytes of picture data of one frame (luma plus the other planes).
    pub fn frame_bytes(&self) -> u64 {
        self.luma_bytes() + self.color_space.extra_plane_bytes(self.width, self.height)
    }

    /// The presentation time of frame `index` (from 0) in seconds, `index · den / num`; `None`
    /// without a known frame rate.
    pub fn frame_time(&self, index: u64) -> Option<f64> {
        let r = self.frame_rate?;
        Some(index as f64 * f64::from(r.den) / f64::from(r.num))
    }

    /// The header line as written to a stream (ending with `\n`).
    pub fn to_line(&self) -> String {
        let mut s = format!("YUV4MPEG2 W{} H{}", self.width, self.height);
        if let Some(r) = self.frame_rate {
            s.push_str(&format!(" F{}:{}", r.num, r.den));
        }
        if let Some(i) = self.interlace {
            s.push_str(&format!(" I{}", i.letter()));
        }
        if let Some(a) = self.aspect {
            s.push_str(&format!(" A{}:{}", a.num, a.den));
        }
        s.push_str(" C");
        s.push_str(self.color_space.tag());
        for x in &self.x_tags {
            s.push_str(" X");
            s.push_str(x);
        }
        s.push('\n');
        s
    }

    /// Parses a header line (without its `\n`), checking sizes against `limits`.
    pub fn parse(line: &[u8], limits: &Y4mLimits) -> Result<Self, Error> {
        let rest = match line.strip_prefix(MAGIC) {
            Some(r) if r.is_empty() || r[0] == b' ' => r,
            _ => {
                return Err(Error::Decode(format!(
                    "y4m: not a YUV4MPEG2 stream (bad magic `{}`)",
                    printable(&line[..line.len().min(16)])
                )));
            }
        };
        let mut width = None;
        let mut height = None;
        let mut frame_rate = None;
        let mut interlace = None;
        let mut aspect = None;
        let mut color_space = None;
        let mut x_tags = Vec::new();
        for token in rest.split(|&b| b == b' ').filter(|t| !t.is_empty()) {
            let value = &token[1..];
            let text = || String::from_utf8_lossy(value).into_owned();
            match token[0] {
                b'W' => width = Some(parse_dimension(value, "W (width)")?),
                b'H' => height = Some(parse_dimension(value, "H (height)")?),
                b'F' => frame_rate = parse_ratio(value, "F (frame rate)")?,
                b'A' => aspect = parse_ratio(value, "A (pixel aspect)")?,
                b'I' => {
                    interlace = Some(match value {
                        b"p" => Interlace::Progressive,
                        b"t" => Interlace::TopFirst,
                        b"b" => Interlace::BottomFirst,
                        b"m" => Interlace::Mixed,
                        b"?" => Interlace::Unknown,
                        _ => {
                            return Err(Error::Decode(format!(
                                "y4m: bad interlace tag I{}: expected Ip, It, Ib, Im or I?",
                                printable(value)
                            )));
                        }
                    })
                }
                b'C' => color_space = Some(ColorSpace::from_tag(&text())?),
                b'X' => x_tags.push(text()),
                // Unknown tags are ignored, as the format asks of readers.
                _ => {}
            }
        }
        let width =
            width.ok_or_else(|| Error::Decode("y4m: header has no W (width) tag".into()))?;
        let height =
            height.ok_or_else(|| Error::Decode("y4m: header has no H (height) tag".into()))?;
        if width > limits.max_width || height > limits.max_height {
            return Err(Error::Decode(format!(
                "y4m: frame size {width}x{height} exceeds the limit of {}x{}",
                limits.max_width, limits.max_height
            )));
        }
        let pixels = u64::from(width) * u64::from(height);
        if pixels > limits.max_pixels {
            return Err(Error::Decode(format!(
                "y4m: frame size {width}x{height} ({pixels} pixels) exceeds the limit of {} pixels",
                limits.max_pixels
            )));
        }
        let color_space = match color_space {
            Some(c) => c,
            None => {
                let mut found = None;
                for x in &x_tags {
                    if let Some(v) = x.strip_prefix("YSCSS=") {
                        found = ColorSpace::from_xyscss(v)?;
                    }
                }
                found.unwrap_or(ColorSpace::C420Jpeg)
            }
        };
        Ok(Y4mHeader {
            width,
            height,
            frame_rate,
            interlace,
            aspect,
            color_space,
            x_tags,
        })
    }
}

fn parse_u32(value: &[u8]) -> Option<u32> {
    if value.is_empty() || !value.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(value).ok()?.parse().ok()
}

fn parse_dimension(value: &[u8], what: &str) -> Result<u32, Error> {
    match parse_u32(value) {
        Some(0) => Err(Error::Decode(format!("y4m: {what} is zero"))),
        Some(v) => Ok(v),
        None => Err(Error::Decode(format!(
            "y4m: bad {what} value `{}`",
            printable(value)
        ))),
    }
}

/// `n:d`; `None` when either is zero (unknown).
fn parse_ratio(value: &[u8], what: &str) -> Result<Option<Ratio>, Error> {
    let bad = || Error::Decode(format!("y4m: bad {what} value `{}`", printable(value)));
    let colon = value.iter().position(|&b| b == b':').ok_or_else(bad)?;
    let num = parse_u32(&value[..colon]).ok_or_else(bad)?;
    let den = parse_u32(&value[colon + 1..]).ok_or_else(bad)?;
    Ok((num != 0 && den != 0).then_some(Ratio { num, den }))
}

/// Bytes shown in a message: ASCII as is, anything else escaped.
fn printable(bytes: &[u8]) -> String {
    bytes.escape_ascii().to_string()
}

/// Limits that keep a corrupt header from allocating huge buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Y4mLimits {
    /// Largest accepted width (default 32768).
    pub max_width: u32,
    /// Largest accepted height (default 32768).
    pub max_height: u32,
    /// Largest accepted `W·H` (default 2²⁷ = 134 M pixels, a 128 MiB luma plane; 8K video is 33 M).
    pub max_pixels: u64,
    /// Longest accepted stream or frame header line in bytes (default 4096).
    pub max_header_len: usize,
}

impl Default for Y4mLimits {
    fn default() -> Self {
        Y4mLimits {
            max_width: 32768,
            max_height: 32768,
            max_pixels: crate::io::limits::DEFAULT_MAX_PIXELS,
            max_header_len: 4096,
        }
    }
}

/// One decoded frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Y4mFrame {
    /// Frame number in the stream, from 0.
    pub index: u64,
    /// Presentation time in seconds (`index · den / num` from the header's `F` tag), if known.
    pub time_s: Option<f64>,
    /// The luma plane.
    pub luma: GrayImage,
}

/// Reads a YUV4MPEG2 stream frame by frame from any [`Read`] (a file, stdin, a byte slice).
///
/// After the first error (truncated frame, bad `FRAME` marker, read failure) the stream cannot
/// be resynchronised: the reader then reports end of stream.
#[derive(Debug)]
pub struct Y4mReader<R> {
    inner: R,
    header: Y4mHeader,
    limits: Y4mLimits,
    next_index: u64,
    finished: bool,
}

impl<R: Read> Y4mReader<R> {
    /// Reads and parses the stream header with the default [`Y4mLimits`].
    pub fn new(inner: R) -> Result<Self, Error> {
        Self::with_limits(inner, Y4mLimits::default())
    }

    /// Reads and parses the stream header with the given limits.
    pub fn with_limits(mut inner: R, limits: Y4mLimits) -> Result<Self, Error> {
        let line = read_header_line(&mut inner, limits.max_header_len, MAGIC)
            .map_err(|e| e.into_error("stream header"))?;
        let line = match line {
            Some(l) => l,
            None => return Err(Error::Decode("y4m: empty stream".into())),
        };
        let header = Y4mHeader::parse(&line, &limits)?;
        Ok(Y4mReader {
            inner,
            header,
            limits,
            next_index: 0,
            finished: false,
        })
    }

    /// The stream header.
    pub fn header(&self) -> &Y4mHeader {
        &self.header
    }

    /// The index the next frame will have.
    pub fn next_index(&self) -> u64 {
        self.next_index
    }

    /// Reads the next frame: `Ok(None)` at the end of the stream (or after an earlier error).
    pub fn read_frame(&mut self) -> Result<Option<Y4mFrame>, Error> {
        let index = self.next_index;
        if !self.begin_frame()? {
            return Ok(None);
        }
        let (w, h) = (self.header.width, self.header.height);
        // W·H ≤ max_pixels was checked when the header was parsed, so this fits in usize.
        let luma_len = self.header.luma_bytes() as usize;
        let mut luma = vec![0u8; luma_len];
        let got = self.fill(&mut luma, index)?;
        if got < luma_len {
            return Err(self.truncated(index, got as u64));
        }
        self.discard_extra(index, luma_len as u64)?;
        self.next_index += 1;
        let luma = GrayImage::from_raw(w, h, luma)
            .ok_or_else(|| Error::Decode("y4m: internal size mismatch".into()))?;
        Ok(Some(Y4mFrame {
            index,
            time_s: self.header.frame_time(index),
            luma,
        }))
    }

    /// Skips the next frame without keeping its pixels: `Ok(Some(index))` of the skipped frame,
    /// `Ok(None)` at the end of the stream.
    pub fn skip_frame(&mut self) -> Result<Option<u64>, Error> {
        let index = self.next_index;
        if !self.begin_frame()? {
            return Ok(None);
        }
        self.discard_extra(index, 0)?;
        self.next_index += 1;
        Ok(Some(index))
    }

    /// Reads a `FRAME` line; `false` at a clean end of stream.
    fn begin_frame(&mut self) -> Result<bool, Error> {
        if self.finished {
            return Ok(false);
        }
        let index = self.next_index;
        let line = match read_header_line(&mut self.inner, self.limits.max_header_len, FRAME_MAGIC)
        {
            Ok(Some(line)) => line,
            Ok(None) => {
                self.finished = true;
                return Ok(false);
            }
            Err(e) => {
                self.finished = true;
                return Err(e.into_error(&format!("frame {index}")));
            }
        };
        let ok = line
            .strip_prefix(FRAME_MAGIC)
            .is_some_and(|r| r.is_empty() || r[0] == b' ');
        if !ok {
            self.finished = true;
            return Err(Error::Decode(format!(
                "y4m: frame {index}: expected a `FRAME` header, found `{}`",
                printable(&line[..line.len().min(16)])
            )));
        }
        Ok(true)
    }

    /// Reads as much of `buf` as the stream has; the number of bytes read.
    fn fill(&mut self, buf: &mut [u8], index: u64) -> Result<usize, Error> {
        let mut got = 0;
        while got < buf.len() {
            match self.inner.read(&mut buf[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.finished = true;
                    return Err(Error::Decode(format!(
                        "y4m: frame {index}: read error: {e}"
                    )));
                }
            }
        }
        Ok(got)
    }

    /// Reads and drops the frame's bytes after the first `done` bytes (chroma and alpha, or the
    /// whole picture for a skipped frame), in small chunks.
    fn discard_extra(&mut self, index: u64, done: u64) -> Result<(), Error> {
        let total = self.header.frame_bytes();
        let mut left = total - done;
        let mut chunk = [0u8; 8192];
        while left > 0 {
            let n = left.min(chunk.len() as u64) as usize;
            let got = self.fill(&mut chunk[..n], index)?;
            if got < n {
                return Err(self.truncated(index, total - left + got as u64));
            }
            left -= n as u64;
        }
        Ok(())
    }

    fn truncated(&mut self, index: u64, got: u64) -> Error {
        self.finished = true;
        Error::Decode(format!(
            "y4m: frame {index} is truncated: {got} of {} bytes of picture data ({}x{} {})",
            self.header.frame_bytes(),
            self.header.width,
            self.header.height,
            self.header.color_space.tag()
        ))
    }
}

/// A bare frame header, as ffmpeg writes every one.
const BARE_FRAME_LINE: &[u8] = b"FRAME\n";

impl<R: Read + Seek> Y4mReader<R> {
    /// How many frames the stream holds if every frame header is a bare `FRAME\n` (as ffmpeg
    /// writes them): [`next_index`](Self::next_index) plus the bytes left from the current
    /// position divided by `6 + frame_bytes` (a truncated last frame not counted). Frame
    /// parameters make frames longer, so the true count is never larger; it is an estimate for
    /// splitting a file by frame ranges, not a promise. The position is unchanged. Meant for a
    /// reader at a frame boundary (after the header or after a whole frame).
    pub fn frame_count_estimate(&mut self) -> Result<u64, Error> {
        let io_error = |e: io::Error| Error::Decode(format!("y4m: cannot seek: {e}"));
        let here = self.inner.stream_position().map_err(io_error)?;
        let end = self.inner.seek(SeekFrom::End(0)).map_err(io_error)?;
        self.inner.seek(SeekFrom::Start(here)).map_err(io_error)?;
        let frame_size = BARE_FRAME_LINE.len() as u64 + self.header.frame_bytes();
        Ok(self.next_index + end.saturating_sub(here) / frame_size)
    }

    /// Moves to frame `index` without reading the frames before it, when the stream shows that
    /// it can: the next frame header (at the current position) is a bare `FRAME\n`, and so are
    /// the 6 bytes where frame `index`'s header is if every frame in between has one. Then
    /// `Ok(true)` and [`next_index`](Self::next_index) is `index` (frames keep their true
    /// numbers and times). Otherwise `Ok(false)` with the position unchanged: frame
    /// parameters, a stream shorter than `index + 1` frames, `index` behind the reader or a
    /// finished stream; [`skip_frame`](Self::skip_frame) then gets there by reading. Also
    /// `Ok(true)` when `index` is already the next frame. A frame damaged *before* `index` is
    /// not seen (reading would have stopped there); an I/O error ends the stream.
    pub fn seek_to_frame(&mut self, index: u64) -> Result<bool, Error> {
        if self.finished || index < self.next_index {
            return Ok(false);
        }
        if index == self.next_index {
            return Ok(true);
        }
        match self.try_seek(index) {
            Ok(moved) => {
                if moved {
                    self.next_index = index;
                }
                Ok(moved)
            }
            Err(e) => {
                self.finished = true;
                Err(Error::Decode(format!(
                    "y4m: cannot seek to frame {index}: {e}"
                )))
            }
        }
    }

    fn try_seek(&mut self, index: u64) -> io::Result<bool> {
        let here = self.inner.stream_position()?;
        let end = self.inner.seek(SeekFrom::End(0))?;
        let frame_size = BARE_FRAME_LINE.len() as u64 + self.header.frame_bytes();
        let target = (index - self.next_index)
            .checked_mul(frame_size)
            .and_then(|d| d.checked_add(here))
            .filter(|t| t.saturating_add(BARE_FRAME_LINE.len() as u64) <= end);
        let mut bare_at = |pos: u64| -> io::Result<bool> {
            self.inner.seek(SeekFrom::Start(pos))?;
            let mut line = [0u8; 6];
            self.inner.read_exact(&mut line)?;
            Ok(line == BARE_FRAME_LINE)
        };
        let moved = match target {
            Some(t) => bare_at(here)? && bare_at(t)?,
            None => false,
        };
        let to = match (moved, target) {
            (true, Some(t)) => t,
            _ => here,
        };
        self.inner.seek(SeekFrom::Start(to))?;
        Ok(moved)
    }
}

impl<R: Read> Iterator for Y4mReader<R> {
    type Item = Result<Y4mFrame, Error>;

    /// The next frame, or its error; `None` after the end of the stream or after an error.
    fn next(&mut self) -> Option<Self::Item> {
        self.read_frame().transpose()
    }
}

/// Why a header line could not be read.
enum LineError {
    TooLong(usize),
    Truncated,
    /// The line does not start with the expected magic; the bytes read so far.
    BadPrefix(Vec<u8>),
    Io(io::Error),
}

impl LineError {
    fn into_error(self, what: &str) -> Error {
        Error::Decode(match self {
            LineError::TooLong(max) => format!("y4m: {what}: header line longer than {max} bytes"),
            LineError::Truncated => format!("y4m: {what}: stream ends inside the header line"),
            LineError::BadPrefix(b) if what == "stream header" => {
                format!(
                    "y4m: not a YUV4MPEG2 stream (bad magic `{}`)",
                    printable(&b)
                )
            }
            LineError::BadPrefix(b) => {
                format!(
                    "y4m: {what}: expected a `FRAME` header, found `{}`",
                    printable(&b)
                )
            }
            LineError::Io(e) => format!("y4m: {what}: read error: {e}"),
        })
    }
}

/// Reads one `\n`-terminated line (without the `\n`). `Ok(None)` when the stream ends before its
/// first byte. Fails as soon as the first bytes differ from `prefix`, so a file that is not y4m
/// (or a stream out of step) is refused without scanning it for a newline.
fn read_header_line<R: Read>(
    r: &mut R,
    max_len: usize,
    prefix: &[u8],
) -> Result<Option<Vec<u8>>, LineError> {
    let mut line = Vec::with_capacity(64);
    let mut byte = [0u8; 1];
    loop {
        match r.read(&mut byte) {
            Ok(0) if line.is_empty() => return Ok(None),
            Ok(0) => return Err(LineError::Truncated),
            Ok(_) => {
                if byte[0] == b'\n' && line.len() >= prefix.len() {
                    return Ok(Some(line));
                }
                line.push(byte[0]);
                let i = line.len() - 1;
                if i < prefix.len() && line[i] != prefix[i] {
                    return Err(LineError::BadPrefix(line));
                }
                if line.len() > max_len {
                    return Err(LineError::TooLong(max_len));
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(LineError::Io(e)),
        }
    }
}

/// The chroma planes (Cb, then Cr) of a `420jpeg` frame of `image`: full-range BT.601 (JFIF)
/// colour differences, each the mean of a 2×2 block (edge blocks of odd sizes use the pixels
/// they have), `⌈w/2⌉ × ⌈h/2⌉` samples per plane. With [`crate::preprocess::gray::rgb_to_gray`]
/// as the luma plane this is the frame ffmpeg's `yuvj420p` would hold.
pub fn rgb_to_420jpeg_chroma(image: &image::RgbImage) -> Vec<u8> {
    let (w, h) = image.dimensions();
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let mut cb = Vec::with_capacity((cw * ch) as usize);
    let mut cr = Vec::with_capacity((cw * ch) as usize);
    for by in 0..ch {
        for bx in 0..cw {
            let (mut sb, mut sr, mut n) = (0.0f64, 0.0f64, 0.0f64);
            for y in 2 * by..(2 * by + 2).min(h) {
                for x in 2 * bx..(2 * bx + 2).min(w) {
                    let p = image.get_pixel(x, y);
                    let (r, g, b) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                    sb += -0.168_736 * r - 0.331_264 * g + 0.5 * b;
                    sr += 0.5 * r - 0.418_688 * g - 0.081_312 * b;
                    n += 1.0;
                }
            }
            cb.push((128.0 + sb / n).round().clamp(0.0, 255.0) as u8);
            cr.push((128.0 + sr / n).round().clamp(0.0, 255.0) as u8);
        }
    }
    cb.extend_from_slice(&cr);
    cb
}

/// Writes a YUV4MPEG2 stream: the header on creation, then frames. Used by the tests and the
/// sample generator; `write_gray_frame` fills chroma with neutral 128 (and alpha with 255).
#[derive(Debug)]
pub struct Y4mWriter<W> {
    inner: W,
    header: Y4mHeader,
}

impl<W: Write> Y4mWriter<W> {
    /// Writes the header line. A zero width or height, or an `X` tag containing a space or a
    /// newline, is an [`io::ErrorKind::InvalidInput`] error.
    pub fn new(mut inner: W, header: Y4mHeader) -> io::Result<Self> {
        if header.width == 0 || header.height == 0 {
            return Err(invalid("y4m: width and height must be positive"));
        }
        if header.x_tags.iter().any(|x| x.contains([' ', '\n'])) {
            return Err(invalid("y4m: X tags cannot contain spaces or newlines"));
        }
        inner.write_all(header.to_line().as_bytes())?;
        Ok(Y4mWriter { inner, header })
    }

    /// The stream header.
    pub fn header(&self) -> &Y4mHeader {
        &self.header
    }

    /// Writes one frame: `luma` (the header's size) followed by `extra`, the remaining planes in
    /// stream order (Cb, Cr[, alpha]), exactly [`ColorSpace::extra_plane_bytes`] long.
    pub fn write_frame(&mut self, luma: &GrayImage, extra: &[u8]) -> io::Result<()> {
        self.write_frame_with_params(luma, extra, "")
    }

    /// As [`write_frame`](Self::write_frame), with frame parameters after `FRAME` (e.g. `"Ip"`).
    pub fn write_frame_with_params(
        &mut self,
        luma: &GrayImage,
        extra: &[u8],
        params: &str,
    ) -> io::Result<()> {
        let h = &self.header;
        if luma.width() != h.width || luma.height() != h.height {
            return Err(invalid(&format!(
                "y4m: frame is {}x{}, stream is {}x{}",
                luma.width(),
                luma.height(),
                h.width,
                h.height
            )));
        }
        let want = h.color_space.extra_plane_bytes(h.width, h.height);
        if extra.len() as u64 != want {
            return Err(invalid(&format!(
                "y4m: {} needs {want} bytes after the luma plane, got {}",
                h.color_space.tag(),
                extra.len()
            )));
        }
        if params.contains('\n') {
            return Err(invalid("y4m: frame parameters cannot contain a newline"));
        }
        if params.is_empty() {
            self.inner.write_all(b"FRAME\n")?;
        } else {
            self.inner
                .write_all(format!("FRAME {params}\n").as_bytes())?;
        }
        self.inner.write_all(luma.as_raw())?;
        self.inner.write_all(extra)
    }

    /// Writes one frame with neutral chroma (128) and opaque alpha (255).
    pub fn write_gray_frame(&mut self, luma: &GrayImage) -> io::Result<()> {
        let h = &self.header;
        let n = h.color_space.extra_plane_bytes(h.width, h.height) as usize;
        let mut extra = vec![128u8; n];
        if h.color_space == ColorSpace::C444Alpha {
            let plane = h.luma_bytes() as usize;
            extra[2 * plane..].fill(255);
        }
        self.write_frame(luma, &extra)
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.inner.flush()?;
        Ok(self.inner)
    }
}

fn invalid(msg: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chroma_of_gray_is_neutral_and_of_red_is_red() {
        let grey = image::RgbImage::from_pixel(5, 3, image::Rgb([90, 90, 90]));
        let c = rgb_to_420jpeg_chroma(&grey);
        assert_eq!(c.len(), 2 * 3 * 2); // ⌈5/2⌉ × ⌈3/2⌉ per plane
        assert!(c.iter().all(|&v| v == 128));
        let red = image::RgbImage::from_pixel(2, 2, image::Rgb([255, 0, 0]));
        // JFIF: Cb = 128 − 0.168736·255 = 85, Cr = 128 + 0.5·255 = 255.5 → 255.
        assert_eq!(rgb_to_420jpeg_chroma(&red), vec![85, 255]);
    }

    fn parse(line: &str) -> Result<Y4mHeader, Error> {
        Y4mHeader::parse(line.as_bytes(), &Y4mLimits::default())
    }

    fn decode_msg(r: Result<Y4mHeader, Error>) -> String {
        match r {
            Err(Error::Decode(m)) => m,
            other => panic!("expected a decode error, got {other:?}"),
        }
    }

    #[test]
    fn parses_ffmpeg_header() {
        let h = parse(
            "YUV4MPEG2 W1920 H1080 F30000:1001 Ip A1:1 C420jpeg XYSCSS=420JPEG XCOLORRANGE=LIMITED",
        )
        .unwrap();
        assert_eq!((h.width, h.height), (1920, 1080));
        assert_eq!(
            h.frame_rate,
            Some(Ratio {
                num: 30000,
                den: 1001
            })
        );
        assert_eq!(h.interlace, Some(Interlace::Progressive));
        assert_eq!(h.aspect, Some(Ratio { num: 1, den: 1 }));
        assert_eq!(h.color_space, ColorSpace::C420Jpeg);
        assert_eq!(h.x_tags, vec!["YSCSS=420JPEG", "COLORRANGE=LIMITED"]);
        assert_eq!(h.frame_bytes(), 1920 * 1080 * 3 / 2);
        let t = h.frame_time(30).unwrap();
        assert_eq!(t, 30.0 * 1001.0 / 30000.0);
    }

    #[test]
    fn defaults_and_unknowns() {
        let h = parse("YUV4MPEG2  W2 H2 F0:0 A0:0 Zfoo").unwrap();
        assert_eq!(h.color_space, ColorSpace::C420Jpeg);
        assert_eq!(h.frame_rate, None);
        assert_eq!(h.aspect, None);
        assert_eq!(h.frame_time(5), None);
        let h = parse("YUV4MPEG2 W2 H2 XYSCSS=422").unwrap();
        assert_eq!(h.color_space, ColorSpace::C422);
        // The C tag wins over XYSCSS.
        let h = parse("YUV4MPEG2 W2 H2 XYSCSS=422 C444").unwrap();
        assert_eq!(h.color_space, ColorSpace::C444);
    }

    #[test]
    fn header_errors() {
        assert!(decode_msg(parse("YUV4MPEG W2 H2")).contains("bad magic"));
        assert!(decode_msg(parse("YUV4MPEG2X W2 H2")).contains("bad magic"));
        assert!(decode_msg(parse("YUV4MPEG2 H2")).contains("no W"));
        assert!(decode_msg(parse("YUV4MPEG2 W2")).contains("no H"));
        assert!(decode_msg(parse("YUV4MPEG2 W0 H2")).contains("W (width) is zero"));
        assert!(decode_msg(parse("YUV4MPEG2 W2 H0")).contains("H (height) is zero"));
        assert!(decode_msg(parse("YUV4MPEG2 W-2 H2")).contains("bad W"));
        assert!(decode_msg(parse("YUV4MPEG2 W99999999999 H2")).contains("bad W"));
        assert!(decode_msg(parse("YUV4MPEG2 W2 H2 F30")).contains("bad F"));
        assert!(decode_msg(parse("YUV4MPEG2 W2 H2 Ix")).contains("interlace"));
        let m = decode_msg(parse("YUV4MPEG2 W2 H2 C420p10"));
        assert!(m.contains("C420p10") && m.contains("10-bit"), "{m}");
        let m = decode_msg(parse("YUV4MPEG2 W2 H2 Cmono16"));
        assert!(m.contains("16-bit"), "{m}");
        let m = decode_msg(parse("YUV4MPEG2 W2 H2 XYSCSS=444P12"));
        assert!(m.contains("12-bit"), "{m}");
        let m = decode_msg(parse("YUV4MPEG2 W2 H2 Cyuyv"));
        assert!(m.contains("unknown colour space Cyuyv"), "{m}");
        let m = decode_msg(parse("YUV4MPEG2 W40000 H2"));
        assert!(m.contains("exceeds"), "{m}");
        let m = decode_msg(parse("YUV4MPEG2 W30000 H30000"));
        assert!(m.contains("pixels"), "{m}");
    }

    #[test]
    fn chroma_rounding() {
        assert_eq!(ColorSpace::C420Jpeg.extra_plane_bytes(5, 3), 2 * 3 * 2);
        assert_eq!(ColorSpace::C422.extra_plane_bytes(5, 3), 2 * 3 * 3);
        assert_eq!(ColorSpace::C411.extra_plane_bytes(5, 3), 2 * 2 * 3);
        assert_eq!(ColorSpace::C444.extra_plane_bytes(5, 3), 2 * 15);
        assert_eq!(ColorSpace::C444Alpha.extra_plane_bytes(5, 3), 3 * 15);
        assert_eq!(ColorSpace::Mono.extra_plane_bytes(5, 3), 0);
    }

    #[test]
    fn header_line_round_trip() {
        let mut h = Y4mHeader::new(7, 5);
        h.frame_rate = Some(Ratio { num: 25, den: 1 });
        h.interlace = Some(Interlace::Mixed);
        h.aspect = Some(Ratio { num: 4, den: 3 });
        h.color_space = ColorSpace::C411;
        h.x_tags = vec!["COLORRANGE=FULL".into()];
        let line = h.to_line();
        assert_eq!(
            line,
            "YUV4MPEG2 W7 H5 F25:1 Im A4:3 C411 XCOLORRANGE=FULL\n"
        );
        assert_eq!(parse(line.trim_end()).unwrap(), h);
    }
}
