//! 16-bit BMP samples as OpenCV 4.14's `BmpDecoder` expands them: a 5-bit channel `v` becomes
//! `v << 3` and the 6-bit green of RGB565 `v << 2` (`icvCvt_BGR5552BGR_8u_C2C3R`,
//! `icvCvt_BGR5652BGR_8u_C2C3R`, and their gray forms, which weigh the same shifted values),
//! where the `image` crate scales each channel to the full range (31 → 255). The crate's value
//! keeps the stored bits at its top (`⌊v·255/31⌉` lies in `8v … 8v + 7`, `⌊v·255/63⌉` in
//! `4v … 4v + 3`), so OpenCV's is the crate's with the low bits cleared. Found with the oracle's
//! reads (fixtures `bmp_read/`).

/// The channel masks of a 16-bit BMP's layout that OpenCV reads as it stores them: RGB555 (no
/// compression, or `BI_BITFIELDS` with 555 masks) or RGB565 (`BI_BITFIELDS` with 565 masks);
/// `None` for any other file.
fn layout(bytes: &[u8]) -> Option<[u8; 3]> {
    let u16_at = |i: usize| Some(u16::from_le_bytes(bytes.get(i..i + 2)?.try_into().ok()?));
    let u32_at = |i: usize| Some(u32::from_le_bytes(bytes.get(i..i + 4)?.try_into().ok()?));
    if bytes.get(..2)? != b"BM" || u32_at(14)? < 40 || u16_at(28)? != 16 {
        return None;
    }
    const RGB555: [u8; 3] = [0xF8, 0xF8, 0xF8];
    const RGB565: [u8; 3] = [0xF8, 0xFC, 0xF8];
    match u32_at(30)? {
        0 => Some(RGB555),
        3 => {
            // The masks follow a 40-byte header; later headers hold them in place.
            let masks = [u32_at(54)?, u32_at(58)?, u32_at(62)?];
            match masks {
                [0x7C00, 0x03E0, 0x001F] => Some(RGB555),
                [0xF800, 0x07E0, 0x001F] => Some(RGB565),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Clears the bits below the stored ones in a 16-bit BMP's decoded RGB (see the module docs);
/// nothing for any other file or image.
pub(crate) fn to_opencv_samples(bytes: &[u8], img: &mut image::DynamicImage) {
    let (Some(keep), image::DynamicImage::ImageRgb8(rgb)) = (layout(bytes), img) else {
        return;
    };
    for px in rgb.pixels_mut() {
        for (c, k) in px.0.iter_mut().zip(keep) {
            *c &= k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×1 16-bit BMP with a 40-byte header (and masks after it for `BI_BITFIELDS`).
    fn bmp16(compression: u32, masks: Option<[u32; 3]>, pixels: [u16; 2]) -> Vec<u8> {
        let extra = masks.map_or(0, |_| 12);
        let offset = 14 + 40 + extra;
        let mut f = b"BM".to_vec();
        f.extend_from_slice(&((offset + 4) as u32).to_le_bytes());
        f.extend_from_slice(&[0; 4]);
        f.extend_from_slice(&(offset as u32).to_le_bytes());
        for v in [40u32, 2, 1] {
            f.extend_from_slice(&v.to_le_bytes());
        }
        f.extend_from_slice(&1u16.to_le_bytes());
        f.extend_from_slice(&16u16.to_le_bytes());
        f.extend_from_slice(&compression.to_le_bytes());
        f.extend_from_slice(&4u32.to_le_bytes());
        f.extend_from_slice(&[0; 16]);
        for m in masks.into_iter().flatten() {
            f.extend_from_slice(&m.to_le_bytes());
        }
        for p in pixels {
            f.extend_from_slice(&p.to_le_bytes());
        }
        f
    }

    #[test]
    fn stored_bits_shifted_up_low_bits_clear() {
        // 555: r = 31, g = 1, b = 16; then r = 1, g = 30, b = 31.
        let p555 = [(31 << 10) | (1 << 5) | 16, (1 << 10) | (30 << 5) | 31];
        for file in [
            bmp16(0, None, p555),
            bmp16(3, Some([0x7C00, 0x03E0, 0x001F]), p555),
        ] {
            let mut img = image::load_from_memory(&file).unwrap();
            to_opencv_samples(&file, &mut img);
            assert_eq!(img.to_rgb8().into_raw(), [248, 8, 128, 8, 240, 248]);
        }
        // 565: r = 31, g = 63, b = 1; then r = 2, g = 1, b = 30.
        let p565 = [(31 << 11) | (63 << 5) | 1, (2 << 11) | (1 << 5) | 30];
        let file = bmp16(3, Some([0xF800, 0x07E0, 0x001F]), p565);
        let mut img = image::load_from_memory(&file).unwrap();
        to_opencv_samples(&file, &mut img);
        assert_eq!(img.to_rgb8().into_raw(), [248, 252, 8, 16, 4, 240]);
        // Other masks, and other depths: left as the crate reads them.
        let file = bmp16(3, Some([0x0F00, 0x00F0, 0x000F]), [0x0FFF, 0x0123]);
        assert!(layout(&file).is_none());
        let mut other = file.clone();
        other[28] = 24;
        assert!(layout(&other).is_none());
    }
}
