//! Shared by the integration tests: the fixture manifest, golden files, hashing, and the random
//! images the oracle also generates (tools/oracle/seamark_oracle/random_images.py).
#![allow(dead_code)]

pub mod binary_inputs;
pub mod random_images;

use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `seamark` binary (`CARGO_BIN_EXE_seamark`) as a [`std::process::Command`], started
/// through the target's runner when the tests run under one (qemu-user for the emulated
/// aarch64 suite). Every test that runs the CLI starts it here.
///
/// Cargo starts the test binaries through the runner but tells them nothing about it, and the
/// CLI is built for the same target, so it must go through the same runner ("Exec format
/// error" otherwise). The runner is `SEAMARK_TEST_RUNNER` when set (a command and its
/// arguments, split on whitespace as cargo splits runners; empty for none), otherwise the value
/// of cargo's own `CARGO_TARGET_<TRIPLE>_RUNNER` for the target these tests were built for,
/// which is how `.ci/run` sets it (`CARGO_TARGET_AARCH64_UNKNOWN_LINUX_MUSL_RUNNER=qemu-aarch64`).
/// A runner set only in a `.cargo/config.toml` is not seen: set `SEAMARK_TEST_RUNNER` then.
///
/// WASI has no processes, so the tests that use this are not built for `target_os = "wasi"`.
#[cfg(not(target_os = "wasi"))]
pub fn seamark_cli() -> std::process::Command {
    // `option_env!`: the other test files, which include this module too, still build without
    // the binary (feature `cli` off).
    let Some(binary) = option_env!("CARGO_BIN_EXE_seamark") else {
        panic!("the seamark binary is not built (feature cli)");
    };
    let runner = std::env::var("SEAMARK_TEST_RUNNER")
        .or_else(|_| std::env::var(cargo_runner_variable()))
        .unwrap_or_default();
    let mut words = runner.split_whitespace();
    match words.next() {
        Some(program) => {
            let mut command = std::process::Command::new(program);
            command.args(words).arg(binary);
            command
        }
        None => std::process::Command::new(binary),
    }
}

/// Runs the `seamark` binary with `args` and waits for it (its output captured). Not on WASI
/// (no processes), as [`seamark_cli`].
#[cfg(not(target_os = "wasi"))]
pub fn run_seamark(args: &[&str]) -> std::process::Output {
    seamark_cli().args(args).output().expect("run seamark")
}

/// An empty directory under the system's temporary directory, unique to this test process.
pub fn empty_temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("seamark-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `CARGO_TARGET_<TRIPLE>_RUNNER` for the (Linux) target these tests were built for, e.g.
/// `CARGO_TARGET_AARCH64_UNKNOWN_LINUX_MUSL_RUNNER`.
#[cfg(not(target_os = "wasi"))]
fn cargo_runner_variable() -> String {
    let abi = if cfg!(target_env = "musl") {
        "_MUSL"
    } else if cfg!(target_env = "gnu") {
        "_GNU"
    } else {
        ""
    };
    format!(
        "CARGO_TARGET_{}_UNKNOWN_{}{abi}_RUNNER",
        std::env::consts::ARCH,
        std::env::consts::OS
    )
    .to_ascii_uppercase()
}

/// `tests/fixtures/golden/<name>`.
pub fn golden_path(name: &str) -> PathBuf {
    root().join("tests/fixtures/golden").join(name)
}

/// Reads and parses a golden JSON file; a missing or malformed golden fails the test.
pub fn read_golden<T: for<'de> Deserialize<'de>>(name: &str) -> T {
    let path = golden_path(name);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read golden {}: {e}", path.display()));
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("malformed golden {}: {e}", path.display()))
}

/// One fixture of tests/fixtures/manifest.json.
#[derive(Debug, Clone, Deserialize)]
pub struct Fixture {
    pub name: String,
    pub file: String,
    pub kind: String,
    pub licence: String,
    pub width: u32,
    pub height: u32,
    pub channels: u32,
    pub bit_depth: u32,
    #[serde(default)]
    pub dictionary: Option<String>,
    #[serde(default)]
    pub markers: Vec<TruthMarker>,
    #[serde(default)]
    pub orientation: Option<u16>,
}

/// A marker the synthetic scene generator drew (ground truth, OpenCV's corner convention).
#[derive(Debug, Clone, Deserialize)]
pub struct TruthMarker {
    pub id: u32,
    pub inverted: bool,
    pub corners: [[f64; 2]; 4],
}

impl Fixture {
    pub fn path(&self) -> PathBuf {
        root().join(&self.file)
    }

    pub fn is_jpeg(&self) -> bool {
        let f = self.file.to_ascii_lowercase();
        f.ends_with(".jpg") || f.ends_with(".jpeg")
    }
}

#[derive(Deserialize)]
struct Manifest {
    fixtures: Vec<Fixture>,
}

