//! The `underwater` method's own stages: seamark's method for turbid, fouled frames with flat and
//! 3D (inverted) markers, beyond the seed paper's methods (which stay bit-exact with OpenCV).
//!
//! OpenCV's pipeline decodes a marker from one binarisation of the frame; underwater that one
//! binarisation is usually wrong somewhere (backscatter and a spotlight make the illumination
//! uneven, fouling lowers the contrast below `adaptiveThreshConstant`, and OpenCV's inverted mode
//! may keep the inner outline of a 3D marker). The [`Detector`](crate::Detector) therefore runs its
//! unchanged candidate search and decoding on several views of the frame, each in both
//! polarities ([`UnderwaterParams::views`]), and these stages combine the results:
//!
//! 1. [`fuse`]: detections of one place are grouped, its id is voted (one vote per view), the
//!    corners are the median of the winning id's detections;
//! 2. [`verify`]: the winning code must explain the grey levels of the gray image itself, all
//!    cells at once, clearly better than any other code of the dictionary;
//! 3. [`edges`]: the fused corners are refined to the half-way crossings of the gray image's edges
//!    (thresholded outlines shift with their threshold);
//! 4. [`accept`]: enough votes, no real dissent, verified (more strictly for a place only one view
//!    decoded); overlapping places keep the better supported one.
//!
//! Default views ([`UnderwaterParams::default`]): the global thresholds 10, 20, …, 250 and, on
//! the image at half size, 5, 10, …, 250 (one adaptive-threshold window, since a thresholded image
//! is binary), each in both polarities: less work than the iterative method's 52 thresholds.
//! Measured on the simulator's scenes by `tools/eval/benchmark.py` (README). On the development
//! scenes (seeds 7, 8, 9) the half-size sweep found as many markers as a second full-size one
//! (5, 15, …, 245) in a quarter of its time, and the gray image itself ([`View::Gray`]) added one
//! marker in 263 for a seventh more time, so it is not a default view.
//!
//! A place that fails any test is dropped: a missed marker costs one observation, a false one
//! moves the vehicle's position estimate.

pub mod edges;
pub mod fuse;
pub mod verify;

pub use fuse::{FuseParams, Place, ViewMarker};
pub use verify::{Evidence, VerifyParams};

use crate::Marker;
use image::GrayImage;

/// One view of the frame that the candidate search and decoding run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// The gray image as it is (for light-bordered markers: its negative).
    Gray,
    /// CLAHE (clip 2, 8 × 8 tiles) then a 3 × 3 box blur: local contrast for low-contrast and
    /// unevenly lit markers (not in the default views: on the simulator's scenes it added about
    /// one marker in a hundred for a third more time).
    Clahe,
    /// `blur₃ₓ₃(threshold(gray, t))` as the iterative method makes it: the global threshold
    /// finds markers whose contrast is below the adaptive threshold's constant.
    Threshold(u8),
    /// [`View::Threshold`] on the image reduced to half size ([`half_size`]): fouling specks
    /// and sensor noise averaged away, so that a large fouled marker's border stays one region,
    /// at a quarter of the cost.
    HalfThreshold(u8),
}

/// The image at half size, each pixel the rounded mean of a 2 × 2 block (an odd last row or
/// column dropped); `None` below 2 × 2.
pub fn half_size(gray: &GrayImage) -> Option<GrayImage> {
    let (w, h) = (gray.width() / 2, gray.height() / 2);
    if w == 0 || h == 0 {
        return None;
    }
    let stride = gray.width() as usize;
    let raw = gray.as_raw();
    let mut out = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h as usize {
        let (r0, r1) = (&raw[2 * y * stride..], &raw[(2 * y + 1) * stride..]);
        for x in 0..w as usize {
            let s = u32::from(r0[2 * x])
                + u32::from(r0[2 * x + 1])
                + u32::from(r1[2 * x])
                + u32::from(r1[2 * x + 1]);
            out.push(((s + 2) / 4) as u8);
        }
    }
    GrayImage::from_raw(w, h, out)
}

