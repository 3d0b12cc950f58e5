//! Inputs the fuzzers (`fuzz/`, README "Hostile input") found crashing, kept as regression tests:
//! each file under `tests/fixtures/fuzz/TARGET/` goes through what that fuzz target calls and must
//! give a result or an error, never a panic; where the right result is known, it is checked too.

use crate::common;

use seamark::decode::Read;
use seamark::io::jpeg;
use std::path::PathBuf;

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = common::root().join("tests/fixtures/fuzz").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no inputs in {}", dir.display());
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, bytes)
        })
        .collect()
}

/// What `fuzz/fuzz_targets/jpeg.rs` calls.
fn jpeg_target(data: &[u8]) {
    let _ = jpeg::dimensions(data);
    let _ = jpeg::info(data);
    for read in [Read::Grayscale, Read::Color] {
        if let Ok(g) = jpeg::decode_gray(data, read) {
            assert_eq!(g.pixels.len(), g.width * g.height);
        }
    }
    if let Ok((w, h, bgr)) = jpeg::decode_bgr(data) {
        assert_eq!(bgr.len(), 3 * w * h);
    }
}

#[test]
fn jpeg_inputs_found_by_the_fuzzer_decode_or_fail_cleanly() {
    for (path, data) in inputs("jpeg") {
        eprintln!("{}", path.display());
        jpeg_target(&data);
    }
}

/// The first fuzzer find: a baseline gray JPEG (one component) whose frame header declares
/// sampling factors 3×2. A scan of one component has one block per MCU whatever its factors
/// (T.81 A.2.2), so the file decodes as the same file with 1×1 does; the decoder's one-MCU-row
/// buffer assumed v block rows per MCU row and indexed below its first row.
#[test]
fn a_gray_jpeg_with_sampling_factors_above_one_decodes_as_with_one() {
    let path = common::root().join("tests/fixtures/fuzz/jpeg/gray_sampling_3x2.jpg");
    let data = std::fs::read(&path).expect("fixture");
    let sof = data
        .windows(2)
        .position(|w| w == [0xFF, 0xC0])
        .expect("SOF0");
    assert_eq!(data[sof + 9], 1, "one component");
    assert_eq!(data[sof + 11], 0x32, "sampling factors 3x2");
    let mut one_by_one = data.clone();
    one_by_one[sof + 11] = 0x11;
    for read in [Read::Grayscale, Read::Color] {
        let got = jpeg::decode_gray(&data, read).expect("decodes");
        let want = jpeg::decode_gray(&one_by_one, read).expect("decodes");
        assert_eq!((got.width, got.height), (17, 9));
        assert_eq!(got, want, "{read:?}");
    }
}
