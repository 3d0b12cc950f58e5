//! Plain 8-bit gray PNG files read directly: the chunks walked here, the zlib stream inflated by
//! `fdeflate` (the inflater the `png` crate uses) into the image's own buffer, the rows
//! unfiltered in place.
//!
//! Why: on the noisy 1080p bench frames the `png` crate's path spent about a fifth of the PNG
//! time in its row unfiltering (libpng, under OpenCV's `imwrite`, chose the Sub filter for every
//! row of those frames: a serial prefix sum in the crate), a few per cent of a whole detection
//! run (README, "Noisy frames"). Here Sub runs as a prefix sum over 16 bytes at a time (SSE2 on
//! x86-64); Average and Paeth (libpng's usual choice for smoother pictures), serial by nature,
//! run two rows at a time, the second a byte behind the first.
//!
//! The reader takes only the files it is sure of and gives `None` for anything else, which the
//! caller then hands to the `png` crate — so every error message, every unusual file and every
//! colour type stay the crate's. Taken: colour type 0 (gray), bit depth 8, no interlace;
//! chunks `IHDR`, `IDAT`… and `IEND`, and between them ancillary chunks that change no pixel
//! (`pHYs`, `gAMA`, `tEXt`, `iCCP` and the like, up to 1 MiB in all; see `is_inert_ancillary`) but not
//! between two `IDAT`s, nothing after `IEND`, every CRC right (the crate checks them too; it
//! would skip an ancillary chunk with a wrong one, this reader declines it); one zlib stream
//! giving exactly `(width + 1) · height` bytes and ending with the last `IDAT` (bytes after its
//! end are declined, but for the few the inflater has already read ahead, which the crate
//! ignores too); filter types 0–4. The Adler-32 of the stream is not
//! checked, as the crate does not check it by default. Pixels: the PNG specification (ISO/IEC
//! 15948, clause 9, "Filtering"), filters None, Sub, Up, Average and Paeth for one byte per
//! pixel; the tests compare every case with the crate's output.

use image::GrayImage;

/// The largest image this reader takes (bytes of the decoded frame); larger ones go to the
/// crate, whose allocation limit (`image`'s default 512 MiB) then decides.
const MAX_PIXELS: usize = 256 << 20;

/// Bytes of output room past the image (see `decode`).
const OUTPUT_SLACK: usize = 64;

const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n'];

/// Most bytes of ancillary chunks taken (the crate keeps text and EXIF chunks in memory under
/// its allocation limit; far below it, that limit cannot decide anything).
const MAX_ANCILLARY_BYTES: usize = 1 << 20;

/// Most bytes of one `iCCP` chunk taken. The crate inflates the first profile with its
/// allocation limit (`image`'s default 512 MiB) as the bound and counts the profile against
/// that limit; a deflate stream expands at most 1032-fold (a 258-byte match in two bits), so a
/// profile from 256 KiB (at most 264 MiB) leaves the limit room for everything else the crate
/// allocates, and the limit cannot decide anything.
const MAX_ICCP_BYTES: usize = 256 << 10;

/// Whether `kind` is an ancillary chunk that changes no pixel of an 8-bit gray image in the
/// `png` crate's read, and that the crate reads or skips without failing whatever it holds:
/// ancillary (bit 5 of the first byte: lower case), four letters, and none of
///
/// * `tRNS` (the crate then expands the image to gray + alpha),
/// * `acTL`, `fcTL`, `fdAT` (an animation: the crate checks its sequence).
///
/// Everything else the crate parses or skips and, when a chunk's contents are malformed or in
/// the wrong place, ignores (`StreamingDecoder::parse_chunk`: "benign errors in auxiliary
/// chunks"). The compressed ones among them: `zTXt` and `iTXt` are kept compressed (their raw
/// bytes counted against the allocation limit, as `tEXt`'s are: within [`MAX_ANCILLARY_BYTES`]
/// that limit cannot decide anything); the first `iCCP` before the data is inflated, its errors
/// ignored, the profile counted against the limit, so one chunk is taken only up to
/// [`MAX_ICCP_BYTES`]. OpenCV's libpng read does not change an 8-bit gray image for any of them
/// either: `gAMA`/`sRGB`/`iCCP` matter only to its colour-to-gray conversion (libpng reports a
/// malformed profile or text chunk as a benign error: a warning), `sBIT` only with
/// `png_set_shift`, which OpenCV does not ask for. What such files usually carry: `pHYs`
/// (ffmpeg, GIMP), `gAMA`, `cHRM`, `sRGB`, `bKGD`, `tIME`, `tEXt`, and `iCCP` (Photoshop, GIMP
/// with colour management).
fn is_inert_ancillary(kind: &[u8; 4]) -> bool {
    kind.iter().all(u8::is_ascii_alphabetic)
        && kind[0].is_ascii_lowercase()
        && !matches!(kind, b"tRNS" | b"acTL" | b"fcTL" | b"fdAT")
}

/// One chunk: its type and data, the CRC checked.
fn chunk(bytes: &[u8], pos: usize) -> Option<([u8; 4], &[u8], usize)> {
    let len = u32::from_be_bytes(*bytes.get(pos..)?.first_chunk::<4>()?) as usize;
    let end = pos.checked_add(12)?.checked_add(len)?;
    let all = bytes.get(pos..end)?;
    let (kind_and_data, crc) = all[4..].split_at(len + 4);
    if crc32fast::hash(kind_and_data) != u32::from_be_bytes(crc.try_into().ok()?) {
        return None;
    }
    let kind = *kind_and_data.first_chunk::<4>()?;
    Some((kind, &kind_and_data[4..], end))
}

