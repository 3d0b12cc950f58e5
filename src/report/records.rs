//! Reading the JSON-lines records that `seamark detect` writes (one dataset per file).
//!
//! Only the fields the report needs are read: `path`, `frame`, `method`, `dictionary`,
//! `markers[].id`, `markers[].pose.distance`, `rig` and `elapsed_ms`; a failed item
//! (`{"path", "frame", "error"}`) is kept as a failure. Anything else — a line that is not a
//! JSON object, a record without `path`, `method`, `markers` or `elapsed_ms`, a marker without
//! an integer `id`, two dictionaries in one dataset — is an error naming the file and line.

use crate::Error;
use serde_json::Value;

/// One detected marker of a record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenMarker {
    /// Dictionary id.
    pub id: u32,
    /// `pose.distance` when the record has a pose (metres).
    pub distance: Option<f64>,
}

/// A rig pose of a record (`detect --rig`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigSample {
    /// The rig origin in camera coordinates.
    pub tvec: [f64; 3],
    /// The rotation, `[w, x, y, z]`.
    pub quaternion: [f64; 4],
    /// `|tvec|`.
    pub distance: f64,
    /// RMS reprojection error (px).
    pub reprojection_error: f64,
}

/// One processed image or video frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRecord {
    /// Line number in the input file (from 1).
    pub line: usize,
    /// The image or stream path as `detect` was given it.
    pub path: String,
    /// The frame number in a stream; `None` for stills.
    pub frame: Option<u64>,
    /// The detection method (`none`, `clahe`, …).
    pub method: String,
    /// The markers found.
    pub markers: Vec<SeenMarker>,
    /// The rig pose: `None` without `--rig` or when the rig was not seen.
    pub rig: Option<RigSample>,
    /// Time spent on the frame (ms).
    pub elapsed_ms: f64,
}

impl FrameRecord {
    /// Whether `id` was detected in this frame.
    pub fn found(&self, id: u32) -> bool {
        self.markers.iter().any(|m| m.id == id)
    }
}

/// An item `detect` could not process.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedRecord {
    /// Line number (from 1).
    pub line: usize,
    /// Path.
    pub path: String,
    /// Frame, if a stream.
    pub frame: Option<u64>,
    /// The message.
    pub error: String,
}

/// The records of one input file.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The dataset's name (the file stem, or `NAME` of `NAME=FILE`).
    pub name: String,
    /// The file it was read from.
    pub source: String,
    /// Processed frames in file order.
    pub records: Vec<FrameRecord>,
    /// Failed items.
    pub failed: Vec<FailedRecord>,
    /// The dictionary every record names (`None` if no record names one).
    pub dictionary: Option<String>,
    /// Whether any record carries a `rig` field (`detect --rig`).
    pub has_rig: bool,
}

impl Dataset {
    /// The methods of the records, in the order seamark lists them (`none`, `clahe`,
    /// `normalize`, `iterative`, `underwater`), others after them alphabetically.
    pub fn methods(&self) -> Vec<String> {
        let mut m: Vec<String> = Vec::new();
        for r in &self.records {
            if !m.contains(&r.method) {
                m.push(r.method.clone());
            }
        }
        m.sort_by_key(|x| (method_rank(x), x.clone()));
        m
    }
}

/// The position of a method in reports.
pub fn method_rank(method: &str) -> usize {
    ["none", "clahe", "normalize", "iterative", "underwater"]
        .iter()
        .position(|m| *m == method)
        .unwrap_or(usize::MAX)
}

struct Line<'a> {
    source: &'a str,
    line: usize,
}

impl Line<'_> {
    fn err(&self, msg: impl std::fmt::Display) -> Error {
        Error::Format(format!("{}: line {}: {msg}", self.source, self.line))
    }
}

fn frame_of(at: &Line, v: &Value) -> Result<Option<u64>, Error> {
    match v.get("frame") {
        None | Some(Value::Null) => Ok(None),
        Some(f) => f
            .as_u64()
            .map(Some)
            .ok_or_else(|| at.err(format!("`frame` must be a frame number, found {f}"))),
    }
}

