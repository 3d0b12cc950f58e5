//! The batch driver behind `seamark detect`: inputs → ordered parallel work → records on stdout,
//! annotated images, summary, progress, exit status. Detection itself is not here: the caller
//! passes the per-item work as a closure.
//!
//! # Contract of [`run_batch`]
//! ```text
//! run_batch(paths, &options, |item: WorkItem| -> ItemResult { ... }) -> ExitCode
//! ```
//! 1. `paths` are expanded ([`inputs::expand`]); a missing path, an unreadable directory, `-`
//!    twice, `-` while stdin is a terminal, `--every 0`, `--shard` with `-` or `--realtime`, or
//!    an annotation directory that cannot be created is reported on stderr
//!    (`seamark: error: ...`) and the run ends with status 2 before any item is processed and
//!    before the closure is ever called. With `--frames` and `--shard` the run then takes only
//!    its part of the inputs ([`shard::plan`]): whole stills and frame ranges of videos.
//! 2. Items are produced in input order: each still is one [`WorkItem`] carrying its path
//!    ([`Payload::Still`]; the closure decodes it, in parallel); each kept frame of a y4m stream
//!    is one item carrying its luma plane ([`Payload::Frame`]), frames `0, N, 2N, …` with
//!    `--every N`; with `--realtime` a frame still waiting when a newer one arrives is dropped
//!    (counted, no record; see [`pipeline::run_ordered_latest`]). Only frames in the slice's
//!    range are kept (a file is seeked to its start when it can be); a stream that ends, or is
//!    damaged, before the range gives a note on stderr and no record, as that frame is not
//!    this run's. A stream that cannot be opened or has a bad header, a stream with no frames
//!    and a truncated or corrupt frame each become one error record (frame number included
//!    where known) without calling the closure; the rest of that stream is abandoned, the other
//!    inputs go on.
//! 3. The closure runs on a pool of `jobs` threads (rayon; see [`pipeline`]); it must be `Sync`
//!    and may use rayon itself. It returns `Ok(ItemOutput)` (the record's content and, when
//!    `item.annotate` is set, the RGB image to draw on) or `Err(message)` for a bad input
//!    (unreadable, not an image, …). A panic in the closure is caught and becomes an error
//!    record (`internal error: ...`); processing goes on.
//! 4. The batch fills in `path`, `frame`, `time_s` and, when the closure leaves it at 0,
//!    `elapsed_ms` (the closure's wall time). With `--annotate DIR` it draws the markers (and
//!    the projected axes in [`MarkerRecord::axes`](super::output::MarkerRecord)) on the
//!    returned canvas and writes `DIR/<stem>.png` (stills) or `DIR/<stem>_f<frame:06>.png`
//!    (frames) atomically, in the worker thread. A failed annotation write adds a warning to
//!    the record and makes the exit status 2.
//! 5. Records are written to stdout strictly in input order (identical with any `--jobs`),
//!    flushed one by one: JSON lines or CSV ([`output`]). Each error record also prints
//!    `seamark: <path>[, frame k]: <message>` on stderr. At most `2·jobs` items are in memory.
//! 6. At the end: `--summary` prints the table on stderr, `--summary-json FILE` writes the JSON
//!    object atomically ([`summary`](super::summary)). If stdout is closed early (`| head`) the run stops
//!    quietly.
//! 7. Exit status 2 if any item failed or any output could not be written, else 0.
//!
//! # Wiring into `detect`
//! ```ignore
//! #[derive(clap::Args)]
//! struct DetectArgs {
//!     #[arg(long)] dict: String,
//!     // ... method, params, camera ...
//!     #[command(flatten)] batch: batch::BatchArgs,   // PATH..., --format, --jobs, --every,
//! }                                                  // --annotate, --summary(-json), --quiet
//! let options = args.batch.options(camera.is_some());   // pose columns in CSV with a camera
//! let code = batch::run_batch(&args.batch.paths, &options, |item| {
//!     let (gray, capture_time) = match &item.payload {
//!         Payload::Still(path) => decode(path)?,            // Err(String) → error record
//!         Payload::Frame(luma) => (luma.clone(), None),     // or move out of `item.payload`
//!     };
//!     let det = detector.detect(&gray).map_err(|e| e.to_string())?;
//!     let mut d = Detected::from_detection(gray.width(), gray.height(), method, &det);
//!     d.capture_time = capture_time;
//!     // poses: d.markers[i].pose = Some(PoseRecord { .. }); .axes = Some(projected axes)
//!     Ok(ItemOutput { detected: d, canvas: item.annotate.then(|| gray_to_rgb(&gray)) })
//! });
//! ```