/// Every fixture, sorted by name.
pub fn fixtures() -> Vec<Fixture> {
    let path = root().join("tests/fixtures/manifest.json");
    let text = std::fs::read_to_string(&path).expect("tests/fixtures/manifest.json");
    let m: Manifest = serde_json::from_str(&text).expect("manifest.json");
    m.fixtures
}

/// How many of the repeated behavioural checks run: with `SEAMARK_TEST_STRIDE=N` they take every
/// N-th fixture or generated image (`step_by(N)`), unset or 1 all of them. `.ci/run` sets 6 for
/// the emulated suites (aarch64 under qemu-user, wasm32-wasip1 under Wasmtime), where the
/// windowed-search equivalence and the underwater method's no-false-marker checks took ~7 of
/// their 28 minutes at 3; the full sets run natively in the same CI. The parity tests (goldens)
/// never read it: every one of them runs everything on every target.
pub fn stride() -> usize {
    match std::env::var("SEAMARK_TEST_STRIDE") {
        Ok(v) => v
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|&n| n >= 1)
            .unwrap_or_else(|| panic!("SEAMARK_TEST_STRIDE={v:?}: a whole number from 1")),
        Err(_) => 1,
    }
}

/// OpenCV's gray image of a fixture, as recorded in golden/gray.json.
#[derive(Debug, Clone, Deserialize)]
pub struct GrayGolden {
    pub width: u32,
    pub height: u32,
    pub sha256: String,
    pub opencv: String,
    pub imread_grayscale_sha256: String,
    #[serde(default)]
    pub pixels: Option<String>,
    /// For JPEG fixtures: OpenCV's decoded gray image, stored losslessly.
    #[serde(default)]
    pub png: Option<String>,
}

pub fn gray_goldens() -> BTreeMap<String, GrayGolden> {
    read_golden("gray.json")
}

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Lower-case hex XXH3-128 of `bytes` (32 digits, the oracle's `common.xxh3_128`): the digest of
/// the pre-processing goldens, which hash gigabytes per run (tests/fixtures/README.md).
pub fn xxh3_128_hex(bytes: &[u8]) -> String {
    format!("{:032x}", xxhash_rust::xxh3::xxh3_128(bytes))
}

/// Decodes a PNG that holds 8-bit gray pixels (the oracle's `gray/*.png`), without seamark.
pub fn read_gray_png(path: &Path) -> image::GrayImage {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    match img {
        image::DynamicImage::ImageLuma8(g) => g,
        other => panic!(
            "{}: expected 8-bit gray PNG, got {:?}",
            path.display(),
            other.color()
        ),
    }
}

/// OpenCV's gray image of a fixture, read from the fixture file itself by seamark's decoder
/// (its default read: `imread(IMREAD_GRAYSCALE)` for JPEG, `cvtColor(imread(IMREAD_COLOR))`
/// otherwise) and checked against the digest of OpenCV's image in golden/gray.json. So every
/// parity test that starts from a fixture runs end to end from the file, JPEGs included
/// (tests/decode_parity.rs and tests/jpeg_parity.rs prove the reads exact).
pub fn opencv_gray(f: &Fixture) -> image::GrayImage {
    let golden = gray_goldens()
        .remove(&f.name)
        .unwrap_or_else(|| panic!("{}: no gray golden", f.name));
    let bytes = std::fs::read(f.path()).unwrap_or_else(|e| panic!("{}: {e}", f.file));
    let img = seamark::decode::decode(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}", f.file))
        .image;
    assert_eq!(
        sha256_hex(img.as_raw()),
        golden.sha256,
        "{}: seamark's read of the file differs from OpenCV's gray image",
        f.name
    );
    img
}

/// A camera as the oracle writes it in its pose and rig goldens.
#[derive(Debug, Clone, Deserialize)]
pub struct OracleCamera {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub dist: Vec<f64>,
    pub width: u32,
    pub height: u32,
}

impl OracleCamera {
    /// The camera model, with its distortion and image size.
    pub fn camera(&self) -> seamark::pose::Camera {
        seamark::pose::Camera::new(self.fx, self.fy, self.cx, self.cy)
            .unwrap()
            .with_distortion(seamark::pose::Distortion::new(&self.dist).unwrap())
            .with_image_size(self.width, self.height)
    }
}

/// `cvtColor(COLOR_BGR2GRAY)` of an RGB image with OpenCV's weights, written out here so that
/// the simulator's tests do not depend on the detector's own conversion (in `decode`).
pub fn gray_of_rgb(img: &image::RgbImage) -> image::GrayImage {
    image::GrayImage::from_fn(img.width(), img.height(), |x, y| {
        let p = img.get_pixel(x, y);
        let v = (4899 * p[0] as u32 + 9617 * p[1] as u32 + 1868 * p[2] as u32 + 8192) >> 14;
        image::Luma([v as u8])
    })
}
