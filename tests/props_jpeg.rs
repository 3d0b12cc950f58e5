//! The JPEG decoder never panics: on JPEGs the oracle wrote (every sampling factor, baseline and
//! progressive, restart intervals) with bytes flipped, inserted, deleted or the file cut, both
//! reads and the BGR read return an image or an error. `seamark::decode` also guards its
//! decoders with `catch_unwind`; these call the decoder directly, so a panic fails them.

use crate::common;

use proptest::prelude::*;
use seamark::io::jpeg::{Read, decode_bgr, decode_gray, info};

/// Small files of each kind: (sampling, coding) crossed at odd sizes.
const SEEDS: &[&str] = &[
    "cross_17x9_photo_q75_s422_rst1.jpg",
    "cross_17x9_noise_q90_s422_prog.jpg",
    "cross_33x31_photo_q90_s411_prog.jpg",
    "cross_33x31_photo_q95_s422_prog_rst2.jpg",
    "cross_33x31_mixed_q75_s420_prog.jpg",
    "cross_17x9_gradient_q90_s440_opt.jpg",
    "cross_33x31_marker_q100_s444.jpg",
    "cross_33x31_checker1rc_q100_s420_rst1.jpg",
];

fn seeds() -> Vec<Vec<u8>> {
    SEEDS
        .iter()
        .map(|name| {
            let path = common::root().join("tests/fixtures/images/jpeg").join(name);
            std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        })
        .collect()
}

#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Cut(usize),
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let n = bytes.len().max(1);
        match *e {
            Edit::Set(i, v) => {
                let i = i % n;
                if i < bytes.len() {
                    bytes[i] = v;
                }
            }
            Edit::Insert(i, v) => bytes.insert(i % (bytes.len() + 1), v),
            Edit::Delete(i) => {
                if !bytes.is_empty() {
                    bytes.remove(i % bytes.len());
                }
            }
            Edit::Cut(i) => bytes.truncate(i % n),
        }
    }
    bytes
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Edit::Set(i, v)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Edit::Insert(i, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Cut),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn damaged_jpegs_give_an_image_or_an_error(
        seed in 0..SEEDS.len(),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let bytes = apply(seeds()[seed].clone(), &edits);
        let header = info(&bytes);
        for read in [Read::Grayscale, Read::Color] {
            if let Ok(g) = decode_gray(&bytes, read) {
                prop_assert_eq!(g.pixels.len(), g.width * g.height);
                let h = header.as_ref().expect("decoded, so the header parses");
                prop_assert_eq!((g.width, g.height), (h.frame.width, h.frame.height));
            }
        }
        if let Ok((w, h, bgr)) = decode_bgr(&bytes) {
            prop_assert_eq!(bgr.len(), 3 * w * h);
        }
    }
}
