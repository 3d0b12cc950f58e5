//! Properties of bit extraction and identification (seamark::bits) on synthetic markers:
//! a marker rendered at a random pose, rotation and scale into a random image decodes to its id,
//! with the rotation that puts the marker's own top-left corner first; bit errors up to the
//! dictionary's correction capacity `int(maxCorrectionBits · errorCorrectionRate)` are corrected
//! and one more is not; inverted markers decode only with `detectInvertedMarker`.

use crate::common;

use common::random_images::splitmix64;
use image::GrayImage;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use seamark::bits::{self, BitParams};
use seamark::{Dictionary, PredefinedDictionary};

/// The homography mapping the unit square's corners (0,0), (1,0), (1,1), (0,1) onto `quad`,
/// solved independently of seamark (nalgebra LU).
fn square_to_quad(quad: &[[f64; 2]; 4]) -> Matrix3<f64> {
    let src = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for i in 0..4 {
        let ([x, y], [u, v]) = (src[i], quad[i]);
        let r = [x, y, 1.0, 0.0, 0.0, 0.0, -x * u, -y * u];
        let s = [0.0, 0.0, 0.0, x, y, 1.0, -x * v, -y * v];
        for k in 0..8 {
            a[(2 * i, k)] = r[k];
            a[(2 * i + 1, k)] = s[k];
        }
        b[2 * i] = u;
        b[2 * i + 1] = v;
    }
    let h = a.lu().solve(&b).expect("non-degenerate quad");
    Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0)
}

/// A random convex quad (clockwise in image coordinates, y down): a square of side `side`
/// rotated by `angle` around `(cx, cy)`, each corner moved by up to `jitter · side`.
fn pose(seed: u64, cx: f64, cy: f64, side: f64, angle: f64, jitter: f64) -> [[f64; 2]; 4] {
    let h = side / 2.0;
    let base = [[-h, -h], [h, -h], [h, h], [-h, h]];
    let (s, c) = angle.sin_cos();
    std::array::from_fn(|i| {
        let u = |k: u64| (splitmix64(seed, 2 * i as u64 + k) >> 11) as f64 / (1u64 << 53) as f64;
        let [x, y] = base[i];
        let dx = (2.0 * u(0) - 1.0) * jitter * side;
        let dy = (2.0 * u(1) - 1.0) * jitter * side;
        [cx + c * x - s * y + dx, cy + s * x + c * y + dy]
    })
}

/// Cell values of a marker with its border, `(n+2)²`, row-major: `true` = white.
fn marker_cells(bits: &[u8], n: usize, inverted: bool) -> Vec<bool> {
    let cells = n + 2;
    (0..cells * cells)
        .map(|i| {
            let (y, x) = (i / cells, i % cells);
            let white = if y == 0 || x == 0 || y == cells - 1 || x == cells - 1 {
                false
            } else {
                bits[(y - 1) * n + (x - 1)] == 1
            };
            white != inverted
        })
        .collect()
}

/// Gray levels of black and white cells and the noise amplitude.
#[derive(Debug, Clone, Copy)]
struct Levels {
    lo: u8,
    hi: u8,
    noise: u8,
}

struct Scene {
    image: GrayImage,
    /// The marker's own corners (top-left, top-right, bottom-right, bottom-left of the drawn
    /// marker) in OpenCV's convention (pixel centres at integer coordinates).
    corners: [[f32; 2]; 4],
}

/// Draws `cells` (a `(n+2)²` marker including its border) into a random image: each pixel centre
/// is mapped back into the marker by the inverse homography and takes its cell's level
/// (`lo` / `hi`, plus noise of ±`noise`); pixels outside the marker are random.
fn render(
    cells: &[bool],
    seed: u64,
    quad: &[[f64; 2]; 4],
    w: u32,
    h: u32,
    levels: Levels,
) -> Scene {
    let Levels { lo, hi, noise } = levels;
    let side = (cells.len() as f64).sqrt().round() as usize;
    let inv = square_to_quad(quad).try_inverse().expect("invertible");
    let image = GrayImage::from_fn(w, h, |x, y| {
        let r = splitmix64(seed ^ 0xD1CE, (y * w + x) as u64);
        let p = inv * Vector3::new(x as f64, y as f64, 1.0);
        let (u, v) = (p.x / p.z, p.y / p.z);
        if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
            return image::Luma([(r & 255) as u8]);
        }
        let (cx, cy) = ((u * side as f64) as usize, (v * side as f64) as usize);
        let level = if cells[cy * side + cx] { hi } else { lo } as i32;
        let n = noise as i32;
        let jitter = if n == 0 {
            0
        } else {
            (r % (2 * n as u64 + 1)) as i32 - n
        };
        image::Luma([(level + jitter).clamp(0, 255) as u8])
    });
    Scene {
        image,
        corners: quad.map(|[x, y]| [x as f32, y as f32]),
    }
}