/// The views [`crate::Method::Underwater`] runs, each in both polarities.
#[derive(Debug, Clone, PartialEq)]
pub struct UnderwaterParams {
    /// The views.
    pub views: Vec<View>,
    /// Grouping of detections into places.
    pub fuse: FuseParams,
    /// Verification on the gray image of a place that two views or more decoded.
    pub verify: VerifyParams,
    /// The stricter verification of a place that one view decoded.
    pub verify_single: VerifyParams,
    /// The adaptive-threshold window of each [`View::Threshold`] view (the k-th view's is entry
    /// `k mod len`; empty: the parameters' windows). A thresholded image is binary, so every
    /// window finds the boundaries of its regions and one is enough: the default, 5, found as
    /// many markers on the simulator's scenes as OpenCV's three (3, 13, 23) in a third of the
    /// time; alternating 5 and 13 found fewer.
    pub threshold_windows: Vec<i32>,
    /// Refine the fused corners to the half-way edges of the gray image ([`edges`]); a place
    /// whose sides are not found is dropped.
    pub refine_edges: bool,
    /// The edges required (`light_border` is set per place).
    pub edge: edges::Edge,
    /// Fewest views (view × polarity) that must decode a place's id.
    pub min_votes: usize,
    /// Largest accepted share of dissenting views at a place (views that decoded another id or
    /// polarity there), relative to its votes.
    pub max_dissent_ratio: f32,
}

impl Default for UnderwaterParams {
    fn default() -> Self {
        let mut views = Vec::new();
        views.extend((10..=250).step_by(10).map(|t| View::Threshold(t as u8)));
        views.extend((5..=250).step_by(5).map(|t| View::HalfThreshold(t as u8)));
        UnderwaterParams {
            views,
            fuse: FuseParams::default(),
            verify: VerifyParams::default(),
            verify_single: VerifyParams {
                min_separation: 4.0,
                max_cell_errors: 0,
                min_margin: 1.5,
            },
            threshold_windows: vec![5],
            refine_edges: true,
            edge: edges::Edge {
                light_border: false,
                min_step: 4.0,
                min_share: 0.4,
            },
            min_votes: 1,
            max_dissent_ratio: 0.25,
        }
    }
}

/// A place that [`accept`] kept, with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct Accepted {
    /// The fused place.
    pub place: Place,
    /// Its verification on the gray image.
    pub evidence: Evidence,
}

/// Why [`accept`] dropped a place.
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// Fewer votes than [`UnderwaterParams::min_votes`].
    FewVotes,
    /// Too many views decoded another id or polarity there.
    Dissent,
    /// Its cells could not be sampled (partly outside the image).
    Unsampled,
    /// Its sides are not edges of the gray image ([`edges::refine_corners`] failed): a pattern
    /// inside a uniform area (marine snow) or an outline off the marker.
    NoEdges,
    /// The gray image does not show the code clearly enough.
    Evidence(Evidence),
    /// It overlaps a better supported place.
    Overlap,
}

/// A place that [`accept`] dropped, with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// The fused place (corners refined if [`UnderwaterParams::refine_edges`] got that far).
    pub place: Place,
    /// Why it was dropped.
    pub reason: Reason,
}

