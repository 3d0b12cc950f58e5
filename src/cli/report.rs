//! `seamark report`: reads the inputs, hands them to `seamark::report`, writes its files.

use super::CliError;
use super::atomic::write_atomic_bytes;
use seamark::report::{Dataset, FrameList, RangeBins, Report, ReportOptions, Truth, parse_dataset};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
#[command(after_long_help = AFTER_HELP)]
pub struct Args {
    /// JSON-lines files written by `seamark detect`, one per dataset (e.g. one per deployment
    /// day), named by the file stem or as NAME=FILE. A file may hold the records of several
    /// methods (concatenate the runs).
    #[arg(value_name = "INPUT", required = true)]
    inputs: Vec<String>,

    /// Output directory (created): detections.csv, range.csv, time.csv, rig.csv (with rig
    /// poses), figures/*.svg and *.png, report.html.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,

    /// The truth.json of `seamark simulate` (or the bundled samples/truth.json): then each
    /// marker counts only in the frames where it is present, and ranges come from the truth.
    /// `NAME=FILE` gives one dataset its own truth (repeatable); a bare FILE applies to every
    /// other dataset.
    #[arg(long, value_name = "[NAME=]FILE")]
    truth: Vec<String>,

    /// Count only these frames: a file of `path` (every frame of it) or `path#frame` lines,
    /// e.g. the frames in which every deployed marker is in view. Paths match records by whole
    /// components from the end.
    #[arg(long, value_name = "FILE")]
    frames: Option<PathBuf>,

    /// Range bin edges in metres, increasing (bins [a, b), the last one closed; values outside
    /// go to open bins below and above).
    #[arg(
        long,
        value_name = "EDGES",
        default_value = "0,1,2,3,4,5,6",
        value_delimiter = ','
    )]
    range_bins: Vec<f64>,
}

const AFTER_HELP: &str = "\
Counting: a marker's detection percentage is 100 x (frames in which it was found) / (frames
counted). Frames counted are every processed record of the dataset and method (failed ones are
listed, not counted), or with --frames only the listed ones, or with --truth per marker only the
frames where the truth has it. Marker ids are those detected anywhere in the dataset (and, with
a truth, present in it), so a method that never finds a marker shows 0 %.

Examples:
  seamark detect --dict 4x4_50 --method clahe day0/ > day0.jsonl
  seamark detect --dict 4x4_50 --method iterative day0/ >> day0.jsonl
  seamark report --out report day0.jsonl day20=dive_0520.jsonl day45.jsonl
  seamark simulate --seed 1 --count 40 sim && seamark detect --dict 4x4_50 --method underwater \\
      sim/images > sim.jsonl && seamark report --truth sim/truth.json --out sim_report sim.jsonl";

/// `NAME=FILE` or `FILE` (named by its stem). An existing file whose name contains `=` is a file.
fn named(arg: &str) -> (Option<String>, PathBuf) {
    if !Path::new(arg).exists()
        && let Some((name, file)) = arg.split_once('=')
        && !name.is_empty()
        && !name.contains(['/', '\\'])
    {
        return (Some(name.to_string()), PathBuf::from(file));
    }
    (None, PathBuf::from(arg))
}

fn read(path: &Path) -> Result<String, CliError> {
    seamark::io::limits::read_text_file(path)
        .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))
}

fn command_line() -> String {
    std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains([' ', '"', '\'']) {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let bins = RangeBins::new(args.range_bins.clone())
        .map_err(|e| CliError::Message(format!("--range-bins: {e}")))?;
    let mut datasets: Vec<Dataset> = Vec::new();
    for input in &args.inputs {
        let (name, path) = named(input);
        let name = match name {
            Some(n) => n,
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .ok_or_else(|| CliError::Message(format!("{input}: not a file name")))?,
        };
        let text = read(&path)?;
        datasets.push(parse_dataset(&name, &path.display().to_string(), &text)?);
    }
    let mut truths: Vec<Option<Truth>> = vec![None; datasets.len()];
    let mut shared: Option<Truth> = None;
    for t in &args.truth {
        let (name, path) = named(t);
        let truth = Truth::parse(&read(&path)?, &path.display().to_string())?;
        match name {
            Some(n) => {
                let i = datasets.iter().position(|d| d.name == n).ok_or_else(|| {
                    CliError::Message(format!(
                        "--truth {t}: no input is named `{n}` (inputs: {})",
                        datasets
                            .iter()
                            .map(|d| d.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
                if truths[i].is_some() {
                    return Err(CliError::Message(format!(
                        "--truth: dataset `{n}` has two truths"
                    )));
                }
                truths[i] = Some(truth);
            }
            None => {
                if shared.is_some() {
                    return Err(CliError::Message(
                        "--truth: more than one truth file for all datasets; bind each to its \
                         dataset with NAME=FILE"
                            .into(),
                    ));
                }
                shared = Some(truth);
            }
        }
    }
    if let Some(s) = shared {
        for t in truths.iter_mut().filter(|t| t.is_none()) {
            *t = Some(s.clone());
        }
    }
    let frames = match &args.frames {
        Some(p) => Some(FrameList::parse(&read(p)?, &p.display().to_string())?),
        None => None,
    };
    let records: usize = datasets.iter().map(|d| d.records.len()).sum();
    let failed: usize = datasets.iter().map(|d| d.failed.len()).sum();
    let count = datasets.len();
    let report = Report::build(
        datasets,
        ReportOptions {
            truths,
            frames,
            bins,
            command: command_line(),
        },
    )?;
    let files = report.files()?;
    let figures_dir = args.out.join("figures");
    std::fs::create_dir_all(&figures_dir)
        .map_err(|e| CliError::Message(format!("cannot create {}: {e}", figures_dir.display())))?;
    for f in &files {
        let path = args.out.join(&f.name);
        write_atomic_bytes(&path, &f.bytes)
            .map_err(|e| CliError::Message(format!("{}: {e}", path.display())))?;
    }
    eprintln!(
        "seamark: report of {count} dataset(s), {records} records ({failed} failed, not counted): {} \
         ({} figures, tables {})",
        args.out.join("report.html").display(),
        report.figures.len(),
        files
            .iter()
            .filter(|f| f.name.ends_with(".csv"))
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(ExitCode::SUCCESS)
}
