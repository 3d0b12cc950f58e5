//! Every pre-processing operation, byte for byte against OpenCV 4.14, on every fixture's gray
//! image and on every random image, over the spread of parameters the oracle recorded
//! (tools/oracle/seamark_oracle/preprocess.py; format in tests/fixtures/README.md).

use crate::common;

use common::random_images;
use image::GrayImage;
use seamark::preprocess::{self, *};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};

#[derive(Deserialize)]
struct Golden {
    digest: String,
    digest_hex_digits: usize,
    small: usize,
    ops: Vec<String>,
    #[serde(default)]
    sweep_thresholds: Vec<u8>,
    #[serde(default)]
    count: Option<usize>,
    images: BTreeMap<String, Record>,
}

#[derive(Deserialize)]
struct Record {
    width: u32,
    height: u32,
    min: u8,
    max: u8,
    otsu: u8,
    out: Vec<String>,
    #[serde(default)]
    pixels: Option<Vec<String>>,
    #[serde(default)]
    sweep: Option<Vec<String>>,
}

fn wh(s: &str) -> (u32, u32) {
    let (w, h) = s.split_once('x').unwrap_or_else(|| panic!("bad size {s}"));
    (w.parse().unwrap(), h.parse().unwrap())
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("bad number {s}"))
}

/// Runs the operation an oracle spec string names (see preprocess.py).
fn run(spec: &str, g: &GrayImage) -> GrayImage {
    let parts: Vec<&str> = spec.split(':').collect();
    let r = match parts[0] {
        "clahe" => {
            let (tiles_x, tiles_y) = wh(parts[2]);
            clahe(
                g,
                &ClaheParams {
                    clip_limit: num(parts[1]),
                    tiles_x,
                    tiles_y,
                },
            )
        }
        "normalize" => min_max_normalize(
            g,
            &NormalizeParams {
                alpha: num(parts[1]),
                beta: num(parts[2]),
            },
        ),
        "invert" => Ok(invert(g)),
        "blur" => {
            let (kernel_width, kernel_height) = wh(parts[1]);
            box_blur(
                g,
                &BlurParams {
                    kernel_width,
                    kernel_height,
                },
            )
        }
        "threshold" | "threshold_inv" => threshold(
            g,
            &ThresholdParams {
                thresh: num(parts[1]),
                inverse: parts[0] == "threshold_inv",
            },
        ),
        "otsu" | "otsu_inv" => Ok(otsu(
            g,
            &OtsuParams {
                inverse: parts[0] == "otsu_inv",
            },
        )
        .1),
        "adaptive" | "adaptive_inv" => adaptive_threshold(
            g,
            &AdaptiveThresholdParams {
                block_size: parts[1].parse().unwrap(),
                c: num(parts[2]),
                inverse: parts[0] == "adaptive_inv",
            },
        ),
        "method_clahe" => method_clahe(g, &MethodClaheParams::default()),
        "method_normalize" => Ok(method_normalize(g)),
        other => panic!("the oracle lists an operation the test does not know: {other}"),
    };
    r.unwrap_or_else(|e| panic!("{spec}: {e}"))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap())
        .collect()
}

/// The golden must cover at least the parameters issue 3 asks for.
fn assert_required_spread(ops: &[String]) {
    let have: BTreeSet<&str> = ops.iter().map(|s| s.as_str()).collect();
    let mut required = vec![
        "invert".to_string(),
        "otsu".into(),
        "otsu_inv".into(),
        "method_clahe".into(),
        "method_normalize".into(),
        "normalize:0:255".into(),
    ];
    for c in ["0", "1", "2", "40"] {
        for g in ["1x1", "8x8", "4x6", "16x16"] {
            required.push(format!("clahe:{c}:{g}"));
        }
    }
    for k in ["1x1", "3x3", "5x5", "7x7", "3x5"] {
        required.push(format!("blur:{k}"));
    }
    for t in ["0", "5", "127", "250", "255"] {
        required.push(format!("threshold:{t}"));
        required.push(format!("threshold_inv:{t}"));
    }
    for b in ["3", "13", "23", "51"] {
        required.push(format!("adaptive:{b}:7"));
        required.push(format!("adaptive_inv:{b}:7"));
    }
    for r in &required {
        assert!(have.contains(r.as_str()), "golden lacks required op {r}");
    }
}

struct Tally {
    digits: usize,
    compared: usize,
    failures: Vec<String>,
}

impl Tally {
    fn check(
        &mut self,
        what: &str,
        rec: &Record,
        ours: &GrayImage,
        want: &str,
        pixels: Option<&str>,
    ) {
        self.compared += 1;
        let got = &common::xxh3_128_hex(ours.as_raw())[..self.digits];
        let mut msg = None;
        if (ours.width(), ours.height()) != (rec.width, rec.height) {
            msg = Some(format!("size {}x{}", ours.width(), ours.height()));
        } else if got != want {
            msg = Some(format!("digest {got} != OpenCV {want}"));
        }
        if let Some(p) = pixels {
            let want_px = unhex(p);
            if want_px != ours.as_raw().as_slice() {
                let diff = want_px
                    .iter()
                    .zip(ours.as_raw())
                    .filter(|(a, b)| a != b)
                    .count();
                msg = Some(format!(
                    "{diff} pixels differ: ours {} OpenCV {p}",
                    hex(ours.as_raw())
                ));
            }
        }
        if let Some(m) = msg {
            self.failures.push(format!(
                "{what} ({}x{}, min {} max {} otsu {}): {m}",
                rec.width, rec.height, rec.min, rec.max, rec.otsu
            ));
        }
    }
}

