//! The ray caster: one ray per sub-pixel through the (distorted) camera, the nearest surface of
//! the markers and the structure, shading by a spotlight (with a shadow ray) and downwelling
//! ambient light, and the water between: the underwater image formation model
//! `I = J·e^(−c·d) + B∞·(1 − e^(−c·d))` per colour channel (direct signal attenuated over the
//! range `d`, plus backscatter; Jaffe 1990, "Computer modeling and the design of optimal
//! underwater imaging systems", IEEE JOE 15(2), in the simplified form of Akkaynak & Treibitz
//! 2018, CVPR), with the light's path attenuated the same way.
//!
//! Output is linear RGB radiance (arbitrary units); [`super::sensor`] turns it into an image.

use super::model::{MarkerModel, Surface, V3, facing, plane_t};
use super::noise;
use crate::math;
use crate::pose::{Camera, Pose};
use nalgebra::Matrix3;

/// Linear RGB.
pub type Rgb = [f64; 3];

/// A marker placed in the scene.
#[derive(Debug, Clone)]
pub struct PlacedMarker {
    /// Its geometry.
    pub model: MarkerModel,
    /// Marker frame → camera frame.
    pub pose: Pose,
    /// Fouling coverage, 0 (clean) to 1 (covered).
    pub fouling: f64,
    /// Seed of its fouling pattern.
    pub fouling_seed: u64,
}

/// The structure the markers are fixed to: the plane `z = 0` of its frame, facing `+z`.
#[derive(Debug, Clone)]
pub struct Structure {
    /// Structure frame → camera frame.
    pub pose: Pose,
    /// Mean reflectance.
    pub albedo: Rgb,
    /// Seed of its texture.
    pub texture_seed: u64,
    /// Fouling coverage of the structure around the markers.
    pub fouling: f64,
}

/// The water and the light in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Water {
    /// Beam attenuation coefficient per channel (1/m).
    pub attenuation: Rgb,
    /// Backscatter radiance of an infinitely long line of sight lit by the ambient light.
    pub veil: Rgb,
    /// Downwelling ambient irradiance (colour of the daylight at depth).
    pub ambient: Rgb,
}

/// The vehicle's spotlight.
#[derive(Debug, Clone, PartialEq)]
pub struct Spotlight {
    /// Position in the camera frame (m).
    pub position: [f64; 3],
    /// Unit direction of the beam's axis in the camera frame.
    pub direction: [f64; 3],
    /// Half-angle of the beam (rad); the intensity falls smoothly to 0 there from half of it.
    pub half_angle: f64,
    /// Intensity on the axis (irradiance at 1 m in clear water).
    pub intensity: f64,
    /// Backscatter of a line of sight along the beam, relative to the veil's colour.
    pub backscatter: f64,
}

/// Everything the ray caster needs.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera (intrinsics and distortion).
    pub camera: Camera,
    /// The markers.
    pub markers: Vec<PlacedMarker>,
    /// The structure behind them.
    pub structure: Structure,
    /// The water.
    pub water: Water,
    /// The vehicle's light, if on.
    pub spotlight: Option<Spotlight>,
    /// World up in the camera frame (unit): sediment settles on surfaces facing it.
    pub up: [f64; 3],
}