/// The image of a plain 8-bit gray PNG, or `None` for any file this reader does not take (see
/// the module's documentation); never a different image than the `png` crate's (which refuses
/// one kind of file that this reader and OpenCV read: a malformed `cICP` chunk before the data,
/// see [`png_benign`](super::png_benign), where the crate's path reads such files too).
pub(crate) fn decode(bytes: &[u8]) -> Option<GrayImage> {
    if bytes.get(..8)? != SIGNATURE {
        return None;
    }
    let (kind, ihdr, mut pos) = chunk(bytes, 8)?;
    if &kind != b"IHDR" || ihdr.len() != 13 {
        return None;
    }
    let w = u32::from_be_bytes(ihdr[0..4].try_into().ok()?);
    let h = u32::from_be_bytes(ihdr[4..8].try_into().ok()?);
    // Depth 8, gray, compression 0, filter method 0, no interlace.
    if ihdr[8..13] != [8, 0, 0, 0, 0] || w == 0 || h == 0 || w > i32::MAX as u32 {
        return None;
    }
    let (wu, hu) = (w as usize, h as usize);
    let pixels = wu.checked_mul(hu).filter(|&n| n <= MAX_PIXELS)?;
    let filtered_len = pixels.checked_add(hu)?;

    // Inflated rows, each its filter byte and `w` bytes; unfiltered in place to `w` bytes a row.
    // Room for a few bytes more than the image: the inflater reads a stream's end (its last
    // block's end code) only with room to write, and a stream that gives more is declined below.
    let mut buf = vec![0u8; filtered_len.checked_add(OUTPUT_SLACK)?];
    let mut inflater = fdeflate::Decompressor::new();
    inflater.ignore_adler32();
    let mut written = 0usize;
    let mut seen_idat = false;
    // A chunk other than IDAT came after the data: no more data may follow.
    let mut idat_closed = false;
    let mut ancillary_bytes = 0usize;
    loop {
        let (kind, data, next) = chunk(bytes, pos)?;
        pos = next;
        match &kind {
            b"IDAT" => {
                if idat_closed {
                    return None;
                }
                seen_idat = true;
                // The stream must end with the last IDAT: no data after its end.
                if inflater.is_done() && !data.is_empty() {
                    return None;
                }
                let mut used = 0usize;
                while used < data.len() {
                    let (consumed, produced) = inflater
                        .read(&data[used..], &mut buf, written, false)
                        .ok()?;
                    used += consumed;
                    written += produced;
                    if inflater.is_done() {
                        if used != data.len() {
                            return None;
                        }
                    } else if consumed == 0 && produced == 0 {
                        // The output is full and the stream goes on: more data than the image.
                        return None;
                    }
                }
            }
            b"IEND" if seen_idat => break,
            k if is_inert_ancillary(k) => {
                if k == b"iCCP" && data.len() > MAX_ICCP_BYTES {
                    return None;
                }
                ancillary_bytes += data.len();
                if ancillary_bytes > MAX_ANCILLARY_BYTES {
                    return None;
                }
                idat_closed = seen_idat;
            }
            _ => return None,
        }
    }
    if pos != bytes.len() {
        return None;
    }
    if !inflater.is_done() {
        // Symbols still in the inflater's bit buffer, given with the end of input.
        let (_, produced) = inflater.read(&[], &mut buf, written, true).ok()?;
        written += produced;
    }
    if !inflater.is_done() || written != filtered_len {
        return None;
    }
    unfilter_rows(&mut buf, wu, hu)?;
    buf.truncate(pixels);
    GrayImage::from_raw(w, h, buf)
}

/// Unfilters the `h` rows of `w` bytes in `buf` (each after its filter byte) and packs them to
/// the front: row `r` moves from `r·(w + 1) + 1` to `r·w`. `None` for a filter type above 4.
///
/// Average and Paeth are serial along a row (each byte's prediction needs the byte just
/// decoded), a few cycles of latency per byte. Two consecutive rows of those types are decoded
/// together, the second one byte behind the first ([`unfilter_row_pair`]): two independent
/// chains that the CPU runs side by side.
fn unfilter_rows(buf: &mut [u8], w: usize, h: usize) -> Option<()> {
    let (mut raw, mut raw_next) = (vec![0u8; w], vec![0u8; w]);
    let mut r = 0;
    while r < h {
        let (done, rest) = buf.split_at_mut(r * w);
        // Read the row before writing: its output starts `r + 1` bytes before it.
        let filter = rest[r];
        raw.copy_from_slice(&rest[r + 1..r + 1 + w]);
        let prev = (r > 0).then(|| &done[(r - 1) * w..]);
        // The next row's filter byte lies at (r + 1)·(w + 1) in `buf`, after this row's output.
        let next_filter = (r + 1 < h).then(|| rest[(r + 1) * (w + 1) - r * w]);
        if let (Some(prev), Some(f2 @ (3 | 4))) = (prev, next_filter)
            && matches!(filter, 3 | 4)
        {
            let start = (r + 1) * (w + 1) + 1 - r * w;
            raw_next.copy_from_slice(&rest[start..start + w]);
            let (out, out_next) = rest.split_at_mut(w);
            let out_next = &mut out_next[..w];
            match (filter, f2) {
                (3, 3) => unfilter_row_pair::<3, 3>(&raw, &raw_next, prev, out, out_next),
                (3, _) => unfilter_row_pair::<3, 4>(&raw, &raw_next, prev, out, out_next),
                (_, 3) => unfilter_row_pair::<4, 3>(&raw, &raw_next, prev, out, out_next),
                _ => unfilter_row_pair::<4, 4>(&raw, &raw_next, prev, out, out_next),
            }
            r += 2;
            continue;
        }
        let out = &mut rest[..w];
        match (filter, prev) {
            (0, _) => out.copy_from_slice(&raw),
            (1, _) => unfilter_sub(&raw, out),
            // Up, Average and Paeth of the first row: the row above is zero.
            (2, None) => out.copy_from_slice(&raw),
            (2, Some(prev)) => {
                for ((o, &x), &b) in out.iter_mut().zip(&raw).zip(prev) {
                    *o = x.wrapping_add(b);
                }
            }
            (3, None) => {
                let mut a = 0u8;
                for (o, &x) in out.iter_mut().zip(&raw) {
                    a = x.wrapping_add(a >> 1);
                    *o = a;
                }
            }
            (3 | 4, Some(prev)) => unfilter_row_serial(filter, &raw, prev, out),
            (4, None) => unfilter_sub(&raw, out),
            _ => return None,
        }
        r += 1;
    }
    Some(())
}

