//! A JPEG decoder whose pixels are byte-identical to OpenCV 4.14's `imread`, which decodes with
//! libjpeg-turbo at its defaults (`JDCT_ISLOW`, fancy upsampling):
//!
//! * [`Read::Grayscale`] is `imread(path, IMREAD_GRAYSCALE)`: OpenCV asks libjpeg for
//!   `JCS_GRAYSCALE`, which is the luminance component as decoded (no chroma is touched; RGB
//!   JPEGs go through libjpeg's RGB → gray);
//! * [`Read::Color`] is `cvtColor(imread(path, IMREAD_COLOR), COLOR_BGR2GRAY)`: libjpeg's
//!   `JCS_EXT_BGR` output — chroma upsampled by its triangle filters, then its fixed-point YCbCr →
//!   RGB — reduced to gray with OpenCV's weights; [`decode_bgr`] gives the BGR image itself.
//!
//! The stages follow libjpeg-turbo's decompressor, one module each: [`markers`] (the header),
//! `entropy` (Huffman decoding of sequential and progressive scans into coefficients, jdhuff.c /
//! jdphuff.c), `idct` (`jpeg_idct_islow`, jidctint.c), `upsample` (jdsample.c) and `color`
//! (jdcolor.c). Supported: baseline, extended (8-bit) and progressive Huffman-coded JPEGs, any
//! sampling factors with integral ratios (4:4:4, 4:2:2, 4:2:0, 4:4:0, 4:1:1, …), restart
//! intervals, gray, YCbCr, RGB, CMYK and YCCK files (four-component files through OpenCV's own
//! CMYK conversion), Motion-JPEG frames without Huffman tables (the standard's tables, as
//! libjpeg-turbo uses). Arithmetic coding, 12-bit samples, lossless and hierarchical JPEGs and
//! DNL-defined heights give [`JpegError::Unsupported`].
//! Data that ends early decodes as libjpeg does (missing bits read as zeros), so a truncated
//! file gives an image as `imread` does; a progressive file cut short before its last scan is
//! not smoothed as libjpeg's `decompress_smooth_data` would smooth it.
//!
//! EXIF orientation is left to [`decode`](crate::decode), which applies it to every format.

mod color;
mod entropy;
mod idct;
pub mod markers;
mod std_tables;
mod upsample;

pub use super::Read;
use entropy::{Coefficients, Huffman, ScanJob, ScanLayout, ScanTables, decode_scan, next_marker};
use markers::{ColorSpace, FrameHeader, HuffmanSpec, Process};
use std::fmt;
use upsample::{Method, Plane};

/// Why a JPEG could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JpegError {
    /// The data ends inside a header.
    Truncated,
    /// The data violates the format.
    Corrupt(String),
    /// A valid JPEG of a kind this decoder (and OpenCV's 8-bit `imread`) does not read.
    Unsupported(String),
}

impl fmt::Display for JpegError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JpegError::Truncated => write!(f, "the data ends inside a marker segment"),
            JpegError::Corrupt(m) => write!(f, "corrupt JPEG: {m}"),
            JpegError::Unsupported(m) => write!(f, "not supported: {m}"),
        }
    }
}

impl std::error::Error for JpegError {}

/// What the headers say, for reports and tests.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JpegInfo {
    /// The frame header.
    pub frame: FrameHeader,
    /// How the components map to colour.
    pub color_space: ColorSpace,
    /// The restart interval of the last DRI before the first scan (0: none).
    pub restart_interval: usize,
    /// Number of scans decoded.
    pub scans: usize,
}

/// A decoded 8-bit gray image, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gray {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height` samples.
    pub pixels: Vec<u8>,
}

/// Decodes `data` to gray as the chosen OpenCV read does.
pub fn decode_gray(data: &[u8], read: Read) -> Result<Gray, JpegError> {
    let want = match read {
        Read::Grayscale => Want::Luma,
        Read::Color => Want::All,
    };
    let image = Decoder::new(data, want).run()?;
    image.gray(read)
}

/// Decodes `data` to interleaved BGR (`imread(path, IMREAD_COLOR)`): returns width, height and
/// `3 × width × height` bytes.
pub fn decode_bgr(data: &[u8]) -> Result<(usize, usize, Vec<u8>), JpegError> {
    let image = Decoder::new(data, Want::All).run()?;
    let (w, h) = (image.info.frame.width, image.info.frame.height);
    Ok((w, h, image.bgr()?))
}