/// The corners as a detector candidate would list them: starting `shift` corners later.
fn shifted(corners: [[f32; 2]; 4], shift: usize) -> [[f32; 2]; 4] {
    std::array::from_fn(|i| corners[(i + shift) % 4])
}

/// The rotation OpenCV reports for a marker seen in `rotation`: the first rotation with the
/// same code (they differ only for rotationally symmetric markers, e.g. DICT_ARUCO_ORIGINAL 1023,
/// whose 180° rotation is itself; `hammingDistanceToId` stops at the first perfect match).
fn reported_rotation(dict: &Dictionary, id: usize, rotation: usize) -> usize {
    (0..4)
        .find(|&r| dict.rotation_bytes(id, r) == dict.rotation_bytes(id, rotation))
        .expect("rotation itself matches")
}

fn capacity(dict: &Dictionary) -> usize {
    (dict.max_correction_bits() as f64 * BitParams::default().error_correction_rate) as usize
}

#[derive(Debug, Clone)]
struct MarkerCase {
    dict: PredefinedDictionary,
    id_seed: u64,
    shift: usize,
    cell_px: f64,
    angle: f64,
    jitter: f64,
    lo: u8,
    hi: u8,
    noise: u8,
    seed: u64,
}

fn marker_case() -> impl Strategy<Value = MarkerCase> {
    (
        0..PredefinedDictionary::ALL.len(),
        any::<u64>(),
        0..4usize,
        6.0..14.0f64,
        0.0..std::f64::consts::TAU,
        0.0..0.08f64,
        0u8..80,
        170u8..=255,
        0u8..4,
        any::<u64>(),
    )
        .prop_map(
            |(d, id_seed, shift, cell_px, angle, jitter, lo, hi, noise, seed)| MarkerCase {
                dict: PredefinedDictionary::ALL[d],
                id_seed,
                shift,
                cell_px,
                angle,
                jitter,
                lo,
                hi,
                noise,
                seed,
            },
        )
}

impl MarkerCase {
    fn dictionary(&self) -> &'static Dictionary {
        self.dict.get()
    }

    fn id(&self) -> usize {
        (self.id_seed % self.dictionary().len() as u64) as usize
    }

    /// Renders marker `id` (rotation-0 bits, optionally with `flips` inner cells inverted and the
    /// whole marker inverted) and returns the scene with the candidate corners shifted by `shift`.
    fn scene(&self, flips: &[usize], inverted: bool) -> (GrayImage, [[f32; 2]; 4], [[f32; 2]; 4]) {
        let dict = self.dictionary();
        let n = dict.marker_size();
        let mut bits = dict.marker_bits(self.id(), 0);
        for &f in flips {
            bits[f] ^= 1;
        }
        let cells = marker_cells(&bits, n, inverted);
        let side = self.cell_px * (n + 2) as f64;
        let size = (side * 1.6) as u32 + 8;
        let c = size as f64 / 2.0;
        let quad = pose(self.seed, c, c, side, self.angle, self.jitter);
        let levels = Levels {
            lo: self.lo,
            hi: self.hi,
            noise: self.noise,
        };
        let scene = render(&cells, self.seed, &quad, size, size, levels);
        (
            scene.image,
            shifted(scene.corners, self.shift),
            scene.corners,
        )
    }
}