fn parse_marker(at: &Line, k: usize, m: &Value) -> Result<SeenMarker, Error> {
    let id = m
        .get("id")
        .and_then(Value::as_u64)
        .filter(|&id| id <= u64::from(u32::MAX))
        .ok_or_else(|| at.err(format!("markers[{k}] has no integer `id`")))?;
    let distance = match m.get("pose") {
        None | Some(Value::Null) => None,
        Some(p) => Some(
            p.get("distance")
                .and_then(Value::as_f64)
                .ok_or_else(|| at.err(format!("markers[{k}].pose has no `distance`")))?,
        ),
    };
    Ok(SeenMarker {
        id: id as u32,
        distance,
    })
}

fn parse_rig(at: &Line, v: &Value) -> Result<Option<RigSample>, Error> {
    let r = match v {
        Value::Null => return Ok(None),
        Value::Object(_) => v,
        other => return Err(at.err(format!("`rig` must be an object or null, found {other}"))),
    };
    let arr = |key: &str, n: usize| -> Result<Vec<f64>, Error> {
        let a = r
            .get(key)
            .and_then(Value::as_array)
            .filter(|a| a.len() == n)
            .ok_or_else(|| at.err(format!("`rig.{key}` must be {n} numbers")))?;
        a.iter()
            .map(|x| {
                x.as_f64()
                    .ok_or_else(|| at.err(format!("`rig.{key}` must be {n} numbers")))
            })
            .collect()
    };
    let num = |key: &str| {
        r.get(key)
            .and_then(Value::as_f64)
            .ok_or_else(|| at.err(format!("`rig.{key}` must be a number")))
    };
    let t = arr("tvec", 3)?;
    let q = arr("quaternion", 4)?;
    Ok(Some(RigSample {
        tvec: [t[0], t[1], t[2]],
        quaternion: [q[0], q[1], q[2], q[3]],
        distance: num("distance")?,
        reprojection_error: num("reprojection_error")?,
    }))
}