/// The frame's width and height, from the markers before the frame header alone (no scan is
/// decoded, nothing is allocated): for checking limits before decoding. Files the decoder
/// refuses as not supported give the same error here.
pub fn dimensions(data: &[u8]) -> Result<(u32, u32), JpegError> {
    if data.len() < 2 || data[0] != 0xFF || data[1] != 0xD8 {
        return Err(JpegError::Corrupt("no SOI marker".into()));
    }
    let mut pos = 2;
    while let Some((marker, after)) = next_marker(data, pos) {
        pos = after;
        match marker {
            0xC0..=0xC2 => {
                let (p, _) = markers::segment(data, pos)?;
                let f = markers::parse_frame(marker, p)?;
                return Ok((f.width as u32, f.height as u32));
            }
            0xC3 => return Err(unsupported("lossless JPEG (SOF3)")),
            0xC5..=0xC7 | 0xCD..=0xCF => {
                return Err(unsupported("hierarchical (differential) JPEG"));
            }
            0xC9..=0xCC => return Err(unsupported("arithmetic-coded JPEG")),
            0xC8 | 0xF0..=0xFD => return Err(unsupported("a JPEG extension (JPG marker)")),
            0xD9 | 0xDA => break,
            0xD0..=0xD7 | 0x01 | 0xD8 => {}
            _ => pos = markers::segment(data, pos)?.1,
        }
    }
    Err(JpegError::Corrupt("no frame header".into()))
}

/// Reads the headers and decodes the scans (no output conversion): for `info` only.
pub fn info(data: &[u8]) -> Result<JpegInfo, JpegError> {
    Ok(Decoder::new(data, Want::All).run()?.info)
}

/// Largest image this decoder accepts, in pixels (as OpenCV's default
/// `OPENCV_IO_MAX_IMAGE_PIXELS`, 2³⁰): the coefficient buffers are allocated from the header.
const MAX_PIXELS: usize = 1 << 30;

/// Which components the output needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// Only the luminance (`JCS_GRAYSCALE` of a YCbCr or gray file).
    Luma,
    /// All components.
    All,
}

struct Decoder<'a> {
    data: &'a [u8],
    want: Want,
    quant: [Option<[u16; 64]>; 4],
    dc: [Option<HuffmanSpec>; 4],
    ac: [Option<HuffmanSpec>; 4],
    restart_interval: usize,
    jfif: bool,
    adobe: Option<u8>,
    /// Consume the bits of components the output does not need without storing them, and do
    /// not decode scans of only such components (always, except in the test that proves the
    /// output the same either way).
    skip_unneeded: bool,
}

/// The decoded coefficients, before the inverse DCT, upsampling and colour conversion (done
/// only for the components the chosen output needs, as libjpeg skips the chroma of a
/// `JCS_GRAYSCALE` read).
struct Decoded {
    info: JpegInfo,
    comps: Vec<ComponentState>,
    methods: Vec<Method>,
}

/// Per-component state while decoding.
struct ComponentState {
    coefs: Coefficients,
    /// The quantisation table latched when the component first appears in a scan (jdinput.c
    /// `latch_quant_tables`); all zero if it never does (jddctmgr.c leaves it so).
    quant: Option<[u16; 64]>,
    /// The inverse-transformed samples, once made.
    plane: Option<Plane>,
    /// The output needs this component.
    needed: bool,
    width: usize,
    height: usize,
    blocks_w: usize,
    blocks_h: usize,
}

fn ceil_div(a: usize, b: usize) -> usize {
    a.div_ceil(b)
}

impl<'a> Decoder<'a> {
    fn new(data: &'a [u8], want: Want) -> Self {
        Decoder {
            data,
            want,
            quant: [None; 4],
            dc: Default::default(),
            ac: Default::default(),
            restart_interval: 0,
            jfif: false,
            adobe: None,
            skip_unneeded: true,
        }
    }

