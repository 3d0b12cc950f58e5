//! seamark::decode against OpenCV 4.14's gray image of every fixture (golden/gray.json): exact for
//! every format (JPEG through seamark's libjpeg-turbo-exact decoder), EXIF orientation and metadata, and
//! decoding errors instead of panics on bad bytes.

use crate::common;

use seamark::decode::{self, Format, apply_orientation, decode};

fn read(f: &common::Fixture) -> Vec<u8> {
    std::fs::read(f.path()).unwrap_or_else(|e| panic!("{}: {e}", f.file))
}

#[test]
fn every_lossless_fixture_decodes_to_opencvs_gray_exactly() {
    let grays = common::gray_goldens();
    let mut compared = 0;
    let mut kinds = std::collections::BTreeSet::new();
    for f in common::fixtures().iter().filter(|f| !f.is_jpeg()) {
        let d = decode(&read(f)).unwrap_or_else(|e| panic!("{}: {e}", f.name));
        let g = &grays[&f.name];
        assert_eq!(
            (d.image.width(), d.image.height()),
            (g.width, g.height),
            "{}: size",
            f.name
        );
        assert_eq!(
            common::sha256_hex(d.image.as_raw()),
            g.sha256,
            "{}: pixels differ from OpenCV's cvtColor(imread(IMREAD_COLOR), COLOR_BGR2GRAY) \
             ({} channels, {} bit)",
            f.name,
            f.channels,
            f.bit_depth
        );
        if let Some(px) = &g.pixels {
            let hex: String = d
                .image
                .as_raw()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect();
            assert_eq!(&hex, px, "{}: small image pixels", f.name);
        }
        kinds.insert((format!("{:?}", d.format), f.channels, f.bit_depth));
        compared += 1;
    }
    // 48 lossless fixtures: PNG gray/colour/RGBA/gray+alpha/16-bit, BMP, TIFF, PGM, PPM.
    assert_eq!(compared, 48, "number of lossless fixtures compared");
    for want in [
        ("Png", 1, 8),
        ("Png", 3, 8),
        ("Png", 4, 8),
        ("Png", 1, 16),
        ("Png", 3, 16),
        ("Bmp", 3, 8),
        ("Tiff", 3, 8),
        ("Pnm", 1, 8),
        ("Pnm", 3, 8),
    ] {
        let want = (want.0.to_string(), want.1, want.2);
        assert!(kinds.contains(&want), "no fixture of kind {want:?}");
    }
}

/// Every JPEG fixture through the default read (`imread(IMREAD_GRAYSCALE)`, seamark's
/// libjpeg-turbo-exact decoder) is byte-identical to OpenCV's gray image, stored losslessly.
/// (Until issue 15 this test measured the agreement of a generic decoder: 99.49 %.)
#[test]
fn jpeg_fixtures_decode_to_opencvs_luminance_exactly() {
    let grays = common::gray_goldens();
    let mut files = 0;
    for f in common::fixtures().iter().filter(|f| f.is_jpeg()) {
        let d = decode(&read(f)).unwrap_or_else(|e| panic!("{}: {e}", f.name));
        assert_eq!(d.format, Format::Jpeg);
        let want =
            common::read_gray_png(&common::root().join(grays[&f.name].png.as_ref().unwrap()));
        assert_eq!(d.image.dimensions(), want.dimensions(), "{}: size", f.name);
        let differing = d
            .image
            .as_raw()
            .iter()
            .zip(want.as_raw())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(
            differing, 0,
            "{}: {differing} pixels differ from OpenCV's",
            f.name
        );
        files += 1;
    }
    assert_eq!(files, 35, "number of JPEG fixtures");
}