use super::atomic;
use super::inputs::{self, Input, InputKind, Location};
use super::output::{self, CsvWriter, Detected, Outcome, Record};
use super::pipeline::{self, PipelineConfig};
use super::progress::{self, Progress};
use super::shard::{self, FrameRange, Shard, Slice};
use super::summary::Summary;
use image::{GrayImage, RgbImage};
use indicatif::ProgressDrawTarget;
use seamark::annotate;
use seamark::y4m::{Y4mLimits, Y4mReader};
use std::io::{self, BufReader, IsTerminal, Read, Seek, SeekFrom, Write};
use std::ops::ControlFlow;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// One JSON object per image or frame.
    #[default]
    Jsonl,
    /// A header, then one row per detected marker.
    Csv,
}

/// The batch flags of `seamark detect`, to `#[command(flatten)]` into its arguments.
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct BatchArgs {
    /// Images, directories (searched recursively, in sorted order, for png, jpg, jpeg, tif,
    /// tiff, bmp, pgm, ppm, pnm and y4m files) and y4m video streams; `-` reads a y4m stream
    /// from standard input (e.g. `ffmpeg -i dive.mp4 -f yuv4mpegpipe - | seamark detect ... -`).
    #[arg(value_name = "PATH", required = true)]
    pub paths: Vec<PathBuf>,

    /// Output format: `jsonl`, one JSON object per image or frame; `csv`, a header then one row
    /// per detected marker (with pose columns when a camera is given).
    #[arg(long, value_enum, default_value_t = Format::Jsonl)]
    pub format: Format,

    /// Worker threads [default: all cores]. Output is identical for any value.
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,

    /// Process only every Nth frame of a video (frames 0, N, 2N, ...); all stills are processed.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,

    /// Live camera: when detection falls behind a video stream, skip frames instead of queueing
    /// them. The stream is read as fast as it arrives; when a worker is free it takes the
    /// newest frame and older waiting ones are dropped (never more than one waits). Records say
    /// their `frame`; the summary counts `dropped`. Stills and error records are never dropped.
    /// Meant for pipes from a camera: a file is read as fast as the disk allows, so most of its
    /// frames would be dropped. Without it every frame is processed.
    #[arg(long)]
    pub realtime: bool,

    /// Only video frames A ≤ i < B (from 0, as the records' `frame`; `A..` to the end, `..B`
    /// from the start). Applies to every y4m input; still images are processed as usual. Records
    /// keep their true frame numbers and times, and `--every N` still keeps frames 0, N, 2N, …
    /// (those in the range). Frames before A are not decoded: a file is seeked there when its
    /// frame headers are bare `FRAME` lines (as ffmpeg writes them), otherwise they are skipped
    /// by reading; a stream is not read past B. With --realtime, the range says which frames may
    /// be processed (frames in it can still be dropped). Split one video over a job array by
    /// giving each task its own range (`--frames 0..9000`, `--frames 9000..18000`, …), or let
    /// --shard do it.
    #[arg(long, value_name = "A..B", value_parser = super::shard::parse_frames)]
    pub frames: Option<FrameRange>,

    /// Process only shard I of N (I from 0 to N-1): for job arrays that split an archive with
    /// no coordination, e.g. `--shard "$SLURM_ARRAY_TASK_ID/16"` (sbatch --array=0-15) or
    /// `--shard "$JOB_COMPLETION_INDEX/16"` (a Kubernetes indexed Job with completions 16). The
    /// run's items — every still, and every frame of every y4m file (within --frames) — in the
    /// order one run writes them, are cut into N contiguous blocks of equal size; shard I takes
    /// block I. A long video is thus split by frame ranges (its frame count is its file size
    /// over the frame size), and the shards' outputs concatenated in shard order are one run's
    /// records (but for `elapsed_ms`). Every shard must get the same PATHs and options. Not
    /// with `-` (standard input) or --realtime.
    #[arg(long, value_name = "I/N", value_parser = super::shard::parse_shard)]
    pub shard: Option<Shard>,

    /// Largest image or video frame accepted, in pixels: checked against each file's or
    /// stream's header before anything is decoded or allocated, so a damaged or hostile file
    /// (a decompression bomb) is an error record, not gigabytes of memory. Image files larger
    /// than 8 bytes a pixel plus 16 MiB are refused unread.
    #[arg(long, value_name = "N", default_value_t = seamark::io::limits::DEFAULT_MAX_PIXELS,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub max_pixels: u64,

    /// Write one annotated PNG per image (`<name>.png`) or per processed frame
    /// (`<name>_f<frame>.png`) into DIR (created if needed): outlines, ids, pose axes.
    #[arg(long, value_name = "DIR")]
    pub annotate: Option<PathBuf>,

    /// At the end, print a summary on stderr: inputs, items, failures, and per marker id the
    /// number and percentage of processed images/frames in which it was detected.
    #[arg(long)]
    pub summary: bool,

    /// Write the summary as one JSON object to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    pub summary_json: Option<PathBuf>,

    /// No progress bar (it is also off when stderr is not a terminal). Errors are still printed.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl BatchArgs {
    /// The options these flags select; `pose_columns` adds the CSV pose columns (set it when a
    /// camera is given).
    pub fn options(&self, pose_columns: bool) -> BatchOptions {
        BatchOptions {
            jobs: self.jobs.map_or(0, |j| j as usize),
            every: self.every,
            realtime: self.realtime,
            frames: self.frames.unwrap_or(FrameRange::ALL),
            shard: self.shard,
            max_pixels: self.max_pixels,
            format: self.format,
            pose_columns,
            annotate: self.annotate.clone(),
            summary: self.summary,
            summary_json: self.summary_json.clone(),
            quiet: self.quiet,
            max_in_flight: None,
        }
    }
}