    fn run(mut self) -> Result<Decoded, JpegError> {
        let data = self.data;
        if data.len() < 2 || data[0] != 0xFF || data[1] != 0xD8 {
            return Err(JpegError::Corrupt("no SOI marker".into()));
        }
        let mut pos = 2;
        let mut frame: Option<FrameHeader> = None;
        let mut comps: Vec<ComponentState> = Vec::new();
        let mut scans = 0usize;
        let mut first_restart = None;
        let mut streaming = false;
        // The data may end without EOI: libjpeg warns and outputs what it has.
        while let Some((marker, after)) = next_marker(data, pos) {
            pos = after;
            match marker {
                0xD9 => break,
                0xC0..=0xC2 => {
                    if frame.is_some() {
                        return Err(JpegError::Corrupt("a second frame header".into()));
                    }
                    let (p, next) = markers::segment(data, pos)?;
                    let f = markers::parse_frame(marker, p)?;
                    comps = self.components(&f)?;
                    frame = Some(f);
                    pos = next;
                }
                0xC3 => return Err(unsupported("lossless JPEG (SOF3)")),
                0xC5..=0xC7 | 0xCD..=0xCF => {
                    return Err(unsupported("hierarchical (differential) JPEG"));
                }
                0xC9..=0xCC => return Err(unsupported("arithmetic-coded JPEG")),
                0xC8 | 0xF0..=0xFD => {
                    return Err(unsupported("a JPEG extension (JPG marker)"));
                }
                0xC4 => {
                    let (p, next) = markers::segment(data, pos)?;
                    markers::parse_dht(p, &mut self.dc, &mut self.ac)?;
                    pos = next;
                }
                0xDB => {
                    let (p, next) = markers::segment(data, pos)?;
                    markers::parse_dqt(p, &mut self.quant)?;
                    pos = next;
                }
                0xDD => {
                    let (p, next) = markers::segment(data, pos)?;
                    if p.len() < 2 {
                        return Err(JpegError::Corrupt("DRI segment too short".into()));
                    }
                    self.restart_interval = markers::be16(p, 0)?;
                    pos = next;
                }
                0xDC => return Err(unsupported("a DNL marker")),
                0xDA => {
                    let f = frame
                        .as_ref()
                        .ok_or_else(|| JpegError::Corrupt("scan before the frame header".into()))?;
                    let (p, next) = markers::segment(data, pos)?;
                    let scan = markers::parse_sos(p, f)?;
                    if scans == 0 {
                        first_restart = Some(self.restart_interval);
                        if f.process == Process::Sequential {
                            self.default_huffman_tables();
                        }
                        let cs = markers::color_space(f, self.jfif, self.adobe);
                        streaming = f.process == Process::Sequential
                            && scan.components.len() == f.components.len();
                        self.allocate(f, cs, streaming, &mut comps);
                    } else if streaming {
                        // Every component was in the first, complete scan of this sequential
                        // file; nothing can follow but EOI.
                        return Err(JpegError::Corrupt(
                            "a scan after the complete sequential scan".into(),
                        ));
                    }
                    pos = self.scan(f, &scan, &mut comps, next, streaming)?;
                    scans += 1;
                }
                0xE0 => {
                    let (p, next) = markers::segment(data, pos)?;
                    if p.starts_with(b"JFIF\0") {
                        self.jfif = true;
                    }
                    pos = next;
                }
                0xEE => {
                    let (p, next) = markers::segment(data, pos)?;
                    if p.len() >= 12 && p.starts_with(b"Adobe") {
                        self.adobe = Some(p[11]);
                    }
                    pos = next;
                }
                0xD0..=0xD7 | 0x01 | 0xD8 => {} // stray markers without a length
                _ => {
                    let (_, next) = markers::segment(data, pos)?;
                    pos = next;
                }
            }
        }
        let frame = frame.ok_or_else(|| JpegError::Corrupt("no frame header".into()))?;
        if scans == 0 {
            return Err(JpegError::Corrupt("no scan".into()));
        }
        let color_space = markers::color_space(&frame, self.jfif, self.adobe);
        let max_h = frame.components.iter().map(|c| c.h).max().unwrap_or(1);
        let max_v = frame.components.iter().map(|c| c.v).max().unwrap_or(1);
        let mut methods = Vec::with_capacity(comps.len());
        for (state, c) in comps.iter().zip(&frame.components) {
            methods.push(upsample::method(c.h, c.v, max_h, max_v, state.width)?);
        }
        Ok(Decoded {
            info: JpegInfo {
                frame,
                color_space,
                restart_interval: first_restart.unwrap_or(0),
                scans,
            },
            comps,
            methods,
        })
    }

