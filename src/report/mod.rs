//! Field-trial reports from `seamark detect` records: the tables and figures of the seed paper
//! (detection percentage per marker, dataset, method and range; time per method; the pose of
//! the deployed structure over the frames) and one self-contained HTML page.
//!
//! The report reads records only — it never runs the detector — so it can summarise output
//! made elsewhere (other machines, earlier versions that wrote the same fields).
//!
//! - [`records`]: reading JSON lines into datasets;
//! - [`truth`]: the simulator's ground truth and `--frames` lists (which frames count);
//! - [`tables`]: the counting rules and the CSV tables;
//! - [`plot`]: the figures (SVG and PNG through one drawing API);
//! - [`html`]: the page.

pub mod html;
pub mod plot;
pub mod records;
pub mod tables;
pub mod truth;

pub use records::{Dataset, parse_dataset};
pub use tables::{Counting, RangeBins};
pub use truth::{FrameList, Truth};

use crate::Error;
use plot::{Bars, Figure, Lines, Series};
use tables::{DetectionRow, RangeRow, RigRow, TimeRow};

/// What the report is made from, besides the datasets.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// `--truth`: per dataset (by index), its truth, if any.
    pub truths: Vec<Option<Truth>>,
    /// `--frames`: the frames to count.
    pub frames: Option<FrameList>,
    /// `--range-bins`.
    pub bins: RangeBins,
    /// The command line, shown on the page.
    pub command: String,
}

/// A computed report.
#[derive(Debug, Clone)]
pub struct Report {
    /// The datasets, in input order.
    pub datasets: Vec<Dataset>,
    /// The counting rule of each dataset, in words.
    pub rules: Vec<String>,
    /// `detections.csv`.
    pub detections: Vec<DetectionRow>,
    /// `range.csv`.
    pub ranges: Vec<RangeRow>,
    /// Whether ranges come from the truth (else from pose distances).
    pub ranges_from_truth: bool,
    /// `time.csv`.
    pub times: Vec<TimeRow>,
    /// `rig.csv` (empty when no record has a rig pose).
    pub rigs: Vec<RigRow>,
    /// Figures: (file stem, figure).
    pub figures: Vec<(String, Figure)>,
    /// The options it was made with.
    pub options: ReportOptions,
}

/// One output file: a name relative to the output directory and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// E.g. `detections.csv`, `figures/time_by_method.svg`.
    pub name: String,
    /// Content.
    pub bytes: Vec<u8>,
}

/// A value rounded to `decimals` places, written in its shortest form (`100`, `33.333`).
pub fn rounded(v: f64, decimals: i32) -> String {
    let p = 10f64.powi(decimals);
    let r = (v * p).round() / p;
    // -0 prints as "-0".
    if r == 0.0 { "0".into() } else { r.to_string() }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn pct_cell(v: Option<f64>) -> String {
    v.map(|x| rounded(x, 3)).unwrap_or_default()
}

fn csv_text<R>(header: &[&str], rows: &[R], row: impl Fn(&R) -> Vec<String>) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    // Writing to memory cannot fail.
    w.write_record(header).ok();
    for r in rows {
        w.write_record(row(r)).ok();
    }
    w.into_inner().unwrap_or_default()
}

/// A file-name-safe form of a dataset or method name.
pub fn slug(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if t.is_empty() { "_".into() } else { t }
}

impl Report {
    /// Computes every table and figure. Errors when a record is not in its dataset's truth or
    /// when dataset names repeat.
    pub fn build(datasets: Vec<Dataset>, options: ReportOptions) -> Result<Report, Error> {
        for (i, d) in datasets.iter().enumerate() {
            if datasets[..i].iter().any(|e| e.name == d.name) {
                return Err(Error::InvalidArgument(format!(
                    "two inputs are named `{}`; name them with NAME=FILE",
                    d.name
                )));
            }
        }
        let mut detections = Vec::new();
        let mut ranges = Vec::new();
        let mut times = Vec::new();
        let mut rigs = Vec::new();
        let mut rules = Vec::new();
        for (i, ds) in datasets.iter().enumerate() {
            let c = Counting {
                frames: options.frames.as_ref(),
                truth: options.truths.get(i).and_then(Option::as_ref),
            };
            if let (Some(t), Some(d)) = (c.truth.and_then(Truth::dictionary), &ds.dictionary)
                && t != d
            {
                return Err(Error::InvalidArgument(format!(
                    "{}: the records are of {d}, its truth {} of {t}",
                    ds.source,
                    c.truth.map(Truth::source).unwrap_or_default()
                )));
            }
            rules.push(c.describe());
            detections.extend(tables::detection_rows(ds, &c)?);
            ranges.extend(tables::range_rows(ds, &c, &options.bins)?);
            times.extend(tables::time_rows(ds, &c));
            rigs.extend(tables::rig_rows(ds, &c));
        }
        let ranges_from_truth = options.truths.iter().any(Option::is_some);
        let mut report = Report {
            datasets,
            rules,
            detections,
            ranges,
            ranges_from_truth,
            times,
            rigs,
            figures: Vec::new(),
            options,
        };
        report.figures = report.make_figures();
        Ok(report)
    }

