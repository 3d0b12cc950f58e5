//! Tests of the batch machinery with a fake per-item work (the real detector is plugged in by
//! the `detect` command): order with 1, 2 and 8 threads, bounded memory on a long stream,
//! `--every`, error items in place, CSV rows, summary percentages, annotations, atomic outputs.
//!
//! Fake stills are text files `FAKE <id> <id> ...` (anything else is "not an image", `FAKE panic`
//! panics); fake frames carry their ids in the first luma bytes.

use super::batch::{
    BatchArgs, BatchIo, BatchOptions, BatchReport, Format, ItemOutput, ItemResult, Payload,
    WorkItem, run_batch_io,
};
use super::output::{Detected, MarkerRecord};
use super::shard::{FrameRange, Shard};
use super::testutil::{TempDir, splitmix64};
use clap::Parser;
use image::{GrayImage, RgbImage};
use seamark::y4m::{ColorSpace, Ratio, Y4mHeader, Y4mWriter};
use serde_json::Value;
use std::fs;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;

fn corners(id: u32, k: u32) -> [[f32; 2]; 4] {
    let x = id as f32 * 1.5 + 0.1 + k as f32;
    [[x, 2.25], [x + 10.0, 2.25], [x + 10.0, 12.3], [x, 12.3]]
}

/// The least time the fake work takes: well above the microsecond `elapsed_ms` is rounded to,
/// so a measured time is never 0 (a random delay alone could be 0 µs, as one CI run found).
const FAKE_MIN_DELAY_US: u64 = 50;

/// The fake work: random delay, ids from the file text or the frame's first bytes.
fn fake(item: WorkItem, fixed_elapsed: bool) -> ItemResult {
    let key = item.path.bytes().fold(item.frame.unwrap_or(999), |h, b| {
        h.wrapping_mul(31).wrapping_add(b as u64)
    });
    std::thread::sleep(Duration::from_micros(
        FAKE_MIN_DELAY_US + splitmix64(5, key) % 1500,
    ));
    let (w, h, ids, capture_time) = match &item.payload {
        Payload::Still(p) => {
            let bytes = fs::read(p).map_err(|e| format!("cannot read: {e}"))?;
            let text = String::from_utf8(bytes).map_err(|_| "not an image")?;
            let rest = text.strip_prefix("FAKE").ok_or("not an image")?;
            if rest.contains("panic") {
                panic!("fake detector bug");
            }
            let ids: Vec<u32> = rest
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            (64, 48, ids, Some("2024:05:01 10:22:33".to_string()))
        }
        Payload::Frame(luma) => {
            let raw = luma.as_raw();
            let n = (raw[0] % 3) as usize;
            let ids = raw[1..=n].iter().map(|&b| u32::from(b % 20)).collect();
            (luma.width(), luma.height(), ids, None)
        }
    };
    let markers = ids
        .iter()
        .enumerate()
        .map(|(k, &id)| MarkerRecord {
            id,
            corners: corners(id, k as u32),
            pose: None,
            axes: None,
        })
        .collect();
    Ok(ItemOutput {
        detected: Detected {
            width: w,
            height: h,
            method: "none".into(),
            threshold: None,
            markers,
            capture_time,
            elapsed_ms: if fixed_elapsed { 1.0 } else { 0.0 },
            ..Detected::default()
        },
        canvas: item.annotate.then(|| RgbImage::new(w, h)),
    })
}

/// Frame k of the test streams: its first bytes give the fake ids.
fn frame_luma(k: u64, w: u32, h: u32) -> GrayImage {
    let raw = (0..u64::from(w * h))
        .map(|i| splitmix64(k + 1000, i) as u8)
        .collect();
    GrayImage::from_raw(w, h, raw).unwrap()
}

fn y4m_bytes(frames: u64, w: u32, h: u32) -> Vec<u8> {
    let mut header = Y4mHeader::new(w, h);
    header.frame_rate = Some(Ratio { num: 25, den: 1 });
    header.color_space = ColorSpace::C420Jpeg;
    let mut wr = Y4mWriter::new(Vec::new(), header).unwrap();
    for k in 0..frames {
        wr.write_gray_frame(&frame_luma(k, w, h)).unwrap();
    }
    wr.into_inner().unwrap()
}

/// Runs a batch with captured streams; returns the report, stdout and stderr.
fn run(
    paths: &[PathBuf],
    options: &BatchOptions,
    stdin: Option<Box<dyn Read + Send>>,
    fixed: bool,
) -> (BatchReport, String, String) {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin,
        progress: None,
    };
    let report = run_batch_io(paths, options, io, |item| fake(item, fixed));
    (
        report,
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    )
}

fn jsonl(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A directory with good and bad stills and streams.
fn corpus(dir: &Path) {
    let w = |rel: &str, bytes: &[u8]| {
        let p = dir.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, bytes).unwrap();
    };
    w("a.png", b"FAKE 1 2");
    w("b.png", b"\x89PNG garbage");
    let mut c = y4m_bytes(12, 16, 8);
    c.truncate(c.len() - 50); // frame 11 truncated
    w("c.y4m", &c);
    w("d.JPG", b"FAKE 3");
    w("e.tif", b"FAKE panic");
    w("empty.bmp", b"");
    w("noframes.y4m", b"YUV4MPEG2 W4 H4 F25:1\n");
    w("badhdr.y4m", b"YUV4MPEG2 W0 H2\n");
    w("sub/f.pgm", b"FAKE 4 4 5");
    w("notes.txt", b"FAKE 9");
}