/// The prediction of filter type `F` (3 Average, 4 Paeth) from left `a`, above `b` and upper
/// left `c`.
#[inline(always)]
fn predict<const F: u8>(a: u8, b: u8, c: u8) -> u8 {
    if F == 3 {
        ((u16::from(a) + u16::from(b)) >> 1) as u8
    } else {
        paeth(a, b, c)
    }
}

/// One Average or Paeth row under the row `prev`.
fn unfilter_row_serial(filter: u8, raw: &[u8], prev: &[u8], out: &mut [u8]) {
    #[inline(always)]
    fn row<const F: u8>(raw: &[u8], prev: &[u8], out: &mut [u8]) {
        let (mut a, mut c) = (0u8, 0u8);
        for ((o, &x), &b) in out.iter_mut().zip(raw).zip(prev) {
            a = x.wrapping_add(predict::<F>(a, b, c));
            c = b;
            *o = a;
        }
    }
    if filter == 3 {
        row::<3>(raw, prev, out)
    } else {
        row::<4>(raw, prev, out)
    }
}

/// Two consecutive rows of types `F1` and `F2` (Average or Paeth) under the row `prev`: byte
/// `i` of the first and byte `i − 1` of the second in one step. The second row's "above" is the
/// first row's byte decoded one step earlier, still in a register.
#[inline(always)]
fn unfilter_row_pair<const F1: u8, const F2: u8>(
    raw1: &[u8],
    raw2: &[u8],
    prev: &[u8],
    out1: &mut [u8],
    out2: &mut [u8],
) {
    let w = out1.len();
    let (raw1, raw2, prev, out2) = (&raw1[..w], &raw2[..w], &prev[..w], &mut out2[..w]);
    // Byte 0 of the first row: no left or upper-left neighbour.
    let (mut a1, mut c1) = (raw1[0].wrapping_add(predict::<F1>(0, prev[0], 0)), prev[0]);
    out1[0] = a1;
    let (mut a2, mut c2) = (0u8, 0u8);
    for i in 1..w {
        let b2 = a1;
        a2 = raw2[i - 1].wrapping_add(predict::<F2>(a2, b2, c2));
        c2 = b2;
        out2[i - 1] = a2;
        let b1 = prev[i];
        a1 = raw1[i].wrapping_add(predict::<F1>(a1, b1, c1));
        c1 = b1;
        out1[i] = a1;
    }
    out2[w - 1] = raw2[w - 1].wrapping_add(predict::<F2>(a2, a1, c2));
}

/// The Paeth predictor (ISO/IEC 15948, 9.4): of left `a`, above `b` and upper left `c`, the one nearest
/// to `p = a + b − c`, ties to `a`, then `b`.
///
/// Computed as `hi` if `t ≤ lo`, `lo` if `t ≥ hi`, else `c`, with `lo, hi = min, max(a, b)` and
/// `t = 3c − a − b`, where the left neighbour `a` (the byte just decoded) enters only through
/// one sum and one min/max: a short dependency from byte to byte, and no branch. Why it is the
/// same: with `d₁ = hi − c` and `d₂ = c − lo` (the distances of `p` to `lo` and `hi`), `c` is
/// at `|d₁ − d₂|` from `p` and is chosen iff that is below both, i.e. `max(d₁, d₂) < 2·min(d₁,
/// d₂)`; otherwise the nearer of `lo` and `hi` (never a tie between them then, but when
/// `a = b`). For `c ≥ (lo + hi)/2` (`t ≥ c`) the condition reads `t < hi`, else `lo`; for
/// `c` below it, `t > lo`, else `hi`; and `t ≤ lo` cannot hold in the upper case nor `t ≥ hi`
/// in the lower one unless `a = b = c`. The test compares it with the specification's form on
/// every input.
#[inline(always)]
fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let (lo, hi) = (a.min(b), a.max(b));
    let t = 3 * i16::from(c) - i16::from(a) - i16::from(b);
    if t <= i16::from(lo) {
        hi
    } else if t >= i16::from(hi) {
        lo
    } else {
        c
    }
}