/// What [`run_batch`] does besides the per-item work.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOptions {
    /// Worker threads; 0 = all cores.
    pub jobs: usize,
    /// Keep video frames whose index is a multiple of this (≥ 1).
    pub every: u64,
    /// Drop video frames when detection is behind the stream (`--realtime`).
    pub realtime: bool,
    /// Video frames to process (`--frames`; [`FrameRange::ALL`] without it).
    pub frames: FrameRange,
    /// This run's shard (`--shard`).
    pub shard: Option<Shard>,
    /// Largest video frame, in pixels (`--max-pixels`; stills are checked by the work's
    /// decoder).
    pub max_pixels: u64,
    /// Output format.
    pub format: Format,
    /// CSV pose columns.
    pub pose_columns: bool,
    /// Directory for annotated images.
    pub annotate: Option<PathBuf>,
    /// Print the summary table on stderr.
    pub summary: bool,
    /// Write the summary JSON here.
    pub summary_json: Option<PathBuf>,
    /// No progress bar.
    pub quiet: bool,
    /// Items in memory at once; `None` = `2·jobs`.
    pub max_in_flight: Option<usize>,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            jobs: 0,
            every: 1,
            realtime: false,
            frames: FrameRange::ALL,
            shard: None,
            max_pixels: seamark::io::limits::DEFAULT_MAX_PIXELS,
            format: Format::Jsonl,
            pose_columns: false,
            annotate: None,
            summary: false,
            summary_json: None,
            quiet: false,
            max_in_flight: None,
        }
    }
}

