//! Binary PGM and PPM files (`P5`, `P6`) read as OpenCV 4.14's `PxMDecoder` reads them, which
//! differs from the `image` crate's reader for any maximum value other than 255 and 65535:
//!
//! * the samples are taken as stored, not scaled to the full range: one byte each when the
//!   maximum value is below 256 (values above it too), else two (big-endian), of which an
//!   8-bit read keeps the high byte;
//! * the data start one byte after the maximum value's last digit, whatever that byte is (a
//!   second blank, or the line feed of a CR LF, is already a sample);
//! * a maximum value of 0, or fewer data bytes than the image needs, is refused; bytes after
//!   the image are ignored.
//!
//! Found with the oracle's reads of such files (fixtures
//! `pnm_read/*.pgm`, `*.ppm`). The header's three numbers are decimal tokens separated by
//! blanks and `#` comments (to the end of the line). ASCII files (`P1`–`P3`), `P4` and PAM stay
//! with the crate.

use image::{DynamicImage, ImageBuffer, Luma, Rgb};

/// The image of a `P5`/`P6` file with OpenCV's samples (see the module docs): `None` for any
/// other file (the caller's crate path), `Some(Err)` for one that OpenCV refuses.
pub(crate) fn decode(bytes: &[u8]) -> Option<Result<DynamicImage, String>> {
    let channels = match bytes.get(..2)? {
        b"P5" => 1usize,
        b"P6" => 3,
        _ => return None,
    };
    let mut numbers = [0u64; 3];
    let mut i = 2;
    for n in &mut numbers {
        loop {
            match *bytes.get(i)? {
                b'#' => {
                    while *bytes.get(i)? != b'\n' {
                        i += 1;
                    }
                }
                c if c.is_ascii_whitespace() => i += 1,
                c if c.is_ascii_digit() => break,
                _ => return None,
            }
        }
        let start = i;
        while bytes.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        *n = std::str::from_utf8(&bytes[start..i]).ok()?.parse().ok()?;
    }
    let [w, h, maxval] = numbers;
    if w == 0 || h == 0 || w > u64::from(u32::MAX) || h > u64::from(u32::MAX) || maxval > 65535 {
        return None;
    }
    if maxval == 0 {
        return Some(Err("PNM: a maximum value of 0".into()));
    }
    // One byte after the last digit, whatever it is.
    let data = bytes.get(i + 1..).unwrap_or(&[]);
    let wide = maxval > 255;
    let samples = usize::try_from(w * h).ok()?.checked_mul(channels)?;
    let need = samples.checked_mul(1 + usize::from(wide))?;
    if data.len() < need {
        return Some(Err(format!(
            "PNM: {} bytes of image data, {need} needed for {w}x{h}",
            data.len()
        )));
    }
    let data = &data[..need];
    let (w, h) = (w as u32, h as u32);
    let image = if wide {
        let values: Vec<u16> = data
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
            .collect();
        if channels == 1 {
            DynamicImage::ImageLuma16(ImageBuffer::<Luma<u16>, _>::from_raw(w, h, values)?)
        } else {
            DynamicImage::ImageRgb16(ImageBuffer::<Rgb<u16>, _>::from_raw(w, h, values)?)
        }
    } else if channels == 1 {
        DynamicImage::ImageLuma8(ImageBuffer::from_raw(w, h, data.to_vec())?)
    } else {
        DynamicImage::ImageRgb8(ImageBuffer::from_raw(w, h, data.to_vec())?)
    };
    Some(Ok(image))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn luma8(img: DynamicImage) -> Vec<u8> {
        match img {
            DynamicImage::ImageLuma8(g) => g.into_raw(),
            other => panic!("not 8-bit gray: {other:?}"),
        }
    }

    #[test]
    fn samples_as_stored_from_one_byte_after_the_maximum() {
        let px: Vec<u8> = (0..24).map(|i| i * 10).collect();
        for maxval in [1, 15, 100, 254, 255] {
            let file = [format!("P5\n6 4\n{maxval}\n").into_bytes(), px.clone()].concat();
            assert_eq!(
                luma8(decode(&file).unwrap().unwrap()),
                px,
                "maxval {maxval}"
            );
        }
        // A second blank, a CR LF, a comment right after the maximum: the byte after the
        // first is a sample.
        for (sep, first) in [(&b"  "[..], b' '), (b"\r\n", b'\n'), (b"#x", b'x')] {
            let file = [b"P5 6 4 255".to_vec(), sep.to_vec(), px.clone()].concat();
            let got = luma8(decode(&file).unwrap().unwrap());
            assert_eq!(got[0], first);
            assert_eq!(got[1..], px[..23]);
        }
        // Comments between the numbers; bytes after the image ignored.
        let file = [
            b"P5\n#a\n6 4\n#b c\n255\n".to_vec(),
            px.clone(),
            b"xyz".to_vec(),
        ]
        .concat();
        assert_eq!(luma8(decode(&file).unwrap().unwrap()), px);
    }

    #[test]
    fn wide_samples_and_colour() {
        let file = [
            b"P5\n2 2\n1000\n".to_vec(),
            vec![0, 100, 1, 0, 3, 232, 255, 255],
        ]
        .concat();
        match decode(&file).unwrap().unwrap() {
            DynamicImage::ImageLuma16(g) => assert_eq!(g.into_raw(), [100, 256, 1000, 65535]),
            other => panic!("{other:?}"),
        }
        let file = [b"P6\n2 1\n100\n".to_vec(), (0..6).collect()].concat();
        match decode(&file).unwrap().unwrap() {
            DynamicImage::ImageRgb8(g) => assert_eq!(g.into_raw(), [0, 1, 2, 3, 4, 5]),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn refused_and_left_to_the_crate() {
        let px = vec![7u8; 24];
        let truncated = [b"P5\n6 4\n255\n".to_vec(), px[..23].to_vec()].concat();
        assert!(decode(&truncated).unwrap().is_err());
        let zero = [b"P5\n6 4\n0\n".to_vec(), px.clone()].concat();
        assert!(decode(&zero).unwrap().is_err());
        for other in [
            &b"P2\n1 1\n255\n7\n"[..],
            b"P4\n8 1\n\x00",
            b"P7\nWIDTH 1\n",
            b"P5\n6 4\n70000\n",
        ] {
            assert!(
                decode(other).is_none(),
                "{:?}",
                String::from_utf8_lossy(other)
            );
        }
        assert!(decode(b"P5\n6 x4\n255\n").is_none());
    }
}
