//! JPEG marker segments (ITU-T T.81 annex B): the frame header, quantisation and Huffman tables,
//! restart interval, scan headers, and the colour-space hints (JFIF, Adobe) that decide, as
//! libjpeg-turbo's `default_decompress_parms` (jdapimin.c) does, how three components are read.

use super::JpegError;

/// Zig-zag position → natural (row-major) position of the 64 coefficients (T.81 figure A.6).
/// Entries past 63 are guards for corrupt spectral ranges (libjpeg's `jpeg_natural_order`
/// pads the same way), so a bad `Se` can never index out of the block.
pub(crate) const NATURAL_ORDER: [usize; 80] = [
    0, 1, 8, 16, 9, 2, 3, 10, 17, 24, 32, 25, 18, 11, 4, 5, 12, 19, 26, 33, 40, 48, 41, 34, 27, 20,
    13, 6, 7, 14, 21, 28, 35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51, 58, 59,
    52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63, 63,
    63, 63, 63, 63, 63, 63,
];

/// The frame's coding process, from its SOF marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Process {
    /// SOF0 / SOF1: sequential DCT, Huffman coding.
    Sequential,
    /// SOF2: progressive DCT, Huffman coding.
    Progressive,
}

/// One image component of the frame header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Component {
    /// Component identifier (1, 2, 3 for JFIF's Y, Cb, Cr).
    pub id: u8,
    /// Horizontal sampling factor, 1–4.
    pub h: usize,
    /// Vertical sampling factor, 1–4.
    pub v: usize,
    /// Quantisation table selector, 0–3.
    pub tq: usize,
}

/// The frame header (SOFn).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameHeader {
    /// Coding process.
    pub process: Process,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Components in frame order.
    pub components: Vec<Component>,
}

/// A Huffman table as transmitted (DHT): code counts per length 1–16 and the symbols.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HuffmanSpec {
    /// Number of codes of each length 1–16.
    pub counts: [u8; 16],
    /// Symbols in code order.
    pub symbols: Vec<u8>,
}

/// One component of a scan header (SOS).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanComponent {
    /// Index into [`FrameHeader::components`].
    pub index: usize,
    /// DC table selector.
    pub td: usize,
    /// AC table selector.
    pub ta: usize,
}

/// A scan header (SOS).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanHeader {
    /// Components in scan order.
    pub components: Vec<ScanComponent>,
    /// Start of spectral selection.
    pub ss: usize,
    /// End of spectral selection.
    pub se: usize,
    /// Successive approximation, high bit position.
    pub ah: u32,
    /// Successive approximation, low bit position.
    pub al: u32,
}

/// Big-endian 16-bit value at `pos`.
pub(crate) fn be16(data: &[u8], pos: usize) -> Result<usize, JpegError> {
    match data.get(pos..pos + 2) {
        Some(b) => Ok(usize::from(b[0]) << 8 | usize::from(b[1])),
        None => Err(JpegError::Truncated),
    }
}

/// The payload of the marker segment whose length field is at `pos`; returns it and the position
/// after it.
pub(crate) fn segment(data: &[u8], pos: usize) -> Result<(&[u8], usize), JpegError> {
    let len = be16(data, pos)?;
    if len < 2 {
        return Err(JpegError::Corrupt(format!(
            "marker segment length {len} at byte {pos}"
        )));
    }
    let end = pos + len;
    let payload = data.get(pos + 2..end).ok_or(JpegError::Truncated)?;
    Ok((payload, end))
}

