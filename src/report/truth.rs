//! Which frames count: ground truth (per frame, the markers present and their range) and
//! `--frames` lists (`path` or `path#frame` lines).
//!
//! Two truth layouts are read: `seamark simulate`'s `truth.json` (`images` a list of
//! `{file, markers: [{id, range_m, …}]}`, clips with `frames: [{frame, markers}]`) and the
//! bundled sample's `samples/truth.json` (`images` a mapping from file to its markers, or for a
//! clip to one marker list per frame; no ranges).
//!
//! A record's path is matched to a truth entry or list line by whole path components from the
//! end: `images/sim_0003.png` matches the records `sim/images/sim_0003.png` and
//! `/data/run2/images/sim_0003.png`, not `xsim_0003.png`. The records carry the paths `detect`
//! was given, the truth the paths relative to its own directory, so neither needs the other's
//! working directory.

use crate::Error;
use serde_json::Value;
use std::collections::HashMap;

/// Path components, ignoring `.`, empty components and the separator (`/` or `\`).
fn components(path: &str) -> Vec<&str> {
    path.split(['/', '\\'])
        .filter(|c| !c.is_empty() && *c != ".")
        .collect()
}

/// Whether `suffix`'s components end `path`'s.
fn ends_with(path: &[&str], suffix: &[String]) -> bool {
    suffix.len() <= path.len()
        && path[path.len() - suffix.len()..]
            .iter()
            .zip(suffix)
            .all(|(a, b)| *a == b)
}

/// A marker present in a frame, from the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresentMarker {
    /// Dictionary id.
    pub id: u32,
    /// Distance from the camera (m), `range_m`; `None` when the truth has no ranges.
    pub range: Option<f64>,
}

#[derive(Debug, Clone)]
struct Entry {
    file: Vec<String>,
    frame: Option<u64>,
    markers: Vec<PresentMarker>,
}

/// The truth file of `seamark simulate`.
#[derive(Debug, Clone)]
pub struct Truth {
    source: String,
    dictionary: Option<String>,
    entries: Vec<Entry>,
    by_name: HashMap<String, Vec<usize>>,
}