fn options(jobs: usize) -> BatchOptions {
    BatchOptions {
        jobs,
        quiet: true,
        ..BatchOptions::default()
    }
}

#[test]
fn output_is_identical_for_1_2_and_8_threads_with_errors_in_place() {
    let t = TempDir::new("batch-order");
    corpus(t.path());
    let paths = vec![t.path().to_path_buf()];
    let (r1, out1, err1) = run(&paths, &options(1), None, true);
    for jobs in [2, 8] {
        let (r, out, err) = run(&paths, &options(jobs), None, true);
        assert_eq!(out, out1, "jobs {jobs}");
        assert_eq!(err, err1, "jobs {jobs}");
        assert_eq!(r.exit_code, 2);
        let mut s = r.summary.clone();
        s.elapsed_s = r1.summary.elapsed_s;
        assert_eq!(s, r1.summary, "jobs {jobs}");
    }
    assert_eq!(r1.exit_code, 2);
    let recs = jsonl(&out1);
    let key = |v: &Value| {
        let p = v["path"].as_str().unwrap();
        let name = Path::new(p)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        (name, v["frame"].as_u64(), v.get("error").is_some())
    };
    let got: Vec<(String, Option<u64>, bool)> = recs.iter().map(key).collect();
    let mut want = vec![
        ("a.png".to_string(), None, false),
        ("b.png".to_string(), None, true),
        ("badhdr.y4m".to_string(), None, true),
    ];
    for k in 0..11 {
        want.push(("c.y4m".into(), Some(k), false));
    }
    want.push(("c.y4m".into(), Some(11), true));
    want.extend([
        ("d.JPG".to_string(), None, false),
        ("e.tif".to_string(), None, true),
        ("empty.bmp".to_string(), None, true),
        ("noframes.y4m".to_string(), None, true),
        ("f.pgm".to_string(), None, false),
    ]);
    assert_eq!(got, want);
    assert_eq!(r1.records, want.len() as u64);
    // Records carry the fake work's content, with frame times from F25:1.
    assert_eq!(recs[0]["markers"][1]["id"], 2);
    assert_eq!(recs[0]["capture_time"], "2024:05:01 10:22:33");
    assert_eq!(recs[0]["frame"], Value::Null);
    assert_eq!(recs[3]["time_s"], 0.0);
    assert_eq!(recs[5]["time_s"], 0.08);
    assert_eq!(recs[5]["width"], 16);
    assert_eq!(recs[14]["time_s"], 0.44);
    assert!(
        recs[14]["error"]
            .as_str()
            .unwrap()
            .contains("frame 11 is truncated"),
        "{}",
        recs[14]
    );
    assert_eq!(recs[1]["error"], "not an image");
    assert!(
        recs[2]["error"]
            .as_str()
            .unwrap()
            .contains("W (width) is zero")
    );
    assert_eq!(recs[16]["error"], "internal error: fake detector bug");
    assert_eq!(recs[18]["error"], "y4m: the stream has no frames");
    // One stderr line per error record, in order, naming path and frame.
    let lines: Vec<&str> = err1.lines().collect();
    assert_eq!(lines.len(), 6, "{err1}");
    assert!(
        lines[0].starts_with("seamark: ") && lines[0].ends_with("b.png: not an image"),
        "{}",
        lines[0]
    );
    assert!(
        lines[2].contains("c.y4m, frame 11: cannot decode: y4m: frame 11 is truncated"),
        "{}",
        lines[2]
    );
    // The summary counts what the records say.
    let s = &r1.summary;
    assert_eq!(
        (s.inputs, s.images, s.video_frames, s.failures),
        (9, 3, 11, 6)
    );
}