#[test]
fn exif_orientation_is_applied_as_opencv_does() {
    let grays = common::gray_goldens();
    let fixtures = common::fixtures();
    let by_name = |n: &str| fixtures.iter().find(|f| f.name == n).unwrap();
    let gray_png =
        |n: &str| common::read_gray_png(&common::root().join(grays[n].png.as_ref().unwrap()));
    let base = decode(&read(by_name("exif_orientation_1"))).unwrap();
    assert_eq!(base.orientation, 1);
    let opencv_base = gray_png("exif_orientation_1");
    for o in 1..=8u16 {
        let name = format!("exif_orientation_{o}");
        let f = by_name(&name);
        assert_eq!(f.orientation, Some(o));
        let d = decode(&read(f)).unwrap();
        assert_eq!(d.orientation, o, "{name}: reported orientation");
        assert_eq!(
            (d.image.width(), d.image.height()),
            (grays[&name].width, grays[&name].height),
            "{name}: size after orientation"
        );
        // The same JPEG payload with another Orientation tag: seamark's result is its
        // orientation-1 image transformed, ...
        assert_eq!(
            apply_orientation(&base.image, o),
            d.image,
            "{name}: seamark"
        );
        // ... and the transform is OpenCV's: applied to OpenCV's orientation-1 gray image it
        // gives OpenCV's gray image for this orientation exactly.
        assert_eq!(
            apply_orientation(&opencv_base, o).as_raw(),
            gray_png(&name).as_raw(),
            "{name}: transform differs from OpenCV's ExifTransform"
        );
        // Ignoring the tag gives the unrotated image.
        let raw = decode::decode_with(
            &read(f),
            &decode::DecodeParams {
                apply_orientation: false,
                ..decode::DecodeParams::default()
            },
        )
        .unwrap();
        assert_eq!(raw.orientation, 1);
        assert_eq!(raw.image, base.image, "{name}: IMREAD_IGNORE_ORIENTATION");
    }
}

#[test]
fn exif_capture_time_and_focal_lengths() {
    let fixtures = common::fixtures();
    let f = fixtures.iter().find(|f| f.name == "exif_camera").unwrap();
    let d = decode(&read(f)).unwrap();
    let t = d.capture_time().expect("DateTimeOriginal");
    assert_eq!(t.to_string(), "2026-06-14T09:31:27");
    assert_eq!(d.focal_length_mm(), Some(4.25));
    assert_eq!(d.focal_length_35mm(), Some(28.0));
    let exif = d.exif.as_ref().expect("EXIF kept for callers");
    let make = exif
        .get_field(exif::Tag::Make, exif::In::PRIMARY)
        .expect("Make");
    assert_eq!(make.display_value().to_string(), "\"seamark\"");
    // A file without EXIF has none of it.
    let plain = fixtures.iter().find(|f| f.name == "fmt_bmp").unwrap();
    let d = decode(&read(plain)).unwrap();
    assert!(d.exif.is_none() && d.capture_time().is_none() && d.focal_length_mm().is_none());
}

fn assert_decode_error(bytes: &[u8], what: &str) {
    match decode(bytes) {
        Err(seamark::Error::Decode(_)) => {}
        Err(e) => panic!("{what}: wrong error kind {e:?}"),
        Ok(d) => panic!(
            "{what}: decoded a {}x{} image from bad bytes",
            d.image.width(),
            d.image.height()
        ),
    }
}

#[test]
fn bad_bytes_are_decode_errors_not_panics() {
    assert_decode_error(&[], "empty");
    assert_decode_error(b"hello, this is not an image at all", "text");
    assert_decode_error(&[0u8; 1000], "zeros");
    let noise: Vec<u8> = (0..4096)
        .map(|i| common::random_images::splitmix64(77, i) as u8)
        .collect();
    assert_decode_error(&noise, "noise");
    // GIF and WebP signatures: real formats this crate does not read.
    assert_decode_error(b"GIF89a\x01\x00\x01\x00\x00\x00\x00;", "GIF");
    let mut checked = 0;
    for f in common::fixtures() {
        let bytes = read(&f);
        // Truncated anywhere from the header to just before the end. A JPEG cut inside its
        // entropy-coded data still decodes, as libjpeg (and so imread) does: the rest reads as
        // zero bits, then uniform gray (golden/jpeg.json has OpenCV's pixels of such a file);
        // cut inside the headers it is an error.
        for frac in [0.02, 0.1, 0.5, 0.9] {
            let cut = ((bytes.len() as f64 * frac) as usize).max(1);
            if cut >= bytes.len() {
                continue;
            }
            let what = format!("{} cut at {cut}", f.name);
            let first_scan = bytes.windows(2).position(|w| w == [0xFF, 0xDA]);
            match first_scan {
                Some(sos) if f.is_jpeg() && cut > sos + 16 => {
                    let d = decode(&bytes[..cut]).unwrap_or_else(|e| panic!("{what}: {e}"));
                    let whole = decode(&bytes).unwrap();
                    assert_eq!(d.image.dimensions(), whole.image.dimensions(), "{what}");
                }
                _ => assert_decode_error(&bytes[..cut], &what),
            }
            checked += 1;
        }
        // A corrupted signature.
        let mut bad = bytes.clone();
        bad[0] ^= 0xFF;
        assert_decode_error(&bad, &format!("{} with a broken signature", f.name));
        checked += 1;
    }
    assert!(checked > 300, "{checked} bad inputs");
}
