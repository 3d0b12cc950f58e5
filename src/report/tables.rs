//! The report's tables, computed from the records alone.
//!
//! Counting rules (per dataset and method, over the records of that method):
//! - **all frames** (no `--frames`, no truth): every processed record counts for every marker
//!   id detected anywhere in the dataset; `detected` is the number of those records in which the
//!   marker was found (a marker found twice in one frame counts once).
//! - **listed frames** (`--frames`): only records whose path (and frame) is listed count.
//! - **truth** (`--truth`): per marker, only the records whose truth frame holds that marker
//!   count (and, with `--frames`, only the listed ones); the marker ids are those detected or
//!   present in the truth.
//!
//! Failed items (records with `error`) are never counted; the report lists them.

use super::records::{Dataset, FrameRecord};
use super::truth::{FrameList, PresentMarker, Truth};
use crate::Error;
use crate::math;
use std::collections::BTreeSet;

/// How frames are counted.
#[derive(Debug, Clone, Copy)]
pub struct Counting<'a> {
    /// The frames list of `--frames`.
    pub frames: Option<&'a FrameList>,
    /// The truth of `--truth` for this dataset.
    pub truth: Option<&'a Truth>,
}

impl Counting<'_> {
    /// A sentence for the report.
    pub fn describe(&self) -> String {
        let base = match self.truth {
            Some(t) => format!(
                "per marker, the frames in which the truth ({}) says the marker is present",
                t.source()
            ),
            None => "every processed frame, for every marker id detected in the dataset".into(),
        };
        match self.frames {
            Some(f) => format!("{base}, among the {} listed frame entries", f.len()),
            None => base,
        }
    }
}

/// One row of `detections.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionRow {
    /// Dataset name.
    pub dataset: String,
    /// Method (empty for an empty dataset's row).
    pub method: String,
    /// Marker id (`None` for an empty dataset's row).
    pub marker: Option<u32>,
    /// Frames counted.
    pub frames: usize,
    /// Frames in which the marker was found.
    pub detected: usize,
}

/// `100 · detected / frames`, `None` without frames.
pub fn percent(detected: usize, frames: usize) -> Option<f64> {
    (frames > 0).then(|| 100.0 * detected as f64 / frames as f64)
}

impl DetectionRow {
    /// The detection percentage.
    pub fn percent(&self) -> Option<f64> {
        percent(self.detected, self.frames)
    }
}

/// One row of `range.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeRow {
    /// Dataset name.
    pub dataset: String,
    /// Method.
    pub method: String,
    /// Marker id.
    pub marker: u32,
    /// Lower edge (m); `None`: below the first edge.
    pub range_min: Option<f64>,
    /// Upper edge (m); `None`: beyond the last edge.
    pub range_max: Option<f64>,
    /// With truth: frames with the marker present in this range; without: detections in it.
    pub frames: usize,
    /// Of those, the frames in which it was found.
    pub detected: usize,
}

impl RangeRow {
    /// The detection percentage.
    pub fn percent(&self) -> Option<f64> {
        percent(self.detected, self.frames)
    }
}

/// One row of `time.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeRow {
    /// Dataset name.
    pub dataset: String,
    /// Method.
    pub method: String,
    /// Frames timed.
    pub frames: usize,
    /// Mean `elapsed_ms`.
    pub mean_ms: f64,
    /// Median (the mean of the two middle values for an even count).
    pub median_ms: f64,
    /// 90th percentile, nearest rank: the ⌈0.9·n⌉-th smallest.
    pub p90_ms: f64,
}

/// One row of `rig.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigRow {
    /// Dataset name.
    pub dataset: String,
    /// Method.
    pub method: String,
    /// Frames counted.
    pub frames: usize,
    /// Of those, the frames with a rig pose.
    pub rig_frames: usize,
    /// Mean rig position (camera frame).
    pub mean: [f64; 3],
    /// Standard deviation of each coordinate (population).
    pub std: [f64; 3],
    /// Mean distance.
    pub distance_mean: f64,
    /// Its standard deviation.
    pub distance_std: f64,
    /// RMS angle between each frame's rotation and the mean rotation (degrees).
    pub rotation_spread_deg: f64,
    /// Mean RMS reprojection error (px).
    pub reprojection_error_mean: f64,
}