/// An item's pixels, or where to get them.
#[derive(Debug, Clone, PartialEq)]
pub enum Payload {
    /// A still image file, not yet decoded (the work decodes it).
    Still(PathBuf),
    /// A video frame's luma plane.
    Frame(GrayImage),
}

/// One unit of work: a still image or one video frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkItem {
    /// Index of the input (after expansion) this item comes from.
    pub input: usize,
    /// The input's path as shown in the output (`-` for stdin).
    pub path: String,
    /// Frame number (from 0) for video frames.
    pub frame: Option<u64>,
    /// Frame time in seconds, when the stream has a frame rate.
    pub time_s: Option<f64>,
    /// The pixels.
    pub payload: Payload,
    /// `--annotate` is on: return a canvas in [`ItemOutput::canvas`].
    pub annotate: bool,
}

/// What the work returns for a processed item.
#[derive(Debug, Clone, PartialEq)]
pub struct ItemOutput {
    /// The record's content.
    pub detected: Detected,
    /// The image to draw the annotations on (the original image or the gray one as RGB), when
    /// [`WorkItem::annotate`] is set.
    pub canvas: Option<RgbImage>,
}

impl From<Detected> for ItemOutput {
    fn from(detected: Detected) -> Self {
        ItemOutput {
            detected,
            canvas: None,
        }
    }
}

/// The work's result: `Err` is a bad input, reported as an error record.
pub type ItemResult = Result<ItemOutput, String>;

/// Standard streams, replaceable in tests.
pub struct BatchIo<'a> {
    /// Records go here.
    pub stdout: &'a mut dyn Write,
    /// Messages, the summary table.
    pub stderr: &'a mut dyn Write,
    /// The stream read for `-`.
    pub stdin: Option<Box<dyn Read + Send>>,
    /// Where the progress bar is drawn; `None`: no bar.
    pub progress: Option<ProgressDrawTarget>,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchReport {
    /// 0 or 2.
    pub exit_code: u8,
    /// The counts (also when no summary was asked for).
    pub summary: Summary,
    /// Records written to stdout.
    pub records: u64,
}

/// Runs the batch on the real standard streams: see the [module documentation](self).
pub fn run_batch<F>(paths: &[PathBuf], options: &BatchOptions, work: F) -> ExitCode
where
    F: Fn(WorkItem) -> ItemResult + Sync,
{
    let stdout = io::stdout();
    let mut out = stdout.lock();
    // Not locked for the whole run: the progress bar's ticker thread writes to stderr too.
    let mut err = io::stderr();
    if let Err(e) = check_options(paths, options) {
        let _ = writeln!(err, "seamark: error: {e}");
        return ExitCode::from(2);
    }
    let reads_stdin = paths.iter().any(|p| p.as_os_str() == "-");
    if reads_stdin && io::stdin().is_terminal() {
        let _ = writeln!(
            err,
            "seamark: error: `-` reads a y4m stream from standard input, which is a terminal; \
             pipe one in, e.g. `ffmpeg -i dive.mp4 -f yuv4mpegpipe - | seamark detect ... -`"
        );
        return ExitCode::from(2);
    }
    let show = progress::should_show(options.quiet, io::stderr().is_terminal());
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin: Some(Box::new(io::stdin())),
        progress: show.then(ProgressDrawTarget::stderr),
    };
    ExitCode::from(run_batch_io(paths, options, io, work).exit_code)
}

/// An item as the producer hands it to the workers.
enum Prepared {
    Work(WorkItem, Option<PathBuf>),
    Failed(Record),
    /// A line for stderr that is no record: a stream that ended, or was damaged, before the
    /// frames this run processes.
    Note(String),
}

/// A finished item as the workers hand it to the writer.
enum Finished {
    Item {
        /// Boxed: a note is small and records are large.
        record: Box<Record>,
        /// An output (annotation) that could not be written.
        output_error: Option<String>,
    },
    Note(String),
}

/// Where a y4m stream's bytes come from: a file can seek (to `--frames`' start).
enum Source {
    File(BufReader<std::fs::File>),
    Stdin(BufReader<Box<dyn Read + Send>>),
}

