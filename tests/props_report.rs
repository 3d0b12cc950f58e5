//! Properties of the report's counting (issue 13): percentages stay within 0–100, a marker is
//! never detected in more frames than were counted, every marker of a method is counted over the
//! same frames without truth, and with truth the range table sums to the detection table.

// `seamark::report` is the `report` feature, which the wasm32-wasip1 suite leaves out: plotters
// 0.3.7 compiles its ab_glyph text for no wasm32 target.
#![cfg(feature = "report")]

use proptest::prelude::*;
use seamark::report::tables::{detection_rows, range_rows};
use seamark::report::{Counting, RangeBins, Truth, parse_dataset};

const C: &str = r#""corners":[[0,0],[9,0],[9,9],[0,9]]"#;

/// (method index, detected ids, present ids with ranges) per image.
type Frame = (usize, Vec<u32>, Vec<(u32, f64)>);

fn frames() -> impl Strategy<Value = Vec<Frame>> {
    prop::collection::vec(
        (
            0usize..3,
            prop::collection::vec(0u32..6, 0..5),
            prop::collection::vec((0u32..6, 0.0f64..8.0), 0..5),
        ),
        0..25,
    )
}

fn inputs(frames: &[Frame]) -> (String, String) {
    let methods = ["none", "clahe", "underwater"];
    let mut jsonl = String::new();
    let mut images = Vec::new();
    for (k, (m, found, present)) in frames.iter().enumerate() {
        let markers: Vec<String> = found
            .iter()
            .map(|id| format!(r#"{{"id":{id},{C}}}"#))
            .collect();
        jsonl.push_str(&format!(
            r#"{{"path":"set/img_{k}.png","frame":null,"method":"{}","markers":[{}],"elapsed_ms":{}}}"#,
            methods[*m],
            markers.join(","),
            k + 1
        ));
        jsonl.push('\n');
        let mut seen = Vec::new();
        let present: Vec<String> = present
            .iter()
            .filter(|(id, _)| {
                let fresh = !seen.contains(id);
                seen.push(*id);
                fresh
            })
            .map(|(id, r)| format!(r#"{{"id":{id},"range_m":{r}}}"#))
            .collect();
        images.push(format!(
            r#"{{"file":"img_{k}.png","markers":[{}]}}"#,
            present.join(",")
        ));
    }
    (jsonl, format!(r#"{{"images":[{}]}}"#, images.join(",")))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn counts_are_consistent(frames in frames()) {
        let (jsonl, truth_text) = inputs(&frames);
        let ds = parse_dataset("d", "d.jsonl", &jsonl).unwrap();
        let truth = Truth::parse(&truth_text, "truth.json").unwrap();
        let bins = RangeBins::new(vec![0.0, 1.0, 2.5, 4.0]).unwrap();
        for with_truth in [false, true] {
            let c = Counting { frames: None, truth: with_truth.then_some(&truth) };
            let rows = detection_rows(&ds, &c).unwrap();
            for r in &rows {
                prop_assert!(r.detected <= r.frames, "{r:?}");
                if let Some(p) = r.percent() {
                    prop_assert!((0.0..=100.0).contains(&p), "{r:?}");
                    prop_assert!((p - 100.0 * r.detected as f64 / r.frames as f64).abs() < 1e-9);
                } else {
                    prop_assert_eq!(r.frames, 0);
                }
                if !with_truth && !r.method.is_empty() {
                    let n = ds.records.iter().filter(|x| x.method == r.method).count();
                    prop_assert_eq!(r.frames, n, "all frames count for every marker");
                }
            }
            let ranges = range_rows(&ds, &c, &bins).unwrap();
            for g in &ranges {
                prop_assert!(g.detected <= g.frames);
                prop_assert!(g.percent().is_some_and(|p| (0.0..=100.0).contains(&p)));
            }
            if with_truth {
                // Open bins below and above the edges: every presence is in exactly one bin.
                for r in rows.iter().filter(|r| r.marker.is_some()) {
                    let (f, d) = ranges
                        .iter()
                        .filter(|g| g.method == r.method && Some(g.marker) == r.marker)
                        .fold((0, 0), |(f, d), g| (f + g.frames, d + g.detected));
                    prop_assert_eq!((f, d), (r.frames, r.detected), "{:?}", r);
                }
            }
        }
        if ds.records.is_empty() {
            prop_assert_eq!(detection_rows(&ds, &Counting { frames: None, truth: None }).unwrap().len(), 1);
        }
    }
}