/// Parses SOF0/1/2 (`marker` is the second marker byte).
pub(crate) fn parse_frame(marker: u8, p: &[u8]) -> Result<FrameHeader, JpegError> {
    let process = match marker {
        0xC0 | 0xC1 => Process::Sequential,
        0xC2 => Process::Progressive,
        _ => unreachable!("parse_frame called for SOF{:X}", marker & 0x0F),
    };
    if p.len() < 6 {
        return Err(JpegError::Corrupt("frame header too short".into()));
    }
    let precision = p[0];
    if precision != 8 {
        return Err(JpegError::Unsupported(format!(
            "{precision}-bit samples (only 8-bit JPEGs, as OpenCV's 8-bit imread reads them)"
        )));
    }
    let height = usize::from(p[1]) << 8 | usize::from(p[2]);
    let width = usize::from(p[3]) << 8 | usize::from(p[4]);
    let n = usize::from(p[5]);
    if width == 0 {
        return Err(JpegError::Corrupt("image width 0".into()));
    }
    if height == 0 {
        // A height of 0 defers it to a DNL marker after the first scan (T.81 B.2.5), which
        // libjpeg-turbo rejects as well ("Empty JPEG image (DNL not supported)").
        return Err(JpegError::Unsupported(
            "image height 0 (height given by a DNL marker)".into(),
        ));
    }
    if n == 0 || n > 4 {
        return Err(JpegError::Corrupt(format!("{n} components in the frame")));
    }
    if p.len() < 6 + 3 * n {
        return Err(JpegError::Corrupt("frame header too short".into()));
    }
    let mut components = Vec::with_capacity(n);
    for c in p[6..6 + 3 * n].chunks_exact(3) {
        let (h, v, tq) = (
            usize::from(c[1] >> 4),
            usize::from(c[1] & 15),
            usize::from(c[2]),
        );
        if !(1..=4).contains(&h) || !(1..=4).contains(&v) {
            return Err(JpegError::Corrupt(format!(
                "sampling factors {h}x{v} of component {}",
                c[0]
            )));
        }
        if tq > 3 {
            return Err(JpegError::Corrupt(format!("quantisation table {tq}")));
        }
        components.push(Component { id: c[0], h, v, tq });
    }
    Ok(FrameHeader {
        process,
        width,
        height,
        components,
    })
}

/// Parses a DQT segment into `tables` (natural order; 8- or 16-bit entries).
pub(crate) fn parse_dqt(
    mut p: &[u8],
    tables: &mut [Option<[u16; 64]>; 4],
) -> Result<(), JpegError> {
    while !p.is_empty() {
        let (pq, tq) = (p[0] >> 4, usize::from(p[0] & 15));
        if tq > 3 || pq > 1 {
            return Err(JpegError::Corrupt(format!(
                "quantisation table {tq} of precision {pq}"
            )));
        }
        let size = if pq == 0 { 64 } else { 128 };
        let body = p.get(1..1 + size).ok_or(JpegError::Truncated)?;
        let mut table = [0u16; 64];
        for (k, &nat) in NATURAL_ORDER.iter().take(64).enumerate() {
            table[nat] = if pq == 0 {
                u16::from(body[k])
            } else {
                u16::from(body[2 * k]) << 8 | u16::from(body[2 * k + 1])
            };
        }
        tables[tq] = Some(table);
        p = &p[1 + size..];
    }
    Ok(())
}

/// Parses a DHT segment; `dc[i]` / `ac[i]` receive the tables.
pub(crate) fn parse_dht(
    mut p: &[u8],
    dc: &mut [Option<HuffmanSpec>; 4],
    ac: &mut [Option<HuffmanSpec>; 4],
) -> Result<(), JpegError> {
    while !p.is_empty() {
        if p.len() < 17 {
            return Err(JpegError::Truncated);
        }
        let (tc, th) = (p[0] >> 4, usize::from(p[0] & 15));
        if tc > 1 || th > 3 {
            return Err(JpegError::Corrupt(format!(
                "Huffman table class {tc} id {th}"
            )));
        }
        let mut counts = [0u8; 16];
        counts.copy_from_slice(&p[1..17]);
        let total: usize = counts.iter().map(|&c| usize::from(c)).sum();
        if total > 256 {
            return Err(JpegError::Corrupt(
                "Huffman table with more than 256 codes".into(),
            ));
        }
        let symbols = p.get(17..17 + total).ok_or(JpegError::Truncated)?.to_vec();
        let spec = HuffmanSpec { counts, symbols };
        if tc == 0 {
            dc[th] = Some(spec);
        } else {
            ac[th] = Some(spec);
        }
        p = &p[17 + total..];
    }
    Ok(())
}