fn check_image(t: &mut Tally, golden: &Golden, name: &str, g: &GrayImage) {
    let rec = &golden.images[name];
    assert_eq!(
        (g.width(), g.height()),
        (rec.width, rec.height),
        "{name}: input size"
    );
    // The debugging values must agree too (they are what a failure message relies on).
    let (mn, mx) = (
        g.as_raw().iter().copied().min().unwrap_or(0),
        g.as_raw().iter().copied().max().unwrap_or(0),
    );
    assert_eq!((mn, mx), (rec.min, rec.max), "{name}: min/max of the input");
    assert_eq!(otsu_level(g), rec.otsu, "{name}: Otsu level");
    assert_eq!(rec.out.len(), golden.ops.len(), "{name}: one digest per op");
    if g.width() as usize * g.height() as usize <= golden.small {
        assert!(rec.pixels.is_some(), "{name}: small image without pixels");
    }
    for (k, op) in golden.ops.iter().enumerate() {
        let ours = run(op, g);
        let px = rec.pixels.as_ref().map(|p| p[k].as_str());
        assert_eq!(t.digits, golden.digest_hex_digits);
        t.check(&format!("{name} {op}"), rec, &ours, &rec.out[k], px);
    }
    if let Some(sweep) = &rec.sweep {
        assert_eq!(
            sweep.len(),
            golden.sweep_thresholds.len(),
            "{name}: sweep length"
        );
        let it = iterative_threshold(g, &IterativeThresholdParams::default()).unwrap();
        let mut seen = 0;
        for ((thr, ours), (want_t, want)) in it.zip(golden.sweep_thresholds.iter().zip(sweep)) {
            assert_eq!(thr, *want_t, "{name}: sweep thresholds");
            t.check(&format!("{name} sweep t={thr}"), rec, &ours, want, None);
            seen += 1;
        }
        assert_eq!(seen, sweep.len(), "{name}: sweep iterator length");
    }
}

/// The goldens name their digest; the comparison below computes XXH3-128 only.
fn assert_xxh3_128_digests(golden: &Golden) {
    assert_eq!(golden.digest, "xxh3_128", "the goldens' digest");
    assert_eq!(golden.digest_hex_digits, 32, "XXH3-128 is 32 hex digits");
}

fn finish(t: Tally, expected: usize) {
    let n = t.failures.len();
    for f in t.failures.iter().take(40) {
        eprintln!("MISMATCH {f}");
    }
    assert_eq!(n, 0, "{n} of {} outputs differ from OpenCV", t.compared);
    assert_eq!(t.compared, expected, "number of comparisons");
    eprintln!("{} outputs byte-identical to OpenCV", t.compared);
}

#[test]
fn every_fixture_every_operation_matches_opencv() {
    let golden: Golden = common::read_golden("preprocess.json");
    assert_required_spread(&golden.ops);
    assert_xxh3_128_digests(&golden);
    assert_eq!(
        golden.sweep_thresholds,
        (0..=255).step_by(5).collect::<Vec<u8>>()
    );
    let fixtures = common::fixtures();
    let grays = common::gray_goldens();
    assert_eq!(
        golden.images.len(),
        fixtures.len(),
        "one record per fixture"
    );
    let mut t = Tally {
        digits: golden.digest_hex_digits,
        compared: 0,
        failures: vec![],
    };
    for f in &fixtures {
        let g = if f.is_jpeg() {
            let png = grays[&f.name].png.as_ref().expect("JPEG gray PNG");
            common::read_gray_png(&common::root().join(png))
        } else {
            let bytes = std::fs::read(f.path()).unwrap();
            seamark::decode::decode(&bytes)
                .unwrap_or_else(|e| panic!("{}: {e}", f.name))
                .image
        };
        assert_eq!(
            common::sha256_hex(g.as_raw()),
            grays[&f.name].sha256,
            "{}: input is not OpenCV's gray image",
            f.name
        );
        check_image(&mut t, &golden, &f.name, &g);
    }
    let expected = fixtures.len() * (golden.ops.len() + golden.sweep_thresholds.len());
    finish(t, expected);
}

#[test]
fn every_random_image_every_operation_matches_opencv() {
    let golden: Golden = common::read_golden("preprocess_random.json");
    assert_required_spread(&golden.ops);
    assert_xxh3_128_digests(&golden);
    assert_eq!(golden.count, Some(random_images::COUNT));
    assert_eq!(golden.images.len(), random_images::COUNT);
    let mut t = Tally {
        digits: golden.digest_hex_digits,
        compared: 0,
        failures: vec![],
    };
    for i in 0..random_images::COUNT {
        let (g, _) = random_images::generate(i);
        check_image(&mut t, &golden, &i.to_string(), &g);
    }
    let expected = random_images::COUNT * golden.ops.len();
    finish(t, expected);
}

#[test]
fn the_module_reexports_are_the_functions() {
    // A cheap guard that the preprocess facade stays complete.
    let g = GrayImage::from_raw(2, 1, vec![0, 255]).unwrap();
    assert_eq!(preprocess::invert(&g).as_raw(), &vec![255, 0]);
}
