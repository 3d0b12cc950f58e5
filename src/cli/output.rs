//! Output records: one per processed image or video frame, written as JSON lines or CSV.
//!
//! # JSONL (`--format jsonl`, one object per line, keys in this order)
//! ```text
//! {"path": "dive.y4m", "frame": 12, "time_s": 0.4004,            // frame/time_s null for stills
//!  "capture_time": "2024:05:01 10:22:33",                         // only if EXIF has it
//!  "width": 1920, "height": 1080, "method": "iterative", "dictionary": "DICT_4X4_50",
//!  "threshold": 60,                                               // null unless iterative
//!  "markers": [{"id": 23, "corners": [[x, y], [x, y], [x, y], [x, y]],
//!               "pose": {"rvec": [..], "tvec": [..], "quaternion": [w, x, y, z], "distance": d,
//!                        "reprojection_error": e,
//!                        "alternative": {"rvec": [..], "tvec": [..], "reprojection_error": e2},
//!                        "ambiguity": r}}],                       // pose only with a camera
//!  "rig": {"rvec": [..], "tvec": [..], "quaternion": [w, x, y, z], "distance": d,
//!          "markers": [ids used], "reprojection_error": e},       // only with --rig; null if
//!                                                                 // no rig marker is seen
//!  "intrinsics": "exif",                                          // only if set by the work
//!  "warnings": ["..."],                                           // only if any
//!  "elapsed_ms": 12.345}
//! ```
//! A failed item: `{"path": ..., "frame": ..., "time_s": ..., "error": "message"}`.
//!
//! Corners are `f32` and printed as the shortest decimal that reads back as the same `f32`;
//! `f64` values likewise for `f64` (serde_json uses Ryu; Rust's `Display` does the same for CSV).
//! Non-finite floats become `null` in JSON.
//!
//! # CSV (`--format csv`)
//! A header row, then one row per detected marker (images without markers and failed items
//! give no row). Columns ([`CSV_COLUMNS`], then [`CSV_POSE_COLUMNS`] when a camera is given):
//! `path, frame, time_s, method, threshold, id, x0, y0, x1, y1, x2, y2, x3, y3` — corners in
//! OpenCV's order (top-left, top-right, bottom-right, bottom-left of the marker) — then
//! `rvec_x, rvec_y, rvec_z, tvec_x, tvec_y, tvec_z, qw, qx, qy, qz, distance,
//! reprojection_error, alt_rvec_x, alt_rvec_y, alt_rvec_z, alt_tvec_x, alt_tvec_y, alt_tvec_z,
//! alt_reprojection_error, ambiguity`. Missing values (stills' frame, no pose, no alternative)
//! are empty cells. Fields are quoted as RFC 4180 asks (only when they contain `,`, `"` or a
//! line break).

use seamark::detection::Detection;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};
use std::io::{self, Write};

pub use seamark::record::{MarkerRecord, PoseRecord, RigRecord};

/// A successfully processed item's content.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detected {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// `none`, `clahe`, `normalize`, `iterative` or `underwater`.
    pub method: String,
    /// The dictionary's OpenCV name (`DICT_4X4_50`).
    pub dictionary: String,
    /// The iterative method's chosen threshold.
    pub threshold: Option<u8>,
    /// Markers in the detector's order.
    pub markers: Vec<MarkerRecord>,
    /// With `--rig`: the rig's pose (`Some(None)`: no rig marker seen, or no pose); `None`
    /// without `--rig` (the field is then not written).
    pub rig: Option<Option<Box<RigRecord>>>,
    /// EXIF DateTimeOriginal of a still, as EXIF writes it.
    pub capture_time: Option<String>,
    /// Where the camera intrinsics came from when not from a file (e.g. `"exif"`).
    pub intrinsics: Option<String>,
    /// Non-fatal problems (pose skipped, camera size mismatch, annotation not written, …).
    pub warnings: Vec<String>,
    /// Time spent on the item (decode, detection, pose), milliseconds.
    pub elapsed_ms: f64,
}

