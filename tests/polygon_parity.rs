//! `approx_poly_dp`, `is_contour_convex`, `arc_length` and `point_polygon_test` against OpenCV
//! 4.14 (golden/contours.json `approx`, golden/polygon.json).

use crate::common;

use common::binary_inputs::{InputBuilder, InputSpec, first_bad_block, points_text, serialise};
use seamark::contours::{ContourFinder, Contours};
use seamark::polygon::{approx_poly_dp, arc_length, is_contour_convex, point_polygon_test};
use seamark::{Point, Point2f};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct ContoursGolden {
    approx_variants: Vec<Variant>,
    gray_fixups: BTreeMap<String, Vec<(usize, u8)>>,
    inputs: Vec<InputRecord>,
}

#[derive(Deserialize)]
struct Variant {
    name: String,
    rate: f64,
    abs: f64,
    closed: bool,
}

#[derive(Deserialize)]
struct InputRecord {
    #[serde(flatten)]
    spec: InputSpec,
    count: usize,
    approx: ApproxRecord,
}

#[derive(Deserialize)]
struct ApproxRecord {
    min_len: usize,
    step: usize,
    selected: usize,
    arc_length_sha256: String,
    variants: BTreeMap<String, VariantRecord>,
}

#[derive(Deserialize)]
struct VariantRecord {
    sha256: String,
    vertices: usize,
    block_size: usize,
    block_sha256: Vec<String>,
    #[serde(default)]
    quads: Option<usize>,
    #[serde(default)]
    convex_quads: Option<usize>,
    #[serde(default)]
    convex_sha256: Option<String>,
    #[serde(default)]
    results: Option<Vec<String>>,
}

