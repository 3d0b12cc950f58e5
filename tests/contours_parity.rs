//! `find_contours` against OpenCV 4.14's `findContours(RETR_LIST, CHAIN_APPROX_NONE)` on every
//! input of golden/contours.json: same number of contours, same point sequences, same order.

use crate::common;

use common::binary_inputs::{InputBuilder, InputSpec, first_bad_block, points_text, serialise};
use seamark::Point;
use seamark::contours::{ContourFinder, Contours, find_contours};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Golden {
    opencv: String,
    gray_fixups: BTreeMap<String, Vec<(usize, u8)>>,
    inputs: Vec<InputRecord>,
}

#[derive(Deserialize)]
struct InputRecord {
    #[serde(flatten)]
    spec: InputSpec,
    count: usize,
    points: usize,
    sha256: String,
    tru_nonzero_area_checked: usize,
    block_size: usize,
    block_sha256: Vec<String>,
    #[serde(default)]
    contours: Option<Vec<String>>,
}

/// What differs between our contours and the golden, for the failure message.
fn explain(rec: &InputRecord, ours: &[&[Point]]) -> String {
    let mut msg = format!(
        "{}: {} contours / {} points, OpenCV {} / {}",
        rec.spec.label(),
        ours.len(),
        ours.iter().map(|c| c.len()).sum::<usize>(),
        rec.count,
        rec.points
    );
    if let Some(expected) = &rec.contours {
        for (i, e) in expected.iter().enumerate() {
            let got = ours.get(i).map(|c| points_text(c));
            if got.as_deref() != Some(e.as_str()) {
                msg += &format!(
                    "\n  first differing contour #{i}:\n    OpenCV: {e}\n    ours:   {}",
                    got.unwrap_or_else(|| "(missing)".into())
                );
                return msg;
            }
        }
        if ours.len() > expected.len() {
            msg += &format!(
                "\n  extra contour #{}: {}",
                expected.len(),
                points_text(ours[expected.len()])
            );
        }
        return msg;
    }
    match first_bad_block(ours, rec.block_size, &rec.block_sha256) {
        Some(b) => {
            let i = b * rec.block_size;
            msg += &format!(
                "\n  first differing block: contours {i}..{}",
                i + rec.block_size
            );
            if let Some(c) = ours.get(i) {
                let head: Vec<Point> = c.iter().take(12).copied().collect();
                msg += &format!(
                    "\n  our contour #{i}: {} points, starts {}",
                    c.len(),
                    points_text(&head)
                );
            }
        }
        None => msg += "\n  all block hashes agree (difference after the last block?)",
    }
    msg
}

#[test]
fn find_contours_matches_opencv_on_every_input() {
    let golden: Golden = common::read_golden("contours.json");
    assert!(
        golden.opencv.starts_with("4.14"),
        "golden from {}",
        golden.opencv
    );
    let fixtures = common::fixtures().len();
    let by_source = |s: &str| golden.inputs.iter().filter(|r| r.spec.source == s).count();
    assert_eq!(by_source("fixture"), 3 * fixtures, "fixture inputs");
    assert_eq!(
        by_source("random"),
        2 * common::random_images::COUNT,
        "random inputs"
    );
    assert!(by_source("tricky") >= 40, "tricky inputs");

    let mut builder = InputBuilder::new(golden.gray_fixups.clone());
    let mut finder = ContourFinder::new();
    let mut set = Contours::new();
    let (mut inputs, mut contours, mut points, mut tru) = (0usize, 0usize, 0usize, 0usize);
    let mut failures = Vec::new();
    for rec in &golden.inputs {
        let img = builder.build(&rec.spec);
        finder.find(&img, 0, usize::MAX, &mut set).unwrap();
        let ours: Vec<&[Point]> = set.iter().collect();
        let bytes = serialise(ours.iter().copied());
        inputs += 1;
        contours += ours.len();
        points += ours.iter().map(|c| c.len()).sum::<usize>();
        tru += rec.tru_nonzero_area_checked;
        if ours.len() != rec.count || common::sha256_hex(&bytes) != rec.sha256 {
            failures.push(explain(rec, &ours));
        }
    }
    eprintln!(
        "contours parity: {inputs} inputs, {contours} contours, {points} points compared \
         ({tru} nonzero-area contours also checked against findTRUContours by the oracle)"
    );
    assert!(
        failures.is_empty(),
        "{} of {inputs} inputs differ from OpenCV:\n{}",
        failures.len(),
        failures
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(inputs, golden.inputs.len());
    assert_eq!(
        contours,
        golden.inputs.iter().map(|r| r.count).sum::<usize>()
    );
    assert!(contours > 1_000_000, "only {contours} contours compared");
}

#[test]
fn plain_function_equals_the_finder() {
    // `find_contours` (one Vec per contour) and `ContourFinder` give the same list.
    let golden: Golden = common::read_golden("contours.json");
    let mut builder = InputBuilder::new(golden.gray_fixups.clone());
    let mut n = 0;
    for rec in golden
        .inputs
        .iter()
        .filter(|r| r.spec.source == "tricky" && r.contours.is_some())
    {
        let img = builder.build(&rec.spec);
        let plain = find_contours(&img).unwrap();
        let texts: Vec<String> = plain.iter().map(|c| points_text(&c.points)).collect();
        assert_eq!(Some(&texts), rec.contours.as_ref(), "{}", rec.spec.label());
        n += 1;
    }
    assert!(n >= 40);
}