impl Detected {
    /// The content for a detection result (markers without poses).
    pub fn from_detection(
        width: u32,
        height: u32,
        method: &str,
        dictionary: &str,
        d: &Detection,
    ) -> Self {
        Detected {
            width,
            height,
            method: method.to_string(),
            dictionary: dictionary.to_string(),
            threshold: d.threshold,
            markers: d.markers.iter().map(MarkerRecord::from).collect(),
            ..Detected::default()
        }
    }
}

/// What happened to an item.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Processed.
    Detected(Detected),
    /// Not processed: the message says why.
    Failed(String),
}

/// One output record: an image or a video frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The input's path as given (`-` for stdin).
    pub path: String,
    /// Frame number in the stream (from 0); `None` for stills.
    pub frame: Option<u64>,
    /// Frame time in seconds from the stream's frame rate; `None` for stills or without a rate.
    pub time_s: Option<f64>,
    /// The result.
    pub outcome: Outcome,
}

impl Record {
    /// The error message of a failed item.
    pub fn error(&self) -> Option<&str> {
        match &self.outcome {
            Outcome::Failed(m) => Some(m),
            Outcome::Detected(_) => None,
        }
    }

    /// `path` or `path, frame k`, for messages.
    pub fn location(&self) -> String {
        match self.frame {
            Some(k) => format!("{}, frame {k}", self.path),
            None => self.path.clone(),
        }
    }
}

/// A float rounded to microseconds for `elapsed_ms` (timings need no more).
fn round_us(ms: f64) -> f64 {
    (ms * 1000.0).round() / 1000.0
}

impl Serialize for Record {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("path", &self.path)?;
        m.serialize_entry("frame", &self.frame)?;
        m.serialize_entry("time_s", &self.time_s)?;
        match &self.outcome {
            Outcome::Failed(e) => m.serialize_entry("error", e)?,
            Outcome::Detected(d) => {
                if let Some(t) = &d.capture_time {
                    m.serialize_entry("capture_time", t)?;
                }
                m.serialize_entry("width", &d.width)?;
                m.serialize_entry("height", &d.height)?;
                m.serialize_entry("method", &d.method)?;
                m.serialize_entry("dictionary", &d.dictionary)?;
                m.serialize_entry("threshold", &d.threshold)?;
                m.serialize_entry("markers", &d.markers)?;
                if let Some(rig) = &d.rig {
                    m.serialize_entry("rig", rig)?;
                }
                if let Some(i) = &d.intrinsics {
                    m.serialize_entry("intrinsics", i)?;
                }
                if !d.warnings.is_empty() {
                    m.serialize_entry("warnings", &d.warnings)?;
                }
                m.serialize_entry("elapsed_ms", &round_us(d.elapsed_ms))?;
            }
        }
        m.end()
    }
}

/// Writes one record as a JSON line.
pub fn write_jsonl(w: &mut dyn Write, record: &Record) -> io::Result<()> {
    serde_json::to_writer(&mut *w, record).map_err(io::Error::from)?;
    w.write_all(b"\n")
}

/// The CSV columns always written.
pub const CSV_COLUMNS: [&str; 14] = [
    "path",
    "frame",
    "time_s",
    "method",
    "threshold",
    "id",
    "x0",
    "y0",
    "x1",
    "y1",
    "x2",
    "y2",
    "x3",
    "y3",
];

/// The pose columns written when a camera is given.
pub const CSV_POSE_COLUMNS: [&str; 20] = [
    "rvec_x",
    "rvec_y",
    "rvec_z",
    "tvec_x",
    "tvec_y",
    "tvec_z",
    "qw",
    "qx",
    "qy",
    "qz",
    "distance",
    "reprojection_error",
    "alt_rvec_x",
    "alt_rvec_y",
    "alt_rvec_z",
    "alt_tvec_x",
    "alt_tvec_y",
    "alt_tvec_z",
    "alt_reprojection_error",
    "ambiguity",
];

/// Writes CSV: a header, then one row per marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvWriter {
    /// Whether the pose columns are present.
    pub pose: bool,
}