#[test]
fn every_nth_frame_and_stdin() {
    let bytes = y4m_bytes(12, 8, 4);
    let opts = BatchOptions {
        every: 5,
        ..options(2)
    };
    let (r, out, err) = run(
        &["-".into()],
        &opts,
        Some(Box::new(io::Cursor::new(bytes.clone()))),
        true,
    );
    assert_eq!(r.exit_code, 0, "{err}");
    assert!(err.is_empty());
    let recs = jsonl(&out);
    let frames: Vec<u64> = recs.iter().map(|v| v["frame"].as_u64().unwrap()).collect();
    assert_eq!(frames, vec![0, 5, 10]);
    let times: Vec<f64> = recs.iter().map(|v| v["time_s"].as_f64().unwrap()).collect();
    assert_eq!(times, vec![0.0, 0.2, 0.4]);
    assert!(recs.iter().all(|v| v["path"] == "-"));
    // The kept frames are the right frames: their fake ids match frames 0, 5, 10.
    for (v, k) in recs.iter().zip([0u64, 5, 10]) {
        let luma = frame_luma(k, 8, 4);
        let n = (luma.as_raw()[0] % 3) as usize;
        let ids: Vec<u64> = luma.as_raw()[1..=n]
            .iter()
            .map(|&b| u64::from(b % 20))
            .collect();
        let got: Vec<u64> = v["markers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["id"].as_u64().unwrap())
            .collect();
        assert_eq!(got, ids, "frame {k}");
    }
    assert_eq!(r.summary.video_frames, 3);
    // Every 1 keeps all 12; every 12 keeps frame 0 only; every 0 is refused.
    let (_, out, _) = run(
        &["-".into()],
        &options(2),
        Some(Box::new(io::Cursor::new(bytes.clone()))),
        true,
    );
    assert_eq!(out.lines().count(), 12);
    let opts = BatchOptions {
        every: 12,
        ..options(2)
    };
    let (_, out, _) = run(
        &["-".into()],
        &opts,
        Some(Box::new(io::Cursor::new(bytes))),
        true,
    );
    assert_eq!(out.lines().count(), 1);
    let opts = BatchOptions {
        every: 0,
        ..options(2)
    };
    let (r, out, err) = run(&["-".into()], &opts, None, true);
    assert_eq!((r.exit_code, out.as_str()), (2, ""));
    assert!(err.contains("--every"));
}

/// A reader that counts the bytes handed out.
struct Counting {
    inner: io::Cursor<Vec<u8>>,
    read: Arc<AtomicU64>,
}

impl Read for Counting {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read.fetch_add(n as u64, Ordering::SeqCst);
        Ok(n)
    }
}

/// A writer that records, at every record, how far the stream has been read.
struct Probe {
    read: Arc<AtomicU64>,
    at_record: Vec<u64>,
}