#[test]
fn approx_poly_dp_convexity_and_arc_length_match_opencv() {
    let golden: ContoursGolden = common::read_golden("contours.json");
    assert_eq!(golden.approx_variants.len(), 3);
    let mut builder = InputBuilder::new(golden.gray_fixups.clone());
    let mut finder = ContourFinder::new();
    let mut set = Contours::new();
    let mut failures: Vec<String> = Vec::new();
    let (mut inputs, mut approximated, mut quads, mut convex) = (0usize, 0usize, 0usize, 0usize);
    for rec in &golden.inputs {
        let img = builder.build(&rec.spec);
        finder.find(&img, 0, usize::MAX, &mut set).unwrap();
        assert_eq!(set.len(), rec.count, "{}: contours", rec.spec.label());
        let all: Vec<&[Point]> = set.iter().collect();
        let long: Vec<&[Point]> = all
            .iter()
            .copied()
            .filter(|c| c.len() >= rec.approx.min_len)
            .collect();
        let step = long.len().div_ceil(400).max(1);
        assert_eq!(
            step,
            rec.approx.step,
            "{}: selection step",
            rec.spec.label()
        );
        let sel: Vec<&[Point]> = long.iter().copied().step_by(step).collect();
        assert_eq!(sel.len(), rec.approx.selected, "{}", rec.spec.label());
        inputs += 1;

        let lengths: Vec<u8> = sel
            .iter()
            .flat_map(|c| arc_length(c, true).to_le_bytes())
            .collect();
        if common::sha256_hex(&lengths) != rec.approx.arc_length_sha256 {
            failures.push(format!("{}: arc_length differs", rec.spec.label()));
        }

        for var in &golden.approx_variants {
            let g = &rec.approx.variants[&var.name];
            let results: Vec<Vec<Point>> = sel
                .iter()
                .map(|c| {
                    let eps = var.rate * c.len() as f64 + var.abs;
                    approx_poly_dp(c, eps, var.closed).unwrap()
                })
                .collect();
            approximated += results.len();
            let refs: Vec<&[Point]> = results.iter().map(Vec::as_slice).collect();
            let hash = common::sha256_hex(&serialise(refs.iter().copied()));
            let vertices: usize = results.iter().map(Vec::len).sum();
            if hash != g.sha256 || vertices != g.vertices {
                let mut msg = format!(
                    "{} / {}: {vertices} vertices, OpenCV {}",
                    rec.spec.label(),
                    var.name,
                    g.vertices
                );
                let first = match &g.results {
                    Some(expected) => expected
                        .iter()
                        .zip(&refs)
                        .position(|(e, r)| *e != points_text(r))
                        .map(|k| (k, Some(expected[k].clone()))),
                    None => first_bad_block(&refs, g.block_size, &g.block_sha256)
                        .map(|b| (b * g.block_size, None)),
                };
                if let Some((k, expected)) = first {
                    msg += &format!(
                        "\n  selected contour #{k} ({} points): {}\n  ours:   {}",
                        sel[k].len(),
                        points_text(sel[k]),
                        points_text(refs[k])
                    );
                    if let Some(e) = expected {
                        msg += &format!("\n  OpenCV: {e}");
                    } else {
                        msg += "\n  (first contour of the first differing block)";
                    }
                }
                failures.push(msg);
            }
            if let (Some(q), Some(cq), Some(ch)) = (g.quads, g.convex_quads, &g.convex_sha256) {
                let flags: Vec<u8> = results
                    .iter()
                    .filter(|r| r.len() == 4)
                    .map(|r| u8::from(is_contour_convex(r)))
                    .collect();
                let n_convex = flags.iter().filter(|&&f| f == 1).count();
                quads += flags.len();
                convex += n_convex;
                if flags.len() != q || n_convex != cq || common::sha256_hex(&flags) != *ch {
                    failures.push(format!(
                        "{}: {} quads / {n_convex} convex, OpenCV {q} / {cq} (or flags differ)",
                        rec.spec.label(),
                        flags.len()
                    ));
                }
            }
        }
    }
    eprintln!(
        "polygon parity: {inputs} inputs, {approximated} approximations \
         ({} variants), {quads} quads of which {convex} convex",
        golden.approx_variants.len()
    );
    assert!(
        failures.is_empty(),
        "{} differences:\n{}",
        failures.len(),
        failures
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(inputs, golden.inputs.len());
    assert!(approximated > 50_000, "only {approximated} approximations");
    assert!(
        quads > 1000 && convex > 1000,
        "{quads} quads, {convex} convex"
    );
}

#[derive(Deserialize)]
struct PolygonGolden {
    point_polygon_test: Vec<PptCase>,
    is_contour_convex: Vec<ConvexCase>,
}

#[derive(Deserialize)]
struct PptCase {
    quad: [f64; 8],
    pt: [f64; 2],
    inside: f64,
    dist: f64,
}

#[derive(Deserialize)]
struct ConvexCase {
    polygon: Vec<[i32; 2]>,
    convex: bool,
}

#[test]
fn point_polygon_test_matches_opencv() {
    let golden: PolygonGolden = common::read_golden("polygon.json");
    let cases = &golden.point_polygon_test;
    assert!(cases.len() >= 1000);
    let (mut on_edge, mut inside, mut outside) = (0, 0, 0);
    for (i, c) in cases.iter().enumerate() {
        let quad: Vec<Point2f> = c
            .quad
            .chunks_exact(2)
            .map(|p| Point2f::new(p[0] as f32, p[1] as f32))
            .collect();
        let pt = Point2f::new(c.pt[0] as f32, c.pt[1] as f32);
        let r = point_polygon_test(&quad, pt, false);
        let d = point_polygon_test(&quad, pt, true);
        assert_eq!(
            r.to_bits(),
            c.inside.to_bits(),
            "case {i}: inside {r} vs {}",
            c.inside
        );
        assert_eq!(
            d.to_bits(),
            c.dist.to_bits(),
            "case {i}: distance {d} vs {}",
            c.dist
        );
        match r {
            0.0 => on_edge += 1,
            1.0 => inside += 1,
            _ => outside += 1,
        }
    }
    eprintln!(
        "pointPolygonTest: {} cases, {on_edge} on the boundary, {inside} inside, {outside} outside",
        cases.len()
    );
    assert!(on_edge > 100 && inside > 100 && outside > 100);
}

#[test]
fn is_contour_convex_matches_opencv() {
    let golden: PolygonGolden = common::read_golden("polygon.json");
    let cases = &golden.is_contour_convex;
    assert!(cases.len() >= 1000);
    let mut convex = 0;
    for (i, c) in cases.iter().enumerate() {
        let poly: Vec<Point> = c.polygon.iter().map(|p| Point::new(p[0], p[1])).collect();
        assert_eq!(
            is_contour_convex(&poly),
            c.convex,
            "case {i}: {:?}",
            c.polygon
        );
        convex += usize::from(c.convex);
    }
    assert!(
        convex > 100 && convex < cases.len() - 100,
        "{convex} convex"
    );
}