    /// Sizes each component (jdinput.c `initial_setup`); the coefficients are allocated at the
    /// first scan ([`Decoder::allocate`]).
    fn components(&self, f: &FrameHeader) -> Result<Vec<ComponentState>, JpegError> {
        if f.width.saturating_mul(f.height) > MAX_PIXELS {
            return Err(JpegError::Unsupported(format!(
                "{}x{} pixels (more than 2^30)",
                f.width, f.height
            )));
        }
        let max_h = f.components.iter().map(|c| c.h).max().unwrap_or(1);
        let max_v = f.components.iter().map(|c| c.v).max().unwrap_or(1);
        let mcus_x = ceil_div(f.width, 8 * max_h);
        Ok(f.components
            .iter()
            .map(|c| {
                let width = ceil_div(f.width * c.h, max_h);
                let height = ceil_div(f.height * c.v, max_v);
                let (blocks_w, blocks_h) = (ceil_div(width, 8), ceil_div(height, 8));
                // Interleaved MCUs cover whole MCUs, a little more than the component.
                let bw = (mcus_x * c.h).max(blocks_w);
                ComponentState {
                    coefs: Coefficients {
                        last: Vec::new(),
                        scratch_last: 0,
                        blocks_w: bw,
                        first_row: 0,
                        data: Vec::new(),
                    },
                    quant: None,
                    plane: None,
                    needed: true,
                    width,
                    height,
                    blocks_w,
                    blocks_h,
                }
            })
            .collect())
    }

    /// Allocates the coefficients: one row of MCUs when the file is one interleaved sequential
    /// scan (each MCU row is inverse-transformed as soon as it is decoded, into the planes of
    /// the components the output needs), else the whole image (progressive or multi-scan
    /// files, transformed after the last scan). The luminance-only read needs component 0 only.
    fn allocate(
        &self,
        f: &FrameHeader,
        cs: ColorSpace,
        streaming: bool,
        comps: &mut [ComponentState],
    ) {
        let luma_only =
            self.want == Want::Luma && matches!(cs, ColorSpace::YCbCr | ColorSpace::Gray);
        for (i, (state, c)) in comps.iter_mut().zip(&f.components).enumerate() {
            state.needed = !luma_only || i == 0;
            let rows = if streaming {
                c.v
            } else {
                let max_v = f.components.iter().map(|c| c.v).max().unwrap_or(1);
                (ceil_div(f.height, 8 * max_v) * c.v).max(state.blocks_h)
            };
            if !state.needed && self.skip_unneeded {
                // Never stored into (decode_scan consumes its bits only): no memory for it.
                continue;
            }
            state.coefs.data = vec![0; state.coefs.blocks_w * rows * 64];
            if f.process == Process::Progressive {
                state.coefs.last = vec![0; state.coefs.blocks_w * rows];
            }
            if streaming && state.needed {
                state.plane = Some(Plane {
                    data: vec![0; state.blocks_w * 8 * state.blocks_h * 8],
                    stride: state.blocks_w * 8,
                    width: state.width,
                    height: state.height,
                });
            }
        }
    }

    /// jdhuff.c `std_huff_tables`: sequential files may leave tables 0 and 1 undefined.
    fn default_huffman_tables(&mut self) {
        let spec = |bits: &[u8; 16], vals: &[u8]| HuffmanSpec {
            counts: *bits,
            symbols: vals.to_vec(),
        };
        use std_tables::*;
        if self.dc[0].is_none() {
            self.dc[0] = Some(spec(&BITS_DC_LUMINANCE, &VAL_DC_LUMINANCE));
        }
        if self.ac[0].is_none() {
            self.ac[0] = Some(spec(&BITS_AC_LUMINANCE, &VAL_AC_LUMINANCE));
        }
        if self.dc[1].is_none() {
            self.dc[1] = Some(spec(&BITS_DC_CHROMINANCE, &VAL_DC_CHROMINANCE));
        }
        if self.ac[1].is_none() {
            self.ac[1] = Some(spec(&BITS_AC_CHROMINANCE, &VAL_AC_CHROMINANCE));
        }
    }