/// `count` distinct inner-cell positions of an `n × n` marker chosen by `seed`.
fn distinct_cells(seed: u64, n: usize, count: usize) -> Vec<usize> {
    let mut cells: Vec<usize> = (0..n * n).collect();
    for i in 0..count.min(cells.len()) {
        let j = i + (splitmix64(seed, i as u64) % (cells.len() - i) as u64) as usize;
        cells.swap(i, j);
    }
    cells.truncate(count);
    cells
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any marker at any pose decodes to its id; the rotation puts its own top-left first.
    #[test]
    fn rendered_marker_decodes_with_its_rotation(case in marker_case()) {
        let (image, candidate, own) = case.scene(&[], false);
        let found = bits::identify_candidate(&image, &candidate, case.dictionary(), &BitParams::default(), 1.0)
            .unwrap();
        let found = found.unwrap_or_else(|| panic!("{case:?} not identified"));
        let rotation = reported_rotation(case.dictionary(), case.id(), case.shift);
        prop_assert_eq!(found.id, case.id());
        prop_assert_eq!(found.rotation as usize, rotation);
        prop_assert!(!found.inverted);
        prop_assert_eq!(found.corners, bits::correct_corner_position(candidate, found.rotation));
        if rotation == case.shift {
            // The corrected corners start at the marker's own top-left.
            prop_assert_eq!(found.corners, own);
        }
    }

    /// Errors up to the correction capacity are corrected, one more is not (rendered markers).
    #[test]
    fn rendered_bit_errors_within_capacity_are_corrected(case in marker_case(), flip_seed in any::<u64>()) {
        let dict = case.dictionary();
        let n = dict.marker_size();
        let cap = capacity(dict);
        let flips = distinct_cells(flip_seed, n, cap + 1);
        let params = BitParams::default();

        let (image, candidate, _) = case.scene(&flips[..cap], false);
        let found = bits::identify_candidate(&image, &candidate, dict, &params, 1.0).unwrap();
        let found = found.unwrap_or_else(|| panic!("{case:?} with {cap} errors not identified"));
        let rotation = reported_rotation(dict, case.id(), case.shift);
        prop_assert_eq!((found.id, found.rotation as usize), (case.id(), rotation));

        let (image, candidate, _) = case.scene(&flips, false);
        let found = bits::identify_candidate(&image, &candidate, dict, &params, 1.0).unwrap();
        prop_assert!(
            found.as_ref().is_none_or(|f| f.id != case.id()),
            "{} errors (capacity {}) still decoded to id {}", cap + 1, cap, case.id()
        );
    }

    /// White-bordered (inverted) markers decode only with detectInvertedMarker.
    #[test]
    fn inverted_marker_needs_detect_inverted_marker(case in marker_case()) {
        let (image, candidate, own) = case.scene(&[], true);
        let dict = case.dictionary();
        let normal = BitParams::default();
        prop_assert_eq!(bits::identify_candidate(&image, &candidate, dict, &normal, 1.0).unwrap(), None);
        let inverted = BitParams { detect_inverted_marker: true, ..normal };
        let found = bits::identify_candidate(&image, &candidate, dict, &inverted, 1.0).unwrap();
        let found = found.unwrap_or_else(|| panic!("{case:?} inverted not identified"));
        let rotation = reported_rotation(dict, case.id(), case.shift);
        prop_assert_eq!((found.id, found.rotation as usize, found.inverted), (case.id(), rotation, true));
        if rotation == case.shift {
            prop_assert_eq!(found.corners, own);
        }
        // A normal marker is still found, and as normal, with the flag on.
        let (image, candidate, _) = case.scene(&[], false);
        let found = bits::identify_candidate(&image, &candidate, dict, &inverted, 1.0).unwrap();
        prop_assert_eq!(found.map(|f| (f.id, f.inverted)), Some((case.id(), false)));
    }

    /// The same on ideal cell ratios, for every dictionary, marker, rotation and error pattern:
    /// `k ≤ capacity` flipped cells decode to (id, rotation); `capacity + 1` do not give the id.
    #[test]
    fn ratio_bit_errors_within_capacity_are_corrected(
        d in 0..PredefinedDictionary::ALL.len(),
        id_seed in any::<u64>(),
        rotation in 0..4usize,
        flip_seed in any::<u64>(),
        extra in any::<bool>(),
    ) {
        let dict = PredefinedDictionary::ALL[d].get();
        let id = (id_seed % dict.len() as u64) as usize;
        let n = dict.marker_size();
        let cap = capacity(dict);
        // The high word, shifted as a u64: on 32-bit targets (wasm32) `flip_seed as usize >> 32`
        // would shift a 32-bit value by 32.
        let k = if extra { cap + 1 } else { (flip_seed >> 32) as usize % (cap + 1) };
        let mut bits = dict.marker_bits(id, rotation);
        for f in distinct_cells(flip_seed, n, k) {
            bits[f] ^= 1;
        }
        let ratios: Vec<f32> = bits.iter().map(|&b| b as f32).collect();
        let p = BitParams::default();
        let found = bits::identify(dict, &ratios, p.error_correction_rate, p.valid_bit_id_threshold).unwrap();
        if k <= cap {
            let rotation = reported_rotation(dict, id, rotation);
            prop_assert_eq!(found, Some(bits::Match { id, rotation: rotation as u8 }));
            let (dist, rot) = bits::distance_to_id(dict, &ratios, id, true, p.valid_bit_id_threshold).unwrap();
            prop_assert_eq!((dist as usize, rot as usize), (k, rotation));
        } else {
            prop_assert!(found.is_none_or(|m| m.id != id), "{} errors decoded to {}", k, id);
        }
    }
}