impl Truth {
    /// Parses `truth.json` (stills: `images[].file` and `.markers`; clips: `images[].file`
    /// and `.frames[].{frame, markers}`).
    pub fn parse(text: &str, source: &str) -> Result<Truth, Error> {
        let err = |m: String| Error::Format(format!("{source}: {m}"));
        let v: Value = serde_json::from_str(text)
            .map_err(|e| err(format!("not a truth file of `seamark simulate` ({e})")))?;
        let markers_of = |list: &Value, at: &str| -> Result<Vec<PresentMarker>, Error> {
            let Some(items) = list.as_array() else {
                return Err(err(format!("{at}: `markers` must be a list")));
            };
            items
                .iter()
                .enumerate()
                .map(|(k, m)| {
                    let id = m.get("id").and_then(Value::as_u64);
                    let range = m.get("range_m").map(Value::as_f64);
                    match (id, range) {
                        (Some(id), None | Some(Some(_))) if id <= u64::from(u32::MAX) => {
                            Ok(PresentMarker {
                                id: id as u32,
                                range: range.flatten(),
                            })
                        }
                        _ => Err(err(format!(
                            "{at}: markers[{k}] needs an integer `id` (and `range_m` a number)"
                        ))),
                    }
                })
                .collect()
        };
        let file_of = |file: &str, at: &str| -> Result<Vec<String>, Error> {
            let f: Vec<String> = components(file).into_iter().map(String::from).collect();
            if f.is_empty() {
                Err(err(format!("{at}: empty file name")))
            } else {
                Ok(f)
            }
        };
        let mut entries = Vec::new();
        match v.get("images") {
            // seamark simulate: a list of images (or clips).
            Some(Value::Array(images)) => {
                for (i, img) in images.iter().enumerate() {
                    let at = format!("images[{i}]");
                    let file = img
                        .get("file")
                        .and_then(Value::as_str)
                        .ok_or_else(|| err(format!("{at}: no `file`")))?;
                    let file = file_of(file, &at)?;
                    match img.get("frames").and_then(Value::as_array) {
                        Some(frames) => {
                            for (k, f) in frames.iter().enumerate() {
                                let at = format!("{at}.frames[{k}]");
                                let frame = f
                                    .get("frame")
                                    .and_then(Value::as_u64)
                                    .ok_or_else(|| err(format!("{at}: no `frame` number")))?;
                                let markers =
                                    markers_of(f.get("markers").unwrap_or(&Value::Null), &at)?;
                                entries.push(Entry {
                                    file: file.clone(),
                                    frame: Some(frame),
                                    markers,
                                });
                            }
                        }
                        None => {
                            let markers =
                                markers_of(img.get("markers").unwrap_or(&Value::Null), &at)?;
                            entries.push(Entry {
                                file,
                                frame: None,
                                markers,
                            });
                        }
                    }
                }
            }
            // The bundled sample: file -> markers, or file -> one marker list per frame.
            Some(Value::Object(images)) => {
                for (name, value) in images {
                    let at = format!("images.{name}");
                    let file = file_of(name, &at)?;
                    let list = value
                        .as_array()
                        .ok_or_else(|| err(format!("{at}: expected a list")))?;
                    if !list.is_empty() && list.iter().all(Value::is_array) {
                        for (k, f) in list.iter().enumerate() {
                            entries.push(Entry {
                                file: file.clone(),
                                frame: Some(k as u64),
                                markers: markers_of(f, &format!("{at}[{k}]"))?,
                            });
                        }
                    } else {
                        entries.push(Entry {
                            file,
                            frame: None,
                            markers: markers_of(value, &at)?,
                        });
                    }
                }
            }
            _ => {
                return Err(err(
                    "not a truth file of `seamark simulate`: no `images` list".into(),
                ));
            }
        }
        let mut by_name: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, e) in entries.iter().enumerate() {
            by_name
                .entry(e.file.last().cloned().unwrap_or_default())
                .or_default()
                .push(i);
        }
        Ok(Truth {
            source: source.to_string(),
            dictionary: v
                .get("dictionary")
                .and_then(Value::as_str)
                .map(String::from),
            entries,
            by_name,
        })
    }

    /// The file it was read from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The dictionary of the simulated markers.
    pub fn dictionary(&self) -> Option<&str> {
        self.dictionary.as_deref()
    }

    /// The markers present in the frame `frame` of `path` (a still: `frame` = `None`); `None`
    /// if the truth has no such frame.
    pub fn lookup(&self, path: &str, frame: Option<u64>) -> Option<&[PresentMarker]> {
        let comps = components(path);
        let name = comps.last()?;
        let mut best: Option<&Entry> = None;
        for &i in self.by_name.get(*name)? {
            let e = &self.entries[i];
            if e.frame == frame
                && ends_with(&comps, &e.file)
                && best.is_none_or(|b| e.file.len() > b.file.len())
            {
                best = Some(e);
            }
        }
        best.map(|e| e.markers.as_slice())
    }
}

/// A `--frames` list: the frames to count.
#[derive(Debug, Clone, Default)]
pub struct FrameList {
    items: Vec<(Vec<String>, Option<u64>)>,
}