impl Read for Source {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Source::File(f) => f.read(buf),
            Source::Stdin(r) => r.read(buf),
        }
    }
}

impl Seek for Source {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match self {
            Source::File(f) => f.seek(pos),
            Source::Stdin(_) => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "standard input cannot seek",
            )),
        }
    }
}

/// The y4m stream being read.
struct Stream {
    input: usize,
    /// The frames to process.
    frames: FrameRange,
    reader: Y4mReader<Source>,
}

/// Produces the items in input order, reading y4m streams as it goes.
struct Items<'a> {
    inputs: &'a [Input],
    /// The parts of the inputs this run processes, in input order.
    slices: &'a [Slice],
    next_slice: usize,
    every: u64,
    y4m_limits: Y4mLimits,
    annotate_dir: Option<&'a Path>,
    stdin: Option<Box<dyn Read + Send>>,
    stream: Option<Stream>,
}

impl Items<'_> {
    fn failed(
        &self,
        input: usize,
        frame: Option<u64>,
        time_s: Option<f64>,
        msg: String,
    ) -> Prepared {
        Prepared::Failed(Record {
            path: self.inputs[input].display.clone(),
            frame,
            time_s,
            outcome: Outcome::Failed(msg),
        })
    }

    fn annotate_path(&self, input: usize, frame: Option<u64>) -> Option<PathBuf> {
        let stem = &self.inputs[input].annotate_stem;
        self.annotate_dir.map(|d| match frame {
            Some(k) => d.join(format!("{stem}_f{k:06}.png")),
            None => d.join(format!("{stem}.png")),
        })
    }

    /// What the end of a stream before frame `index` gives: the error record of a stream with
    /// no frames, a note if the stream ended before the range, or nothing.
    fn ended(&self, input: usize, index: u64, range: FrameRange) -> Option<Prepared> {
        if index == 0 {
            Some(self.failed(input, None, None, "y4m: the stream has no frames".into()))
        } else if index < range.start {
            Some(Prepared::Note(format!(
                "{}: no frame in {range}: the stream has {index} frames",
                self.inputs[input].display
            )))
        } else {
            None
        }
    }

    /// The next item of the current stream, or `None` when it is finished.
    fn next_frame(&mut self) -> Option<Prepared> {
        let st = self.stream.as_mut()?;
        let input = st.input;
        let range = st.frames;
        // Skip to the next kept frame (in the range, a multiple of --every) without keeping
        // pixels; stop at the range's end. A frame outside the range that is damaged is not
        // this run's to report (another shard's, or outside --frames): a note, not a record.
        loop {
            let index = st.reader.next_index();
            if range.end.is_some_and(|e| index >= e) {
                self.stream = None;
                return None;
            }
            if index >= range.start && index % self.every == 0 {
                break;
            }
            match st.reader.skip_frame() {
                Ok(Some(_)) => {}
                Ok(None) => {
                    self.stream = None;
                    return self.ended(input, index, range);
                }
                Err(e) => {
                    let t = st.reader.header().frame_time(index);
                    self.stream = None;
                    return Some(if range.contains(index) {
                        self.failed(input, Some(index), t, e.to_string())
                    } else {
                        Prepared::Note(format!(
                            "{}, frame {index}: {e} (outside frames {range}: not reported here)",
                            self.inputs[input].display
                        ))
                    });
                }
            }
        }
        let index = st.reader.next_index();
        match st.reader.read_frame() {
            Ok(Some(f)) => {
                let annotate = self.annotate_path(input, Some(f.index));
                Some(Prepared::Work(
                    WorkItem {
                        input,
                        path: self.inputs[input].display.clone(),
                        frame: Some(f.index),
                        time_s: f.time_s,
                        payload: Payload::Frame(f.luma),
                        annotate: annotate.is_some(),
                    },
                    annotate,
                ))
            }
            Ok(None) => {
                self.stream = None;
                self.ended(input, index, range)
            }
            Err(e) => {
                let t = st.reader.header().frame_time(index);
                self.stream = None;
                Some(self.failed(input, Some(index), t, e.to_string()))
            }
        }
    }
}

