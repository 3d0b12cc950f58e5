//! The fixture corpus itself: manifest, goldens and the random-image generator agree with what
//! the oracle wrote.

use crate::common;

use common::random_images;
use std::collections::BTreeMap;

#[derive(serde::Deserialize)]
struct RandomGolden {
    count: usize,
    images: BTreeMap<String, RandomImage>,
}

#[derive(serde::Deserialize)]
struct RandomImage {
    width: u32,
    height: u32,
    kind: String,
    sha256: String,
}

#[test]
fn random_images_match_the_oracle() {
    let golden: RandomGolden = common::read_golden("random_images.json");
    assert_eq!(golden.count, random_images::COUNT);
    assert_eq!(golden.images.len(), random_images::COUNT);
    for i in 0..random_images::COUNT {
        let g = &golden.images[&i.to_string()];
        let (img, kind) = random_images::generate(i);
        assert_eq!(
            (img.width(), img.height(), kind),
            (g.width, g.height, g.kind.as_str()),
            "image {i}"
        );
        assert_eq!(
            common::sha256_hex(img.as_raw()),
            g.sha256,
            "image {i} pixels"
        );
    }
}

#[test]
fn every_fixture_has_a_gray_golden_and_exists() {
    let fixtures = common::fixtures();
    let gray = common::gray_goldens();
    assert!(
        fixtures.len() >= 60,
        "corpus has {} fixtures",
        fixtures.len()
    );
    for f in &fixtures {
        assert!(f.path().is_file(), "{} missing", f.file);
        let g = gray
            .get(&f.name)
            .unwrap_or_else(|| panic!("{} has no gray golden", f.name));
        assert_eq!((g.width, g.height), (f.width, f.height), "{}", f.name);
        if f.is_jpeg() {
            let png = g
                .png
                .as_ref()
                .unwrap_or_else(|| panic!("{}: JPEG without gray PNG", f.name));
            let img = common::read_gray_png(&common::root().join(png));
            assert_eq!(common::sha256_hex(img.as_raw()), g.sha256, "{}", f.name);
        }
        assert!(!f.licence.is_empty(), "{} has no licence", f.name);
    }
}
