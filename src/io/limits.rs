//! Limits on what a file may make seamark allocate, checked before the allocation: image
//! dimensions (from the header, before any pixel is decoded), y4m frame sizes (from the stream
//! header, see [`Y4mLimits`](crate::io::y4m::Y4mLimits)), and the size of files read whole (text
//! files for the parsers, image files).
//!
//! A damaged cable or a hostile file can claim any size in a few bytes: a 65 535 × 65 535 PNG of
//! a few kilobytes (a decompression bomb) would otherwise ask for 4 GB before the first row
//! failed. Such input is a clear error instead ([`crate::Error::Decode`] or the reader's
//! message), and the command line makes the pixel limit configurable (`--max-pixels`).

use std::io::Read as _;
use std::path::Path;

/// Default largest image or video frame, in pixels: 2²⁷ (134 megapixels, e.g. 16384 × 8192).
/// A frame of that size is 134 MB as 8-bit gray; the colour decoders need about four times that.
pub const DEFAULT_MAX_PIXELS: u64 = 1 << 27;

/// Largest text file (camera, rig, `--params`, report inputs) read whole: 16 MiB. The largest
/// real one is a rig file of a few hundred markers, tens of kilobytes.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// The largest image file worth reading for a pixel limit: no encoding of an image within the
/// limit is larger than its raw 16-bit RGBA samples (8 bytes a pixel, as uncompressed TIFF or
/// PAM) plus 16 MiB of metadata (EXIF, ICC profiles, comments).
pub fn max_image_file_bytes(max_pixels: u64) -> u64 {
    max_pixels.saturating_mul(8).saturating_add(16 << 20)
}

/// Reads a whole file of at most `max_bytes` bytes; a larger one is an error naming the limit,
/// found before reading it (from its metadata) or, for a file that grows or lies (a pipe, a
/// device), after reading `max_bytes + 1` bytes.
pub fn read_file_limited(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let too_large = |size: Option<u64>| {
        let what = size.map_or_else(|| "more than".into(), |s| format!("{s} bytes,"));
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("the file is too large ({what} the limit is {max_bytes} bytes)"),
        )
    };
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    if len > max_bytes {
        return Err(too_large(Some(len)));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(None));
    }
    Ok(bytes)
}

/// [`read_file_limited`] with [`MAX_TEXT_FILE_BYTES`], as UTF-8 text.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    let bytes = read_file_limited(path, MAX_TEXT_FILE_BYTES)?;
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_over_the_limit_are_refused_before_reading() {
        // Under the repository's target/ (WASI has no temporary directory; the repository is
        // the directory its runner opens).
        #[cfg(not(target_os = "wasi"))]
        let pid = std::process::id(); // (WASI has no process ids either)
        #[cfg(target_os = "wasi")]
        let pid = 0;
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join(format!("seamark-limits-{}-{pid}", std::env::consts::ARCH));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("f.txt");
        std::fs::write(&p, b"0123456789").unwrap();
        assert_eq!(read_file_limited(&p, 10).unwrap(), b"0123456789");
        let e = read_file_limited(&p, 9).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert_eq!(
            e.to_string(),
            "the file is too large (10 bytes, the limit is 9 bytes)"
        );
        assert_eq!(read_text_file(&p).unwrap(), "0123456789");
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        assert!(
            read_text_file(&p)
                .unwrap_err()
                .to_string()
                .contains("UTF-8")
        );
        assert!(read_file_limited(&dir.join("missing"), 9).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn image_file_budget_follows_the_pixel_limit() {
        assert_eq!(max_image_file_bytes(0), 16 << 20);
        assert_eq!(max_image_file_bytes(1000), 8000 + (16 << 20));
        assert_eq!(max_image_file_bytes(u64::MAX), u64::MAX);
    }
}