/// Parses one dataset's JSON-lines text. `source` names the file in messages.
pub fn parse_dataset(name: &str, source: &str, text: &str) -> Result<Dataset, Error> {
    let mut ds = Dataset {
        name: name.to_string(),
        source: source.to_string(),
        records: Vec::new(),
        failed: Vec::new(),
        dictionary: None,
        has_rig: false,
    };
    let mut dictionary_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let at = Line {
            source,
            line: i + 1,
        };
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(trimmed)
            .map_err(|e| at.err(format!("not a JSON record of `seamark detect` ({e})")))?;
        if !v.is_object() {
            return Err(at.err("not a record of `seamark detect` (expected a JSON object)"));
        }
        let path = v
            .get("path")
            .and_then(Value::as_str)
            .ok_or_else(|| at.err("not a record of `seamark detect`: no `path`"))?
            .to_string();
        let frame = frame_of(&at, &v)?;
        if let Some(e) = v.get("error") {
            ds.failed.push(FailedRecord {
                line: at.line,
                path,
                frame,
                error: e.as_str().unwrap_or_default().to_string(),
            });
            continue;
        }
        let method = v
            .get("method")
            .and_then(Value::as_str)
            .ok_or_else(|| at.err("record without `method`"))?
            .to_string();
        let markers = v
            .get("markers")
            .and_then(Value::as_array)
            .ok_or_else(|| at.err("record without a `markers` list"))?
            .iter()
            .enumerate()
            .map(|(k, m)| parse_marker(&at, k, m))
            .collect::<Result<Vec<_>, _>>()?;
        let elapsed_ms = v
            .get("elapsed_ms")
            .and_then(Value::as_f64)
            .ok_or_else(|| at.err("record without `elapsed_ms`"))?;
        if let Some(d) = v.get("dictionary") {
            let d = d
                .as_str()
                .ok_or_else(|| at.err("`dictionary` must be a name"))?;
            match &ds.dictionary {
                None => {
                    ds.dictionary = Some(d.to_string());
                    dictionary_line = at.line;
                }
                Some(first) if first != d => {
                    return Err(at.err(format!(
                        "mixed dictionaries in one dataset: {d} here, {first} on line \
                         {dictionary_line}; a dataset's ids are only comparable within one \
                         dictionary (give each dictionary its own input)"
                    )));
                }
                Some(_) => {}
            }
        }
        let rig = match v.get("rig") {
            None => None,
            Some(r) => {
                ds.has_rig = true;
                parse_rig(&at, r)?
            }
        };
        ds.records.push(FrameRecord {
            line: at.line,
            path,
            frame,
            method,
            markers,
            rig,
            elapsed_ms,
        });
    }
    Ok(ds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_records_failures_and_rigs() {
        let text = r#"{"path":"a.png","frame":null,"time_s":null,"width":4,"height":4,"method":"clahe","dictionary":"DICT_4X4_50","threshold":null,"markers":[{"id":3,"corners":[[0,0],[1,0],[1,1],[0,1]],"pose":{"distance":2.5}}],"elapsed_ms":1.5}

{"path":"v.y4m","frame":7,"time_s":0.2,"error":"truncated"}
{"path":"b.png","frame":null,"method":"none","markers":[],"rig":null,"elapsed_ms":2}
{"path":"c.png","method":"none","markers":[],"rig":{"rvec":[0,0,0],"tvec":[1,2,3],"quaternion":[1,0,0,0],"distance":3.7,"markers":[1],"reprojection_error":0.5},"elapsed_ms":2}
"#;
        let d = parse_dataset("day0", "day0.jsonl", text).unwrap();
        assert_eq!(d.records.len(), 3);
        assert_eq!(d.failed.len(), 1);
        assert_eq!(d.failed[0].frame, Some(7));
        assert_eq!(d.records[0].markers[0].distance, Some(2.5));
        assert_eq!(d.dictionary.as_deref(), Some("DICT_4X4_50"));
        assert!(d.has_rig);
        assert_eq!(d.records[1].rig, None);
        assert_eq!(d.records[2].rig.unwrap().tvec, [1.0, 2.0, 3.0]);
        assert_eq!(d.methods(), vec!["none", "clahe"]);
        assert_eq!(d.records[2].line, 5);
    }

    #[test]
    fn bad_input_is_a_clear_error() {
        let cases = [
            ("not json", "line 1: not a JSON record"),
            ("[1]", "expected a JSON object"),
            (r#"{"id": 3}"#, "no `path`"),
            (
                r#"{"path": "a", "markers": [], "elapsed_ms": 1}"#,
                "without `method`",
            ),
            (
                r#"{"path": "a", "method": "none", "elapsed_ms": 1}"#,
                "`markers`",
            ),
            (
                r#"{"path": "a", "method": "none", "markers": []}"#,
                "`elapsed_ms`",
            ),
            (
                r#"{"path": "a", "method": "none", "markers": [{"corners": []}], "elapsed_ms": 1}"#,
                "markers[0] has no integer `id`",
            ),
            (
                r#"{"path": "a", "frame": "x", "method": "none", "markers": [], "elapsed_ms": 1}"#,
                "`frame`",
            ),
            (
                "{\"path\": \"a\", \"method\": \"none\", \"dictionary\": \"DICT_4X4_50\", \"markers\": [], \"elapsed_ms\": 1}\n{\"path\": \"b\", \"method\": \"none\", \"dictionary\": \"DICT_5X5_50\", \"markers\": [], \"elapsed_ms\": 1}",
                "line 2: mixed dictionaries",
            ),
            (
                r#"{"path": "a", "method": "none", "markers": [], "rig": {"tvec": [1]}, "elapsed_ms": 1}"#,
                "rig.tvec",
            ),
        ];
        for (text, want) in cases {
            let e = parse_dataset("d", "d.jsonl", text).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("d.jsonl"), "{text}: {e}");
        }
        let empty = parse_dataset("d", "d.jsonl", "").unwrap();
        assert!(empty.records.is_empty() && empty.failed.is_empty());
    }
}