    /// Decodes one scan whose entropy-coded data starts at `start`; returns where it ends.
    fn scan(
        &self,
        f: &FrameHeader,
        scan: &markers::ScanHeader,
        comps: &mut [ComponentState],
        start: usize,
        streaming: bool,
    ) -> Result<usize, JpegError> {
        let progressive = f.process == Process::Progressive;
        let max_h = f.components.iter().map(|c| c.h).max().unwrap_or(1);
        let max_v = f.components.iter().map(|c| c.v).max().unwrap_or(1);
        for sc in &scan.components {
            let state = &mut comps[sc.index];
            if state.quant.is_none() {
                let tq = f.components[sc.index].tq;
                state.quant = Some(self.quant[tq].ok_or_else(|| {
                    JpegError::Corrupt(format!("quantisation table {tq} was not defined"))
                })?);
            }
        }
        let single = scan.components.len() == 1;
        let layout = ScanLayout {
            comps: scan
                .components
                .iter()
                .map(|sc| {
                    let c = &f.components[sc.index];
                    (sc.index, c.h, c.v)
                })
                .collect(),
            mcus_x: if single {
                comps[scan.components[0].index].blocks_w
            } else {
                ceil_div(f.width, 8 * max_h)
            },
            mcus_y: if single {
                comps[scan.components[0].index].blocks_h
            } else {
                ceil_div(f.height, 8 * max_v)
            },
            single,
        };
        let mut built: Vec<(Option<Huffman>, Option<Huffman>)> = Vec::new();
        for sc in &scan.components {
            let dc = if !progressive || (scan.ss == 0 && scan.ah == 0) {
                match &self.dc[sc.td] {
                    Some(s) => Some(Huffman::new(s, true)?),
                    None => None,
                }
            } else {
                None
            };
            let ac = if !progressive || scan.ss > 0 {
                match &self.ac[sc.ta] {
                    Some(s) => Some(Huffman::new(s, false)?),
                    None => None,
                }
            } else {
                None
            };
            built.push((dc, ac));
        }
        let tables = ScanTables {
            dc: built.iter().map(|t| t.0.as_ref()).collect(),
            ac: built.iter().map(|t| t.1.as_ref()).collect(),
        };
        let comps_needed: Vec<bool> = comps
            .iter()
            .map(|c| c.needed || !self.skip_unneeded)
            .collect();
        let (mut coefs, mut rest): (Vec<&mut Coefficients>, Vec<_>) = comps
            .iter_mut()
            .map(|c| {
                (
                    &mut c.coefs,
                    (
                        c.plane.as_mut(),
                        c.quant.unwrap_or([0; 64]),
                        c.blocks_w,
                        c.blocks_h,
                    ),
                )
            })
            .unzip();
        // Block rows per MCU row: a component's v in an interleaved scan, one in a scan of one
        // component (its MCU is one block whatever its sampling factors, T.81 A.2.2; a
        // single-component frame may still declare h, v > 1).
        let vs: Vec<usize> = f
            .components
            .iter()
            .map(|c| if single { 1 } else { c.v })
            .collect();
        let job = ScanJob {
            data: self.data,
            start,
            scan,
            progressive,
            layout: &layout,
            tables: &tables,
            restart_interval: self.restart_interval,
            needed: &comps_needed,
        };
        decode_scan(&job, &mut coefs, |my, coefs| {
            if !streaming {
                return;
            }
            for (ci, coef) in coefs.iter_mut().enumerate() {
                let (plane, quant, blocks_w, blocks_h) = &mut rest[ci];
                if let Some(plane) = plane.as_deref_mut() {
                    let first = my * vs[ci];
                    let last = (first + vs[ci]).min(*blocks_h);
                    idct_rows(coef, quant, *blocks_w, first..last, plane);
                    coef.data.fill(0);
                }
                coef.first_row = (my + 1) * vs[ci];
            }
        })
    }
}

fn unsupported(what: &str) -> JpegError {
    JpegError::Unsupported(what.to_string())
}

/// Inverse-transforms block rows `rows` of a component (the blocks it has, not the MCU padding:
/// `blocks_w` of each row) from `coef` into `plane`, through `jpeg_idct_islow`, compiled for AVX2
/// where the CPU has it (integer arithmetic: the same result either way).
fn idct_rows(
    coef: &Coefficients,
    quant: &[u16; 64],
    blocks_w: usize,
    rows: std::ops::Range<usize>,
    plane: &mut Plane,
) {
    crate::simd::widest(InverseDct {
        coef,
        quant,
        blocks_w,
        rows,
        plane,
    });
}

