//! `--frames A..B` and `--shard I/N`: which part of the expanded inputs one run processes.
//!
//! # `--frames A..B`
//! Video frames with index `A ≤ i < B` (from 0, as the records' `frame`; `A..` and `..B` leave
//! a side open). Still images are not affected. Frames before `A` are not decoded: a file is
//! seeked to frame `A` when its frame headers allow it
//! ([`Y4mReader::seek_to_frame`](seamark::y4m::Y4mReader::seek_to_frame)), otherwise its frames
//! are skipped by reading; a stream stops being read at frame `B`.
//!
//! # `--shard I/N`
//! The run's *items* — each still image, and each frame of each y4m file (within `--frames`) —
//! numbered in the order one run writes their records, are cut into `N` contiguous blocks of
//! equal size (to one item); shard `I` takes block `I`, from item `⌊I·T/N⌋` to `⌊(I+1)·T/N⌋`
//! of `T`. So a long video is split by frame ranges across shards, several short inputs go to
//! one shard whole, and the shards' outputs concatenated in shard order are one run's output.
//!
//! A y4m file's frame count is
//! [`Y4mReader::frame_count_estimate`](seamark::y4m::Y4mReader::frame_count_estimate) (its
//! length over the frame size); it only places the block boundaries. Whatever the true count,
//! the shard holding a file's last estimated frame also takes every frame after it (its range
//! is open, or ends at `--frames`' end), so each frame belongs to exactly one shard. A y4m file
//! whose frames cannot be counted (unreadable, bad header, not a regular file) counts as one
//! item and goes whole to one shard, which reports its error record as one run would.
//! Standard input cannot be sharded (each shard has its own).

use super::inputs::{Input, InputKind, Location};
use seamark::y4m::{Y4mLimits, Y4mReader};
use std::fmt;
use std::io::BufReader;
use std::path::Path;

/// `--shard I/N`: shard `index` of `count` (`index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, from 0.
    pub index: u64,
    /// `N` ≥ 1.
    pub count: u64,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Checks `index < count` and `count ≥ 1`.
    pub fn check(self) -> Result<Self, String> {
        if self.count == 0 {
            return Err("the shard count N must be at least 1".into());
        }
        if self.index >= self.count {
            let last = self.count - 1;
            return Err(format!(
                "shard index {} is out of range for {} shards: I counts from 0, so I is 0 to {last} \
                 (Slurm: --array=0-{last}; Kubernetes: completions {})",
                self.index, self.count, self.count
            ));
        }
        Ok(self)
    }
}

/// Parses `--shard I/N`.
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let Some((i, n)) = s.split_once('/') else {
        return Err(format!(
            "expected I/N (shard I of N, I from 0 to N-1, e.g. 0/4 or \
             \"$SLURM_ARRAY_TASK_ID/4\"), got `{s}`"
        ));
    };
    let number = |t: &str, what: &str| -> Result<u64, String> {
        if t.is_empty() {
            return Err(format!(
                "the {what} is empty in `{s}` (is the variable set, e.g. $SLURM_ARRAY_TASK_ID \
                 or $JOB_COMPLETION_INDEX?)"
            ));
        }
        t.parse::<u64>()
            .map_err(|_| format!("the {what} `{t}` is not a whole number ≥ 0 (in `{s}`)"))
    };
    Shard {
        index: number(i, "shard index I")?,
        count: number(n, "shard count N")?,
    }
    .check()
}

/// `--frames A..B`: the frames `start ≤ i < end` (`end` `None`: to the end of the stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameRange {
    /// First frame, from 0.
    pub start: u64,
    /// One past the last frame; `None` for no end.
    pub end: Option<u64>,
}

impl fmt::Display for FrameRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.end {
            Some(e) => write!(f, "{}..{e}", self.start),
            None => write!(f, "{}..", self.start),
        }
    }
}