    /// Methods over all datasets, in report order.
    pub fn methods(&self) -> Vec<String> {
        let mut m: Vec<String> = Vec::new();
        for d in &self.datasets {
            for x in d.methods() {
                if !m.contains(&x) {
                    m.push(x);
                }
            }
        }
        m.sort_by_key(|x| (records::method_rank(x), x.clone()));
        m
    }

    /// Mean over markers of the detection percentage of (dataset, method); `None` without rows.
    pub fn average(&self, dataset: &str, method: &str) -> Option<f64> {
        let p: Vec<f64> = self
            .detections
            .iter()
            .filter(|r| r.dataset == dataset && r.method == method)
            .filter_map(DetectionRow::percent)
            .collect();
        (!p.is_empty()).then(|| p.iter().sum::<f64>() / p.len() as f64)
    }

    fn make_figures(&self) -> Vec<(String, Figure)> {
        let mut figs = Vec::new();
        let methods = self.methods();
        let names: Vec<String> = self.datasets.iter().map(|d| d.name.clone()).collect();
        // 1. Per marker, grouped by dataset: one figure per method (the paper's bar charts).
        for m in &methods {
            let mut ids: Vec<u32> = self
                .detections
                .iter()
                .filter(|r| &r.method == m)
                .filter_map(|r| r.marker)
                .collect();
            ids.sort_unstable();
            ids.dedup();
            let series = names
                .iter()
                .map(|d| Series {
                    name: d.clone(),
                    values: ids
                        .iter()
                        .map(|&id| {
                            self.detections
                                .iter()
                                .find(|r| &r.dataset == d && &r.method == m && r.marker == Some(id))
                                .and_then(DetectionRow::percent)
                        })
                        .collect(),
                })
                .collect();
            figs.push((
                format!("detection_by_marker_{}", slug(m)),
                Figure::Bars(Bars {
                    title: format!("Detection per marker — method {m}"),
                    x_label: "Marker id".into(),
                    y_label: "Frames with the marker detected (%)".into(),
                    categories: ids.iter().map(u32::to_string).collect(),
                    series,
                    y_max: Some(100.0),
                }),
            ));
        }
        // 2. Per method (mean over markers), one bar per dataset; 3. per dataset, one bar per
        //    method.
        let avg = |d: &str, m: &str| self.average(d, m);
        figs.push((
            "detection_by_method".into(),
            Figure::Bars(Bars {
                title: "Average detection per method".into(),
                x_label: "Method".into(),
                y_label: "Mean over markers of detection (%)".into(),
                categories: methods.clone(),
                series: names
                    .iter()
                    .map(|d| Series {
                        name: d.clone(),
                        values: methods.iter().map(|m| avg(d, m)).collect(),
                    })
                    .collect(),
                y_max: Some(100.0),
            }),
        ));
        figs.push((
            "average_by_dataset".into(),
            Figure::Bars(Bars {
                title: "Average detection per dataset".into(),
                x_label: "Dataset".into(),
                y_label: "Mean over markers of detection (%)".into(),
                categories: names.clone(),
                series: methods
                    .iter()
                    .map(|m| Series {
                        name: m.clone(),
                        values: names.iter().map(|d| avg(d, m)).collect(),
                    })
                    .collect(),
                y_max: Some(100.0),
            }),
        ));
        // 4. Detection versus range, per dataset: one line per method (all markers pooled).
        let bins = self.options.bins.all();
        for d in &names {
            let series: Vec<Series<(f64, f64)>> = methods
                .iter()
                .filter_map(|m| {
                    let rows: Vec<&RangeRow> = self
                        .ranges
                        .iter()
                        .filter(|r| &r.dataset == d && &r.method == m)
                        .collect();
                    let points: Vec<(f64, f64)> = bins
                        .iter()
                        .filter_map(|&(lo, hi)| {
                            let (lo, hi) = (lo?, hi?);
                            let in_bin: Vec<&&RangeRow> = rows
                                .iter()
                                .filter(|r| r.range_min == Some(lo) && r.range_max == Some(hi))
                                .collect();
                            let frames: usize = in_bin.iter().map(|r| r.frames).sum();
                            let detected: usize = in_bin.iter().map(|r| r.detected).sum();
                            let y = if self.ranges_from_truth {
                                tables::percent(detected, frames)?
                            } else {
                                detected as f64
                            };
                            Some(((lo + hi) / 2.0, y))
                        })
                        .collect();
                    (!points.is_empty()).then(|| Series {
                        name: m.clone(),
                        values: points,
                    })
                })
                .collect();
            if series.is_empty() {
                continue;
            }
            let (title, y_label, y_range) = if self.ranges_from_truth {
                (
                    format!("Detection versus range — {d}"),
                    "Frames with the marker detected (%)",
                    Some((0.0, 100.0)),
                )
            } else {
                (
                    format!("Detections versus pose distance — {d}"),
                    "Detections (count)",
                    None,
                )
            };
            figs.push((
                format!("range_{}", slug(d)),
                Figure::Lines(Lines {
                    title,
                    x_label: "Range, bin centre (m)".into(),
                    y_label: y_label.into(),
                    series,
                    y_range,
                }),
            ));
        }
        // 5. Time per method.
        figs.push((
            "time_by_method".into(),
            Figure::Bars(Bars {
                title: "Time per frame (median)".into(),
                x_label: "Method".into(),
                y_label: "Median time per frame (ms)".into(),
                categories: methods.clone(),
                series: names
                    .iter()
                    .map(|d| Series {
                        name: d.clone(),
                        values: methods
                            .iter()
                            .map(|m| {
                                self.times
                                    .iter()
                                    .find(|t| &t.dataset == d && &t.method == m)
                                    .map(|t| t.median_ms)
                            })
                            .collect(),
                    })
                    .collect(),
                y_max: None,
            }),
        ));
        // 6. Rig position over frames, per dataset and method with rig poses.
        for ds in &self.datasets {
            for m in ds.methods() {
                let poses: Vec<(f64, [f64; 3])> = ds
                    .records
                    .iter()
                    .filter(|r| r.method == m)
                    .filter(|r| {
                        self.options
                            .frames
                            .as_ref()
                            .is_none_or(|f| f.contains(&r.path, r.frame))
                    })
                    .enumerate()
                    .filter_map(|(k, r)| {
                        r.rig
                            .map(|g| (r.frame.map_or(k as f64, |f| f as f64), g.tvec))
                    })
                    .collect();
                if poses.is_empty() {
                    continue;
                }
                let axis = |k: usize, name: &str| Series {
                    name: name.into(),
                    values: poses.iter().map(|(f, t)| (*f, t[k])).collect(),
                };
                figs.push((
                    format!("rig_{}_{}", slug(&ds.name), slug(&m)),
                    Figure::Lines(Lines {
                        title: format!("Rig position over frames — {} ({m})", ds.name),
                        x_label: "Frame (stills: record number)".into(),
                        y_label: "Rig origin in camera frame (m)".into(),
                        series: vec![axis(0, "x"), axis(1, "y"), axis(2, "z")],
                        y_range: None,
                    }),
                ));
            }
        }
        figs
    }