impl Iterator for Items<'_> {
    type Item = Prepared;

    fn next(&mut self) -> Option<Prepared> {
        loop {
            if self.stream.is_some() {
                match self.next_frame() {
                    Some(p) => return Some(p),
                    None => continue,
                }
            }
            let slice = *self.slices.get(self.next_slice)?;
            self.next_slice += 1;
            let i = slice.input;
            let input = &self.inputs[i];
            match (input.kind, &input.location) {
                (InputKind::Still, Location::File(p)) => {
                    let annotate = self.annotate_path(i, None);
                    return Some(Prepared::Work(
                        WorkItem {
                            input: i,
                            path: input.display.clone(),
                            frame: None,
                            time_s: None,
                            payload: Payload::Still(p.clone()),
                            annotate: annotate.is_some(),
                        },
                        annotate,
                    ));
                }
                (_, location) => {
                    let source = match location {
                        Location::File(p) => match std::fs::File::open(p) {
                            Ok(f) => Source::File(BufReader::with_capacity(1 << 20, f)),
                            Err(e) => {
                                return Some(self.failed(
                                    i,
                                    None,
                                    None,
                                    format!("cannot open: {e}"),
                                ));
                            }
                        },
                        Location::Stdin => match self.stdin.take() {
                            Some(r) => Source::Stdin(BufReader::with_capacity(1 << 20, r)),
                            None => {
                                return Some(self.failed(
                                    i,
                                    None,
                                    None,
                                    "standard input is not available".into(),
                                ));
                            }
                        },
                    };
                    let mut reader = match Y4mReader::with_limits(source, self.y4m_limits) {
                        Ok(reader) => reader,
                        Err(e) => return Some(self.failed(i, None, None, e.to_string())),
                    };
                    // A file goes straight to the range's first frame when it can (see
                    // `seek_to_frame`); otherwise `next_frame` skips the frames before it.
                    if slice.frames.start > 0
                        && matches!(location, Location::File(_))
                        && let Err(e) = reader.seek_to_frame(slice.frames.start)
                    {
                        return Some(self.failed(i, None, None, e.to_string()));
                    }
                    self.stream = Some(Stream {
                        input: i,
                        frames: slice.frames,
                        reader,
                    });
                }
            }
        }
    }
}