struct InverseDct<'a> {
    coef: &'a Coefficients,
    quant: &'a [u16; 64],
    blocks_w: usize,
    rows: std::ops::Range<usize>,
    plane: &'a mut Plane,
}

impl crate::simd::Kernel for InverseDct<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, wide: bool) {
        let stride = self.plane.stride;
        let bw = self.coef.blocks_w;
        // The AVX2 form (with the table widened to 32 bits) where this copy is compiled for
        // it; the test per block is always predicted.
        #[cfg(target_arch = "x86_64")]
        let avx2 = pulp::core_arch::x86::Avx2::try_new()
            .filter(|_| wide)
            .map(|avx2| {
                let q: [[i32; 8]; 8] = std::array::from_fn(|k| {
                    std::array::from_fn(|c| i32::from(self.quant[k * 8 + c]))
                });
                (avx2, q)
            });
        #[cfg(not(target_arch = "x86_64"))]
        let _ = wide;
        for by in self.rows {
            let band = &mut self.plane.data[by * 8 * stride..(by + 1) * 8 * stride];
            let at = (by - self.coef.first_row) * bw * 64;
            let coefs = &self.coef.data[at..at + self.blocks_w * 64];
            for (bx, coef) in coefs.chunks_exact(64).enumerate() {
                let coef: &[i16; 64] = coef.try_into().expect("64 coefficients");
                let out = &mut band[bx * 8..];
                #[cfg(target_arch = "x86_64")]
                if let Some((avx2, quant32)) = &avx2 {
                    idct::idct_islow_avx2(*avx2, coef, quant32, out, stride);
                    continue;
                }
                idct::idct_islow(coef, self.quant, out, stride);
            }
        }
    }
}

/// The component's samples: made during the scan, or now from the whole-image coefficients.
fn plane_of(state: &mut ComponentState) -> Plane {
    if let Some(p) = state.plane.take() {
        return p;
    }
    let mut plane = Plane {
        data: vec![0; state.blocks_w * 8 * state.blocks_h * 8],
        stride: state.blocks_w * 8,
        width: state.width,
        height: state.height,
    };
    if !state.coefs.data.is_empty() {
        let quant = state.quant.unwrap_or([0; 64]);
        idct_rows(
            &state.coefs,
            &quant,
            state.blocks_w,
            0..state.blocks_h,
            &mut plane,
        );
    }
    plane
}

/// Rows of one component, upsampled to the image width.
struct Rows {
    plane: Plane,
    method: Method,
    buf: Vec<u8>,
    sums: Vec<u16>,
}

impl Rows {
    /// Output row `y` (the first `width` samples of the returned slice).
    #[inline(always)]
    fn row(&mut self, y: usize) -> &[u8] {
        if self.method == Method::Full {
            // Nothing to upsample: the plane's own row, not a copy of it.
            return self.plane.row(y);
        }
        upsample::row(&self.plane, self.method, y, &mut self.buf, &mut self.sums);
        &self.buf
    }
}

impl Decoded {
    fn size(&self) -> (usize, usize) {
        (self.info.frame.width, self.info.frame.height)
    }

    /// Component `c` inverse-transformed, ready to give upsampled rows.
    fn rows(&mut self, c: usize) -> Rows {
        let (w, _) = self.size();
        Rows {
            plane: plane_of(&mut self.comps[c]),
            method: self.methods[c],
            buf: vec![0u8; upsample::padded_width(w)],
            sums: Vec::with_capacity(w),
        }
    }

