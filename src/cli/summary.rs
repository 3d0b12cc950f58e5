//! The end-of-run summary: how many inputs, items and failures, and per marker id in how many
//! processed images/frames it was detected — the detection percentage field papers report.
//!
//! Definitions: an *item* is one still image or one processed video frame (frames skipped by
//! `--every` are not items). *Processed* items are those without an error; *failures* those with
//! one (an unreadable file, a bad stream header or a truncated frame each count once). For each
//! id, `detected` counts the processed items in which it was found at least once (an id seen
//! twice in one image counts once) and `percent = 100 · detected / processed`. With
//! `--realtime`, `dropped` counts the video frames skipped because detection was behind the
//! stream (they are not items either; 0 without `--realtime`).
//!
//! `--summary` prints [`Summary::write_table`] on stderr; `--summary-json FILE` writes
//! [`Summary::to_json`] as one JSON object, atomically:
//! ```text
//! {"inputs": 3, "items": 120, "processed": 118, "failures": 2, "images": 2, "video_frames": 116,
//!  "dropped": 0, "markers": [{"id": 7, "detected": 100, "percent": 84.7457627118644}],
//!  "shard": {"index": 1, "count": 4}, "frames": {"start": 0, "end": 9000},
//!  "videos": [{"path": "dive.y4m", "start": 2250, "end": 4500}], "elapsed_s": 3.2}
//! ```
//! (`markers` sorted by id; `shard` is `--shard` and `frames` is `--frames`, `null` without
//! them; `videos` lists the y4m inputs read with the frames this run took of each (`end`
//! `null`: to the end of the stream), so a shard's summary says which part of the archive its
//! records cover; `elapsed_s` the run's wall time.) With `--shard`, `inputs` counts the inputs
//! of this shard (a video split between shards counts in each), and the items, failures and
//! detections of the shards add up to one run's.

use super::output::{Outcome, Record};
use super::shard::{FrameRange, Shard};
use serde_json::{Value, json};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{self, Write};

/// Counts accumulated while records are emitted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// Inputs after expansion (files and streams).
    pub inputs: usize,
    /// Stills processed without error.
    pub images: u64,
    /// Video frames processed without error.
    pub video_frames: u64,
    /// Failed items.
    pub failures: u64,
    /// Video frames skipped by `--realtime` (not items).
    pub dropped: u64,
    /// Per id: processed items in which it was detected.
    pub detected: BTreeMap<u32, u64>,
    /// Wall time of the run in seconds.
    pub elapsed_s: f64,
    /// `--shard`.
    pub shard: Option<Shard>,
    /// `--frames`, if given.
    pub frames: Option<FrameRange>,
    /// The y4m inputs read (display path) and the frames taken of each.
    pub videos: Vec<(String, FrameRange)>,
}

impl Summary {
    /// An empty summary for `inputs` inputs.
    pub fn new(inputs: usize) -> Self {
        Summary {
            inputs,
            ..Summary::default()
        }
    }

    /// Counts one emitted record.
    pub fn add(&mut self, record: &Record) {
        match &record.outcome {
            Outcome::Failed(_) => self.failures += 1,
            Outcome::Detected(d) => {
                if record.frame.is_some() {
                    self.video_frames += 1;
                } else {
                    self.images += 1;
                }
                let ids: BTreeSet<u32> = d.markers.iter().map(|m| m.id).collect();
                for id in ids {
                    *self.detected.entry(id).or_default() += 1;
                }
            }
        }
    }

    /// Items processed without error.
    pub fn processed(&self) -> u64 {
        self.images + self.video_frames
    }

    /// All items (processed and failed).
    pub fn items(&self) -> u64 {
        self.processed() + self.failures
    }

    /// Percentage of processed items in which `count` detections were made.
    pub fn percent(&self, count: u64) -> f64 {
        if self.processed() == 0 {
            0.0
        } else {
            100.0 * count as f64 / self.processed() as f64
        }
    }

    /// The JSON object written by `--summary-json`.
    pub fn to_json(&self) -> Value {
        let markers: Vec<Value> = self
            .detected
            .iter()
            .map(|(id, n)| json!({"id": id, "detected": n, "percent": self.percent(*n)}))
            .collect();
        json!({
            "inputs": self.inputs,
            "items": self.items(),
            "processed": self.processed(),
            "failures": self.failures,
            "images": self.images,
            "video_frames": self.video_frames,
            "dropped": self.dropped,
            "markers": markers,
            "shard": self.shard.map(|s| json!({"index": s.index, "count": s.count})),
            "frames": self.frames.map(|f| json!({"start": f.start, "end": f.end})),
            "videos": self
                .videos
                .iter()
                .map(|(path, f)| json!({"path": path, "start": f.start, "end": f.end}))
                .collect::<Vec<Value>>(),
            "elapsed_s": (self.elapsed_s * 1000.0).round() / 1000.0,
        })
    }

