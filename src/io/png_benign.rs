//! PNG files that the `png` crate refuses and libpng (under OpenCV's `imread`) reads, for chunks
//! that libpng treats as benign errors or leaves to the animation reader:
//!
//! * a malformed `cICP` chunk before the image data. `cICP` (coding-independent code points,
//!   PNG third edition) holds four bytes: colour primaries, transfer function, matrix
//!   coefficients (0 for RGB, the only model PNG has) and a full-range flag (0 or 1). The
//!   crate's `StreamingDecoder::parse_cicp` reports other matrix coefficients or flags as an
//!   I/O error, which fails the whole read, where it treats every other malformed ancillary
//!   chunk as benign; libpng reports a benign error (a warning) and reads the pixels;
//! * an animation (APNG: `acTL`, `fcTL`, `fdAT`) that the crate finds inconsistent: a frame
//!   control chunk out of sequence, a first frame not the image's size, a later frame's data
//!   that does not decode. `imread` reads the default image, the `IDAT` data, whatever the
//!   frames say.
//!
//! No `cICP` and no animation chunk changes a pixel of OpenCV's reads of the default image (the
//! oracle fixtures `png_read/gray8_malformed_ancillary_23x41.png`, `rgb8_cicp_malformed_64x64.png`,
//! `rgb8_cicp_64x64.png`, `rgb8_apng_*`). So a file the crate refuses and that has such chunks is
//! read again without them; no other file is changed or copied. (OpenCV 4.14's own chunk walk
//! refuses a few files that seamark reads: an `acTL` of other than eight bytes or of no frames,
//! an `fcTL` with a dispose operation above 2, a `bKGD` of other than 1, 2 or 6 bytes before the
//! data.)

/// Chunks left out of the second read.
const LEFT_OUT: [&[u8; 4]; 4] = [b"cICP", b"acTL", b"fcTL", b"fdAT"];

/// `image::load_from_memory_with_format(bytes, Png)`, and when that fails on a file with a
/// malformed `cICP` chunk ([`crate_refuses_cicp`]) or with animation chunks, the same read of
/// the file without its `cICP`, `acTL`, `fcTL` and `fdAT` chunks (the crate's first error when
/// that fails too).
pub(crate) fn load_png(bytes: &[u8]) -> image::ImageResult<image::DynamicImage> {
    let first = image::load_from_memory_with_format(bytes, image::ImageFormat::Png);
    match first {
        Err(e) if crate_refuses_cicp(bytes) || has_animation_chunks(bytes) => {
            match without_left_out(bytes) {
                Some(stripped) => {
                    image::load_from_memory_with_format(&stripped, image::ImageFormat::Png)
                }
                None => Err(e),
            }
        }
        other => other,
    }
}

fn is_png(bytes: &[u8]) -> bool {
    bytes.get(..8) == Some(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n'][..])
}

/// The chunks of a PNG file after its signature: `(type, data, crc right)`, up to the first
/// one that does not fit in the file.
fn chunks(bytes: &[u8]) -> impl Iterator<Item = ([u8; 4], &[u8], bool)> + '_ {
    let mut pos = 8usize;
    std::iter::from_fn(move || {
        let len = u32::from_be_bytes(*bytes.get(pos..)?.first_chunk::<4>()?) as usize;
        let end = pos.checked_add(12)?.checked_add(len)?;
        let all = bytes.get(pos..end)?;
        let (kind_and_data, crc) = all[4..].split_at(len + 4);
        let right = crc32fast::hash(kind_and_data) == u32::from_be_bytes(crc.try_into().ok()?);
        pos = end;
        Some((
            *kind_and_data.first_chunk::<4>()?,
            &kind_and_data[4..],
            right,
        ))
    })
}

/// Whether the crate fails this file for its `cICP` chunk: the first one it parses (4 bytes,
/// the CRC right: it skips other lengths and wrong CRCs; before `PLTE` and `IDAT`, after which it
/// ignores them as misplaced) has matrix coefficients other than 0 or a range flag above 1.
pub(crate) fn crate_refuses_cicp(bytes: &[u8]) -> bool {
    if !is_png(bytes) {
        return false;
    }
    for (kind, data, crc_right) in chunks(bytes) {
        match &kind {
            b"PLTE" | b"IDAT" | b"IEND" => return false,
            b"cICP" if data.len() == 4 && crc_right => return data[2] != 0 || data[3] > 1,
            _ => {}
        }
    }
    false
}

/// Whether the file has an `acTL`, `fcTL` or `fdAT` chunk.
fn has_animation_chunks(bytes: &[u8]) -> bool {
    is_png(bytes) && chunks(bytes).any(|(kind, _, _)| LEFT_OUT[1..].contains(&&kind))
}

