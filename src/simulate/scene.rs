//! Random scenes with ground truth: a benchmark set is its seed and its options. Every parameter
//! is drawn from a range (water, light, range, viewing angle, fouling, blur, snow, noise,
//! compression), so a set is diverse by construction rather than one look.

use super::model::{Enclosure, EnclosureShape, MarkerKind, MarkerModel, V3};
use super::render::{
    self, PlacedMarker, Scene, Spotlight, Structure, Water, first_marker_at, pixel_ray,
};
use super::rng::Rng;
use super::sensor::{self, Sensor};
use crate::Error;
use crate::dictionary::PredefinedDictionary;
use crate::math;
use crate::pose::{Camera, Distortion, Pose};
use image::RgbImage;
use nalgebra::Matrix3;
use serde_json::{Value, json};

/// The kinds of marker a set may contain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KindChoice {
    /// Printed markers on the structure.
    Flat,
    /// 3D binary markers.
    Binary3d,
}

impl KindChoice {
    /// Parses `flat` or `3d`.
    pub fn from_name(name: &str) -> Result<KindChoice, Error> {
        match name.trim() {
            "flat" => Ok(KindChoice::Flat),
            "3d" => Ok(KindChoice::Binary3d),
            other => Err(Error::InvalidArgument(format!(
                "unknown marker kind {other:?} (kinds: flat, 3d)"
            ))),
        }
    }
}

/// What a simulated set holds.
#[derive(Debug, Clone)]
pub struct SimulationOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Marker kinds to draw from (at least one).
    pub kinds: Vec<KindChoice>,
    /// The dictionary of every marker.
    pub dictionary: PredefinedDictionary,
    /// Days since deployment of every image; `None`: each image its own, 0–60 days.
    pub days: Option<f64>,
    /// Rays per pixel along each axis (2: four rays per pixel).
    pub samples: u32,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            width: 1280,
            height: 720,
            kinds: vec![KindChoice::Flat, KindChoice::Binary3d],
            dictionary: PredefinedDictionary::Dict4x4_50,
            days: None,
            samples: 2,
        }
    }
}

/// A seeded set of simulated images sharing one camera.
#[derive(Debug, Clone)]
pub struct Simulation {
    seed: u64,
    options: SimulationOptions,
    camera: Camera,
}

/// One simulated image and its ground truth.
#[derive(Debug, Clone)]
pub struct SimulatedImage {
    /// The colour image as the camera records it (before any compression).
    pub image: RgbImage,
    /// JPEG quality the scene asks for (`None`: lossless).
    pub jpeg_quality: Option<u8>,
    /// The ground truth (see [`Simulation::image`]).
    pub truth: Value,
    /// The scene that was rendered.
    pub scene: Scene,
}

/// The rotation by `angle` about `axis` (normalised here): nalgebra's
/// `Rotation3::from_axis_angle`, term for term, with [`math::sin_cos`] in place of the platform's
/// sine and cosine (which differ between C libraries).
fn axis_angle(axis: V3, angle: f64) -> Matrix3<f64> {
    if angle == 0.0 {
        return Matrix3::identity();
    }
    let u = axis.normalize();
    let (ux, uy, uz) = (u.x, u.y, u.z);
    let (sqx, sqy, sqz) = (ux * ux, uy * uy, uz * uz);
    let (sin, cos) = math::sin_cos(angle);
    let one_m_cos = 1.0 - cos;
    Matrix3::new(
        sqx + (1.0 - sqx) * cos,
        ux * uy * one_m_cos - uz * sin,
        ux * uz * one_m_cos + uy * sin,
        ux * uy * one_m_cos + uz * sin,
        sqy + (1.0 - sqy) * cos,
        uy * uz * one_m_cos - ux * sin,
        ux * uz * one_m_cos - uy * sin,
        uy * uz * one_m_cos + ux * sin,
        sqz + (1.0 - sqz) * cos,
    )
}

fn rotation_matrix(r: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
        [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
    ]
}