/// The places that pass the votes, dissent and verification tests on `gray`, overlapping ones
/// reduced to the best supported (most votes, then the larger separation); in order of id, then
/// position. Also returns the dropped places with the reason.
pub fn accept(
    gray: &GrayImage,
    dictionary: &crate::Dictionary,
    places: Vec<Place>,
    params: &UnderwaterParams,
) -> (Vec<Accepted>, Vec<Rejected>) {
    let mut rejected = Vec::new();
    let mut kept: Vec<Accepted> = Vec::new();
    for mut place in places {
        if place.votes < params.min_votes {
            rejected.push(Rejected {
                place,
                reason: Reason::FewVotes,
            });
            continue;
        }
        if place.dissent as f32 > params.max_dissent_ratio * place.votes as f32 {
            rejected.push(Rejected {
                place,
                reason: Reason::Dissent,
            });
            continue;
        }
        if params.refine_edges {
            let cell =
                fuse::mean_side(&place.corners) as f64 / (dictionary.marker_size() + 2) as f64;
            let reach = (0.6 * cell).max(1.5);
            let edge = edges::Edge {
                light_border: place.light_border,
                ..params.edge
            };
            // The median outline first; when its sides are not found (views that found
            // different outlines, e.g. a 3D marker's plate and its enclosure, can give a median
            // that is neither), each view's own outline.
            let refined = std::iter::once(&place.corners)
                .chain(place.outlines.iter())
                .find_map(|c| edges::refine_corners(gray, c, reach, &edge));
            match refined {
                Some(c) => place.corners = c,
                None => {
                    rejected.push(Rejected {
                        place,
                        reason: Reason::NoEdges,
                    });
                    continue;
                }
            }
        }
        let Some(evidence) = verify::verify_marker(
            gray,
            &place.corners,
            dictionary,
            place.id as usize,
            place.light_border,
        ) else {
            rejected.push(Rejected {
                place,
                reason: Reason::Unsampled,
            });
            continue;
        };
        let rule = if place.votes >= 2 {
            &params.verify
        } else {
            &params.verify_single
        };
        if evidence.accepted(rule) {
            kept.push(Accepted { place, evidence });
        } else {
            rejected.push(Rejected {
                place,
                reason: Reason::Evidence(evidence),
            });
        }
    }
    // Best supported first; a place overlapping a better one is dropped.
    kept.sort_by(|a, b| {
        b.place
            .votes
            .cmp(&a.place.votes)
            .then(b.evidence.separation.total_cmp(&a.evidence.separation))
    });
    let mut out: Vec<Accepted> = Vec::new();
    for a in kept {
        if out
            .iter()
            .any(|o| overlaps(&o.place.corners, &a.place.corners))
        {
            rejected.push(Rejected {
                place: a.place,
                reason: Reason::Overlap,
            });
        } else {
            out.push(a);
        }
    }
    out.sort_by(|a, b| {
        let (ca, cb) = (a.place.corners[0], b.place.corners[0]);
        a.place
            .id
            .cmp(&b.place.id)
            .then(ca[1].total_cmp(&cb[1]))
            .then(ca[0].total_cmp(&cb[0]))
    });
    (out, rejected)
}

/// Whether either quadrilateral's centre lies inside the other.
fn overlaps(a: &[[f32; 2]; 4], b: &[[f32; 2]; 4]) -> bool {
    let inside = |q: &[[f32; 2]; 4], p: [f32; 2]| {
        let mut sign = 0i32;
        for i in 0..4 {
            let (u, v) = (q[i], q[(i + 1) % 4]);
            let cross = (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
            let s = if cross > 0.0 { 1 } else { -1 };
            if sign != 0 && s != sign {
                return false;
            }
            sign = s;
        }
        true
    };
    inside(a, fuse::centre(b)) || inside(b, fuse::centre(a))
}

/// The accepted places as markers.
pub fn markers(accepted: &[Accepted]) -> Vec<Marker> {
    accepted
        .iter()
        .map(|a| Marker {
            id: a.place.id,
            corners: a.place.corners,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_size_rounds_the_block_means_and_drops_an_odd_edge() {
        let img = GrayImage::from_raw(
            5,
            3,
            vec![0, 1, 10, 20, 99, 2, 2, 30, 41, 99, 7, 7, 7, 7, 7],
        )
        .unwrap();
        let h = half_size(&img).unwrap();
        assert_eq!(h.dimensions(), (2, 1));
        // Means 5/4 = 1.25 → 1 and 101/4 = 25.25 → 25; the fifth column and third row dropped.
        assert_eq!(h.as_raw(), &vec![1, 25]);
        assert!(half_size(&GrayImage::new(1, 9)).is_none());
    }

    #[test]
    fn overlap_is_centre_inside() {
        let a = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        let b = [[4.0, 4.0], [8.0, 4.0], [8.0, 8.0], [4.0, 8.0]];
        let c = [[20.0, 0.0], [30.0, 0.0], [30.0, 10.0], [20.0, 10.0]];
        assert!(overlaps(&a, &b) && overlaps(&b, &a));
        assert!(!overlaps(&a, &c));
    }
}