/// The file with every chunk of [`LEFT_OUT`] left out (`None` when its chunks do not reach
/// `IEND`).
fn without_left_out(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(bytes.len());
    out.extend_from_slice(bytes.get(..8)?);
    let mut pos = 8usize;
    for (kind, data, _) in chunks(bytes) {
        let end = pos + 12 + data.len();
        if !LEFT_OUT.contains(&&kind) {
            out.extend_from_slice(&bytes[pos..end]);
        }
        pos = end;
        if &kind == b"IEND" {
            return Some(out);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        c.extend_from_slice(kind);
        c.extend_from_slice(data);
        let crc = crc32fast::hash(&c[4..]);
        c.extend_from_slice(&crc.to_be_bytes());
        c
    }

    /// A 5×3 RGB file (filter 0 rows) with `extra` chunks after IHDR and `late` after IDAT.
    fn rgb_png(extra: &[Vec<u8>], late: &[Vec<u8>]) -> (Vec<u8>, Vec<u8>) {
        let (w, h) = (5u32, 3u32);
        let pixels: Vec<u8> = (0..w * h * 3).map(|i| (i * 37 % 251) as u8).collect();
        let mut raw = Vec::new();
        for row in pixels.chunks(w as usize * 3) {
            raw.push(0);
            raw.extend_from_slice(row);
        }
        let mut ihdr = w.to_be_bytes().to_vec();
        ihdr.extend_from_slice(&h.to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        let mut file = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n'];
        file.extend(chunk(b"IHDR", &ihdr));
        for c in extra {
            file.extend_from_slice(c);
        }
        file.extend(chunk(b"IDAT", &fdeflate::compress_to_vec(&raw)));
        for c in late {
            file.extend_from_slice(c);
        }
        file.extend(chunk(b"IEND", &[]));
        (file, pixels)
    }

    fn rgb(img: image::DynamicImage) -> Vec<u8> {
        img.into_rgb8().into_raw()
    }

    /// An `fcTL` chunk: sequence number, frame size and offset, delay, dispose and blend.
    fn fctl(seq: u32, w: u32, h: u32, dispose: u8) -> Vec<u8> {
        let mut d = Vec::new();
        for v in [seq, w, h, 0, 0] {
            d.extend_from_slice(&v.to_be_bytes());
        }
        d.extend_from_slice(&[0, 1, 0, 10, dispose, 0]);
        chunk(b"fcTL", &d)
    }

    #[test]
    fn inconsistent_animations_give_the_default_image() {
        let actl = |frames: u32| chunk(b"acTL", &[frames.to_be_bytes(), [0; 4]].concat());
        let (file, pixels) = rgb_png(&[actl(1), fctl(0, 5, 3, 0)], &[]);
        // A consistent one: the crate reads it as it is.
        assert!(!crate_refuses_cicp(&file) && has_animation_chunks(&file));
        let direct = image::load_from_memory_with_format(&file, image::ImageFormat::Png);
        assert_eq!(rgb(direct.unwrap()), pixels);
        // Out of sequence, a first frame smaller than the image (twice), no acTL: the crate
        // refuses them; the default image.
        for (extra, late) in [
            (vec![actl(1), fctl(1, 5, 3, 0)], vec![]),
            (vec![actl(1), fctl(0, 4, 3, 0)], vec![]),
            (vec![actl(1), fctl(0, 5, 2, 2)], vec![]),
            (vec![fctl(3, 5, 3, 0)], vec![]),
        ] {
            let (file, _) = rgb_png(&extra, &late);
            let direct = image::load_from_memory_with_format(&file, image::ImageFormat::Png);
            assert!(direct.is_err(), "{extra:?} {late:?}");
            assert_eq!(rgb(load_png(&file).unwrap()), pixels);
        }
    }

    #[test]
    fn a_malformed_cicp_is_read_past_and_nothing_else_changes() {
        let bad = chunk(b"cICP", &[1, 13, 1, 5]);
        let bad_flag = chunk(b"cICP", &[1, 13, 0, 2]);
        let good = chunk(b"cICP", &[1, 13, 0, 1]);
        let (file, pixels) = rgb_png(std::slice::from_ref(&bad), &[]);
        // The crate refuses it; read again without the chunk, the pixels.
        assert!(image::load_from_memory_with_format(&file, image::ImageFormat::Png).is_err());
        assert!(crate_refuses_cicp(&file));
        assert_eq!(rgb(load_png(&file).unwrap()), pixels);
        let (file, _) = rgb_png(&[bad_flag], &[]);
        assert!(crate_refuses_cicp(&file));
        assert_eq!(rgb(load_png(&file).unwrap()), pixels);
        // What the crate reads as it is: a valid chunk, then a malformed one (a duplicate, which
        // it ignores); a malformed one after the data; one of the wrong length; a wrong CRC.
        let mut wrong_crc = bad.clone();
        *wrong_crc.last_mut().unwrap() ^= 1;
        for (extra, late) in [
            (vec![good.clone()], vec![]),
            (vec![good, bad.clone()], vec![]),
            (vec![], vec![bad.clone()]),
            (vec![chunk(b"cICP", &[1, 13, 1, 5, 0])], vec![]),
            (vec![wrong_crc], vec![]),
        ] {
            let (file, _) = rgb_png(&extra, &late);
            assert!(!crate_refuses_cicp(&file), "{extra:?} {late:?}");
            let direct = image::load_from_memory_with_format(&file, image::ImageFormat::Png);
            assert_eq!(rgb(direct.unwrap()), pixels);
            assert_eq!(rgb(load_png(&file).unwrap()), pixels);
        }
        // A file broken otherwise stays refused, with the crate's error.
        let (mut file, _) = rgb_png(&[bad], &[]);
        let idat_at = file.windows(4).position(|w| w == b"IDAT").unwrap();
        file[idat_at + 6] ^= 0xFF;
        assert!(load_png(&file).is_err());
        file.truncate(file.len() - 12);
        assert!(without_left_out(&file).is_none());
        assert!(load_png(&file).is_err());
    }
}