fn arr(v: V3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rounds for the truth file: millimetres and thousandths are plenty, and short numbers keep
/// the file readable.
fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

impl Simulation {
    /// The set `seed` with `options`.
    pub fn new(seed: u64, options: SimulationOptions) -> Result<Simulation, Error> {
        if options.width < 64
            || options.height < 64
            || options.width > 8192
            || options.height > 8192
        {
            return Err(Error::InvalidArgument(format!(
                "image size {}x{} must be between 64x64 and 8192x8192",
                options.width, options.height
            )));
        }
        if options.kinds.is_empty() {
            return Err(Error::InvalidArgument("no marker kind chosen".into()));
        }
        if let Some(d) = options.days
            && !(d.is_finite() && (0.0..=3650.0).contains(&d))
        {
            return Err(Error::InvalidArgument(format!(
                "days {d} must be between 0 and 3650"
            )));
        }
        let mut rng = Rng::new(seed).fork(0);
        let (w, h) = (options.width as f64, options.height as f64);
        let fx = w * rng.uniform(0.75, 1.05);
        let fy = fx * rng.uniform(0.995, 1.005);
        let cx = w / 2.0 + w * rng.uniform(-0.015, 0.015);
        let cy = h / 2.0 + h * rng.uniform(-0.015, 0.015);
        let dist = [
            rng.uniform(-0.25, 0.05),
            rng.uniform(-0.05, 0.12),
            rng.uniform(-0.002, 0.002),
            rng.uniform(-0.002, 0.002),
            0.0,
        ];
        let camera = Camera::new(fx, fy, cx, cy)?
            .with_distortion(Distortion::new(&dist)?)
            .with_image_size(options.width, options.height);
        Ok(Simulation {
            seed,
            options,
            camera,
        })
    }

    /// The set's camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The options.
    pub fn options(&self) -> &SimulationOptions {
        &self.options
    }

    /// Image `index` of the set: rendered, with its truth: `{"index", "days", "water": {...},
    /// "light": {...}, "sensor": {...}, "markers": [{"dictionary", "id", "kind", "shape",
    /// "side_m", "corners" (OpenCV's order and pixel convention), "range_m", "rvec", "tvec",
    /// "view_angle_deg", "fouling"}]}`.
    pub fn image(&self, index: u64) -> SimulatedImage {
        let mut rng = Rng::new(self.seed).fork(index + 1);
        let sampled = self.sample_scene(&mut rng, index);
        let radiance = render::render_radiance(&sampled.scene, self.options.samples);
        let (w, h) = (sampled.scene.width, sampled.scene.height);
        let image = sensor::expose(radiance, w, h, &sensor_of(&sampled.truth), &mut rng.fork(7));
        SimulatedImage {
            image,
            jpeg_quality: sampled.jpeg_quality,
            truth: sampled.truth,
            scene: sampled.scene,
        }
    }

    fn sample_scene(&self, rng: &mut Rng, index: u64) -> Sampled {
        let o = &self.options;
        let (w, h) = (o.width as f64, o.height as f64);
        let dict = o.dictionary.get();
        // Water: turbidity spreads attenuation and veil over an order of magnitude.
        let turbidity = rng.log_uniform(0.4, 6.0);
        let c_g = 0.03 + turbidity * rng.uniform(0.04, 0.10);
        let attenuation = [
            c_g + rng.uniform(0.25, 0.55),
            c_g,
            c_g * rng.uniform(1.0, 1.5),
        ];
        let veil_level = turbidity * rng.uniform(0.008, 0.04);
        let veil = [
            veil_level * rng.uniform(0.15, 0.4),
            veil_level * rng.uniform(0.7, 1.0),
            veil_level * rng.uniform(0.6, 1.0),
        ];
        let spot_on = rng.chance(0.85);
        let ambient_level = if spot_on {
            rng.uniform(0.0, 0.5)
        } else {
            rng.uniform(0.3, 1.0)
        };
        let ambient = [
            ambient_level * rng.uniform(0.2, 0.5),
            ambient_level * rng.uniform(0.7, 1.0),
            ambient_level * rng.uniform(0.7, 1.0),
        ];
        let water = Water {
            attenuation,
            veil,
            ambient,
        };
        let days = o.days.unwrap_or_else(|| rng.uniform(0.0, 60.0));
        let growth_days = rng.uniform(20.0, 80.0);
        let site_fouling = 1.0 - math::exp(-days / growth_days);
        let blur_sigma = (0.3 + turbidity * rng.uniform(0.03, 0.25)) * (w / 1280.0).max(0.25);
        let sensor = json!({
            "blur_sigma_px": round(blur_sigma, 3),
            "snow_per_mpx": round(turbidity * rng.uniform(0.0, 250.0), 1),
            "exposure": round(rng.uniform(0.6, 1.1), 3),
            "noise_sigma": round(rng.uniform(1.0, 8.0), 2),
        });
        let jpeg_quality = rng.chance(0.5).then(|| 55 + rng.below(41) as u8);
        let spot_params = (
            [
                rng.uniform(-0.4, 0.4),
                rng.uniform(-0.3, 0.1),
                rng.uniform(-0.1, 0.1),
            ],
            rng.uniform(18f64, 40.0).to_radians(),
            rng.uniform(1.5, 4.0),
            rng.uniform(0.5, 3.0),
        );
        let structure_albedo = {
            let g = rng.uniform(0.12, 0.45);
            [g * rng.uniform(0.8, 1.1), g, g * rng.uniform(0.8, 1.05)]
        };
        // Geometry: retried until every marker is inside the image, facing the camera and not
        // hidden behind another marker's enclosure.
        for _attempt in 0..200 {
            let count = 1 + rng.below(3) as usize;
            let range = rng.log_uniform(0.8, 5.0);
            let aim = [rng.uniform(0.2, 0.8) * w, rng.uniform(0.2, 0.8) * h];
            let q = pixel_ray(&self.camera, aim);
            let view = V3::new(q[0], q[1], 1.0).normalize();
            let centre = view * range;
            // The structure's normal: back towards the camera, tilted by up to 65°, smaller tilts
            // more often (the lesser of two uniform draws).
            let tilt = rng
                .uniform(0.0, 65f64.to_radians())
                .min(rng.uniform(0.0, 1.2));
            let tilt_axis_angle = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            let perp = {
                let a = if view.x.abs() < 0.9 { V3::x() } else { V3::y() };
                let p = view.cross(&a).normalize();
                axis_angle(view, tilt_axis_angle) * p
            };
            let normal = axis_angle(perp, tilt) * (-view);
            // Structure frame: z = normal, y = world up (the camera rolls about its axis).
            let roll = rng.uniform(-0.6, 0.6);
            let cam_up = axis_angle(V3::z(), roll) * V3::new(0.0, -1.0, 0.0);
            let y_s = (cam_up - normal * cam_up.dot(&normal)).normalize();
            let x_s = y_s.cross(&normal);
            let r_s = Matrix3::from_columns(&[x_s, y_s, normal]);
            let up_tilt =
                V3::new(rng.uniform(-0.15, 0.15), 1.0, rng.uniform(-0.3, 0.3)).normalize();
            let up = r_s * up_tilt;
            // Markers.
            let mut ids: Vec<usize> = Vec::new();
            let mut placed: Vec<(MarkerModel, V3, f64)> = Vec::new(); // model, offset, roll
            let mut meta: Vec<MarkerMeta> = Vec::new();
            for k in 0..count {
                let kind = o.kinds[rng.below(o.kinds.len() as u64) as usize];
                let (model_kind, side, shape, relief) = match kind {
                    KindChoice::Flat => (MarkerKind::Flat, rng.uniform(0.10, 0.30), None, false),
                    KindChoice::Binary3d => {
                        let shape = EnclosureShape::ALL[rng.below(3) as usize];
                        let relief = rng.chance(0.3);
                        let e = Enclosure {
                            shape,
                            relief_period: relief.then_some(0.02),
                            ..Enclosure::default()
                        };
                        (
                            MarkerKind::Binary3d(e),
                            rng.uniform(0.10, 0.20),
                            Some(shape),
                            relief,
                        )
                    }
                };
                let mut id = rng.below(dict.len() as u64) as usize;
                while ids.contains(&id) {
                    id = (id + 1) % dict.len();
                }
                ids.push(id);
                let bits = dict.marker_bits(id, 0);
                let model = MarkerModel::new(&bits, dict.marker_size(), 1, side, model_kind);
                let offset = if k == 0 {
                    V3::zeros()
                } else {
                    let (prev, poff, _) = &placed[rng.below(placed.len() as u64) as usize];
                    let a = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
                    let gap =
                        prev.footprint_radius() + model.footprint_radius() + rng.uniform(0.03, 0.3);
                    poff + V3::new(math::cos(a) * gap, math::sin(a) * gap, 0.0)
                };
                let too_close = placed.iter().any(|(m, off, _)| {
                    (off - offset).norm() < m.footprint_radius() + model.footprint_radius()
                });
                if too_close {
                    ids.pop();
                    continue;
                }
                let mroll = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
                meta.push(MarkerMeta {
                    id,
                    kind,
                    shape,
                    relief,
                });
                placed.push((model, offset, mroll));
            }
            let standoff0 = placed[0].0.standoff();
            let origin = centre - r_s * V3::new(0.0, 0.0, standoff0);
            let fouling_seed = rng.next_u64();
            let markers: Vec<PlacedMarker> = placed
                .iter()
                .enumerate()
                .map(|(i, (m, off, mroll))| {
                    let r_m = r_s * axis_angle(V3::z(), *mroll);
                    let t_m = origin + r_s * (off + V3::new(0.0, 0.0, m.standoff()));
                    PlacedMarker {
                        model: m.clone(),
                        pose: Pose::from_rotation_tvec(rotation_matrix(&r_m), arr(t_m)),
                        fouling: (site_fouling * rng.uniform(0.7, 1.2)).clamp(0.0, 0.95),
                        fouling_seed: fouling_seed.wrapping_add(i as u64),
                    }
                })
                .collect();
            let spotlight = spot_on.then(|| {
                let pos = V3::new(spot_params.0[0], spot_params.0[1], spot_params.0[2]);
                let jitter = V3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), 0.0);
                let dir = ((centre - pos).normalize() + jitter).normalize();
                Spotlight {
                    position: arr(pos),
                    direction: arr(dir),
                    half_angle: spot_params.1,
                    intensity: spot_params.2,
                    backscatter: spot_params.3,
                }
            });
            let scene = Scene {
                width: o.width,
                height: o.height,
                camera: self.camera.clone(),
                markers,
                structure: Structure {
                    pose: Pose::from_rotation_tvec(rotation_matrix(&r_s), arr(origin)),
                    albedo: structure_albedo,
                    texture_seed: rng.next_u64(),
                    fouling: site_fouling,
                },
                water: water.clone(),
                spotlight,
                up: arr(up),
            };
            let Some(marker_truth) = self.marker_truth(&scene, &meta) else {
                continue;
            };
            let truth = json!({
                "index": index,
                "days": round(days, 2),
                "water": {
                    "turbidity": round(turbidity, 3),
                    "attenuation_per_m": attenuation.map(|v| round(v, 4)),
                    "veil": veil.map(|v| round(v, 5)),
                    "ambient": ambient.map(|v| round(v, 4)),
                },
                "light": scene.spotlight.as_ref().map(|s| json!({
                    "position_m": s.position.map(|v| round(v, 3)),
                    "direction": s.direction.map(|v| round(v, 4)),
                    "half_angle_deg": round(s.half_angle.to_degrees(), 2),
                    "intensity": round(s.intensity, 3),
                })),
                "sensor": sensor,
                "compression": jpeg_quality.map_or(json!("png"), |q| json!({"jpeg_quality": q})),
                "markers": marker_truth,
            });
            return Sampled {
                scene,
                truth,
                jpeg_quality,
                meta,
            };
        }
        // Unreachable in practice (a face-on marker in the middle always fits); keep a scene
        // without markers rather than panic.
        let scene = Scene {
            width: o.width,
            height: o.height,
            camera: self.camera.clone(),
            markers: Vec::new(),
            structure: Structure {
                pose: Pose::from_rotation_tvec(
                    [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
                    [0.0, 0.0, 3.0],
                ),
                albedo: structure_albedo,
                texture_seed: 1,
                fouling: 0.0,
            },
            water,
            spotlight: None,
            up: [0.0, -1.0, 0.0],
        };
        let truth = json!({"index": index, "days": days, "sensor": sensor, "markers": []});
        Sampled {
            scene,
            truth,
            jpeg_quality,
            meta: Vec::new(),
        }
    }

    /// The truth of every marker, or `None` if one of them is not wholly and clearly in view.
    fn marker_truth(&self, scene: &Scene, meta: &[MarkerMeta]) -> Option<Vec<Value>> {
        (0..scene.markers.len())
            .map(|i| self.marker_truth_one(scene, i, &meta[i]))
            .collect()
    }

    /// The truth of marker `i`, or `None` if it is not wholly and clearly in view: a corner
    /// behind the camera or within 4 px of the border, its face turned more than ~70° away,
    /// another marker in front of its corners or centre, or under 3 px per module.
    fn marker_truth_one(&self, scene: &Scene, i: usize, meta: &MarkerMeta) -> Option<Value> {
        let (w, h) = (scene.width as f64, scene.height as f64);
        let m = &scene.markers[i];
        let cam: Vec<[f64; 3]> = m
            .model
            .corners()
            .iter()
            .map(|c| m.pose.transform(arr(*c)))
            .collect();
        if cam.iter().any(|p| p[2] < 0.2) {
            return None;
        }
        let px: Vec<[f64; 2]> = cam
            .iter()
            .map(|p| self.camera.project_camera_point(*p))
            .collect();
        let margin = 4.0;
        if px.iter().any(|p| {
            p[0] < margin || p[1] < margin || p[0] > w - 1.0 - margin || p[1] > h - 1.0 - margin
        }) {
            return None;
        }
        // Facing the camera: the face's normal against the line of sight to its centre.
        let r = m.pose.rotation;
        let n = V3::new(r[0][2], r[1][2], r[2][2]);
        let t = V3::new(m.pose.tvec[0], m.pose.tvec[1], m.pose.tvec[2]);
        let cos_view = n.dot(&(-t).normalize());
        if cos_view < 0.35 {
            return None;
        }
        // Nothing else in front of its corners (just inside them) or its centre.
        let centre = self.camera.project_camera_point(m.pose.tvec);
        let mut probes = vec![centre];
        probes.extend(px.iter().map(|p| {
            [
                p[0] + (centre[0] - p[0]) * 0.03,
                p[1] + (centre[1] - p[1]) * 0.03,
            ]
        }));
        if probes
            .iter()
            .any(|p| first_marker_at(scene, *p).map(|h| h.0) != Some(i))
        {
            return None;
        }
        // At least 3 px per module: smaller markers are not a fair question.
        let side_px = (0..4)
            .map(|k| {
                let (a, b) = (px[k], px[(k + 1) % 4]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        if side_px < 3.0 * scene_dict_cells(self.options.dictionary) as f64 {
            return None;
        }
        Some(json!({
            "dictionary": self.options.dictionary.name(),
            "id": meta.id,
            "kind": match meta.kind { KindChoice::Flat => "flat", KindChoice::Binary3d => "3d" },
            "shape": meta.shape.map(|s| s.name()),
            "relief": meta.relief,
            "side_m": round(m.model.side, 4),
            "corners": px.iter().map(|p| [round(p[0], 3), round(p[1], 3)]).collect::<Vec<_>>(),
            "range_m": round(m.pose.distance(), 4),
            "view_angle_deg": round(math::acos(cos_view.clamp(-1.0, 1.0)).to_degrees(), 2),
            "rvec": m.pose.rvec.map(|v| round(v, 6)),
            "tvec": m.pose.tvec.map(|v| round(v, 6)),
            "fouling": round(m.fouling, 3),
        }))
    }

    /// Clip `index` of the set: `frames` frames (at least 2) along a vehicle path that
    /// approaches the scene of image `index` from its first view to about half the range,
    /// swaying sideways and up and down while it keeps the scene in view; the light moves with
    /// the vehicle. Per frame the truth lists the markers wholly in view (as for images).
    pub fn clip(&self, index: u64, frames: u32) -> SimulatedClip {
        let mut rng = Rng::new(self.seed).fork(index + 1);
        let sampled = self.sample_scene(&mut rng, index);
        let base = sampled.scene;
        let sensor = sensor_of(&sampled.truth);
        let target = base
            .markers
            .first()
            .map_or(V3::new(0.0, 0.0, 3.0), |m| V3::from(m.pose.tvec));
        let frames = frames.max(2);
        let mut path = rng.fork(3);
        let (ax, ay) = (path.uniform(0.05, 0.25), path.uniform(0.03, 0.15));
        let (fx, fy) = (path.uniform(0.5, 1.5), path.uniform(0.5, 1.5));
        let (px, py) = (path.uniform(0.0, 6.3), path.uniform(0.0, 6.3));
        let approach = path.uniform(0.3, 0.6);
        let mut out = Vec::new();
        let mut truth_frames = Vec::new();
        for f in 0..frames {
            let s = f as f64 / (frames - 1) as f64;
            let tau = std::f64::consts::TAU;
            let sway = |a: f64, fr: f64, ph: f64| a * target.norm() * math::sin(tau * fr * s + ph);
            let centre =
                target * (approach * s) + V3::x() * sway(ax, fx, px) + V3::y() * sway(ay, fy, py);
            // Look at the target, keeping the first view's up (−y).
            let fwd = (target - centre).normalize();
            let right = V3::new(0.0, -1.0, 0.0).cross(&fwd).normalize() * -1.0;
            let down = fwd.cross(&right);
            let r_f = Matrix3::from_columns(&[right, down, fwd]); // camera f → camera 0
            let to_f = |p: &Pose| {
                let r0 = Matrix3::from_row_slice(&p.rotation.concat());
                let r = r_f.transpose() * r0;
                let t = r_f.transpose() * (V3::from(p.tvec) - centre);
                Pose::from_rotation_tvec(rotation_matrix(&r), arr(t))
            };
            let mut scene = base.clone();
            for m in &mut scene.markers {
                m.pose = to_f(&m.pose);
            }
            scene.structure.pose = to_f(&base.structure.pose);
            scene.up = arr(r_f.transpose() * V3::from(base.up));
            let markers: Vec<Value> = (0..scene.markers.len())
                .filter_map(|i| self.marker_truth_one(&scene, i, &sampled.meta[i]))
                .collect();
            let radiance = render::render_radiance(&scene, self.options.samples);
            let image = sensor::expose(
                radiance,
                scene.width,
                scene.height,
                &sensor,
                &mut rng.fork(100 + u64::from(f)),
            );
            out.push(image);
            truth_frames.push(json!({"frame": f, "markers": markers}));
        }
        let mut truth = sampled.truth;
        truth["markers"] = json!(null);
        truth["compression"] = json!("y4m");
        truth["frames"] = json!(truth_frames);
        SimulatedClip { frames: out, truth }
    }
}

/// A simulated clip: frames and truth (see [`Simulation::clip`]).
#[derive(Debug, Clone)]
pub struct SimulatedClip {
    /// The frames as the camera records them.
    pub frames: Vec<RgbImage>,
    /// The scene's truth, with `frames: [{"frame", "markers": [...]}]`.
    pub truth: Value,
}

/// Identity of a sampled marker, for its truth record.
#[derive(Debug, Clone, Copy)]
struct MarkerMeta {
    id: usize,
    kind: KindChoice,
    shape: Option<EnclosureShape>,
    relief: bool,
}

/// A sampled scene with its truth and how it is to be compressed.
struct Sampled {
    scene: Scene,
    truth: Value,
    jpeg_quality: Option<u8>,
    meta: Vec<MarkerMeta>,
}

fn sensor_of(truth: &Value) -> Sensor {
    let s = &truth["sensor"];
    Sensor {
        blur_sigma: s["blur_sigma_px"].as_f64().unwrap_or(0.0),
        snow_per_mpx: s["snow_per_mpx"].as_f64().unwrap_or(0.0),
        exposure: s["exposure"].as_f64().unwrap_or(1.0),
        noise_sigma: s["noise_sigma"].as_f64().unwrap_or(0.0),
    }
}

fn scene_dict_cells(d: PredefinedDictionary) -> usize {
    d.get().marker_size() + 2
}

/// The camera as an OpenCV `FileStorage` YAML file (`camera_matrix`, `distortion_coefficients`,
/// `image_width`, `image_height`), the format `seamark detect --camera` reads.
pub fn camera_file_yaml(camera: &Camera, width: u32, height: u32) -> String {
    let k = camera.matrix();
    let d = camera.distortion().coefficients();
    let num = |v: f64| format!("{v:e}");
    let kd: Vec<String> = k.iter().flatten().map(|v| num(*v)).collect();
    let dd: Vec<String> = d.iter().map(|v| num(*v)).collect();
    format!(
        "%YAML:1.0\n---\nimage_width: {width}\nimage_height: {height}\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: {}\n   dt: d\n   data: [ {} ]\n",
        kd.join(", "),
        dd.len(),
        dd.join(", ")
    )
}