    fn gray(mut self, read: Read) -> Result<Gray, JpegError> {
        let (w, h) = self.size();
        let luminance_only = matches!(
            (self.info.color_space, read),
            (ColorSpace::Gray, _) | (ColorSpace::YCbCr, Read::Grayscale)
        );
        if luminance_only && self.methods[0] == Method::Full {
            // The luminance plane at full resolution is the output: its rows are moved into
            // place instead of copied into another frame-sized buffer (which would be one more
            // fresh allocation to fault in, and two copies of every row).
            let plane = plane_of(&mut self.comps[0]);
            if plane.width == w
                && plane.height == h
                && plane.stride >= w
                && plane.data.len() >= plane.stride * h
            {
                return Ok(Gray {
                    width: w,
                    height: h,
                    pixels: plane.into_rows(),
                });
            }
            self.comps[0].plane = Some(plane);
        }
        let mut pixels = vec![0u8; w * h];
        match (self.info.color_space, read) {
            (ColorSpace::Gray, _) | (ColorSpace::YCbCr, Read::Grayscale) => {
                // JCS_GRAYSCALE output (and gray → BGR → gray is the identity).
                let mut y0 = self.rows(0);
                for (y, row) in pixels.chunks_exact_mut(w).enumerate() {
                    row.copy_from_slice(&y0.row(y)[..w]);
                }
            }
            (ColorSpace::YCbCr, Read::Color) => {
                let (mut c0, mut c1, mut c2) = (self.rows(0), self.rows(1), self.rows(2));
                for (y, row) in pixels.chunks_exact_mut(w).enumerate() {
                    color::ycc_row_to_gray(&c0.row(y)[..w], &c1.row(y)[..w], &c2.row(y)[..w], row);
                }
            }
            (ColorSpace::Rgb, read) => {
                let (mut c0, mut c1, mut c2) = (self.rows(0), self.rows(1), self.rows(2));
                for (y, row) in pixels.chunks_exact_mut(w).enumerate() {
                    let (r, g, b) = (&c0.row(y)[..w], &c1.row(y)[..w], &c2.row(y)[..w]);
                    for (((o, &r), &g), &b) in row.iter_mut().zip(r).zip(g).zip(b) {
                        *o = match read {
                            Read::Grayscale => color::rgb_to_libjpeg_gray(r, g, b),
                            Read::Color => crate::preprocess::gray::gray_value(r, g, b),
                        };
                    }
                }
            }
            (ColorSpace::Cmyk | ColorSpace::Ycck, read) => {
                let ycck = self.info.color_space == ColorSpace::Ycck;
                let mut c: Vec<Rows> = (0..4).map(|i| self.rows(i)).collect();
                for (y, row) in pixels.chunks_exact_mut(w).enumerate() {
                    let planes: Vec<Vec<u8>> =
                        c.iter_mut().map(|r| r.row(y)[..w].to_vec()).collect();
                    for (x, o) in row.iter_mut().enumerate() {
                        let px = [planes[0][x], planes[1][x], planes[2][x], planes[3][x]];
                        let cmyk = if ycck {
                            color::ycck_to_cmyk(px[0], px[1], px[2], px[3])
                        } else {
                            px
                        };
                        *o = match read {
                            Read::Grayscale => color::opencv_cmyk_to_gray(cmyk),
                            Read::Color => {
                                let (r, g, b) = color::opencv_cmyk_to_rgb(cmyk);
                                crate::preprocess::gray::gray_value(r, g, b)
                            }
                        };
                    }
                }
            }
            (ColorSpace::Unknown, _) => {
                return Err(unsupported("a JPEG of 2 components (unknown colour space)"));
            }
        }
        Ok(Gray {
            width: w,
            height: h,
            pixels,
        })
    }