    /// The CSV tables, figures (SVG and PNG) and `report.html`.
    pub fn files(&self) -> Result<Vec<OutputFile>, Error> {
        let mut out = Vec::new();
        out.push(OutputFile {
            name: "detections.csv".into(),
            bytes: csv_text(
                &[
                    "dataset", "method", "marker", "frames", "detected", "percent",
                ],
                &self.detections,
                |r| {
                    vec![
                        r.dataset.clone(),
                        r.method.clone(),
                        r.marker.map(|m| m.to_string()).unwrap_or_default(),
                        r.frames.to_string(),
                        r.detected.to_string(),
                        pct_cell(r.percent()),
                    ]
                },
            ),
        });
        out.push(OutputFile {
            name: "range.csv".into(),
            bytes: csv_text(
                &[
                    "dataset",
                    "method",
                    "marker",
                    "range_min",
                    "range_max",
                    "frames",
                    "detected",
                    "percent",
                ],
                &self.ranges,
                |r| {
                    vec![
                        r.dataset.clone(),
                        r.method.clone(),
                        r.marker.to_string(),
                        fmt_opt(r.range_min),
                        fmt_opt(r.range_max),
                        r.frames.to_string(),
                        r.detected.to_string(),
                        pct_cell(r.percent()),
                    ]
                },
            ),
        });
        out.push(OutputFile {
            name: "time.csv".into(),
            bytes: csv_text(
                &[
                    "dataset",
                    "method",
                    "frames",
                    "mean_ms",
                    "median_ms",
                    "p90_ms",
                ],
                &self.times,
                |r| {
                    vec![
                        r.dataset.clone(),
                        r.method.clone(),
                        r.frames.to_string(),
                        rounded(r.mean_ms, 3),
                        rounded(r.median_ms, 3),
                        rounded(r.p90_ms, 3),
                    ]
                },
            ),
        });
        if !self.rigs.is_empty() {
            out.push(OutputFile {
                name: "rig.csv".into(),
                bytes: csv_text(&html::RIG_COLUMNS, &self.rigs, html::rig_cells),
            });
        }
        let mut svgs = Vec::new();
        for (stem, fig) in &self.figures {
            let svg = plot::render_svg(fig)?;
            out.push(OutputFile {
                name: format!("figures/{stem}.svg"),
                bytes: svg.clone().into_bytes(),
            });
            out.push(OutputFile {
                name: format!("figures/{stem}.png"),
                bytes: plot::render_png(fig)?,
            });
            svgs.push((stem.clone(), fig.title().to_string(), svg));
        }
        out.push(OutputFile {
            name: "report.html".into(),
            bytes: html::page(self, &svgs).into_bytes(),
        });
        Ok(out)
    }
}