/// Parses an SOS segment against the frame.
pub(crate) fn parse_sos(p: &[u8], frame: &FrameHeader) -> Result<ScanHeader, JpegError> {
    let n = usize::from(*p.first().ok_or(JpegError::Truncated)?);
    if n == 0 || n > 4 || p.len() < 1 + 2 * n + 3 {
        return Err(JpegError::Corrupt(format!(
            "scan header with {n} components"
        )));
    }
    let mut components: Vec<ScanComponent> = Vec::with_capacity(n);
    for c in p[1..1 + 2 * n].chunks_exact(2) {
        let index = frame
            .components
            .iter()
            .position(|fc| fc.id == c[0])
            .ok_or_else(|| JpegError::Corrupt(format!("scan names unknown component {}", c[0])))?;
        if components.iter().any(|sc| sc.index == index) {
            return Err(JpegError::Corrupt(format!(
                "component {} twice in a scan",
                c[0]
            )));
        }
        let (td, ta) = (usize::from(c[1] >> 4), usize::from(c[1] & 15));
        if td > 3 || ta > 3 {
            return Err(JpegError::Corrupt(format!(
                "Huffman table selectors {td}/{ta}"
            )));
        }
        components.push(ScanComponent { index, td, ta });
    }
    let q = &p[1 + 2 * n..];
    let (ss, se, ah, al) = (
        usize::from(q[0]),
        usize::from(q[1]),
        u32::from(q[2] >> 4),
        u32::from(q[2] & 15),
    );
    let blocks_in_mcu: usize = if n == 1 {
        1
    } else {
        components
            .iter()
            .map(|sc| frame.components[sc.index].h * frame.components[sc.index].v)
            .sum()
    };
    if blocks_in_mcu > 10 {
        return Err(JpegError::Corrupt(format!(
            "{blocks_in_mcu} blocks in an MCU (at most 10)"
        )));
    }
    match frame.process {
        Process::Sequential => {
            // libjpeg-turbo ignores the spectral fields of sequential scans (it warns only).
            Ok(ScanHeader {
                components,
                ss: 0,
                se: 63,
                ah: 0,
                al: 0,
            })
        }
        Process::Progressive => {
            // The checks of libjpeg-turbo's start_pass_phuff_decoder (jdphuff.c).
            let bad = if ss == 0 {
                se != 0
            } else {
                se < ss || se > 63 || n != 1
            };
            if bad || ah > 13 || al > 13 {
                return Err(JpegError::Corrupt(format!(
                    "progressive scan parameters Ss={ss} Se={se} Ah={ah} Al={al}"
                )));
            }
            Ok(ScanHeader {
                components,
                ss,
                se,
                ah,
                al,
            })
        }
    }
}

/// How the components map to colour, decided as libjpeg-turbo's `default_decompress_parms`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorSpace {
    /// One component.
    Gray,
    /// Three components, YCbCr (JFIF, or the default).
    YCbCr,
    /// Three components stored as RGB (Adobe transform 0, or component ids 'R', 'G', 'B').
    Rgb,
    /// Four components stored as CMYK (Adobe transform 0, or no Adobe marker).
    Cmyk,
    /// Four components stored as YCCK (Adobe transform 2, or any other transform).
    Ycck,
    /// Two components: no colour space libjpeg knows (`JCS_UNKNOWN`).
    Unknown,
}

/// The colour space of a frame given the markers seen before it.
pub(crate) fn color_space(frame: &FrameHeader, jfif: bool, adobe: Option<u8>) -> ColorSpace {
    match frame.components.len() {
        1 => ColorSpace::Gray,
        3 => {
            let ids: Vec<u8> = frame.components.iter().map(|c| c.id).collect();
            if jfif {
                ColorSpace::YCbCr
            } else if let Some(transform) = adobe {
                if transform == 0 {
                    ColorSpace::Rgb
                } else {
                    ColorSpace::YCbCr
                }
            } else if ids == [b'R', b'G', b'B'] {
                ColorSpace::Rgb
            } else {
                ColorSpace::YCbCr
            }
        }
        4 => match adobe {
            Some(0) | None => ColorSpace::Cmyk,
            Some(_) => ColorSpace::Ycck,
        },
        _ => ColorSpace::Unknown,
    }
}