/// Range bins from sorted edges: `[e0, e1), …, [e_{n-1}, e_n]`, plus open bins below and above
/// when a value falls there.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeBins {
    edges: Vec<f64>,
}

impl RangeBins {
    /// Edges must be at least two, finite and strictly increasing.
    pub fn new(edges: Vec<f64>) -> Result<RangeBins, Error> {
        if edges.len() < 2 {
            return Err(Error::InvalidArgument(
                "range bins need at least two edges, e.g. 0,1,2,3,4,5".into(),
            ));
        }
        if edges.iter().any(|e| !e.is_finite()) || edges.windows(2).any(|w| w[0] >= w[1]) {
            return Err(Error::InvalidArgument(format!(
                "range bin edges must be increasing numbers, got {edges:?}"
            )));
        }
        Ok(RangeBins { edges })
    }

    /// The edges.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// The bins as (min, max), with the open ones first and last.
    pub fn all(&self) -> Vec<(Option<f64>, Option<f64>)> {
        let mut v = vec![(None, Some(self.edges[0]))];
        v.extend(self.edges.windows(2).map(|w| (Some(w[0]), Some(w[1]))));
        v.push((Some(*self.edges.last().unwrap()), None));
        v
    }

    /// The index into [`RangeBins::all`] of a value.
    pub fn index(&self, r: f64) -> usize {
        let n = self.edges.len();
        if r < self.edges[0] {
            0
        } else if r > self.edges[n - 1] {
            n
        } else {
            // [e_i, e_{i+1}) with the last bin closed.
            let i = self.edges.partition_point(|&e| e <= r);
            i.min(n - 1)
        }
    }
}

fn counted<'a>(ds: &'a Dataset, method: &str, c: &Counting) -> Vec<&'a FrameRecord> {
    ds.records
        .iter()
        .filter(|r| r.method == method)
        .filter(|r| c.frames.is_none_or(|f| f.contains(&r.path, r.frame)))
        .collect()
}

/// The truth of each counted record; a record the truth does not know is an error.
fn truth_of<'a>(
    records: &[&FrameRecord],
    truth: &'a Truth,
    ds: &Dataset,
) -> Result<Vec<&'a [PresentMarker]>, Error> {
    records
        .iter()
        .map(|r| {
            truth.lookup(&r.path, r.frame).ok_or_else(|| {
                Error::Format(format!(
                    "{}: line {}: {}{} is not in the truth {} (is it the truth of this dataset?)",
                    ds.source,
                    r.line,
                    r.path,
                    r.frame.map(|f| format!(" frame {f}")).unwrap_or_default(),
                    truth.source()
                ))
            })
        })
        .collect()
}

/// The marker ids of a dataset: detected in any record, or present in the truth of a counted
/// record.
fn marker_ids(ds: &Dataset, truths: &[&[PresentMarker]]) -> BTreeSet<u32> {
    let mut ids: BTreeSet<u32> = ds
        .records
        .iter()
        .flat_map(|r| r.markers.iter().map(|m| m.id))
        .collect();
    ids.extend(truths.iter().flat_map(|t| t.iter().map(|m| m.id)));
    ids
}