/// A CSV field, quoted if needed.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

impl CsvWriter {
    /// The header row.
    pub fn write_header(&self, w: &mut dyn Write) -> io::Result<()> {
        let mut cols: Vec<&str> = CSV_COLUMNS.to_vec();
        if self.pose {
            cols.extend(CSV_POSE_COLUMNS);
        }
        writeln!(w, "{}", cols.join(","))
    }

    /// The rows of one record (one per marker); returns how many were written.
    pub fn write_record(&self, w: &mut dyn Write, record: &Record) -> io::Result<usize> {
        let Outcome::Detected(d) = &record.outcome else {
            return Ok(0);
        };
        let prefix = [
            csv_field(&record.path),
            opt(record.frame),
            opt(record.time_s),
            csv_field(&d.method),
            opt(d.threshold),
        ]
        .join(",");
        for m in &d.markers {
            let mut row = format!("{prefix},{}", m.id);
            for c in &m.corners {
                row.push_str(&format!(",{},{}", c[0], c[1]));
            }
            if self.pose {
                let mut cells: Vec<String> = Vec::with_capacity(CSV_POSE_COLUMNS.len());
                match &m.pose {
                    Some(p) => {
                        cells.extend(p.rvec.iter().map(f64::to_string));
                        cells.extend(p.tvec.iter().map(f64::to_string));
                        cells.extend(p.quaternion.iter().map(f64::to_string));
                        cells.push(p.distance.to_string());
                        cells.push(p.reprojection_error.to_string());
                        match &p.alternative {
                            Some(a) => {
                                cells.extend(a.rvec.iter().map(f64::to_string));
                                cells.extend(a.tvec.iter().map(f64::to_string));
                                cells.push(a.reprojection_error.to_string());
                            }
                            None => cells.extend(std::iter::repeat_n(String::new(), 7)),
                        }
                        cells.push(opt(p.ambiguity));
                    }
                    None => {
                        cells.extend(std::iter::repeat_n(String::new(), CSV_POSE_COLUMNS.len()))
                    }
                }
                row.push(',');
                row.push_str(&cells.join(","));
            }
            writeln!(w, "{row}")?;
        }
        Ok(d.markers.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::testutil::splitmix64;
    use seamark::detection::Marker;
    use seamark::record::AlternativePose;
    use serde_json::Value;

    fn marker(id: u32, base: f32) -> MarkerRecord {
        MarkerRecord {
            id,
            corners: [
                [base, 1.5],
                [base + 10.25, 1.5],
                [base + 10.25, 11.0],
                [base, 11.0],
            ],
            pose: None,
            axes: None,
        }
    }

    fn pose() -> PoseRecord {
        PoseRecord {
            rvec: [0.1, -0.2, 3.0],
            tvec: [0.01, 0.02, 1.5],
            quaternion: [0.5, 0.5, -0.5, 0.5],
            distance: 1.500_166_657_4,
            reprojection_error: 0.031,
            alternative: Some(AlternativePose {
                rvec: [0.3, 0.2, 3.1],
                tvec: [0.011, 0.02, 1.49],
                reprojection_error: 0.062,
            }),
            ambiguity: Some(0.5),
        }
    }

    fn still(markers: Vec<MarkerRecord>) -> Record {
        Record {
            path: "shots/a,b.png".into(),
            frame: None,
            time_s: None,
            outcome: Outcome::Detected(Detected {
                width: 640,
                height: 480,
                method: "iterative".into(),
                dictionary: "DICT_4X4_50".into(),
                threshold: Some(60),
                markers,
                capture_time: Some("2024:05:01 10:22:33".into()),
                elapsed_ms: 12.345_678_9,
                ..Detected::default()
            }),
        }
    }

    fn json(r: &Record) -> String {
        let mut v = Vec::new();
        write_jsonl(&mut v, r).unwrap();
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn jsonl_schema_and_key_order() {
        let mut m = marker(23, 100.0);
        m.pose = Some(pose());
        let line = json(&still(vec![m, marker(4, 7.0)]));
        assert!(line.ends_with("}\n") && !line[..line.len() - 1].contains('\n'));
        assert!(line.starts_with(
            r#"{"path":"shots/a,b.png","frame":null,"time_s":null,"capture_time":"2024:05:01 10:22:33","width":640,"height":480,"method":"iterative","dictionary":"DICT_4X4_50","threshold":60,"markers":[{"id":23,"corners":[[100.0,1.5],[110.25,1.5],[110.25,11.0],[100.0,11.0]],"pose":{"rvec":[0.1,-0.2,3.0],"#
        ), "{line}");
        let v: Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["elapsed_ms"], 12.346);
        assert_eq!(
            v["markers"][0]["pose"]["alternative"]["reprojection_error"],
            0.062
        );
        assert_eq!(v["markers"][0]["pose"]["ambiguity"], 0.5);
        assert!(v.get("rig").is_none(), "no rig field without --rig");
        let mut with_rig = still(vec![]);
        if let Outcome::Detected(d) = &mut with_rig.outcome {
            d.rig = Some(None);
        }
        assert!(json(&with_rig).contains(r#""markers":[],"rig":null,"elapsed_ms""#));
        if let Outcome::Detected(d) = &mut with_rig.outcome {
            d.rig = Some(Some(Box::new(RigRecord {
                rvec: [0.1, 0.2, 0.3],
                tvec: [0.0, 0.0, 2.0],
                quaternion: [1.0, 0.0, 0.0, 0.0],
                distance: 2.0,
                markers: vec![3, 7],
                reprojection_error: 0.25,
            })));
        }
        assert!(json(&with_rig).contains(
            r#""rig":{"rvec":[0.1,0.2,0.3],"tvec":[0.0,0.0,2.0],"quaternion":[1.0,0.0,0.0,0.0],"distance":2.0,"markers":[3,7],"reprojection_error":0.25}"#
        ));
        assert_eq!(v["markers"][0]["pose"]["quaternion"][2], -0.5);
        assert!(v["markers"][1].get("pose").is_none());
        assert!(v.get("warnings").is_none() && v.get("intrinsics").is_none());
    }

    #[test]
    fn frame_and_error_records() {
        let r = Record {
            path: "dive.y4m".into(),
            frame: Some(12),
            time_s: Some(12.0 * 1001.0 / 30000.0),
            outcome: Outcome::Failed("y4m: frame 12 is truncated".into()),
        };
        assert_eq!(
            json(&r),
            "{\"path\":\"dive.y4m\",\"frame\":12,\"time_s\":0.4004,\"error\":\"y4m: frame 12 is truncated\"}\n"
        );
        assert_eq!(r.location(), "dive.y4m, frame 12");
        let mut d = Detected::from_detection(
            3,
            2,
            "none",
            "DICT_4X4_50",
            &Detection {
                markers: vec![Marker {
                    id: 1,
                    corners: [[0.0; 2]; 4],
                }],
                rejected: vec![],
                threshold: None,
            },
        );
        d.warnings.push("pose skipped: no camera".into());
        d.intrinsics = Some("exif".into());
        let r = Record {
            path: "-".into(),
            frame: Some(0),
            time_s: None,
            outcome: Outcome::Detected(d),
        };
        let v: Value = serde_json::from_str(&json(&r)).unwrap();
        assert_eq!(v["threshold"], Value::Null);
        assert_eq!(v["time_s"], Value::Null);
        assert_eq!(v["warnings"][0], "pose skipped: no camera");
        assert_eq!(v["intrinsics"], "exif");
        assert_eq!(v["markers"][0]["id"], 1);
    }

    #[test]
    fn f32_corners_round_trip_exactly() {
        let mut markers = Vec::new();
        for i in 0..2000u64 {
            let bits = splitmix64(11, i) as u32;
            let mut x = f32::from_bits(bits);
            if !x.is_finite() {
                x = (bits % 100_000) as f32 / 7.0;
            }
            let y = (splitmix64(12, i) % 4_000_000) as f32 / 1024.0 + 1.0 / 3.0;
            markers.push(MarkerRecord {
                id: i as u32,
                corners: [[x, y]; 4],
                pose: None,
                axes: None,
            });
        }
        let rec = still(markers.clone());
        let line = json(&rec);
        let v: Value = serde_json::from_str(&line).unwrap();
        let mut csv = Vec::new();
        CsvWriter { pose: false }
            .write_record(&mut csv, &rec)
            .unwrap();
        let csv = String::from_utf8(csv).unwrap();
        for (k, (m, row)) in markers.iter().zip(csv.lines()).enumerate() {
            let jx = v["markers"][k]["corners"][0][0].as_f64().unwrap();
            let jy = v["markers"][k]["corners"][0][1].as_f64().unwrap();
            assert_eq!(
                (jx as f32).to_bits(),
                m.corners[0][0].to_bits(),
                "json x {k}"
            );
            assert_eq!(
                (jy as f32).to_bits(),
                m.corners[0][1].to_bits(),
                "json y {k}"
            );
            // The CSV text parses back to the same f32 (row: quoted path, frame, time, method,
            // threshold, id, x0, y0, …).
            let cells: Vec<&str> = row.rsplitn(9, ',').collect();
            let x0: f32 = cells[7].parse().unwrap();
            let y0: f32 = cells[6].parse().unwrap();
            assert_eq!(
                (x0.to_bits(), y0.to_bits()),
                (m.corners[0][0].to_bits(), m.corners[0][1].to_bits()),
                "csv {k}: {row}"
            );
        }
        // Shortest form: 0.1f32 prints as 0.1, not 0.100000001490116.
        let r = still(vec![MarkerRecord {
            id: 0,
            corners: [[0.1, 0.2]; 4],
            pose: None,
            axes: None,
        }]);
        assert!(json(&r).contains("[0.1,0.2]"));
    }

    #[test]
    fn csv_rows_and_columns() {
        let mut m = marker(23, 100.0);
        m.pose = Some(pose());
        let mut m2 = marker(5, 0.5);
        m2.pose = Some(PoseRecord {
            alternative: None,
            ambiguity: None,
            ..pose()
        });
        let rec = still(vec![m, m2, marker(9, 3.0)]);
        for pose_cols in [false, true] {
            let w = CsvWriter { pose: pose_cols };
            let mut out = Vec::new();
            w.write_header(&mut out).unwrap();
            assert_eq!(w.write_record(&mut out, &rec).unwrap(), 3);
            let failed = Record {
                path: "x".into(),
                frame: None,
                time_s: None,
                outcome: Outcome::Failed("bad".into()),
            };
            assert_eq!(w.write_record(&mut out, &failed).unwrap(), 0);
            let text = String::from_utf8(out).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), 4);
            let ncols = if pose_cols { 34 } else { 14 };
            assert_eq!(lines[0].split(',').count(), ncols);
            for l in &lines[1..] {
                // The path "shots/a,b.png" is quoted: one more comma than columns.
                assert!(l.starts_with("\"shots/a,b.png\",,,iterative,60,"), "{l}");
                assert_eq!(l.split(',').count(), ncols + 1, "{l}");
            }
            assert!(
                lines[1].contains(",23,100,1.5,110.25,1.5,110.25,11,100,11"),
                "{}",
                lines[1]
            );
            if pose_cols {
                assert!(lines[1].ends_with(",0.1,-0.2,3,0.01,0.02,1.5,0.5,0.5,-0.5,0.5,1.5001666574,0.031,0.3,0.2,3.1,0.011,0.02,1.49,0.062,0.5"), "{}", lines[1]);
                assert!(lines[2].ends_with(",0.031,,,,,,,,"), "{}", lines[2]);
                assert!(lines[3].ends_with(&",".repeat(20)), "{}", lines[3]);
            }
        }
        assert_eq!(csv_field("a\"b"), "\"a\"\"b\"");
    }
}