impl FrameList {
    /// Parses the list: one `path` (every frame of it) or `path#frame` per line; blank lines
    /// and lines starting with `#` are skipped.
    pub fn parse(text: &str, source: &str) -> Result<FrameList, Error> {
        let mut items = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let l = line.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let (path, frame) = match l.rsplit_once('#') {
                Some((p, f)) => {
                    let f = f.trim().parse::<u64>().map_err(|_| {
                        Error::Format(format!(
                            "{source}: line {}: `{f}` after `#` is not a frame number",
                            i + 1
                        ))
                    })?;
                    (p.trim(), Some(f))
                }
                None => (l, None),
            };
            let comps: Vec<String> = components(path).into_iter().map(String::from).collect();
            if comps.is_empty() {
                return Err(Error::Format(format!("{source}: line {}: no path", i + 1)));
            }
            items.push((comps, frame));
        }
        Ok(FrameList { items })
    }

    /// Number of lines.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Whether frame `frame` of `path` is listed.
    pub fn contains(&self, path: &str, frame: Option<u64>) -> bool {
        let comps = components(path);
        self.items
            .iter()
            .any(|(p, f)| ends_with(&comps, p) && (f.is_none() || *f == frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRUTH: &str = r#"{"dictionary": "DICT_4X4_50", "images": [
        {"file": "images/sim_0000.png", "markers": [{"id": 3, "range_m": 1.5}, {"id": 7, "range_m": 4.2}]},
        {"file": "images/sim_0001.png", "markers": []},
        {"file": "clips/clip_0000.y4m", "markers": null, "frames": [
            {"frame": 0, "markers": [{"id": 3, "range_m": 2.0}]},
            {"frame": 1, "markers": []}]}]}"#;

    #[test]
    fn truth_matches_whole_components_from_the_end() {
        let t = Truth::parse(TRUTH, "truth.json").unwrap();
        assert_eq!(t.dictionary(), Some("DICT_4X4_50"));
        assert_eq!(t.lookup("sim/images/sim_0000.png", None).unwrap().len(), 2);
        assert_eq!(t.lookup("./images/sim_0000.png", None).unwrap()[1].id, 7);
        assert!(
            t.lookup("sim_0000.png", None).is_none(),
            "directory missing"
        );
        assert!(t.lookup("sim/other/sim_0000.png", None).is_none());
        assert!(t.lookup("sim/images/xsim_0000.png", None).is_none());
        assert_eq!(t.lookup("a\\images\\sim_0001.png", None), Some(&[][..]));
        assert_eq!(
            t.lookup("/d/clips/clip_0000.y4m", Some(0)).unwrap()[0].range,
            Some(2.0)
        );
        assert_eq!(t.lookup("/d/clips/clip_0000.y4m", Some(1)), Some(&[][..]));
        assert!(t.lookup("/d/clips/clip_0000.y4m", Some(2)).is_none());
        assert!(t.lookup("/d/clips/clip_0000.y4m", None).is_none());
    }

    #[test]
    fn reads_the_bundled_samples_truth_layout() {
        let text = r#"{"dictionary": "DICT_4X4_50", "images": {
            "clip.y4m": [[{"id": 3, "corners": []}], []],
            "frames/dive_0001.jpg": [{"id": 45, "corners": []}, {"id": 6, "corners": []}],
            "frames/empty.jpg": []}}"#;
        let t = Truth::parse(text, "samples/truth.json").unwrap();
        assert_eq!(t.lookup("samples/clip.y4m", Some(0)).unwrap()[0].id, 3);
        assert_eq!(t.lookup("samples/clip.y4m", Some(1)), Some(&[][..]));
        let still = t.lookup("samples/frames/dive_0001.jpg", None).unwrap();
        assert_eq!((still.len(), still[1].id, still[1].range), (2, 6, None));
        assert_eq!(t.lookup("x/frames/empty.jpg", None), Some(&[][..]));
    }

    #[test]
    fn bad_truth_is_a_clear_error() {
        for (text, want) in [
            ("{", "not a truth file"),
            ("{}", "no `images`"),
            (r#"{"images": [{"markers": []}]}"#, "images[0]: no `file`"),
            (
                r#"{"images": [{"file": "a.png", "markers": [{"id": 1, "range_m": "far"}]}]}"#,
                "markers[0] needs",
            ),
        ] {
            let e = Truth::parse(text, "t.json").unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("t.json"), "{text}: {e}");
        }
    }

    #[test]
    fn frame_lists() {
        let l = FrameList::parse(
            "# frames with every marker in view\nimages/a.png\n\nclip.y4m#12\n",
            "f.txt",
        )
        .unwrap();
        assert_eq!(l.len(), 2);
        assert!(l.contains("x/images/a.png", None));
        assert!(!l.contains("x/images/b.png", None));
        assert!(l.contains("/v/clip.y4m", Some(12)));
        assert!(!l.contains("/v/clip.y4m", Some(13)));
        let e = FrameList::parse("clip.y4m#x\n", "f.txt").unwrap_err();
        assert!(e.to_string().contains("f.txt: line 1"));
    }
}