/// `detections.csv` rows of one dataset: per method, per marker id ascending. An empty
/// dataset (no processed record) gives one row without method and marker.
pub fn detection_rows(ds: &Dataset, c: &Counting) -> Result<Vec<DetectionRow>, Error> {
    let methods = ds.methods();
    if methods.is_empty() {
        return Ok(vec![DetectionRow {
            dataset: ds.name.clone(),
            method: String::new(),
            marker: None,
            frames: 0,
            detected: 0,
        }]);
    }
    let mut per_method = Vec::new();
    let mut all_truths: Vec<&[PresentMarker]> = Vec::new();
    for m in &methods {
        let recs = counted(ds, m, c);
        let truths = match c.truth {
            Some(t) => truth_of(&recs, t, ds)?,
            None => Vec::new(),
        };
        all_truths.extend(truths.iter().copied());
        per_method.push((m, recs, truths));
    }
    let ids = marker_ids(ds, &all_truths);
    let mut rows = Vec::new();
    for (m, recs, truths) in &per_method {
        for &id in &ids {
            let (frames, detected) = if c.truth.is_some() {
                let present: Vec<&&FrameRecord> = recs
                    .iter()
                    .zip(truths)
                    .filter(|(_, t)| t.iter().any(|p| p.id == id))
                    .map(|(r, _)| r)
                    .collect();
                (
                    present.len(),
                    present.iter().filter(|r| r.found(id)).count(),
                )
            } else {
                (recs.len(), recs.iter().filter(|r| r.found(id)).count())
            };
            rows.push(DetectionRow {
                dataset: ds.name.clone(),
                method: (*m).clone(),
                marker: Some(id),
                frames,
                detected,
            });
        }
    }
    Ok(rows)
}

/// `range.csv` rows of one dataset: per method, marker and range bin with anything in it.
pub fn range_rows(ds: &Dataset, c: &Counting, bins: &RangeBins) -> Result<Vec<RangeRow>, Error> {
    let all = bins.all();
    let mut rows = Vec::new();
    for m in ds.methods() {
        let recs = counted(ds, &m, c);
        // (marker, bin) -> (frames, detected)
        let mut cells: std::collections::BTreeMap<(u32, usize), (usize, usize)> =
            Default::default();
        match c.truth {
            Some(t) => {
                let truths = truth_of(&recs, t, ds)?;
                for (r, present) in recs.iter().zip(&truths) {
                    // A truth without ranges (the bundled sample's) adds no range rows.
                    for p in present.iter() {
                        let Some(range) = p.range else { continue };
                        let cell = cells.entry((p.id, bins.index(range))).or_default();
                        cell.0 += 1;
                        if r.found(p.id) {
                            cell.1 += 1;
                        }
                    }
                }
            }
            None => {
                for r in &recs {
                    for s in &r.markers {
                        if let Some(d) = s.distance {
                            let cell = cells.entry((s.id, bins.index(d))).or_default();
                            cell.0 += 1;
                            cell.1 += 1;
                        }
                    }
                }
            }
        }
        for ((id, b), (frames, detected)) in cells {
            rows.push(RangeRow {
                dataset: ds.name.clone(),
                method: m.clone(),
                marker: id,
                range_min: all[b].0,
                range_max: all[b].1,
                frames,
                detected,
            });
        }
    }
    Ok(rows)
}

/// Mean, median and nearest-rank 90th percentile of `v` (not empty).
pub fn summary(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    };
    let rank = (0.9 * n as f64).ceil() as usize;
    (mean, median, s[rank.clamp(1, n) - 1])
}

