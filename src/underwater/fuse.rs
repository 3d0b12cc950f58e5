//! Fusion of the markers that several views (binarisations) of one frame decoded: detections of
//! the same place are grouped, the place's id is voted, the corners are the per-coordinate median
//! of the winning id's detections, and a place whose views disagree on the id is dropped.

use crate::Marker;

/// One marker decoded in one view.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewMarker {
    /// Index of the view that decoded it.
    pub view: usize,
    /// True when it was decoded in a light-bordered (inverted) view of the frame.
    pub light_border: bool,
    /// The marker (corners with its own top-left first).
    pub marker: Marker,
}

/// A place in the frame and what the views decoded there.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// The winning id.
    pub id: u32,
    /// The winning polarity.
    pub light_border: bool,
    /// Fused corners (the marker's top-left first).
    pub corners: [[f32; 2]; 4],
    /// Views that decoded the winning id and polarity.
    pub votes: usize,
    /// Views that decoded something else at this place.
    pub dissent: usize,
    /// The winning id's outlines as the views found them, in view order.
    pub outlines: Vec<[[f32; 2]; 4]>,
}

/// Rules of [`fuse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuseParams {
    /// Two detections are of one place when their centres are closer than this fraction of the
    /// smaller one's mean side …
    pub max_centre_distance: f32,
    /// … and their mean sides differ by less than this factor.
    pub max_side_ratio: f32,
}

impl Default for FuseParams {
    fn default() -> Self {
        FuseParams {
            max_centre_distance: 0.3,
            max_side_ratio: 1.3,
        }
    }
}

pub(crate) fn centre(c: &[[f32; 2]; 4]) -> [f32; 2] {
    let x = c.iter().map(|p| p[0]).sum::<f32>() / 4.0;
    let y = c.iter().map(|p| p[1]).sum::<f32>() / 4.0;
    [x, y]
}

pub(crate) fn mean_side(c: &[[f32; 2]; 4]) -> f32 {
    (0..4)
        .map(|i| {
            let (a, b) = (c[i], c[(i + 1) % 4]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        })
        .sum::<f32>()
        / 4.0
}

fn same_place(a: &[[f32; 2]; 4], b: &[[f32; 2]; 4], p: &FuseParams) -> bool {
    let (ca, cb) = (centre(a), centre(b));
    let (sa, sb) = (mean_side(a), mean_side(b));
    let d = ((ca[0] - cb[0]).powi(2) + (ca[1] - cb[1]).powi(2)).sqrt();
    let (lo, hi) = if sa < sb { (sa, sb) } else { (sb, sa) };
    lo > 0.0 && d < p.max_centre_distance * lo && hi < p.max_side_ratio * lo
}

/// The median of `values` (the lower middle for an even count); `values` is reordered.
fn median(values: &mut [f32]) -> f32 {
    values.sort_by(f32::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Groups `detections` into places (single linkage: a detection joins the first place holding a
/// detection of the same place, in input order) and votes each place's id and polarity: one vote
/// per view. The winner is the (id, polarity) with most views (the first to reach it on ties);
/// its corners the per-coordinate median over its detections.
pub fn fuse(detections: &[ViewMarker], params: &FuseParams) -> Vec<Place> {
    let mut places: Vec<Vec<usize>> = Vec::new();
    for (i, d) in detections.iter().enumerate() {
        let home = places.iter().position(|members| {
            members
                .iter()
                .any(|&j| same_place(&detections[j].marker.corners, &d.marker.corners, params))
        });
        match home {
            Some(k) => places[k].push(i),
            None => places.push(vec![i]),
        }
    }
    places
        .into_iter()
        .map(|members| {
            // Votes per (id, polarity): distinct views.
            let mut tally: Vec<((u32, bool), Vec<usize>)> = Vec::new();
            for &j in &members {
                let d = &detections[j];
                let key = (d.marker.id, d.light_border);
                match tally.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, views)) => {
                        if !views.contains(&d.view) {
                            views.push(d.view);
                        }
                    }
                    None => tally.push((key, vec![d.view])),
                }
            }
            let total: usize = tally.iter().map(|(_, v)| v.len()).sum();
            let mut best = 0;
            for (k, (_, v)) in tally.iter().enumerate() {
                if v.len() > tally[best].1.len() {
                    best = k;
                }
            }
            let ((id, light_border), views) = &tally[best];
            let winners: Vec<&ViewMarker> = members
                .iter()
                .map(|&j| &detections[j])
                .filter(|d| d.marker.id == *id && d.light_border == *light_border)
                .collect();
            let corners = std::array::from_fn(|c| {
                std::array::from_fn(|axis| {
                    let mut v: Vec<f32> =
                        winners.iter().map(|d| d.marker.corners[c][axis]).collect();
                    median(&mut v)
                })
            });
            Place {
                id: *id,
                light_border: *light_border,
                corners,
                votes: views.len(),
                dissent: total - views.len(),
                outlines: winners.iter().map(|d| d.marker.corners).collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f32, y: f32, s: f32) -> [[f32; 2]; 4] {
        [[x, y], [x + s, y], [x + s, y + s], [x, y + s]]
    }

    fn vm(view: usize, id: u32, corners: [[f32; 2]; 4]) -> ViewMarker {
        ViewMarker {
            view,
            light_border: false,
            marker: Marker { id, corners },
        }
    }

    #[test]
    fn votes_and_median_corners() {
        let dets = vec![
            vm(0, 5, square(10.0, 10.0, 40.0)),
            vm(1, 5, square(11.0, 10.0, 40.0)),
            vm(2, 5, square(30.0, 10.0, 40.0)), // same id, far: another place? centre 20 px off
            vm(3, 9, square(200.0, 200.0, 40.0)),
            vm(1, 5, square(12.0, 10.0, 40.0)), // a second detection of view 1: one vote
        ];
        let places = fuse(&dets, &FuseParams::default());
        assert_eq!(places.len(), 3);
        assert_eq!(
            (places[0].id, places[0].votes, places[0].dissent),
            (5, 2, 0)
        );
        assert_eq!(places[0].corners[0], [11.0, 10.0]);
        assert_eq!(places[1].votes, 1);
        assert_eq!(places[2].id, 9);
    }

    #[test]
    fn disagreeing_views_are_dissent() {
        let dets = vec![
            vm(0, 5, square(10.0, 10.0, 40.0)),
            vm(1, 6, square(10.0, 10.0, 40.0)),
            vm(2, 5, square(10.0, 11.0, 40.0)),
        ];
        let places = fuse(&dets, &FuseParams::default());
        assert_eq!(places.len(), 1);
        assert_eq!(
            (places[0].id, places[0].votes, places[0].dissent),
            (5, 2, 1)
        );
    }

    #[test]
    fn nested_outlines_of_different_size_are_different_places() {
        let dets = vec![
            vm(0, 5, square(10.0, 10.0, 60.0)),
            vm(1, 5, square(20.0, 20.0, 40.0)),
        ];
        assert_eq!(fuse(&dets, &FuseParams::default()).len(), 2);
    }
}
