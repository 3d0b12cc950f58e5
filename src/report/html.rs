//! `report.html`: one self-contained page (inline CSS and SVG, no script, no network) with the
//! inputs, the counting rules, every table and every figure.

use super::Report;
use super::tables::RigRow;
use std::fmt::Write;

/// The columns of `rig.csv`.
pub const RIG_COLUMNS: [&str; 14] = [
    "dataset",
    "method",
    "frames",
    "rig_frames",
    "x_mean",
    "y_mean",
    "z_mean",
    "x_std",
    "y_std",
    "z_std",
    "distance_mean",
    "distance_std",
    "rotation_spread_deg",
    "reprojection_error_mean",
];

/// A `rig.csv` row's cells.
pub fn rig_cells(r: &RigRow) -> Vec<String> {
    let mut v = vec![
        r.dataset.clone(),
        r.method.clone(),
        r.frames.to_string(),
        r.rig_frames.to_string(),
    ];
    let m = |x: f64| super::rounded(x, 6);
    v.extend(r.mean.iter().copied().map(m));
    v.extend(r.std.iter().copied().map(m));
    v.push(m(r.distance_mean));
    v.push(m(r.distance_std));
    v.push(super::rounded(r.rotation_spread_deg, 4));
    v.push(super::rounded(r.reprojection_error_mean, 4));
    v
}

/// HTML-escapes text.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

fn pct(p: Option<f64>) -> String {
    p.map(|v| format!("{v:.1}")).unwrap_or_else(|| "–".into())
}