impl FrameRange {
    /// Every frame (`0..`).
    pub const ALL: FrameRange = FrameRange {
        start: 0,
        end: None,
    };

    /// Whether frame `i` is in the range.
    pub fn contains(&self, i: u64) -> bool {
        i >= self.start && self.end.is_none_or(|e| i < e)
    }

    /// Checks `start ≤ end`.
    pub fn check(self) -> Result<Self, String> {
        match self.end {
            Some(e) if e < self.start => Err(format!(
                "the start {} is after the end {e} (frames A ≤ i < B, so A..B needs A ≤ B)",
                self.start
            )),
            _ => Ok(self),
        }
    }
}

/// Parses `--frames A..B`, `A..`, `..B` (or `..`).
pub fn parse_frames(s: &str) -> Result<FrameRange, String> {
    let usage = "expected A..B (frames A ≤ i < B, from 0), A.. or ..B";
    let Some((a, b)) = s.split_once("..") else {
        return Err(format!("{usage}, got `{s}`"));
    };
    if b.starts_with('=') {
        return Err(format!(
            "`..=` is not accepted: the end is excluded, write {a}..B+1 for frames {a} to B"
        ));
    }
    let number = |t: &str| -> Result<Option<u64>, String> {
        if t.is_empty() {
            return Ok(None);
        }
        t.parse::<u64>()
            .map(Some)
            .map_err(|_| format!("{usage}; `{t}` is not a frame number ≥ 0 (in `{s}`)"))
    };
    FrameRange {
        start: number(a)?.unwrap_or(0),
        end: number(b)?,
    }
    .check()
}

/// One input's part of a run: all of a still, the frames of a video in `frames`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slice {
    /// Index in the expanded inputs.
    pub input: usize,
    /// The video frames to process (all for a still).
    pub frames: FrameRange,
}

/// The slices a run processes: every input with `frames`, or with a shard its block (see the
/// module documentation). Errors: `--shard` with standard input.
pub fn plan(
    inputs: &[Input],
    frames: FrameRange,
    shard: Option<Shard>,
    limits: Y4mLimits,
) -> Result<Vec<Slice>, String> {
    let Some(shard) = shard else {
        return Ok((0..inputs.len())
            .map(|input| Slice { input, frames })
            .collect());
    };
    if inputs.iter().any(|i| i.location == Location::Stdin) {
        return Err(stdin_message());
    }
    // Each input's items: a still is one; a video's estimated frames in `frames`, at least one
    // (so an empty or unreadable file has an owner, who reports it).
    let counted: Vec<(u64, Option<u64>)> = inputs
        .iter()
        .map(|input| match (&input.location, input.kind) {
            (Location::File(p), InputKind::Y4m) => match estimated_frames(p, limits) {
                Some(n) => {
                    let end = frames.end.map_or(n, |e| e.min(n));
                    (end.saturating_sub(frames.start).max(1), Some(n))
                }
                None => (1, None),
            },
            _ => (1, None),
        })
        .collect();
    let total: u128 = counted.iter().map(|&(w, _)| u128::from(w)).sum();
    let (i, n) = (u128::from(shard.index), u128::from(shard.count));
    let (lo, hi) = (i * total / n, (i + 1) * total / n);
    let mut slices = Vec::new();
    let mut first = 0u128;
    for (input, &(weight, _)) in counted.iter().enumerate() {
        let last = first + u128::from(weight);
        let (a, b) = (first.max(lo), last.min(hi));
        if a < b {
            let frames = match inputs[input].kind {
                InputKind::Still => frames,
                InputKind::Y4m => {
                    // Item k of the video is frame `frames.start + k`; the block that holds
                    // its first item starts at `frames.start`, the one that holds its last
                    // goes on to `frames.end`.
                    let (ka, kb) = ((a - first) as u64, (b - first) as u64);
                    FrameRange {
                        start: frames.start + ka,
                        end: if b == last {
                            frames.end
                        } else {
                            Some(frames.start + kb)
                        },
                    }
                }
            };
            slices.push(Slice { input, frames });
        }
        first = last;
    }
    Ok(slices)
}