    fn bgr(mut self) -> Result<Vec<u8>, JpegError> {
        let (w, h) = self.size();
        let mut out = vec![0u8; 3 * w * h];
        match self.info.color_space {
            ColorSpace::Gray => {
                let mut c0 = self.rows(0);
                for (y, row) in out.chunks_exact_mut(3 * w).enumerate() {
                    for (o, &v) in row.chunks_exact_mut(3).zip(&c0.row(y)[..w]) {
                        o.fill(v);
                    }
                }
            }
            ColorSpace::YCbCr | ColorSpace::Rgb => {
                let ycc = self.info.color_space == ColorSpace::YCbCr;
                let (mut c0, mut c1, mut c2) = (self.rows(0), self.rows(1), self.rows(2));
                for (y, row) in out.chunks_exact_mut(3 * w).enumerate() {
                    let (a, b, c) = (&c0.row(y)[..w], &c1.row(y)[..w], &c2.row(y)[..w]);
                    if ycc {
                        color::ycc_row_to_bgr(a, b, c, row);
                    } else {
                        for (((o, &r), &g), &b) in row.chunks_exact_mut(3).zip(a).zip(b).zip(c) {
                            o.copy_from_slice(&[b, g, r]);
                        }
                    }
                }
            }
            ColorSpace::Cmyk | ColorSpace::Ycck => {
                let ycck = self.info.color_space == ColorSpace::Ycck;
                let mut c: Vec<Rows> = (0..4).map(|i| self.rows(i)).collect();
                for (y, row) in out.chunks_exact_mut(3 * w).enumerate() {
                    let planes: Vec<Vec<u8>> =
                        c.iter_mut().map(|r| r.row(y)[..w].to_vec()).collect();
                    for (x, o) in row.chunks_exact_mut(3).enumerate() {
                        let px = [planes[0][x], planes[1][x], planes[2][x], planes[3][x]];
                        let cmyk = if ycck {
                            color::ycck_to_cmyk(px[0], px[1], px[2], px[3])
                        } else {
                            px
                        };
                        let (r, g, b) = color::opencv_cmyk_to_rgb(cmyk);
                        o.copy_from_slice(&[b, g, r]);
                    }
                }
            }
            ColorSpace::Unknown => {
                return Err(unsupported("a JPEG of 2 components (unknown colour space)"));
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The luminance-only read with every scan decoded in full, as libjpeg decodes them.
    fn decode_luma_every_scan(data: &[u8]) -> Result<Gray, JpegError> {
        let mut decoder = Decoder::new(data, Want::Luma);
        decoder.skip_unneeded = false;
        decoder.run()?.gray(Read::Grayscale)
    }

    fn fixture(name: &str) -> Vec<u8> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/images/jpeg")
            .join(name);
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// Progressive and sequential, interleaved and not, with restart intervals, every sampling.
    const SEEDS: &[&str] = &[
        "cross_17x9_photo_q75_s422_rst1.jpg",
        "cross_17x9_noise_q90_s422_prog.jpg",
        "cross_33x31_photo_q90_s411_prog.jpg",
        "cross_33x31_photo_q95_s422_prog_rst2.jpg",
        "cross_33x31_mixed_q75_s420_prog.jpg",
        "cross_17x9_gradient_q90_s440_opt.jpg",
        "cross_33x31_checker1rc_q100_s420_rst1.jpg",
        "tiny_31x33_noise_q95_s411_prog.jpg",
    ];

    #[test]
    fn skipping_the_chroma_bits_changes_nothing_on_whole_files() {
        for name in SEEDS {
            let data = fixture(name);
            let skipped = decode_gray(&data, Read::Grayscale).expect(name);
            assert_eq!(
                skipped,
                decode_luma_every_scan(&data).expect(name),
                "{name}"
            );
        }
    }

    /// A luminance-only read keeps no coefficients of the chroma it skips (a progressive
    /// 1080p file's would be 2 MB more to allocate, and to fault in, for every read), and the
    /// full read keeps every component's.
    #[test]
    fn the_luminance_read_allocates_no_chroma_coefficients() {
        for name in SEEDS {
            let data = fixture(name);
            let luma = Decoder::new(&data, Want::Luma).run().expect(name);
            assert!(luma.comps.len() == 3, "{name}: a colour file");
            assert!(!luma.comps[0].coefs.data.is_empty(), "{name}");
            for c in &luma.comps[1..] {
                assert!(c.coefs.data.is_empty() && c.coefs.last.is_empty(), "{name}");
            }
            let all = Decoder::new(&data, Want::All).run().expect(name);
            assert!(all.comps.iter().all(|c| !c.coefs.data.is_empty()), "{name}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

        /// Damaged files too (bytes overwritten, markers destroyed or made, data cut): the
        /// skipped scans end where decoding them would, so the luminance is the same, and so is
        /// any error.
        #[test]
        fn skipping_the_chroma_bits_changes_nothing_on_damaged_files(
            seed in 0..SEEDS.len(),
            edits in prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..4), 1..6),
        ) {
            let mut data = fixture(SEEDS[seed]);
            for (i, v, kind) in edits {
                let i = i % data.len().max(1);
                match kind {
                    0 | 1 if i < data.len() => data[i] = v,
                    2 if i < data.len() => data[i] = 0xFF,
                    _ => data.truncate(i),
                }
            }
            let skipped = decode_gray(&data, Read::Grayscale);
            let full = decode_luma_every_scan(&data);
            prop_assert_eq!(skipped.map_err(|e| e.to_string()), full.map_err(|e| e.to_string()));
        }
    }
}