fn table(out: &mut String, header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) {
    out.push_str("<table><thead><tr>");
    for h in header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead><tbody>");
    for r in rows {
        out.push_str("<tr>");
        for c in r {
            // Numbers (and "75.0 (3/4)") align right, text left.
            let numeric = c
                .split_whitespace()
                .next()
                .is_some_and(|w| w == "–" || w.parse::<f64>().is_ok());
            let class = if numeric { " class=\"n\"" } else { "" };
            let _ = write!(out, "<td{class}>{}</td>", escape(&c));
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>\n");
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'DejaVu Sans',sans-serif;max-width:1040px;margin:2em auto;padding:0 1em;color:#111;line-height:1.45}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}th,td{border:1px solid #bbb;padding:0.2em 0.55em;text-align:left}\
th{background:#f0f0f0}td.n{text-align:right;font-variant-numeric:tabular-nums}figure{margin:1.2em 0}\
figure svg{max-width:100%;height:auto}figcaption{font-size:0.9em;color:#444}code{background:#f4f4f4;padding:0 0.2em}";

/// The page. `svgs`: (file stem, title, SVG text) of each figure.
pub fn page(r: &Report, svgs: &[(String, String, String)]) -> String {
    let mut o = String::new();
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>seamark report</title><style>{STYLE}</style></head><body>\n<h1>Marker detection report</h1>\n"
    );
    // Inputs.
    o.push_str("<h2>Inputs</h2>\n");
    table(
        &mut o,
        &[
            "dataset",
            "file",
            "dictionary",
            "records",
            "failed",
            "methods",
            "counting rule",
        ],
        r.datasets.iter().zip(&r.rules).map(|(d, rule)| {
            vec![
                d.name.clone(),
                d.source.clone(),
                d.dictionary.clone().unwrap_or_else(|| "–".into()),
                d.records.len().to_string(),
                d.failed.len().to_string(),
                d.methods().join(", "),
                rule.clone(),
            ]
        }),
    );
    for d in r.datasets.iter().filter(|d| d.records.is_empty()) {
        let _ = writeln!(
            o,
            "<p><strong>{}</strong> holds no processed frame ({} failed): it is listed with 0 frames.</p>",
            escape(&d.name),
            d.failed.len()
        );
    }
    let failures: Vec<_> = r
        .datasets
        .iter()
        .flat_map(|d| d.failed.iter().map(move |f| (d, f)))
        .collect();
    if !failures.is_empty() {
        o.push_str("<p>Failed items are not counted:</p>\n");
        table(
            &mut o,
            &["dataset", "line", "path", "frame", "error"],
            failures.iter().take(50).map(|(d, f)| {
                vec![
                    d.name.clone(),
                    f.line.to_string(),
                    f.path.clone(),
                    f.frame.map(|x| x.to_string()).unwrap_or_default(),
                    f.error.clone(),
                ]
            }),
        );
        if failures.len() > 50 {
            let _ = writeln!(o, "<p>… and {} more.</p>", failures.len() - 50);
        }
    }
    let _ = writeln!(
        o,
        "<p>Made by <code>{}</code> (seamark {}). A marker's detection percentage is 100 × the \
         frames in which it was found / the frames counted; a frame counts once however many \
         times the marker was found in it. The CSV files beside this page hold every number.</p>",
        escape(&r.options.command),
        env!("CARGO_PKG_VERSION")
    );

    // Detection per marker: one table per method, markers × datasets.
    o.push_str("<h2>Detection per marker (%)</h2>\n");
    let names: Vec<String> = r.datasets.iter().map(|d| d.name.clone()).collect();
    for m in r.methods() {
        let _ = writeln!(o, "<p>Method <code>{}</code>:</p>", escape(&m));
        let mut ids: Vec<u32> = r
            .detections
            .iter()
            .filter(|x| x.method == m)
            .filter_map(|x| x.marker)
            .collect();
        ids.sort_unstable();
        ids.dedup();
        let mut header = vec!["marker".to_string()];
        header.extend(names.iter().map(|n| format!("{n} (detected / frames)")));
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        let mut rows: Vec<Vec<String>> = ids
            .iter()
            .map(|&id| {
                let mut row = vec![id.to_string()];
                for n in &names {
                    row.push(
                        match r
                            .detections
                            .iter()
                            .find(|x| &x.dataset == n && x.method == m && x.marker == Some(id))
                        {
                            Some(x) => {
                                format!("{} ({}/{})", pct(x.percent()), x.detected, x.frames)
                            }
                            None => "–".into(),
                        },
                    );
                }
                row
            })
            .collect();
        let mut avg = vec!["average".to_string()];
        avg.extend(names.iter().map(|n| pct(r.average(n, &m))));
        rows.push(avg);
        table(&mut o, &header, rows);
    }

    // Figures.
    o.push_str("<h2>Figures</h2>\n");
    for (stem, title, svg) in svgs {
        let _ = writeln!(
            o,
            "<figure>{svg}<figcaption>{} (<code>figures/{stem}.svg</code>, <code>.png</code>)</figcaption></figure>",
            escape(title)
        );
    }

    // Range.
    o.push_str("<h2>Detection versus range</h2>\n");
    if r.ranges_from_truth {
        o.push_str(
            "<p>Ranges from the truth (<code>range_m</code>): per bin, the frames in which the \
             marker is present at that range and, of those, the frames in which it was found. \
             Bins are [min, max), the last one closed; values outside the edges fall into open \
             bins.</p>\n",
        );
    } else {
        o.push_str(
            "<p>No truth was given: ranges are the detections' pose distances \
             (<code>--marker-length</code>), so each bin counts detections only (a marker that \
             was missed has no range) and every percentage is 100.</p>\n",
        );
    }
    table(
        &mut o,
        &[
            "dataset",
            "method",
            "marker",
            "range min",
            "range max",
            "frames",
            "detected",
            "%",
        ],
        r.ranges.iter().map(|x| {
            vec![
                x.dataset.clone(),
                x.method.clone(),
                x.marker.to_string(),
                x.range_min.map(|v| v.to_string()).unwrap_or("–".into()),
                x.range_max.map(|v| v.to_string()).unwrap_or("–".into()),
                x.frames.to_string(),
                x.detected.to_string(),
                pct(x.percent()),
            ]
        }),
    );
    if r.ranges.is_empty() {
        o.push_str("<p>No ranges: neither the truth nor the records' poses give any.</p>\n");
    }

    // Time.
    o.push_str("<h2>Time per frame</h2>\n<p>From each record's <code>elapsed_ms</code> (decoding, detection and pose of that frame). The 90th percentile is the nearest-rank value.</p>\n");
    table(
        &mut o,
        &[
            "dataset",
            "method",
            "frames",
            "mean (ms)",
            "median (ms)",
            "p90 (ms)",
        ],
        r.times.iter().map(|t| {
            vec![
                t.dataset.clone(),
                t.method.clone(),
                t.frames.to_string(),
                format!("{:.2}", t.mean_ms),
                format!("{:.2}", t.median_ms),
                format!("{:.2}", t.p90_ms),
            ]
        }),
    );

    // Rig.
    if !r.rigs.is_empty() {
        o.push_str("<h2>Structure (rig) pose</h2>\n<p>The rig origin in camera coordinates (<code>detect --rig</code>): mean and standard deviation over the frames with a rig pose; the rotation spread is the RMS angle between each frame's rotation and their mean.</p>\n");
        table(
            &mut o,
            &[
                "dataset",
                "method",
                "frames",
                "with rig",
                "x (m)",
                "y (m)",
                "z (m)",
                "σx",
                "σy",
                "σz",
                "distance (m)",
                "σ distance",
                "rotation spread (°)",
                "reprojection (px)",
            ],
            r.rigs.iter().map(|g| {
                let f = |v: f64| format!("{v:.4}");
                vec![
                    g.dataset.clone(),
                    g.method.clone(),
                    g.frames.to_string(),
                    g.rig_frames.to_string(),
                    f(g.mean[0]),
                    f(g.mean[1]),
                    f(g.mean[2]),
                    f(g.std[0]),
                    f(g.std[1]),
                    f(g.std[2]),
                    f(g.distance_mean),
                    f(g.distance_std),
                    format!("{:.3}", g.rotation_spread_deg),
                    format!("{:.3}", g.reprojection_error_mean),
                ]
            }),
        );
    }
    o.push_str("</body></html>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\"'"), "a&lt;b &amp; &quot;c&quot;&#39;");
    }
}