/// The message of a caught panic.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Draws the record's markers (and axes) on `canvas` and writes it atomically as PNG.
fn write_annotation(path: &Path, mut canvas: RgbImage, d: &Detected) -> Result<(), String> {
    let style = annotate::MarkerStyle::default();
    for m in &d.markers {
        annotate::draw_marker(&mut canvas, &m.corners, Some(m.id), &style);
    }
    for m in &d.markers {
        if let Some(axes) = &m.axes {
            annotate::draw_axes(&mut canvas, axes, 3);
        }
    }
    let mut png = Vec::new();
    canvas
        .write_to(&mut io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("cannot encode {}: {e}", path.display()))?;
    atomic::write_atomic_bytes(path, &png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Runs one item through the work (in a worker thread).
fn process<F>(p: Prepared, work: &F) -> Finished
where
    F: Fn(WorkItem) -> ItemResult,
{
    let (item, annotate_path) = match p {
        Prepared::Failed(record) => {
            return Finished::Item {
                record: Box::new(record),
                output_error: None,
            };
        }
        Prepared::Note(line) => return Finished::Note(line),
        Prepared::Work(item, a) => (item, a),
    };
    let (path, frame, time_s) = (item.path.clone(), item.frame, item.time_s);
    let start = Instant::now();
    let result = panic::catch_unwind(AssertUnwindSafe(|| work(item)));
    let elapsed_ms = start.elapsed().as_secs_f64() * 1000.0;
    let mut output_error = None;
    let outcome = match result {
        Err(p) => Outcome::Failed(format!("internal error: {}", panic_message(p.as_ref()))),
        Ok(Err(msg)) => Outcome::Failed(msg),
        Ok(Ok(out)) => {
            let mut d = out.detected;
            if d.elapsed_ms == 0.0 {
                d.elapsed_ms = elapsed_ms;
            }
            if let Some(target) = annotate_path {
                let r = match out.canvas {
                    Some(canvas) => write_annotation(&target, canvas, &d),
                    None => Err(format!("no image to annotate for {}", target.display())),
                };
                if let Err(e) = r {
                    d.warnings.push(e.clone());
                    output_error = Some(e);
                }
            }
            Outcome::Detected(d)
        }
    };
    Finished::Item {
        record: Box::new(Record {
            path,
            frame,
            time_s,
            outcome,
        }),
        output_error,
    }
}

/// The checks of the options against each other, before anything is read.
fn check_options(paths: &[PathBuf], options: &BatchOptions) -> Result<(), String> {
    if options.every == 0 {
        return Err("--every must be at least 1".into());
    }
    options
        .frames
        .check()
        .map_err(|e| format!("--frames {}: {e}", options.frames))?;
    if let Some(sh) = options.shard {
        sh.check().map_err(|e| format!("--shard {sh}: {e}"))?;
        if options.realtime {
            return Err(
                "--shard cannot be used with --realtime: --realtime drops frames by \
                        timing, so the shards' records would not add up to one run's"
                    .into(),
            );
        }
        if paths.iter().any(|p| p.as_os_str() == "-") {
            return Err(shard::stdin_message());
        }
    }
    Ok(())
}

/// [`run_batch`] with the standard streams given.
pub fn run_batch_io<F>(
    paths: &[PathBuf],
    options: &BatchOptions,
    io: BatchIo<'_>,
    work: F,
) -> BatchReport
where
    F: Fn(WorkItem) -> ItemResult + Sync,
{
    let started = Instant::now();
    let BatchIo {
        stdout,
        stderr,
        stdin,
        progress,
    } = io;
    let progress_target = progress;
    let fail_early = |stderr: &mut dyn Write, msg: String| {
        let _ = writeln!(stderr, "seamark: error: {msg}");
        BatchReport {
            exit_code: 2,
            summary: Summary::default(),
            records: 0,
        }
    };
    if let Err(e) = check_options(paths, options) {
        return fail_early(stderr, e);
    }
    let inputs = match inputs::expand(paths) {
        Ok(i) => i,
        Err(e) => return fail_early(stderr, e),
    };
    let y4m_limits = Y4mLimits {
        max_pixels: options.max_pixels,
        ..Y4mLimits::default()
    };
    let slices = match shard::plan(&inputs, options.frames, options.shard, y4m_limits) {
        Ok(s) => s,
        Err(e) => return fail_early(stderr, e),
    };
    if let Some(sh) = options.shard
        && slices.is_empty()
    {
        let _ = writeln!(
            stderr,
            "seamark: shard {sh} has nothing to process: the inputs hold fewer items than shards"
        );
    }
    if let Some(dir) = &options.annotate
        && let Err(e) = std::fs::create_dir_all(dir)
    {
        return fail_early(
            stderr,
            format!("cannot create annotation directory {}: {e}", dir.display()),
        );
    }

    // The total is known when every input is a still; streams have no known length.
    let total = slices
        .iter()
        .all(|s| inputs[s.input].kind == InputKind::Still)
        .then_some(slices.len() as u64);
    let progress = match progress_target {
        Some(target) => Progress::with_target(total, target),
        None => Progress::hidden(),
    };
    let csv = CsvWriter {
        pose: options.pose_columns,
    };
    let mut summary = Summary::new(slices.len());
    summary.shard = options.shard;
    summary.frames = (options.frames != FrameRange::ALL).then_some(options.frames);
    summary.videos = slices
        .iter()
        .filter(|s| inputs[s.input].kind == InputKind::Y4m)
        .map(|s| (inputs[s.input].display.clone(), s.frames))
        .collect();
    let mut records = 0u64;
    let mut output_failures = 0u64;
    let mut fatal: Option<String> = None;
    let mut dropped = 0u64;
    let mut header_result = Ok(());
    if options.format == Format::Csv {
        header_result = csv.write_header(stdout).and_then(|()| stdout.flush());
    }
    let write_result = |r: io::Result<()>, fatal: &mut Option<String>| -> ControlFlow<()> {
        match r {
            Ok(()) => ControlFlow::Continue(()),
            // The reader went away (`| head`): stop quietly.
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => ControlFlow::Break(()),
            Err(e) => {
                *fatal = Some(format!("cannot write the output: {e}"));
                ControlFlow::Break(())
            }
        }
    };

    if write_result(header_result, &mut fatal).is_continue() {
        let items = Items {
            inputs: &inputs,
            slices: &slices,
            next_slice: 0,
            every: options.every,
            y4m_limits,
            annotate_dir: options.annotate.as_deref(),
            stdin,
            stream: None,
        };
        let mut config = PipelineConfig::with_jobs(options.jobs);
        if options.realtime {
            // No frame queued behind a busy worker: one per worker, the newest in the mailbox.
            config.max_in_flight = config.jobs;
        }
        if let Some(m) = options.max_in_flight {
            config.max_in_flight = m.max(1);
        }
        let emit = |f: Finished| -> ControlFlow<()> {
            let (record, output_error) = match f {
                Finished::Item {
                    record,
                    output_error,
                } => (*record, output_error),
                Finished::Note(line) => {
                    progress.suspend(|| {
                        let _ = writeln!(stderr, "seamark: {line}");
                    });
                    return ControlFlow::Continue(());
                }
            };
            if let Some(msg) = record.error() {
                let line = format!("seamark: {}: {msg}", record.location());
                progress.suspend(|| {
                    let _ = writeln!(stderr, "{line}");
                });
            }
            if let Some(msg) = output_error {
                output_failures += 1;
                let line = format!("seamark: {}: {msg}", record.location());
                progress.suspend(|| {
                    let _ = writeln!(stderr, "{line}");
                });
            }
            let r = match options.format {
                Format::Jsonl => output::write_jsonl(stdout, &record),
                Format::Csv => csv.write_record(stdout, &record).map(|_| ()),
            }
            .and_then(|()| stdout.flush());
            summary.add(&record);
            progress.inc();
            let flow = write_result(r, &mut fatal);
            if flow.is_continue() {
                records += 1;
            }
            flow
        };
        let work = &work;
        let process = |p| process(p, work);
        let run = if options.realtime {
            // Only frames waiting for a worker may be dropped; stills and error records not.
            let is_frame = |p: &Prepared| {
                matches!(
                    p,
                    Prepared::Work(
                        WorkItem {
                            payload: Payload::Frame(_),
                            ..
                        },
                        _
                    )
                )
            };
            pipeline::run_ordered_latest(config, items, is_frame, process, emit).map(|r| r.dropped)
        } else {
            pipeline::run_ordered(config, items, process, emit).map(|_| 0)
        };
        match run {
            Ok(d) => dropped = d,
            Err(e) => fatal = Some(e),
        }
    }
    summary.dropped = dropped;
    progress.finish();
    summary.elapsed_s = started.elapsed().as_secs_f64();

    let mut exit_code = 0u8;
    if let Some(msg) = fatal {
        let _ = writeln!(stderr, "seamark: error: {msg}");
        exit_code = 2;
    }
    if options.summary {
        let _ = summary.write_table(stderr);
    }
    if let Some(path) = &options.summary_json {
        let text = summary.to_json().to_string() + "\n";
        if let Err(e) = atomic::write_atomic_bytes(path, text.as_bytes()) {
            let _ = writeln!(
                stderr,
                "seamark: error: cannot write {}: {e}",
                path.display()
            );
            exit_code = 2;
        }
    }
    if summary.failures > 0 || output_failures > 0 {
        exit_code = 2;
    }
    BatchReport {
        exit_code,
        summary,
        records,
    }
}