/// The message for `--shard` with `-`.
pub fn stdin_message() -> String {
    "--shard splits files, and `-` (standard input) is not one: every shard would read its own \
     standard input. Give the y4m files as paths (or split a stream by hand with --frames A..B)"
        .into()
}

/// The frame count estimate of a regular y4m file; `None` when it cannot be opened or parsed.
fn estimated_frames(path: &Path, limits: Y4mLimits) -> Option<u64> {
    let file = std::fs::File::open(path).ok()?;
    if !file.metadata().ok()?.is_file() {
        return None;
    }
    let mut reader = Y4mReader::with_limits(BufReader::new(file), limits).ok()?;
    reader.frame_count_estimate().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::inputs;
    use crate::cli::testutil::TempDir;
    use image::GrayImage;
    use seamark::y4m::{Y4mHeader, Y4mWriter};
    use std::fs;
    use std::path::PathBuf;

    #[test]
    fn shard_values() {
        assert_eq!(parse_shard("0/1"), Ok(Shard { index: 0, count: 1 }));
        assert_eq!(parse_shard("2/3"), Ok(Shard { index: 2, count: 3 }));
        assert_eq!(parse_shard("2/3").unwrap().to_string(), "2/3");
        for (bad, needle) in [
            ("3/3", "out of range for 3 shards"),
            ("5/3", "I is 0 to 2"),
            ("0/0", "at least 1"),
            ("1", "expected I/N"),
            ("", "expected I/N"),
            ("/4", "is the variable set"),
            ("1/", "shard count N is empty"),
            ("-1/4", "not a whole number"),
            ("a/4", "`a` is not a whole number"),
            ("1/4/2", "`4/2` is not"),
            ("1.5/4", "not a whole number"),
        ] {
            let e = parse_shard(bad).unwrap_err();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn frame_range_values() {
        let r = |start, end| FrameRange { start, end };
        assert_eq!(parse_frames("3..7"), Ok(r(3, Some(7))));
        assert_eq!(parse_frames("3.."), Ok(r(3, None)));
        assert_eq!(parse_frames("..7"), Ok(r(0, Some(7))));
        assert_eq!(parse_frames(".."), Ok(FrameRange::ALL));
        assert_eq!(parse_frames("4..4"), Ok(r(4, Some(4))));
        assert!(!parse_frames("4..4").unwrap().contains(4));
        assert_eq!(parse_frames("3..7").unwrap().to_string(), "3..7");
        assert_eq!(parse_frames("3..").unwrap().to_string(), "3..");
        let g = parse_frames("3..7").unwrap();
        assert!(!g.contains(2) && g.contains(3) && g.contains(6) && !g.contains(7));
        assert!(FrameRange::ALL.contains(0) && FrameRange::ALL.contains(u64::MAX));
        for (bad, needle) in [
            ("9..3", "the start 9 is after the end 3"),
            ("5", "expected A..B"),
            ("3-7", "expected A..B"),
            ("a..7", "`a` is not a frame number"),
            ("3..-1", "`-1` is not"),
            ("1..2..3", "`2..3` is not"),
            ("3..=7", "the end is excluded"),
        ] {
            let e = parse_frames(bad).unwrap_err();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    fn y4m(path: &Path, frames: u64) {
        let mut w = Y4mWriter::new(Vec::new(), Y4mHeader::new(4, 2)).unwrap();
        for k in 0..frames {
            w.write_gray_frame(&GrayImage::from_pixel(4, 2, image::Luma([k as u8])))
                .unwrap();
        }
        fs::write(path, w.into_inner().unwrap()).unwrap();
    }

    /// The (input, frames) list of every shard of `n`.
    fn shards(inputs: &[Input], frames: FrameRange, n: u64) -> Vec<Vec<(usize, String)>> {
        (0..n)
            .map(|index| {
                plan(
                    inputs,
                    frames,
                    Some(Shard { index, count: n }),
                    Y4mLimits::default(),
                )
                .unwrap()
                .iter()
                .map(|s| (s.input, s.frames.to_string()))
                .collect()
            })
            .collect()
    }

    #[test]
    fn blocks_split_videos_by_frames_and_keep_the_run_order() {
        let t = TempDir::new("shard-plan");
        let d = t.path();
        y4m(&d.join("a.y4m"), 10);
        fs::write(d.join("b.png"), b"x").unwrap();
        fs::write(d.join("c.png"), b"x").unwrap();
        y4m(&d.join("d.y4m"), 0);
        fs::write(d.join("e.y4m"), b"not y4m").unwrap();
        let inputs = inputs::expand(&[d.to_path_buf()]).unwrap();
        // Items: a.y4m 10, b 1, c 1, d.y4m (no frames) 1, e.y4m (bad) 1: 14.
        let s = |v: &[(usize, &str)]| -> Vec<(usize, String)> {
            v.iter().map(|&(i, f)| (i, f.to_string())).collect()
        };
        assert_eq!(
            shards(&inputs, FrameRange::ALL, 1),
            vec![s(&[
                (0, "0.."),
                (1, "0.."),
                (2, "0.."),
                (3, "0.."),
                (4, "0..")
            ])]
        );
        assert_eq!(
            shards(&inputs, FrameRange::ALL, 2),
            vec![
                s(&[(0, "0..7")]),
                s(&[(0, "7.."), (1, "0.."), (2, "0.."), (3, "0.."), (4, "0..")])
            ]
        );
        assert_eq!(
            shards(&inputs, FrameRange::ALL, 3),
            vec![
                s(&[(0, "0..4")]),
                s(&[(0, "4..9")]),
                s(&[(0, "9.."), (1, "0.."), (2, "0.."), (3, "0.."), (4, "0..")])
            ]
        );
        // More shards than items: some are empty, and every item is in exactly one.
        let many = shards(&inputs, FrameRange::ALL, 20);
        assert_eq!(many.iter().filter(|s| s.is_empty()).count(), 6);
        assert_eq!(many.iter().map(Vec::len).sum::<usize>(), 14);
        // With --frames the blocks cut the frames in range; the last keeps the range's end.
        let f = FrameRange {
            start: 2,
            end: Some(8),
        };
        assert_eq!(
            shards(&inputs, f, 2),
            vec![
                s(&[(0, "2..7")]),
                s(&[
                    (0, "7..8"),
                    (1, "2..8"),
                    (2, "2..8"),
                    (3, "2..8"),
                    (4, "2..8")
                ])
            ]
        );
        // A range past the end of a.y4m leaves it one item, for the block that holds it.
        let past = FrameRange {
            start: 50,
            end: None,
        };
        assert_eq!(
            shards(&inputs, past, 2),
            vec![
                s(&[(0, "50.."), (1, "50..")]),
                s(&[(2, "50.."), (3, "50.."), (4, "50..")])
            ]
        );
        // Standard input cannot be sharded; without a shard every input is whole.
        let with_stdin = inputs::expand(&[d.join("b.png"), PathBuf::from("-")]).unwrap();
        let e = plan(
            &with_stdin,
            FrameRange::ALL,
            Some(Shard { index: 0, count: 2 }),
            Y4mLimits::default(),
        )
        .unwrap_err();
        assert!(e.contains("standard input"), "{e}");
        let all = plan(&with_stdin, f, None, Y4mLimits::default()).unwrap();
        assert_eq!(
            all,
            vec![
                Slice {
                    input: 0,
                    frames: f
                },
                Slice {
                    input: 1,
                    frames: f
                }
            ]
        );
    }
}