/// The normalised coordinates `(x/z, y/z)` of the ray through pixel `p`: the exact inverse of
/// [`Camera::distort_normalized`] (Newton's method on the distortion model), not OpenCV's
/// five-step `undistortPoints`, so that rendered geometry and projected truth agree.
pub fn pixel_ray(camera: &Camera, p: [f64; 2]) -> [f64; 2] {
    let x0 = (p[0] - camera.cx()) / camera.fx();
    let y0 = (p[1] - camera.cy()) / camera.fy();
    if camera.distortion().is_zero() {
        return [x0, y0];
    }
    let (mut x, mut y) = (x0, y0);
    for _ in 0..30 {
        let f = |x: f64, y: f64| {
            let q = camera.distort_normalized([x, y]);
            [
                (q[0] - camera.cx()) / camera.fx(),
                (q[1] - camera.cy()) / camera.fy(),
            ]
        };
        let q = f(x, y);
        let (ex, ey) = (q[0] - x0, q[1] - y0);
        if ex.abs() < 1e-14 && ey.abs() < 1e-14 {
            break;
        }
        // Numerical Jacobian (the model is smooth; h is far above rounding at |x| ~ 1).
        let h = 1e-7;
        let qx = f(x + h, y);
        let qy = f(x, y + h);
        let (a, b) = ((qx[0] - q[0]) / h, (qy[0] - q[0]) / h);
        let (c, d) = ((qx[1] - q[1]) / h, (qy[1] - q[1]) / h);
        let det = a * d - b * c;
        if det.abs() < 1e-12 {
            break;
        }
        x -= (d * ex - b * ey) / det;
        y -= (-c * ex + a * ey) / det;
    }
    [x, y]
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn rot(p: &Pose) -> Matrix3<f64> {
    let r = p.rotation;
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

/// A frame's pose prepared for transforming camera rays into it.
struct Frame {
    /// Camera → frame rotation (the pose's transpose).
    rt: Matrix3<f64>,
    /// Frame → camera rotation.
    r: Matrix3<f64>,
    t: V3,
}

impl Frame {
    fn new(p: &Pose) -> Frame {
        let r = rot(p);
        let rt = r.transpose();
        let t = v3(p.tvec);
        Frame { rt, r, t }
    }
    /// A camera-frame ray in this frame.
    fn ray(&self, o_cam: V3, d_cam: V3) -> (V3, V3) {
        (self.rt * (o_cam - self.t), self.rt * d_cam)
    }
}

/// What a camera ray sees first.
enum Seen {
    Marker {
        index: usize,
        hit: super::model::Hit,
    },
    Structure {
        t: f64,
    },
    Water,
}

/// The ray caster's precomputed scene.
pub struct Caster<'a> {
    scene: &'a Scene,
    markers: Vec<Frame>,
    structure: Frame,
    up: V3,
    /// The spotlight and its cone, the cone's cosines once per scene rather than per ray (see
    /// [`Cone`]).
    light: Option<(&'a Spotlight, Cone)>,
}

impl<'a> Caster<'a> {
    /// Prepares `scene`.
    pub fn new(scene: &'a Scene) -> Caster<'a> {
        Caster {
            markers: scene.markers.iter().map(|m| Frame::new(&m.pose)).collect(),
            structure: Frame::new(&scene.structure.pose),
            up: v3(scene.up).normalize(),
            light: scene.spotlight.as_ref().map(|s| (s, Cone::new(s))),
            scene,
        }
    }

    /// The first marker surface or the structure along a camera-frame ray (`d` unit).
    fn trace(&self, o: V3, d: V3, t_max: f64) -> Seen {
        let mut best = Seen::Water;
        let mut best_t = t_max;
        for (index, (f, m)) in self.markers.iter().zip(&self.scene.markers).enumerate() {
            let (om, dm) = f.ray(o, d);
            if let Some(hit) = m.model.intersect(om, dm, 1e-7, best_t) {
                best_t = hit.t;
                best = Seen::Marker { index, hit };
            }
        }
        let (os, ds) = self.structure.ray(o, d);
        if let Some(t) = plane_t(os, ds, 0.0)
            && t > 1e-7
            && t < best_t
            && os.z > 0.0
        {
            best = Seen::Structure { t };
        }
        best
    }

    /// Whether anything of the markers lies between `p` and `q` (camera frame).
    fn occluded(&self, p: V3, q: V3) -> bool {
        let d = q - p;
        let len = d.norm();
        let d = d / len;
        self.markers.iter().zip(&self.scene.markers).any(|(f, m)| {
            let (om, dm) = f.ray(p, d);
            m.model.intersect(om, dm, 1e-6, len - 1e-6).is_some()
        })
    }

    /// The linear RGB radiance arriving at the camera along the unit ray `d`.
    pub fn radiance(&self, d: V3) -> Rgb {
        let w = &self.scene.water;
        let veil = self.veil(d);
        let o = V3::zeros();
        let (t, albedo, normal, ambient_occlusion) = match self.trace(o, d, 1e4) {
            Seen::Water => return veil,
            Seen::Marker { index, hit } => {
                let m = &self.scene.markers[index];
                let f = &self.markers[index];
                let (om, dm) = f.ray(o, d);
                let p_marker = om + dm * hit.t;
                let n_cam = f.r * hit.normal;
                let albedo = marker_albedo(m, hit.surface, p_marker, n_cam, self.up);
                let ao = match hit.surface {
                    Surface::Interior => 0.12,
                    Surface::Exterior => 0.6,
                    _ => 1.0,
                };
                (hit.t, albedo, n_cam, ao)
            }
            Seen::Structure { t } => {
                let (os, ds) = self.structure.ray(o, d);
                let p = os + ds * t;
                let n_cam = facing(self.structure.r * V3::z(), d);
                (t, self.structure_albedo(p), n_cam, 1.0)
            }
        };
        let p = d * t;
        // Irradiance at p: the spotlight (if it reaches p) and the ambient light.
        let mut e = [0.0; 3];
        if let Some((s, cone)) = &self.light {
            let sp = v3(s.position);
            let l = sp - p;
            let dist = l.norm();
            let l = l / dist;
            let cos_i = normal.dot(&l);
            let beam = cone.at(-l);
            if cos_i > 0.0 && beam > 0.0 && !self.occluded(p + normal * 1e-5, sp) {
                for (c, ec) in e.iter_mut().enumerate() {
                    *ec += s.intensity * beam * cos_i / (dist * dist)
                        * math::exp(-w.attenuation[c] * dist);
                }
            }
        }
        let sky = 0.4 + 0.6 * normal.dot(&self.up).max(0.0);
        let mut out = [0.0; 3];
        for c in 0..3 {
            let e_c = e[c] + w.ambient[c] * sky * ambient_occlusion;
            let direct = albedo[c] * e_c / std::f64::consts::PI;
            let trans = math::exp(-w.attenuation[c] * t);
            out[c] = direct * trans + veil[c] * (1.0 - trans);
        }
        out
    }

    /// Backscatter of an infinitely long line of sight along `d`: the ambient veil plus the
    /// spotlight's beam where the line of sight crosses it.
    fn veil(&self, d: V3) -> Rgb {
        let w = &self.scene.water;
        let beam = self
            .light
            .as_ref()
            .map_or(0.0, |(s, cone)| s.backscatter * cone.at(d));
        [
            w.veil[0] * (1.0 + beam),
            w.veil[1] * (1.0 + beam),
            w.veil[2] * (1.0 + beam),
        ]
    }

    fn structure_albedo(&self, p: V3) -> Rgb {
        let s = &self.scene.structure;
        let grain = noise::fractal3(s.texture_seed, p * 8.0);
        let stain = noise::fractal3(s.texture_seed ^ 0x5a5a, p * 1.5);
        let k = 0.55 + 0.9 * grain * (0.6 + 0.4 * stain);
        let base = [s.albedo[0] * k, s.albedo[1] * k, s.albedo[2] * k];
        if s.fouling <= 0.0 {
            return base; // as foul() would, without the noise it would not use
        }
        foul(
            base,
            s.fouling,
            noise::fractal3(s.texture_seed ^ 0xf0, p * 12.0),
            0.0,
        )
    }
}

/// The spotlight's relative intensity by direction: 1 within half the half-angle, falling
/// smoothly to 0 at the half-angle.
struct Cone {
    direction: V3,
    /// Cosines of the half-angle and of half of it.
    c_out: f64,
    c_in: f64,
}

impl Cone {
    fn new(s: &Spotlight) -> Cone {
        Cone {
            direction: v3(s.direction),
            c_out: math::cos(s.half_angle),
            c_in: math::cos(s.half_angle * 0.5),
        }
    }

    /// The intensity in direction `dir` (unit, camera frame).
    fn at(&self, dir: V3) -> f64 {
        let cos = dir.dot(&self.direction);
        let (c_out, c_in) = (self.c_out, self.c_in);
        if cos <= c_out {
            0.0
        } else if cos >= c_in {
            1.0
        } else {
            let t = (cos - c_out) / (c_in - c_out);
            t * t * (3.0 - 2.0 * t)
        }
    }
}

/// Reflectances of the printed / 3D-printed materials.
const WHITE: Rgb = [0.82, 0.82, 0.78];
const BLACK: Rgb = [0.04, 0.04, 0.045];
const ENCLOSURE: Rgb = [0.035, 0.035, 0.04];
/// Sediment and growth.
const FOULING: Rgb = [0.30, 0.30, 0.20];

/// Mixes `base` towards the fouling colour: patches where the noise exceeds what the coverage
/// leaves clean, plus sediment on upward-facing surfaces (`upward` = cosine to world up, ≥ 0).
fn foul(base: Rgb, coverage: f64, noise: f64, upward: f64) -> Rgb {
    if coverage <= 0.0 {
        return base;
    }
    let edge = 0.12;
    let threshold = 1.0 - coverage;
    let patch = ((noise - threshold + edge) / (2.0 * edge)).clamp(0.0, 1.0);
    let sediment = (coverage * 1.5 * upward).min(1.0);
    let a = (patch * 0.9).max(sediment);
    let tone = 0.7 + 0.6 * noise;
    [
        base[0] + (FOULING[0] * tone - base[0]) * a,
        base[1] + (FOULING[1] * tone - base[1]) * a,
        base[2] + (FOULING[2] * tone - base[2]) * a,
    ]
}

fn marker_albedo(m: &PlacedMarker, surface: Surface, p: V3, n_cam: V3, up: V3) -> Rgb {
    let base = match surface {
        Surface::White => WHITE,
        Surface::Black => BLACK,
        Surface::Rim | Surface::Interior | Surface::Exterior => ENCLOSURE,
    };
    // Growth inside a 3D marker's cavity is slower (less light, less flow) and stays dark.
    let coverage = match surface {
        Surface::Interior => m.fouling * 0.4,
        _ => m.fouling,
    };
    // Clean surfaces need no noise (foul() returns them unchanged).
    let fouled = if coverage <= 0.0 {
        base
    } else {
        let n = noise::fractal3(m.fouling_seed, p * 60.0);
        foul(base, coverage, n, n_cam.dot(&up).max(0.0))
    };
    if surface == Surface::Interior {
        // What grows in the dark cavity is dark itself.
        [fouled[0] * 0.4, fouled[1] * 0.4, fouled[2] * 0.4]
    } else {
        fouled
    }
}

/// Renders the scene's linear radiance, `samples × samples` stratified rays per pixel (pixel
/// centres at integer coordinates, OpenCV's convention), row-major RGB.
pub fn render_radiance(scene: &Scene, samples: u32) -> Vec<Rgb> {
    let caster = Caster::new(scene);
    let (w, h) = (scene.width as usize, scene.height as usize);
    let n = samples.max(1);
    let offsets: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64 - 0.5).collect();
    let row = |y: usize| -> Vec<Rgb> {
        (0..w)
            .map(|x| {
                let mut acc = [0.0; 3];
                for &dy in &offsets {
                    for &dx in &offsets {
                        let q = pixel_ray(&scene.camera, [x as f64 + dx, y as f64 + dy]);
                        let d = V3::new(q[0], q[1], 1.0).normalize();
                        let r = caster.radiance(d);
                        for c in 0..3 {
                            acc[c] += r[c];
                        }
                    }
                }
                let k = 1.0 / (n * n) as f64;
                [acc[0] * k, acc[1] * k, acc[2] * k]
            })
            .collect()
    };
    #[cfg(feature = "parallel")]
    let rows: Vec<Vec<Rgb>> = {
        use rayon::prelude::*;
        (0..h).into_par_iter().map(row).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let rows: Vec<Vec<Rgb>> = (0..h).map(row).collect();
    rows.into_iter().flatten().collect()
}

/// Which marker (if any) the ray through pixel `p` meets first, and which of its surfaces: for
/// checking that a marker's corners are not hidden behind another marker's enclosure, and that
/// the truth follows the rendered geometry.
pub fn first_marker_at(scene: &Scene, p: [f64; 2]) -> Option<(usize, Surface)> {
    let caster = Caster::new(scene);
    let q = pixel_ray(&scene.camera, p);
    let d = V3::new(q[0], q[1], 1.0).normalize();
    match caster.trace(V3::zeros(), d, 1e4) {
        Seen::Marker { index, hit } => Some((index, hit.surface)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::Distortion;

    #[test]
    fn pixel_rays_invert_the_distortion() {
        let cam = Camera::new(900.0, 905.0, 640.0, 360.0)
            .unwrap()
            .with_distortion(Distortion::new(&[-0.22, 0.08, 0.001, -0.0015, -0.01]).unwrap());
        for (u, v) in [(0.0, 0.0), (1279.0, 719.0), (640.0, 360.0), (100.0, 650.0)] {
            let q = pixel_ray(&cam, [u, v]);
            let back = cam.distort_normalized(q);
            assert!(
                (back[0] - u).abs() < 1e-9 && (back[1] - v).abs() < 1e-9,
                "{u} {v}: {back:?}"
            );
        }
    }
}