impl Write for Probe {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for _ in buf.iter().filter(|&&b| b == b'\n') {
            self.at_record.push(self.read.load(Ordering::SeqCst));
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_long_stream_is_read_only_a_few_frames_ahead() {
    // 150 frames of 640×480 mono (46 MB): with frame 0 slow, an unbounded reader would have
    // consumed the whole stream before the first record is written.
    let (w, h, n) = (640u32, 480u32, 150u64);
    let mut header = Y4mHeader::new(w, h);
    header.color_space = ColorSpace::Mono;
    let mut wr = Y4mWriter::new(Vec::new(), header.clone()).unwrap();
    let luma = GrayImage::from_pixel(w, h, image::Luma([7]));
    for _ in 0..n {
        wr.write_gray_frame(&luma).unwrap();
    }
    let bytes = wr.into_inner().unwrap();
    let frame = 6 + u64::from(w * h);
    let read = Arc::new(AtomicU64::new(0));
    let stdin = Counting {
        inner: io::Cursor::new(bytes),
        read: read.clone(),
    };
    let mut probe = Probe {
        read: read.clone(),
        at_record: Vec::new(),
    };
    let mut err = Vec::new();
    let jobs = 2;
    let max_in_flight = 4;
    let busy = AtomicUsize::new(0);
    let peak_busy = AtomicUsize::new(0);
    let io = BatchIo {
        stdout: &mut probe,
        stderr: &mut err,
        stdin: Some(Box::new(stdin)),
        progress: None,
    };
    let opts = BatchOptions {
        max_in_flight: Some(max_in_flight),
        ..options(jobs)
    };
    let report = run_batch_io(&["-".into()], &opts, io, |item| {
        let now = busy.fetch_add(1, Ordering::SeqCst) + 1;
        peak_busy.fetch_max(now, Ordering::SeqCst);
        if item.frame == Some(0) {
            std::thread::sleep(Duration::from_millis(300));
        }
        busy.fetch_sub(1, Ordering::SeqCst);
        Ok(Detected {
            width: w,
            height: h,
            method: "none".into(),
            elapsed_ms: 1.0,
            ..Detected::default()
        }
        .into())
    });
    assert_eq!(report.exit_code, 0);
    assert_eq!(probe.at_record.len() as u64, n);
    // The BufReader may hold up to 1 MiB more than the frames taken.
    let slack = header.to_line().len() as u64 + (1 << 20) + frame;
    for (k, &consumed) in probe.at_record.iter().enumerate() {
        let limit = (k as u64 + 1 + max_in_flight as u64) * frame + slack;
        assert!(
            consumed <= limit,
            "record {k}: {consumed} bytes read, limit {limit}"
        );
    }
    assert!(
        probe.at_record[0] < 10 * frame,
        "{} bytes read before the first record",
        probe.at_record[0]
    );
    assert!(peak_busy.load(Ordering::SeqCst) <= jobs);
}

#[test]
fn realtime_drops_frames_behind_the_stream_and_keeps_errors() {
    // 60 frames read at memory speed, 4 ms of work per frame: the reader is far ahead.
    let (w, h, n) = (64u32, 48u32, 60u64);
    let mut bytes = y4m_bytes(n, w, h);
    // A truncated 61st frame: its error record must not be dropped.
    bytes.extend_from_slice(b"FRAME\n");
    bytes.extend_from_slice(&[0u8; 100]);
    let dir = TempDir::new("realtime");
    let summary_json = dir.path().join("s.json");
    let opts = BatchOptions {
        realtime: true,
        summary: true,
        summary_json: Some(summary_json.clone()),
        ..options(2)
    };
    let mut out = Vec::new();
    let mut err = Vec::new();
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin: Some(Box::new(io::Cursor::new(bytes))),
        progress: None,
    };
    let report = run_batch_io(&["-".into()], &opts, io, |item| {
        std::thread::sleep(Duration::from_millis(4));
        fake(item, true)
    });
    let (out, err) = (
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    );
    let recs = jsonl(&out);
    let frames: Vec<u64> = recs.iter().map(|v| v["frame"].as_u64().unwrap()).collect();
    assert!(frames.windows(2).all(|f| f[0] < f[1]), "{frames:?}");
    let last = recs.last().unwrap();
    assert_eq!(
        last["frame"], n,
        "the truncated frame's error is the last record"
    );
    assert!(
        last["error"].as_str().unwrap().contains("truncated"),
        "{last}"
    );
    assert_eq!(
        frames[frames.len() - 2],
        n - 1,
        "the newest frame is processed"
    );
    let s = &report.summary;
    assert!(s.dropped > n / 2, "{s:?}");
    assert_eq!(s.video_frames + s.dropped, n);
    assert_eq!((s.failures, report.exit_code), (1, 2));
    let j: Value = serde_json::from_str(&fs::read_to_string(&summary_json).unwrap()).unwrap();
    assert_eq!(j["dropped"], s.dropped);
    assert!(
        err.contains(&format!("dropped       {} video frames", s.dropped)),
        "{err}"
    );
    // Without --realtime the same stream keeps every frame.
    let (r, out, _) = run(
        &["-".into()],
        &options(2),
        Some(Box::new(io::Cursor::new(y4m_bytes(n, w, h)))),
        true,
    );
    assert_eq!((r.summary.video_frames, r.summary.dropped), (n, 0));
    assert_eq!(jsonl(&out).len() as u64, n);
}

#[test]
fn csv_rows_equal_markers() {
    let t = TempDir::new("batch-csv");
    corpus(t.path());
    let paths = vec![t.path().to_path_buf()];
    let (_, json_out, _) = run(&paths, &options(2), None, true);
    let markers: usize = jsonl(&json_out)
        .iter()
        .map(|v| v.get("markers").map_or(0, |m| m.as_array().unwrap().len()))
        .sum();
    assert!(markers > 10);
    for pose in [false, true] {
        let opts = BatchOptions {
            format: Format::Csv,
            pose_columns: pose,
            ..options(2)
        };
        let (r, csv, _) = run(&paths, &opts, None, true);
        assert_eq!(r.exit_code, 2);
        let lines: Vec<&str> = csv.lines().collect();
        assert!(lines[0].starts_with("path,frame,time_s,method,threshold,id,x0,y0"));
        assert_eq!(lines.len(), 1 + markers, "pose {pose}");
        let cols = if pose { 34 } else { 14 };
        assert!(
            lines[1..].iter().all(|l| l.split(',').count() == cols),
            "{csv}"
        );
        assert_eq!(lines[0].split(',').count(), cols);
    }
}

#[test]
fn summary_percentages_and_atomic_summary_file() {
    let t = TempDir::new("batch-summary");
    corpus(t.path());
    let out_dir = TempDir::new("batch-summary-out");
    let summary_path = out_dir.path().join("summary.json");
    let opts = BatchOptions {
        summary: true,
        summary_json: Some(summary_path.clone()),
        ..options(2)
    };
    let (_, out, err) = run(&[t.path().to_path_buf()], &opts, None, true);
    let recs = jsonl(&out);
    let ok: Vec<&Value> = recs.iter().filter(|v| v.get("error").is_none()).collect();
    let s: Value = serde_json::from_str(&fs::read_to_string(&summary_path).unwrap()).unwrap();
    assert_eq!(s["inputs"], 9);
    assert_eq!(s["items"], recs.len());
    assert_eq!(s["processed"], ok.len());
    assert_eq!(s["failures"], recs.len() - ok.len());
    assert_eq!(s["images"], 3);
    assert_eq!(s["video_frames"], 11);
    for m in s["markers"].as_array().unwrap() {
        let id = m["id"].as_u64().unwrap();
        let n = ok
            .iter()
            .filter(|v| {
                v["markers"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|x| x["id"] == id)
            })
            .count();
        assert!(n > 0);
        assert_eq!(m["detected"], n, "id {id}");
        assert_eq!(
            m["percent"].as_f64().unwrap(),
            100.0 * n as f64 / ok.len() as f64,
            "id {id}"
        );
    }
    // id 4 appears twice in f.pgm: counted once.
    let four = s["markers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["id"] == 4)
        .unwrap();
    let four_frames = ok
        .iter()
        .filter(|v| {
            v["markers"]
                .as_array()
                .unwrap()
                .iter()
                .any(|x| x["id"] == 4)
        })
        .count();
    assert_eq!(four["detected"], four_frames);
    assert!(
        err.contains("seamark summary") && err.contains("marker id"),
        "{err}"
    );
    // Only the summary file is in its directory: no temporary file left.
    let names: Vec<String> = fs::read_dir(out_dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["summary.json"]);
    // An unwritable summary path fails the run.
    let opts = BatchOptions {
        summary_json: Some(out_dir.path().join("no/dir/s.json")),
        ..options(2)
    };
    let (r, _, err) = run(&[t.path().join("a.png")], &opts, None, true);
    assert_eq!(r.exit_code, 2);
    assert!(err.contains("cannot write"), "{err}");
}

#[test]
fn annotated_images_are_written_per_item() {
    let t = TempDir::new("batch-annotate");
    corpus(t.path());
    let ann = TempDir::new("batch-annotate-out");
    let dir = ann.path().join("new/sub");
    let opts = BatchOptions {
        annotate: Some(dir.clone()),
        ..options(2)
    };
    let (r, out, _) = run(&[t.path().to_path_buf()], &opts, None, true);
    assert_eq!(r.exit_code, 2);
    let mut names: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = ["a.png", "d.png", "f.png"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    want.extend((0..11).map(|k| format!("c_f{k:06}.png")));
    want.sort();
    assert_eq!(names, want);
    // a.png: 64×48 with markers 1 and 2 drawn (green outline, red first corner, blue id).
    let img = image::open(dir.join("a.png")).unwrap().into_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    let has = |c: [u8; 3]| img.pixels().any(|p| p.0 == c);
    assert!(has([0, 255, 0]) && has([255, 0, 0]) && has([0, 0, 255]));
    // The first marker's top edge (y = 2.25 → row 2) is green between its corners.
    assert_eq!(img.get_pixel(6, 2).0, [0, 255, 0]);
    let recs = jsonl(&out);
    assert!(recs.iter().all(|v| v.get("warnings").is_none()));
}

#[test]
fn annotation_without_canvas_is_a_warning_and_status_2() {
    let t = TempDir::new("batch-nocanvas");
    fs::write(t.path().join("a.png"), b"FAKE 1").unwrap();
    let ann = TempDir::new("batch-nocanvas-out");
    let mut out = Vec::new();
    let mut err = Vec::new();
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin: None,
        progress: None,
    };
    let opts = BatchOptions {
        annotate: Some(ann.path().to_path_buf()),
        ..options(1)
    };
    let r = run_batch_io(&[t.path().to_path_buf()], &opts, io, |item| {
        fake(item, true).map(|o| ItemOutput { canvas: None, ..o })
    });
    assert_eq!(r.exit_code, 2);
    let v: Value = serde_json::from_slice(&out).unwrap();
    assert!(
        v["warnings"][0]
            .as_str()
            .unwrap()
            .contains("no image to annotate")
    );
    assert_eq!(v["markers"][0]["id"], 1);
    assert!(
        String::from_utf8(err)
            .unwrap()
            .contains("no image to annotate")
    );
}

#[test]
fn missing_path_fails_before_any_work() {
    let t = TempDir::new("batch-missing");
    fs::write(t.path().join("a.png"), b"FAKE 1").unwrap();
    let called = AtomicBool::new(false);
    let mut out = Vec::new();
    let mut err = Vec::new();
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin: None,
        progress: None,
    };
    let paths = vec![t.path().join("a.png"), t.path().join("nope.jpg")];
    let r = run_batch_io(&paths, &options(2), io, |item| {
        called.store(true, Ordering::SeqCst);
        fake(item, true)
    });
    assert_eq!(r.exit_code, 2);
    assert!(!called.load(Ordering::SeqCst));
    assert!(out.is_empty());
    let err = String::from_utf8(err).unwrap();
    assert!(
        err.starts_with("seamark: error: no such file or directory: ") && err.contains("nope.jpg"),
        "{err}"
    );
}

#[test]
fn good_inputs_exit_0_and_elapsed_is_measured() {
    let t = TempDir::new("batch-good");
    fs::write(t.path().join("a.png"), b"FAKE 1").unwrap();
    fs::write(t.path().join("v.y4m"), y4m_bytes(3, 4, 4)).unwrap();
    let (r, out, err) = run(&[t.path().to_path_buf()], &options(2), None, false);
    assert_eq!(r.exit_code, 0, "{err}");
    assert!(err.is_empty());
    let recs = jsonl(&out);
    assert_eq!(recs.len(), 4);
    for v in &recs {
        let ms = v["elapsed_ms"].as_f64().unwrap();
        assert!(
            ms >= FAKE_MIN_DELAY_US as f64 / 1000.0 && ms < 10_000.0,
            "{ms}"
        );
    }
}

/// A stdout that breaks after a few lines, as `| head -3` does.
struct ClosesAfter(usize);

impl Write for ClosesAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.0 == 0 {
            return Err(io::Error::new(io::ErrorKind::BrokenPipe, "closed"));
        }
        self.0 -= buf.iter().filter(|&&b| b == b'\n').count().min(self.0);
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn closed_stdout_stops_quietly() {
    let bytes = y4m_bytes(500, 4, 4);
    let calls = AtomicUsize::new(0);
    let mut out = ClosesAfter(3);
    let mut err = Vec::new();
    let io = BatchIo {
        stdout: &mut out,
        stderr: &mut err,
        stdin: Some(Box::new(io::Cursor::new(bytes))),
        progress: None,
    };
    let opts = BatchOptions {
        max_in_flight: Some(4),
        ..options(2)
    };
    let r = run_batch_io(&["-".into()], &opts, io, |item| {
        calls.fetch_add(1, Ordering::SeqCst);
        fake(item, true)
    });
    assert_eq!(r.exit_code, 0);
    assert_eq!(r.records, 3);
    assert!(err.is_empty(), "{}", String::from_utf8_lossy(&err));
    assert!(
        calls.load(Ordering::SeqCst) <= 3 + 1 + 4,
        "{}",
        calls.load(Ordering::SeqCst)
    );
}

#[test]
fn batch_flags_parse() {
    #[derive(Parser, Debug)]
    struct T {
        #[command(flatten)]
        batch: BatchArgs,
    }
    let t = T::try_parse_from(["x", "a.png", "dir", "-"]).unwrap();
    assert_eq!(
        t.batch.paths,
        vec![PathBuf::from("a.png"), "dir".into(), "-".into()]
    );
    let o = t.batch.options(false);
    assert_eq!(o, BatchOptions::default());
    let t = T::try_parse_from([
        "x",
        "--format",
        "csv",
        "-j",
        "3",
        "--every",
        "10",
        "--annotate",
        "ann",
        "--summary",
        "--summary-json",
        "s.json",
        "--quiet",
        "--realtime",
        "--max-pixels",
        "5000",
        "--frames",
        "10..20",
        "--shard",
        "1/4",
        "v.y4m",
    ])
    .unwrap();
    let o = t.batch.options(true);
    assert_eq!(
        o,
        BatchOptions {
            jobs: 3,
            every: 10,
            realtime: true,
            frames: FrameRange {
                start: 10,
                end: Some(20),
            },
            shard: Some(Shard { index: 1, count: 4 }),
            max_pixels: 5000,
            format: Format::Csv,
            pose_columns: true,
            annotate: Some("ann".into()),
            summary: true,
            summary_json: Some("s.json".into()),
            quiet: true,
            max_in_flight: None,
        }
    );
    assert!(T::try_parse_from(["x"]).is_err(), "a PATH is required");
    assert!(T::try_parse_from(["x", "--every", "0", "a"]).is_err());
    assert!(T::try_parse_from(["x", "--jobs", "0", "a"]).is_err());
    assert!(T::try_parse_from(["x", "--format", "xml", "a"]).is_err());
    assert!(T::try_parse_from(["x", "--max-pixels", "0", "a"]).is_err());
    for bad in [
        ["--shard", "4/4"],
        ["--shard", "0/0"],
        ["--shard", "/4"],
        ["--frames", "9..3"],
        ["--frames", "3"],
    ] {
        let e = T::try_parse_from(["x", bad[0], bad[1], "a"]).unwrap_err();
        assert!(e.to_string().contains(bad[1]), "{bad:?}: {e}");
    }
    let t = T::try_parse_from(["x", "--frames", "..5", "a"]).unwrap();
    assert_eq!(
        t.batch.options(false).frames,
        FrameRange {
            start: 0,
            end: Some(5)
        }
    );
}

/// A y4m stream whose frame headers carry parameters (`FRAME Ixx`), so its length does not
/// give its frame count and it cannot be seeked.
fn y4m_with_params(frames: u64, w: u32, h: u32) -> Vec<u8> {
    let mut header = Y4mHeader::new(w, h);
    header.frame_rate = Some(Ratio { num: 25, den: 1 });
    header.color_space = ColorSpace::Mono;
    let mut wr = Y4mWriter::new(Vec::new(), header).unwrap();
    for k in 0..frames {
        wr.write_frame_with_params(&frame_luma(k, w, h), &[], &format!("Ip XK={k:040}"))
            .unwrap();
    }
    wr.into_inner().unwrap()
}

/// The error lines of stderr (the notes about ranges left out).
fn error_lines(err: &str) -> Vec<&str> {
    err.lines()
        .filter(|l| !l.contains("no frame in ") && !l.contains("outside frames "))
        .collect()
}

#[test]
fn shards_concatenated_in_order_are_one_run() {
    let t = TempDir::new("batch-shards");
    corpus(t.path());
    // A long stream (43 frames, --every 3 keeps 15) and one whose frame parameters make its
    // length overstate its frame count.
    fs::write(t.path().join("long.y4m"), y4m_bytes(43, 8, 4)).unwrap();
    fs::write(t.path().join("params.y4m"), y4m_with_params(9, 8, 4)).unwrap();
    // And one damaged in its frame 3 header: the shards after it read up to the damage, and
    // only the shard whose range holds frame 3 reports it.
    let mut damaged = y4m_with_params(30, 8, 4);
    let at = (0..3).fold(0, |from, _| {
        from + damaged[from..]
            .windows(5)
            .position(|w| w == b"FRAME")
            .unwrap()
            + 1
    });
    let at = at
        + damaged[at..]
            .windows(5)
            .position(|w| w == b"FRAME")
            .unwrap();
    damaged[at + 4] = b'X';
    fs::write(t.path().join("params_damaged.y4m"), damaged).unwrap();
    let paths = vec![t.path().to_path_buf(), t.path().join("a.png")];
    for (every, frames) in [
        (1, FrameRange::ALL),
        (3, FrameRange::ALL),
        (
            1,
            FrameRange {
                start: 2,
                end: Some(9),
            },
        ),
        (
            2,
            FrameRange {
                start: 5,
                end: None,
            },
        ),
    ] {
        let base = BatchOptions {
            every,
            frames,
            ..options(2)
        };
        let (one, one_out, one_err) = run(&paths, &base, None, true);
        assert!(one_out.lines().count() > 20, "{one_out}");
        for n in 1..=7u64 {
            let mut out = String::new();
            let mut errors = String::new();
            let (mut items, mut failures, mut exit) = (0, 0, 0);
            let mut videos: Vec<(String, FrameRange)> = Vec::new();
            for index in 0..n {
                let opts = BatchOptions {
                    shard: Some(Shard { index, count: n }),
                    ..base.clone()
                };
                let (r, o, e) = run(&paths, &opts, None, true);
                out.push_str(&o);
                for l in error_lines(&e) {
                    errors.push_str(l);
                    errors.push('\n');
                }
                items += r.summary.items();
                failures += r.summary.failures;
                exit = exit.max(r.exit_code);
                assert_eq!(r.summary.shard, opts.shard);
                videos.extend(r.summary.videos.clone());
            }
            let what = format!("every {every}, frames {frames}, {n} shards");
            assert_eq!(out, one_out, "{what}");
            assert_eq!(
                errors.lines().collect::<Vec<_>>(),
                error_lines(&one_err),
                "{what}"
            );
            assert_eq!(
                (items, failures, exit),
                (one.summary.items(), one.summary.failures, one.exit_code),
                "{what}"
            );
            // The shards' video ranges tile each video's range.
            for (path, _) in &one.summary.videos {
                let mut parts: Vec<FrameRange> = videos
                    .iter()
                    .filter(|(p, _)| p == path)
                    .map(|(_, f)| *f)
                    .collect();
                parts.sort_by_key(|f| f.start);
                assert_eq!(parts[0].start, frames.start, "{what}: {path}");
                assert_eq!(parts.last().unwrap().end, frames.end, "{what}: {path}");
                for w in parts.windows(2) {
                    assert_eq!(w[0].end, Some(w[1].start), "{what}: {path}: {parts:?}");
                }
            }
        }
    }
    // The long stream is split between shards: each of 3 takes part of it.
    let opts = |index| BatchOptions {
        shard: Some(Shard { index, count: 3 }),
        ..options(2)
    };
    let long = t.path().join("long.y4m");
    let parts: Vec<Vec<u64>> = (0..3)
        .map(|i| {
            let (_, out, _) = run(std::slice::from_ref(&long), &opts(i), None, true);
            jsonl(&out)
                .iter()
                .map(|v| v["frame"].as_u64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(
        parts,
        vec![
            (0..14).collect::<Vec<_>>(),
            (14..28).collect(),
            (28..43).collect()
        ]
    );
}

#[test]
fn frame_ranges_seek_files_skip_streams_and_stop_early() {
    let t = TempDir::new("batch-frames");
    let bytes = y4m_bytes(12, 8, 4);
    let frames = |out: &str| -> Vec<u64> {
        jsonl(out)
            .iter()
            .map(|v| v["frame"].as_u64().unwrap())
            .collect()
    };
    let range = |start, end| BatchOptions {
        frames: FrameRange { start, end },
        ..options(2)
    };
    // Standard input (read through): frames 3 to 6, their true numbers and times.
    let (r, out, err) = run(
        &["-".into()],
        &range(3, Some(7)),
        Some(Box::new(io::Cursor::new(bytes.clone()))),
        true,
    );
    assert_eq!((r.exit_code, err.as_str()), (0, ""));
    assert_eq!(frames(&out), vec![3, 4, 5, 6]);
    let times: Vec<f64> = jsonl(&out)
        .iter()
        .map(|v| v["time_s"].as_f64().unwrap())
        .collect();
    assert_eq!(times, vec![0.12, 0.16, 0.2, 0.24]);
    // The whole run's records for those frames are the same.
    let (_, all, _) = run(
        &["-".into()],
        &options(2),
        Some(Box::new(io::Cursor::new(bytes.clone()))),
        true,
    );
    assert_eq!(
        out,
        all.lines()
            .skip(3)
            .take(4)
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    );
    // `..B` stops reading the stream: a 4.6 MB stream is not read to its end.
    let long = y4m_bytes(40, 320, 240);
    let read = Arc::new(AtomicU64::new(0));
    let stdin = Counting {
        inner: io::Cursor::new(long.clone()),
        read: read.clone(),
    };
    let (_, out, _) = run(
        &["-".into()],
        &range(0, Some(2)),
        Some(Box::new(stdin)),
        true,
    );
    assert_eq!(frames(&out), vec![0, 1]);
    assert!(
        read.load(Ordering::SeqCst) < long.len() as u64 / 2,
        "{} of {} bytes read",
        read.load(Ordering::SeqCst),
        long.len()
    );
    // A file is seeked to the range's start: a damaged frame header before it is not read
    // (one run stops there with an error record; the range goes on).
    let mut damaged = bytes.clone();
    let frame = 6 + 8 * 4 + 2 * 4 * 2;
    let header = damaged.len() - 12 * frame;
    damaged[header + 2 * frame + 4] = b'X'; // frame 2: "FRAMX"
    let file = t.path().join("damaged.y4m");
    fs::write(&file, &damaged).unwrap();
    let (r, out, _) = run(std::slice::from_ref(&file), &options(2), None, true);
    assert_eq!(r.exit_code, 2);
    assert_eq!(frames(&out), vec![0, 1, 2]);
    assert!(
        jsonl(&out)[2]["error"]
            .as_str()
            .unwrap()
            .contains("expected a `FRAME` header")
    );
    let (r, out, err) = run(std::slice::from_ref(&file), &range(5, None), None, true);
    assert_eq!((r.exit_code, err.as_str()), (0, ""));
    assert_eq!(frames(&out), (5..12).collect::<Vec<_>>());
    // The same file through standard input is read through: the damage before the range is a
    // note on stderr, with no record (the frame is not this run's).
    let (r, out, err) = run(
        &["-".into()],
        &range(5, None),
        Some(Box::new(io::Cursor::new(damaged))),
        true,
    );
    assert_eq!((r.exit_code, out.as_str()), (0, ""));
    assert!(
        err.contains("-, frame 2: cannot decode: y4m: frame 2: expected a `FRAME` header")
            && err.contains("outside frames 5..: not reported here"),
        "{err}"
    );
    // A stream with frame parameters is skipped by reading, with the same frames.
    let params = t.path().join("params.y4m");
    fs::write(&params, y4m_with_params(12, 8, 4)).unwrap();
    let (_, out, _) = run(
        std::slice::from_ref(&params),
        &range(7, Some(10)),
        None,
        true,
    );
    assert_eq!(frames(&out), vec![7, 8, 9]);
    // A range past the end: no record, a note; an empty range: nothing at all.
    let (r, out, err) = run(std::slice::from_ref(&params), &range(30, None), None, true);
    assert_eq!((r.exit_code, out.as_str()), (0, ""));
    assert!(
        err.contains("params.y4m: no frame in 30..: the stream has 12 frames"),
        "{err}"
    );
    let (r, out, err) = run(
        std::slice::from_ref(&params),
        &range(4, Some(4)),
        None,
        true,
    );
    assert_eq!((r.exit_code, out.as_str(), err.as_str()), (0, "", ""));
    // Stills are not affected; the summary states the range.
    fs::write(t.path().join("s.png"), b"FAKE 1").unwrap();
    let (r, out, _) = run(&[t.path().join("s.png")], &range(5, Some(6)), None, true);
    assert_eq!(jsonl(&out).len(), 1);
    let j = r.summary.to_json();
    assert_eq!(j["frames"], serde_json::json!({"start": 5, "end": 6}));
    assert_eq!(j["shard"], Value::Null);
}

#[test]
fn shard_option_errors_before_any_work() {
    let t = TempDir::new("batch-shard-errors");
    fs::write(t.path().join("a.png"), b"FAKE 1").unwrap();
    let a = t.path().join("a.png");
    let shard = Some(Shard { index: 0, count: 2 });
    let cases: [(Vec<PathBuf>, BatchOptions, &str); 5] = [
        (
            vec![a.clone(), "-".into()],
            BatchOptions {
                shard,
                ..options(1)
            },
            "`-` (standard input) is not one",
        ),
        (
            vec![a.clone()],
            BatchOptions {
                shard,
                realtime: true,
                ..options(1)
            },
            "--shard cannot be used with --realtime",
        ),
        (
            vec![a.clone()],
            BatchOptions {
                shard: Some(Shard { index: 2, count: 2 }),
                ..options(1)
            },
            "--shard 2/2: shard index 2 is out of range",
        ),
        (
            vec![a.clone()],
            BatchOptions {
                shard: Some(Shard { index: 0, count: 0 }),
                ..options(1)
            },
            "at least 1",
        ),
        (
            vec![a.clone()],
            BatchOptions {
                frames: FrameRange {
                    start: 4,
                    end: Some(2),
                },
                ..options(1)
            },
            "--frames 4..2: the start 4 is after the end 2",
        ),
    ];
    for (paths, opts, needle) in cases {
        let (r, out, err) = run(&paths, &opts, None, true);
        assert_eq!((r.exit_code, out.as_str()), (2, ""), "{needle}");
        assert!(
            err.starts_with("seamark: error: ") && err.contains(needle),
            "{err}"
        );
    }
    // More shards than items: the empty ones say so and succeed.
    let (r, out, err) = run(
        std::slice::from_ref(&a),
        &BatchOptions {
            shard: Some(Shard { index: 0, count: 2 }),
            ..options(1)
        },
        None,
        true,
    );
    assert_eq!((r.exit_code, out.as_str()), (0, ""));
    assert!(err.contains("shard 0/2 has nothing to process"), "{err}");
}