    /// The readable table printed by `--summary`.
    pub fn write_table(&self, w: &mut dyn Write) -> io::Result<()> {
        writeln!(w, "seamark summary")?;
        if let Some(s) = self.shard {
            writeln!(w, "  shard         {s}")?;
        }
        if let Some(f) = self.frames {
            writeln!(w, "  frames        {f} (video frames)")?;
        }
        writeln!(w, "  inputs        {}", self.inputs)?;
        writeln!(
            w,
            "  items         {} ({} images, {} video frames processed; {} failed)",
            self.items(),
            self.images,
            self.video_frames,
            self.failures
        )?;
        if self.dropped > 0 {
            writeln!(
                w,
                "  dropped       {} video frames (--realtime: detection was behind the stream)",
                self.dropped
            )?;
        }
        let rate = if self.elapsed_s > 0.0 {
            format!(", {:.1} items/s", self.items() as f64 / self.elapsed_s)
        } else {
            String::new()
        };
        writeln!(w, "  elapsed       {:.2} s{rate}", self.elapsed_s)?;
        if self.detected.is_empty() {
            writeln!(w, "  no markers detected")?;
            return Ok(());
        }
        writeln!(
            w,
            "  {:>9}  {:>10}  {:>8}",
            "marker id", "detected", "percent"
        )?;
        for (id, n) in &self.detected {
            writeln!(w, "  {id:>9}  {n:>10}  {:>7.2}%", self.percent(*n))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::output::{Detected, MarkerRecord};

    fn rec(frame: Option<u64>, ids: &[u32]) -> Record {
        Record {
            path: "p".into(),
            frame,
            time_s: None,
            outcome: Outcome::Detected(Detected {
                markers: ids
                    .iter()
                    .map(|&id| MarkerRecord {
                        id,
                        corners: [[0.0; 2]; 4],
                        pose: None,
                        axes: None,
                    })
                    .collect(),
                ..Detected::default()
            }),
        }
    }

    #[test]
    fn percentages_count_items_not_detections() {
        let mut s = Summary::new(2);
        s.add(&rec(None, &[7, 7, 3]));
        s.add(&rec(Some(0), &[7]));
        s.add(&rec(Some(1), &[]));
        s.add(&Record {
            path: "bad".into(),
            frame: None,
            time_s: None,
            outcome: Outcome::Failed("x".into()),
        });
        s.add(&rec(Some(2), &[3, 9]));
        s.add(&rec(Some(3), &[]));
        s.add(&rec(Some(4), &[7]));
        assert_eq!((s.images, s.video_frames, s.failures), (1, 5, 1));
        assert_eq!((s.processed(), s.items()), (6, 7));
        let v = s.to_json();
        assert_eq!(v["inputs"], 2);
        assert_eq!(v["items"], 7);
        assert_eq!(v["processed"], 6);
        assert_eq!(v["failures"], 1);
        let m = v["markers"].as_array().unwrap();
        let ids: Vec<u64> = m.iter().map(|x| x["id"].as_u64().unwrap()).collect();
        assert_eq!(ids, vec![3, 7, 9]);
        // id 7: seen in 3 of the 6 processed items (twice in the first counts once).
        assert_eq!(m[1]["detected"], 3);
        assert_eq!(m[1]["percent"], 50.0);
        assert_eq!(m[0]["detected"], 2);
        assert_eq!(m[0]["percent"].as_f64().unwrap(), 100.0 * 2.0 / 6.0);
        assert_eq!(m[2]["percent"].as_f64().unwrap(), 100.0 / 6.0);

        let mut t = Vec::new();
        s.write_table(&mut t).unwrap();
        let t = String::from_utf8(t).unwrap();
        assert!(
            t.contains("7 (1 images, 5 video frames processed; 1 failed)"),
            "{t}"
        );
        assert!(t.contains("          7           3    50.00%"), "{t}");
        assert!(t.contains("          3           2    33.33%"), "{t}");
        assert!(t.contains("          9           1    16.67%"), "{t}");
    }

    #[test]
    fn empty_run() {
        let s = Summary::new(0);
        assert_eq!(s.percent(0), 0.0);
        assert_eq!(s.to_json()["markers"].as_array().unwrap().len(), 0);
        let mut t = Vec::new();
        s.write_table(&mut t).unwrap();
        assert!(
            String::from_utf8(t)
                .unwrap()
                .contains("no markers detected")
        );
    }
}