/// `time.csv` rows of one dataset (methods with counted frames).
pub fn time_rows(ds: &Dataset, c: &Counting) -> Vec<TimeRow> {
    ds.methods()
        .into_iter()
        .filter_map(|m| {
            let t: Vec<f64> = counted(ds, &m, c).iter().map(|r| r.elapsed_ms).collect();
            if t.is_empty() {
                return None;
            }
            let (mean_ms, median_ms, p90_ms) = summary(&t);
            Some(TimeRow {
                dataset: ds.name.clone(),
                method: m,
                frames: t.len(),
                mean_ms,
                median_ms,
                p90_ms,
            })
        })
        .collect()
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// The mean rotation of unit quaternions (sign-aligned to the first, normalised sum; good for
/// the small spreads of a fixed structure) and the RMS angle to it in degrees.
pub fn rotation_spread(q: &[[f64; 4]]) -> f64 {
    let first = q[0];
    let mut sum = [0.0; 4];
    for x in q {
        let dot: f64 = (0..4).map(|k| x[k] * first[k]).sum();
        let s = if dot < 0.0 { -1.0 } else { 1.0 };
        for k in 0..4 {
            sum[k] += s * x[k];
        }
    }
    let norm = sum.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mean = sum.map(|v| v / norm);
    let sq: f64 = q
        .iter()
        .map(|x| {
            let dot: f64 = (0..4).map(|k| x[k] * mean[k]).sum::<f64>().abs().min(1.0);
            let angle = 2.0 * math::acos(dot);
            angle * angle
        })
        .sum();
    (sq / q.len() as f64).sqrt().to_degrees()
}

/// `rig.csv` rows of one dataset (methods with at least one rig pose).
pub fn rig_rows(ds: &Dataset, c: &Counting) -> Vec<RigRow> {
    ds.methods()
        .into_iter()
        .filter_map(|m| {
            let recs = counted(ds, &m, c);
            let rigs: Vec<_> = recs.iter().filter_map(|r| r.rig).collect();
            if rigs.is_empty() {
                return None;
            }
            let coord = |k: usize| mean_std(&rigs.iter().map(|r| r.tvec[k]).collect::<Vec<_>>());
            let (x, y, z) = (coord(0), coord(1), coord(2));
            let d = mean_std(&rigs.iter().map(|r| r.distance).collect::<Vec<_>>());
            let e = mean_std(
                &rigs
                    .iter()
                    .map(|r| r.reprojection_error)
                    .collect::<Vec<_>>(),
            );
            Some(RigRow {
                dataset: ds.name.clone(),
                method: m,
                frames: recs.len(),
                rig_frames: rigs.len(),
                mean: [x.0, y.0, z.0],
                std: [x.1, y.1, z.1],
                distance_mean: d.0,
                distance_std: d.1,
                rotation_spread_deg: rotation_spread(
                    &rigs.iter().map(|r| r.quaternion).collect::<Vec<_>>(),
                ),
                reprojection_error_mean: e.0,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_half_open_with_a_closed_last_bin() {
        let b = RangeBins::new(vec![0.0, 1.0, 2.0]).unwrap();
        assert_eq!(b.all().len(), 4);
        assert_eq!(b.index(-0.1), 0);
        assert_eq!(b.index(0.0), 1);
        assert_eq!(b.index(0.999), 1);
        assert_eq!(b.index(1.0), 2);
        assert_eq!(b.index(2.0), 2);
        assert_eq!(b.index(2.01), 3);
        assert!(RangeBins::new(vec![1.0]).is_err());
        assert!(RangeBins::new(vec![1.0, 1.0]).is_err());
        assert!(RangeBins::new(vec![0.0, f64::NAN]).is_err());
    }

    #[test]
    fn summary_statistics() {
        assert_eq!(summary(&[3.0]), (3.0, 3.0, 3.0));
        assert_eq!(summary(&[4.0, 1.0, 3.0, 2.0]), (2.5, 2.5, 4.0));
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(summary(&v).2, 9.0);
        let v: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(summary(&v), (6.0, 6.0, 10.0));
    }

    #[test]
    fn rotation_spread_of_known_rotations() {
        let about_z = |deg: f64| {
            let h = deg.to_radians() / 2.0;
            [h.cos(), 0.0, 0.0, h.sin()]
        };
        assert!(rotation_spread(&[about_z(10.0); 3]) < 1e-6);
        let s = rotation_spread(&[about_z(-2.0), about_z(2.0)]);
        assert!((s - 2.0).abs() < 1e-9, "{s}");
        // q and -q are the same rotation.
        let q = about_z(1.0);
        assert!(rotation_spread(&[q, q.map(|v| -v)]) < 1e-6);
    }
}
