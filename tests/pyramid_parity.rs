//! Image scaling against OpenCV 4.14 (golden/pyramid.json from tools/oracle/seamark_oracle/refine.py):
//! `cv::resize(INTER_LINEAR)` at the Aruco3 factors and others (down and up), `cv::pyrDown` and the
//! levels of `cv::buildPyramid`, on the gray fixtures and the 240 random images; and the Aruco3
//! segmentation size.

use crate::common;
use crate::refine_common;

use refine_common::{Images, Loader, hex_pixels};
use seamark::pyramid::{aruco3_plan, build_pyramid, pyr_down, resize_linear};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Golden {
    fixtures: BTreeMap<String, Loader>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    image: String,
    width: u32,
    height: u32,
    resize: Vec<Resize>,
    pyr_down: ImageRecord,
    pyramid: Vec<ImageRecord>,
}

#[derive(Deserialize)]
struct Resize {
    label: String,
    target: [u32; 2],
    result: ImageRecord,
}

#[derive(Deserialize)]
struct ImageRecord {
    width: u32,
    height: u32,
    sha256: String,
    #[serde(default)]
    pixels: Option<String>,
}

/// Compares an image with a golden record; on a difference, says where (when the golden has the
/// pixels) instead of only "hash differs".
fn check(what: &str, got: &image::GrayImage, want: &ImageRecord) -> bool {
    assert_eq!(
        (got.width(), got.height()),
        (want.width, want.height),
        "{what}: size"
    );
    if common::sha256_hex(got.as_raw()) == want.sha256 {
        return true;
    }
    if let Some(hex) = &want.pixels {
        let px = hex_pixels(hex);
        let diff: Vec<usize> = (0..px.len())
            .filter(|&i| px[i] != got.as_raw()[i])
            .collect();
        let i = diff[0];
        eprintln!(
            "{what}: {} of {} pixels differ, first at ({}, {}): got {}, OpenCV {}",
            diff.len(),
            px.len(),
            i as u32 % want.width,
            i as u32 / want.width,
            got.as_raw()[i],
            px[i]
        );
    } else {
        eprintln!("{what}: hash differs");
    }
    false
}

#[test]
fn resize_linear_bit_identical() {
    let g: Golden = common::read_golden("pyramid.json");
    let mut images = Images::new(g.fixtures);
    let (mut n, mut ok, mut up, mut down, mut aruco3) = (0, 0, 0, 0, 0);
    for case in &g.cases {
        let img = images.get(&case.image).clone();
        assert_eq!((img.width(), img.height()), (case.width, case.height));
        for r in &case.resize {
            let out = resize_linear(&img, r.target[0], r.target[1]).unwrap();
            n += 1;
            if check(
                &format!("{} resize {} to {:?}", case.image, r.label, r.target),
                &out,
                &r.result,
            ) {
                ok += 1;
            }
            if r.target[0] > case.width || r.target[1] > case.height {
                up += 1;
            }
            if r.target[0] < case.width || r.target[1] < case.height {
                down += 1;
            }
            if r.label.starts_with("aruco3") {
                aruco3 += 1;
            }
        }
    }
    eprintln!("resize: {ok}/{n} bit-identical ({up} enlarging, {down} shrinking, {aruco3} Aruco3)");
    assert!(
        n > 2_000 && up > 500 && down > 1_000 && aruco3 > 700,
        "{n} {up} {down} {aruco3}"
    );
    assert_eq!(ok, n);
}

#[test]
fn pyr_down_and_build_pyramid_bit_identical() {
    let g: Golden = common::read_golden("pyramid.json");
    let mut images = Images::new(g.fixtures);
    let (mut n, mut ok, mut odd) = (0, 0, 0);
    for case in &g.cases {
        let img = images.get(&case.image).clone();
        let once = pyr_down(&img).unwrap();
        n += 1;
        if check(&format!("{} pyrDown", case.image), &once, &case.pyr_down) {
            ok += 1;
        }
        if case.width % 2 == 1 || case.height % 2 == 1 {
            odd += 1;
        }
        let levels = build_pyramid(&img, case.pyramid.len()).unwrap();
        assert_eq!(levels.len(), case.pyramid.len() + 1);
        assert_eq!(levels[0], img);
        for (k, (got, want)) in levels[1..].iter().zip(&case.pyramid).enumerate() {
            n += 1;
            if check(&format!("{} level {}", case.image, k + 1), got, want) {
                ok += 1;
            }
        }
    }
    eprintln!("pyrDown / buildPyramid: {ok}/{n} levels bit-identical ({odd} odd-sized sources)");
    assert!(n > 1_000 && odd > 100, "{n} {odd}");
    assert_eq!(ok, n);
}

/// The segmentation sizes the oracle computed with float32 `fxfy` are the ones [`aruco3_plan`]
/// gives.
#[test]
fn aruco3_segmentation_sizes_match() {
    let g: Golden = common::read_golden("pyramid.json");
    let mut n = 0;
    for case in &g.cases {
        for r in case
            .resize
            .iter()
            .filter(|r| r.label.starts_with("aruco3_"))
        {
            let ratio: f32 = r.label["aruco3_".len()..].parse().unwrap();
            let plan = aruco3_plan(case.width, case.height, 32, ratio).unwrap();
            if plan.fxfy == 1.0 {
                continue;
            }
            assert_eq!(
                plan.segmentation_size,
                (r.target[0], r.target[1]),
                "{} ratio {ratio}",
                case.image
            );
            n += 1;
        }
    }
    assert!(n > 700, "{n}");
}