/// Sub for one byte per pixel: `out[i] = raw[i] + out[i − 1]` (mod 256), a prefix sum.
#[inline]
fn unfilter_sub(raw: &[u8], out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    if let Some(sse2) = pulp::core_arch::x86::Sse2::try_new() {
        return unfilter_sub_sse2(sse2, raw, out);
    }
    unfilter_sub_scalar(raw, out, 0);
}

/// The prefix sum one byte at a time, starting from `acc`.
#[inline(always)]
fn unfilter_sub_scalar(raw: &[u8], out: &mut [u8], mut acc: u8) {
    for (o, &x) in out.iter_mut().zip(raw) {
        acc = acc.wrapping_add(x);
        *o = acc;
    }
}

/// The prefix sum sixteen bytes at a time: within a block by four shifted adds (by 1, 2, 4 and
/// 8 bytes; `paddb` wraps per byte as the filter does), plus the sum of everything before the
/// block, kept in every byte of `carry`. The carry's update needs only the block's own last
/// byte, so the blocks depend on each other through one add.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn unfilter_sub_sse2(sse2: pulp::core_arch::x86::Sse2, raw: &[u8], out: &mut [u8]) {
    use core::arch::x86_64::__m128i;
    let mut carry: __m128i = pulp::cast([0u8; 16]);
    let blocks = raw.len() / 16;
    for (o, x) in out.chunks_exact_mut(16).zip(raw.chunks_exact(16)) {
        let x: [u8; 16] = x.try_into().expect("16-byte block");
        let mut v: __m128i = pulp::cast(x);
        v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<1>(v));
        v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<2>(v));
        v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<4>(v));
        v = sse2._mm_add_epi8(v, sse2._mm_slli_si128::<8>(v));
        let sums: [u8; 16] = pulp::cast(sse2._mm_add_epi8(v, carry));
        o.copy_from_slice(&sums);
        // The block's total in every byte: byte 15 moved to byte 0, then spread.
        let last = sse2._mm_srli_si128::<15>(v);
        let last = sse2._mm_unpacklo_epi8(last, last);
        let last = sse2._mm_unpacklo_epi16(last, last);
        carry = sse2._mm_add_epi8(carry, sse2._mm_shuffle_epi32::<0>(last));
    }
    let acc = pulp::cast::<__m128i, [u8; 16]>(carry)[0];
    unfilter_sub_scalar(&raw[blocks * 16..], &mut out[blocks * 16..], acc);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::png_benign::crate_refuses_cicp;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::{ExtendedColorType, ImageEncoder};

    /// Deterministic bytes (splitmix64).
    fn noise(seed: u64, n: usize) -> Vec<u8> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                (z ^ (z >> 31)) as u8
            })
            .collect()
    }

    /// The `png` crate's reading of `bytes` (what the caller falls back to).
    fn crate_read(bytes: &[u8]) -> Option<Vec<u8>> {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png).ok()?;
        Some(img.into_luma8().into_raw())
    }

    /// An 8-bit gray PNG of `pixels`, written by the png crate (through image) with `filter`.
    fn encode(w: u32, h: u32, pixels: &[u8], filter: FilterType) -> Vec<u8> {
        let mut out = Vec::new();
        PngEncoder::new_with_quality(&mut out, CompressionType::Default, filter)
            .write_image(pixels, w, h, ExtendedColorType::L8)
            .unwrap();
        out
    }

    /// The chunks of a PNG (type and data).
    fn chunks(bytes: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
        let mut out = Vec::new();
        let mut pos = 8;
        while let Some((kind, data, next)) = chunk(bytes, pos) {
            out.push((kind, data.to_vec()));
            pos = next;
        }
        out
    }

    /// A PNG of these chunks (lengths and CRCs computed).
    fn assemble(chunks: &[([u8; 4], Vec<u8>)]) -> Vec<u8> {
        let mut out = SIGNATURE.to_vec();
        for (kind, data) in chunks {
            out.extend_from_slice(&(data.len() as u32).to_be_bytes());
            let start = out.len();
            out.extend_from_slice(kind);
            out.extend_from_slice(data);
            let crc = crc32fast::hash(&out[start..]);
            out.extend_from_slice(&crc.to_be_bytes());
        }
        out
    }

    /// The zlib stream of a PNG (its IDAT chunks' data).
    fn stream(bytes: &[u8]) -> Vec<u8> {
        chunks(bytes)
            .into_iter()
            .filter(|(k, _)| k == b"IDAT")
            .flat_map(|(_, d)| d)
            .collect()
    }

    /// Smooth rows with noise, so that every filter type wins somewhere under the adaptive
    /// choice.
    fn picture(w: u32, h: u32, seed: u64) -> Vec<u8> {
        let n = noise(seed, (w * h) as usize);
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                ((x * 3 + y * 5) as u8).wrapping_add(n[i as usize] % 9)
            })
            .collect()
    }

    const FILTERS: [FilterType; 6] = [
        FilterType::Adaptive,
        FilterType::NoFilter,
        FilterType::Sub,
        FilterType::Up,
        FilterType::Avg,
        FilterType::Paeth,
    ];

    #[test]
    fn every_filter_and_width_gives_the_crates_pixels() {
        // Widths around Sub's 16-byte blocks, and a tall one-column image.
        let sizes = [
            (1, 1),
            (1, 40),
            (15, 3),
            (16, 4),
            (17, 5),
            (33, 7),
            (64, 9),
            (250, 31),
        ];
        for (k, &(w, h)) in sizes.iter().enumerate() {
            let pixels = picture(w, h, k as u64);
            for f in FILTERS {
                let bytes = encode(w, h, &pixels, f);
                let img = decode(&bytes).unwrap_or_else(|| panic!("{w}×{h} {f:?} not taken"));
                assert_eq!(img.dimensions(), (w, h));
                assert_eq!(img.as_raw(), &pixels, "{w}×{h} {f:?}");
                assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]));
            }
        }
    }

    /// The Paeth predictor as the specification writes it (ISO/IEC 15948, 9.4): the nearest of
    /// `a`, `b`, `c` to `a + b − c`, ties to `a`, then `b`.
    fn spec_paeth(a: u8, b: u8, c: u8) -> u8 {
        let p = i16::from(a) + i16::from(b) - i16::from(c);
        let (pa, pb, pc) = (
            (p - i16::from(a)).abs(),
            (p - i16::from(b)).abs(),
            (p - i16::from(c)).abs(),
        );
        if pa <= pb && pa <= pc {
            a
        } else if pb <= pc {
            b
        } else {
            c
        }
    }

    /// `pixels` filtered with `types[r]` for row `r` (ISO/IEC 15948, 9.2, one byte per pixel): the
    /// encoder's side, written independently of the reader's.
    fn filter_rows(pixels: &[u8], w: usize, types: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        for (r, row) in pixels.chunks_exact(w).enumerate() {
            let above = |i: usize| if r == 0 { 0 } else { pixels[(r - 1) * w + i] };
            out.push(types[r]);
            for i in 0..w {
                let a = if i == 0 { 0 } else { row[i - 1] };
                let (b, c) = (above(i), if i == 0 { 0 } else { above(i - 1) });
                let predicted = match types[r] {
                    0 => 0,
                    1 => a,
                    2 => b,
                    3 => ((u16::from(a) + u16::from(b)) / 2) as u8,
                    _ => spec_paeth(a, b, c),
                };
                out.push(row[i].wrapping_sub(predicted));
            }
        }
        out
    }

    /// The IHDR chunk of a `w × h` 8-bit gray image.
    fn ihdr(w: u32, h: u32) -> ([u8; 4], Vec<u8>) {
        let mut data = w.to_be_bytes().to_vec();
        data.extend_from_slice(&h.to_be_bytes());
        data.extend_from_slice(&[8, 0, 0, 0, 0]);
        (*b"IHDR", data)
    }

    #[test]
    fn rows_of_mixed_filter_types() {
        // Every filter type after every other, random pixels, widths around Sub's blocks.
        for (k, &(w, h)) in [(1u32, 30u32), (16, 40), (31, 50), (100, 60)]
            .iter()
            .enumerate()
        {
            let pixels = noise(100 + k as u64, (w * h) as usize);
            let types: Vec<u8> = noise(200 + k as u64, h as usize)
                .iter()
                .map(|t| t % 5)
                .collect();
            assert!((0..5).all(|t| types.contains(&t)));
            let rows = filter_rows(&pixels, w as usize, &types);
            let bytes = assemble(&[
                ihdr(w, h),
                (*b"IDAT", stored_zlib(&rows)),
                (*b"IEND", vec![]),
            ]);
            assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]), "{w}×{h}");
            assert_eq!(decode(&bytes).unwrap().as_raw(), &pixels, "{w}×{h}");
        }
    }

    #[test]
    fn sse2_and_scalar_sub_agree() {
        for n in [0, 1, 15, 16, 17, 31, 32, 100, 1920] {
            let raw = noise(n as u64, n);
            let (mut a, mut b) = (vec![0u8; n], vec![0u8; n]);
            unfilter_sub(&raw, &mut a);
            unfilter_sub_scalar(&raw, &mut b, 0);
            assert_eq!(a, b, "{n}");
        }
    }

    #[test]
    fn paeth_equals_the_specifications_form_everywhere() {
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                for c in 0..=255u8 {
                    assert_eq!(paeth(a, b, c), spec_paeth(a, b, c), "{a} {b} {c}");
                }
            }
        }
    }

    #[test]
    fn paeth_prefers_left_then_above_on_ties() {
        // p = a + b − c; the nearest of a, b, c to p.
        assert_eq!(paeth(20, 30, 40), 20); // p 10: distances 10, 20, 30
        assert_eq!(paeth(20, 30, 10), 30); // p 40: 20, 10, 30
        assert_eq!(paeth(20, 30, 25), 25); // p 25: 5, 5, 0
        assert_eq!(paeth(0, 30, 20), 0); // p 10: 10, 20, 10 (left over upper left)
        assert_eq!(paeth(30, 0, 20), 0); // p 10: 20, 10, 10 (above over upper left)
        assert_eq!(paeth(255, 255, 0), 255); // p 510, no wrap inside the predictor
    }

    #[test]
    fn anything_unusual_is_left_to_the_crate() {
        let (w, h) = (40u32, 12u32);
        let pixels = picture(w, h, 3);
        let good = encode(w, h, &pixels, FilterType::Adaptive);
        assert_eq!(decode(&good).unwrap().as_raw(), &pixels);
        // Every single-bit corruption and every truncation: declined (the CRCs catch the flips).
        for i in 0..good.len() {
            for flip in [0x01u8, 0x80] {
                let mut bad = good.clone();
                bad[i] ^= flip;
                assert!(decode(&bad).is_none(), "byte {i} ^ {flip:#x}");
            }
            assert!(decode(&good[..i]).is_none(), "truncated to {i}");
        }
        let mut longer = good.clone();
        longer.push(0);
        assert!(decode(&longer).is_none());

        let parts = chunks(&good);
        let (ihdr, idat, iend) = (&parts[0], &parts[1], &parts[parts.len() - 1]);
        assert_eq!(assemble(&parts), good);
        // Ancillary chunks that change no pixel, before and after the data (malformed or
        // misplaced ones too: the crate ignores them): taken, the crate's image.
        let phys = (*b"pHYs", vec![0, 0, 3, 232, 0, 0, 3, 232, 1]);
        let text = (*b"tEXt", b"Comment\0seamark".to_vec());
        let short_gama = (*b"gAMA", vec![0, 1]);
        let private = (*b"prVt", vec![7; 300]);
        // Compressed chunks, well formed and not: a profile (keyword, method 0, zlib), two of
        // them (the crate parses the first only), one that does not inflate, compressed text.
        let zlib = |data: &[u8]| fdeflate::compress_to_vec(data);
        let profile = [b"gray\0\0".to_vec(), zlib(&[0x5A; 560])].concat();
        let iccp = (*b"iCCP", profile.clone());
        let iccp_bad = (*b"iCCP", b"bad\0\0\x78\x9c\xff\xff".to_vec());
        let ztxt = (
            *b"zTXt",
            [b"Comment\0\0".to_vec(), zlib(b"seamark")].concat(),
        );
        let ztxt_bad = (*b"zTXt", b"Comment\0\x01\x00".to_vec());
        let itxt = (
            *b"iTXt",
            [b"Comment\0\x01\0en\0Kommentar\0".to_vec(), zlib(b"seamark")].concat(),
        );
        let itxt_plain = (*b"iTXt", b"Comment\0\0\0\0\0\xff\xfe".to_vec());
        for extra in [
            vec![phys.clone()],
            vec![text.clone(), short_gama.clone(), private.clone()],
            vec![iccp.clone(), ztxt.clone(), itxt.clone()],
            vec![iccp.clone(), iccp.clone(), iccp_bad.clone()],
            vec![iccp_bad.clone(), ztxt_bad.clone(), itxt_plain.clone()],
        ] {
            for after in [false, true] {
                let mut parts = vec![ihdr.clone()];
                if !after {
                    parts.extend(extra.iter().cloned());
                }
                parts.push(idat.clone());
                if after {
                    parts.extend(extra.iter().cloned());
                }
                parts.push(iend.clone());
                let bytes = assemble(&parts);
                assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]));
                let img = decode(&bytes).unwrap_or_else(|| panic!("{extra:?} after: {after}"));
                assert_eq!(img.as_raw(), &pixels);
            }
        }
        let split = idat.1.len() / 2;
        let (first, second) = (
            (idat.0, idat.1[..split].to_vec()),
            (idat.0, idat.1[split..].to_vec()),
        );
        // Declined: a chunk between two IDATs; chunks that change the image or that the crate
        // may refuse (tRNS, an animation's), unknown critical chunks, types that
        // are not four letters, a wrong CRC in an ancillary chunk, more than 1 MiB of them.
        let declined = |parts: &[([u8; 4], Vec<u8>)], what: &str| {
            assert!(decode(&assemble(parts)).is_none(), "{what}");
        };
        declined(
            &[
                ihdr.clone(),
                first.clone(),
                phys.clone(),
                second.clone(),
                iend.clone(),
            ],
            "pHYs between IDATs",
        );
        for kind in [
            *b"tRNS", *b"acTL", *b"fcTL", *b"fdAT", *b"PLTE", *b"ABCD", *b"a1cd", *b"ab d",
        ] {
            declined(
                &[
                    ihdr.clone(),
                    (kind, vec![0, 0, 1, 0]),
                    idat.clone(),
                    iend.clone(),
                ],
                &String::from_utf8_lossy(&kind),
            );
        }
        let mut bad_crc = assemble(&[ihdr.clone(), phys.clone(), idat.clone(), iend.clone()]);
        let crc_at = 8 + 25 + 8 + phys.1.len();
        bad_crc[crc_at] ^= 1;
        assert!(decode(&bad_crc).is_none());
        assert_eq!(crate_read(&bad_crc).as_deref(), Some(&pixels[..]));
        let big = (*b"tEXt", vec![b'a'; MAX_ANCILLARY_BYTES / 2 + 1]);
        declined(
            &[
                ihdr.clone(),
                big.clone(),
                big.clone(),
                idat.clone(),
                iend.clone(),
            ],
            "over 1 MiB of ancillary chunks",
        );
        let img = decode(&assemble(&[ihdr.clone(), big, idat.clone(), iend.clone()]));
        assert_eq!(img.map(|i| i.into_raw()), Some(pixels.clone()));
        // A malformed cICP before the data: the crate refuses the file, OpenCV reads it
        // (`io::png_benign`), and so does this reader.
        let bad_cicp = (*b"cICP", vec![1, 13, 1, 5]);
        let bytes = assemble(&[ihdr.clone(), bad_cicp.clone(), idat.clone(), iend.clone()]);
        assert!(crate_refuses_cicp(&bytes));
        assert!(crate_read(&bytes).is_none());
        assert_eq!(decode(&bytes).map(|i| i.into_raw()), Some(pixels.clone()));
        // After the data the crate ignores it (out of place: a benign error).
        let bytes = assemble(&[ihdr.clone(), idat.clone(), bad_cicp, iend.clone()]);
        assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]));
        // A profile chunk over 256 KiB: declined (the crate could inflate it to most of its
        // allocation limit); one of exactly 256 KiB taken.
        for (len, taken) in [(MAX_ICCP_BYTES, true), (MAX_ICCP_BYTES + 1, false)] {
            let mut data = profile.clone();
            data.resize(len, 0);
            let bytes = assemble(&[ihdr.clone(), (*b"iCCP", data), idat.clone(), iend.clone()]);
            assert_eq!(decode(&bytes).is_some(), taken, "iCCP of {len} bytes");
        }
        // Other colour types, depths and interlacing: declined.
        for (byte, value) in [(8, 16u8), (9, 4), (9, 2), (12, 1)] {
            let mut header = ihdr.clone();
            header.1[byte] = value;
            assert!(decode(&assemble(&[header, idat.clone(), iend.clone()])).is_none());
        }
        // No IEND, no IDAT, an empty IDAT between data (fine), data after the stream's end.
        assert!(decode(&assemble(&[ihdr.clone(), idat.clone()])).is_none());
        assert!(decode(&assemble(&[ihdr.clone(), iend.clone()])).is_none());
        let empty = ([b'I', b'D', b'A', b'T'], Vec::new());
        let halves = [ihdr.clone(), first, empty.clone(), second, iend.clone()];
        assert_eq!(decode(&assemble(&halves)).unwrap().as_raw(), &pixels);
        // Bytes after the stream's end: the crate ignores them; this reader declines them or,
        // where the inflater has already read them ahead, gives the crate's image.
        for n in [1, 4, 9, 100] {
            let mut trailing = idat.clone();
            trailing.1.extend(std::iter::repeat_n(0x55, n));
            let bytes = assemble(&[ihdr.clone(), trailing, iend.clone()]);
            assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]));
            if let Some(img) = decode(&bytes) {
                assert_eq!(img.as_raw(), &pixels);
            }
        }
        let extra = ([b'I', b'D', b'A', b'T'], vec![0]);
        assert!(
            decode(&assemble(&[
                ihdr.clone(),
                idat.clone(),
                extra,
                iend.clone()
            ]))
            .is_none()
        );
        // A stream of one row too few, or one too many: declined, as the crate refuses the first.
        for rows in [h - 1, h + 1] {
            let other = encode(w, rows, &picture(w, rows, 3), FilterType::Sub);
            let mut parts = chunks(&other);
            parts[0] = ihdr.clone();
            let bytes = assemble(&parts);
            assert!(decode(&bytes).is_none(), "{rows} rows");
            if rows < h {
                assert!(crate_read(&bytes).is_none());
            }
        }
        // A filter type above 4: declined.
        let mut rows = fdeflate::decompress_to_vec(&stream(&good)).unwrap();
        rows[(w as usize + 1) * 5] = 5;
        let restream = stored_zlib(&rows);
        assert!(
            decode(&assemble(&[
                ihdr.clone(),
                ([b'I', b'D', b'A', b'T'], restream),
                iend.clone()
            ]))
            .is_none()
        );
    }

    #[test]
    fn random_ancillary_chunks_give_the_crates_image_or_are_declined() {
        // Chunks the crate parses (with random, mostly malformed contents; the compressed kinds
        // half of the time well formed), unknown ancillary ones and the excluded kinds, 0–3 of
        // them before and after the data: wherever this
        // reader takes the file, the crate reads the same image, and it takes every file
        // whose chunks are all inert.
        let (w, h) = (37u32, 9u32);
        let pixels = picture(w, h, 11);
        let parts = chunks(&encode(w, h, &pixels, FilterType::Adaptive));
        let (ihdr, idat, iend) = (&parts[0], &parts[1], &parts[parts.len() - 1]);
        let kinds: [&[u8; 4]; 22] = [
            b"gAMA", b"sRGB", b"cHRM", b"pHYs", b"sBIT", b"bKGD", b"tIME", b"tEXt", b"eXIf",
            b"cICP", b"mDCV", b"cLLI", b"hIST", b"sPLT", b"prVt", b"zzzz", b"tRNS", b"iCCP",
            b"zTXt", b"iTXt", b"fcTL", b"acTL",
        ];
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        };
        let (mut taken, mut declined) = (0, 0);
        for _ in 0..600 {
            let mut before = Vec::new();
            let mut after = Vec::new();
            let mut inert = true;
            for _ in 0..next(4) {
                let kind = *kinds[next(kinds.len() as u64) as usize];
                let len = next(40) as usize;
                let mut data: Vec<u8> = (0..len).map(|_| next(256) as u8).collect();
                // Half of the compressed kinds well formed: a keyword, the fields before the
                // compressed part, a zlib stream of the random bytes.
                if next(2) == 0 {
                    let head: &[u8] = match &kind {
                        b"iCCP" => b"icc\0\0",
                        b"zTXt" => b"Comment\0\0",
                        b"iTXt" => b"Comment\0\x01\0en\0\0",
                        _ => b"",
                    };
                    if !head.is_empty() {
                        data = [head.to_vec(), fdeflate::compress_to_vec(&data)].concat();
                    }
                }
                inert &= is_inert_ancillary(&kind);
                if next(2) == 0 {
                    before.push((kind, data));
                } else {
                    after.push((kind, data));
                }
            }
            let mut all = vec![ihdr.clone()];
            all.extend(before);
            all.push(idat.clone());
            all.extend(after);
            all.push(iend.clone());
            let bytes = assemble(&all);
            let refused_by_crate = crate_refuses_cicp(&bytes);
            match decode(&bytes) {
                Some(img) => {
                    taken += 1;
                    let expected = (!refused_by_crate).then(|| img.into_raw());
                    assert_eq!(expected, crate_read(&bytes), "{all:?}");
                }
                None => {
                    declined += 1;
                    assert!(!inert, "inert chunks declined: {all:?}");
                }
            }
        }
        assert!(
            taken > 100 && declined > 100,
            "{taken} taken, {declined} declined"
        );
    }

    #[test]
    fn the_oracles_gray_files_with_ancillary_chunks_are_read_directly() {
        // OpenCV's reads of these files are goldens of the parity suite (golden/png_read.json);
        // here: which of them this reader takes, each equal to the crate's image.
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/images/png_read");
        for (name, taken) in [
            ("gray8_random_23x41", true),
            ("gray8_gama45455_23x41", true),
            ("gray8_ancillary_23x41", true),
            ("gray8_phys_1920x8", true),
            ("gray8_trns_23x41", false),
            ("graya8_bkgd_23x41", false),
            ("rgb8_phys_time_33x31", false),
        ] {
            let bytes = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
            match decode(&bytes) {
                Some(img) => {
                    assert!(taken, "{name} taken");
                    assert_eq!(Some(img.into_raw()), crate_read(&bytes), "{name}");
                }
                None => assert!(!taken, "{name} declined"),
            }
        }
    }

    #[test]
    fn damaged_streams_with_right_crcs_are_declined_or_read_as_the_crate_reads_them() {
        // The CRCs recomputed after each damage, so only the stream and the rows can tell.
        let (w, h) = (64u32, 24u32);
        let good = encode(w, h, &picture(w, h, 5), FilterType::Adaptive);
        let parts = chunks(&good);
        let z = stream(&good);
        let (mut taken, mut declined) = (0, 0);
        // (Run once with 50 000 damages: all declined or equal to the crate.)
        for seed in 0..400u64 {
            let r = noise(seed, 8);
            let mut damaged = z.clone();
            for k in 0..1 + usize::from(r[0] % 3) {
                let at = (usize::from(r[1 + 2 * k]) << 8 | usize::from(r[2 + 2 * k])) % z.len();
                damaged[at] ^= r[7] | 1;
            }
            let bytes = assemble(&[
                parts[0].clone(),
                (*b"IDAT", damaged),
                parts[parts.len() - 1].clone(),
            ]);
            match decode(&bytes) {
                Some(img) => {
                    assert_eq!(Some(img.into_raw()), crate_read(&bytes), "seed {seed}");
                    taken += 1;
                }
                None => declined += 1,
            }
        }
        // Both outcomes occur (damage inside literals keeps the size; elsewhere it breaks).
        assert!(
            taken > 0 && declined > 0,
            "{taken} taken, {declined} declined"
        );
    }

    /// A zlib stream of `data` in stored (uncompressed) blocks, with its Adler-32.
    fn stored_zlib(data: &[u8]) -> Vec<u8> {
        let mut out = vec![0x78, 0x01];
        let blocks: Vec<&[u8]> = data.chunks(65_535).collect();
        for (k, b) in blocks.iter().enumerate() {
            out.push(u8::from(k + 1 == blocks.len()));
            out.extend_from_slice(&(b.len() as u16).to_le_bytes());
            out.extend_from_slice(&(!(b.len() as u16)).to_le_bytes());
            out.extend_from_slice(b);
        }
        let (mut a, mut s) = (1u32, 0u32);
        for &x in data {
            a = (a + u32::from(x)) % 65_521;
            s = (s + a) % 65_521;
        }
        out.extend_from_slice(&(s << 16 | a).to_be_bytes());
        out
    }

    #[test]
    fn streams_split_over_many_idat_chunks_and_stored_blocks() {
        let (w, h) = (300u32, 50u32);
        let pixels = picture(w, h, 11);
        let good = encode(w, h, &pixels, FilterType::Adaptive);
        let parts = chunks(&good);
        let (ihdr, iend) = (&parts[0], &parts[parts.len() - 1]);
        let mut split = vec![ihdr.clone()];
        for piece in stream(&good).chunks(97) {
            split.push(([b'I', b'D', b'A', b'T'], piece.to_vec()));
        }
        split.push(iend.clone());
        assert!(split.len() > 10);
        assert_eq!(decode(&assemble(&split)).unwrap().as_raw(), &pixels);
        // The same rows in stored blocks, one byte per IDAT at the start.
        let rows = fdeflate::decompress_to_vec(&stream(&good)).unwrap();
        let z = stored_zlib(&rows);
        let mut parts = vec![ihdr.clone()];
        for k in 0..20 {
            parts.push(([b'I', b'D', b'A', b'T'], z[k..k + 1].to_vec()));
        }
        parts.push(([b'I', b'D', b'A', b'T'], z[20..].to_vec()));
        parts.push(iend.clone());
        let bytes = assemble(&parts);
        assert_eq!(decode(&bytes).unwrap().as_raw(), &pixels);
        assert_eq!(crate_read(&bytes).as_deref(), Some(&pixels[..]));
    }
}
