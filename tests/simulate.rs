//! The scene simulator: rendered markers decode to their ids at the truth's corners, the truth
//! follows the rendered geometry under any pose, sets are deterministic per seed, and the camera
//! file reads back.

use crate::common;

use image::{GrayImage, RgbImage};
use proptest::prelude::*;
use seamark::pose::{Camera, Distortion, Pose, parse_camera_file};
use seamark::simulate::model::Surface;
use seamark::simulate::render::first_marker_at;
use seamark::simulate::rng::Rng;
use seamark::simulate::{
    Enclosure, EnclosureShape, KindChoice, MarkerKind, MarkerModel, PlacedMarker, Scene, Sensor,
    Simulation, SimulationOptions, Spotlight, Structure, Water, camera_file_yaml, render_radiance,
};
use seamark::{Detector, DetectorParameters, PredefinedDictionary};

/// A marker facing the camera squarely at `distance`, rotated in-plane by `roll`.
fn face_on(distance: f64, roll: f64) -> Pose {
    let (c, s) = (roll.cos(), roll.sin());
    // Marker x → camera x, marker y (up) → camera −y, marker z (out of the face) → camera −z,
    // then the in-plane roll.
    let r = [[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]];
    Pose::from_rotation_tvec(r, [0.0, 0.0, distance])
}

fn clear_scene(camera: Camera, marker: PlacedMarker, spot: bool) -> Scene {
    let standoff = marker.model.standoff();
    let mut structure_pose = marker.pose;
    structure_pose.tvec[2] += standoff;
    Scene {
        width: 640,
        height: 480,
        camera,
        markers: vec![marker],
        structure: Structure {
            pose: structure_pose,
            albedo: [0.3, 0.3, 0.3],
            texture_seed: 3,
            fouling: 0.0,
        },
        water: Water {
            attenuation: [0.01, 0.01, 0.01],
            veil: [0.0, 0.0, 0.0],
            ambient: [1.0, 1.0, 1.0],
        },
        spotlight: spot.then_some(Spotlight {
            position: [0.05, -0.05, 0.0],
            direction: [0.0, 0.0, 1.0],
            half_angle: 0.8,
            intensity: 2.0,
            backscatter: 0.0,
        }),
        up: [0.0, -1.0, 0.0],
    }
}

fn camera() -> Camera {
    Camera::new(700.0, 700.0, 319.5, 239.5).unwrap()
}

fn render(scene: &Scene) -> RgbImage {
    let sensor = Sensor {
        blur_sigma: 0.0,
        snow_per_mpx: 0.0,
        exposure: 1.0,
        noise_sigma: 0.0,
    };
    let rad = render_radiance(scene, 2);
    seamark::simulate::sensor::expose(rad, scene.width, scene.height, &sensor, &mut Rng::new(1))
}

fn truth_corners(scene: &Scene, m: &PlacedMarker) -> Vec<[f64; 2]> {
    m.model
        .corners()
        .iter()
        .map(|c| {
            scene
                .camera
                .project_camera_point(m.pose.transform([c.x, c.y, c.z]))
        })
        .collect()
}

/// Detects with `params` in the rendered `img` and returns the worst corner error against the
/// truth, or panics if the marker is not found exactly once with its id.
fn detect_and_compare(
    scene: &Scene,
    img: &GrayImage,
    id: usize,
    params: DetectorParameters,
) -> f64 {
    let dict = PredefinedDictionary::Dict4x4_50.get();
    let det = Detector::new(dict, params).unwrap().detect(img).unwrap();
    let ids: Vec<usize> = det.markers.iter().map(|m| m.id as usize).collect();
    assert_eq!(ids, vec![id], "markers found");
    let truth = truth_corners(scene, &scene.markers[0]);
    det.markers[0]
        .corners
        .iter()
        .zip(&truth)
        .map(|(g, t)| ((g[0] as f64 - t[0]).powi(2) + (g[1] as f64 - t[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

fn marker(id: usize, side: f64, kind: MarkerKind, pose: Pose) -> PlacedMarker {
    let dict = PredefinedDictionary::Dict4x4_50.get();
    PlacedMarker {
        model: MarkerModel::new(&dict.marker_bits(id, 0), dict.marker_size(), 1, side, kind),
        pose,
        fouling: 0.0,
        fouling_seed: 0,
    }
}

#[test]
fn face_on_flat_marker_decodes_at_the_truth_corners() {
    for (id, roll) in [(7, 0.0), (23, 0.4), (42, -2.0)] {
        let scene = clear_scene(
            camera(),
            marker(id, 0.2, MarkerKind::Flat, face_on(1.0, roll)),
            false,
        );
        let params = DetectorParameters {
            corner_refinement_method: seamark::CornerRefineMethod::Subpix,
            ..Default::default()
        };
        let img = common::gray_of_rgb(&render(&scene));
        let err = detect_and_compare(&scene, &img, id, params);
        assert!(err < 0.5, "id {id} roll {roll}: corner error {err} px");
    }
}

#[test]
fn face_on_3d_marker_decodes_as_an_inverted_marker() {
    for shape in EnclosureShape::ALL {
        let kind = MarkerKind::Binary3d(Enclosure {
            shape,
            ..Enclosure::default()
        });
        let scene = clear_scene(camera(), marker(11, 0.1, kind, face_on(0.6, 0.3)), true);
        // A 3D marker is white on dark: OpenCV's normal detection does not see it …
        let img = common::gray_of_rgb(&render(&scene));
        let dict = PredefinedDictionary::Dict4x4_50.get();
        let normal = Detector::new(dict, DetectorParameters::default()).unwrap();
        assert!(normal.detect(&img).unwrap().markers.is_empty(), "{shape:?}");
        // … the inverted detection does, at the truth's corners.
        let params = DetectorParameters {
            detect_inverted_marker: true,
            corner_refinement_method: seamark::CornerRefineMethod::Subpix,
            ..Default::default()
        };
        let err = detect_and_compare(&scene, &img, 11, params);
        assert!(err < 0.5, "{shape:?}: corner error {err} px");
    }
}

#[test]
fn oblique_3d_marker_shows_parallax_and_shadow() {
    // Seen from 45° to the side, the back wall seen through a hole is displaced by the depth
    // (10 cm · tan 45° ≈ the hole's own width several times): the pixel at a hole's centre shows
    // a side wall or the plate's shadowed back wall, much darker than the plate.
    let a = 45f64.to_radians();
    let (c, s) = (a.cos(), a.sin());
    // Rotate the face-on pose about the marker's y axis.
    let r = [[c, 0.0, s], [0.0, -1.0, 0.0], [s, 0.0, -c]];
    let pose = Pose::from_rotation_tvec(r, [0.0, 0.0, 0.7]);
    let kind = MarkerKind::Binary3d(Enclosure::default());
    let scene = clear_scene(camera(), marker(11, 0.1, kind, pose), true);
    let img = common::gray_of_rgb(&render(&scene));
    let m = &scene.markers[0];
    // The plate's corner region (border: material) is bright, the enclosure's inside dark.
    let border = scene
        .camera
        .project_camera_point(m.pose.transform([-0.045, 0.045, 0.0]));
    let gap = scene
        .camera
        .project_camera_point(m.pose.transform([0.0555, 0.0, 0.0]));
    let at = |p: [f64; 2]| img.get_pixel(p[0].round() as u32, p[1].round() as u32)[0];
    assert!(at(border) > 150, "plate {}", at(border));
    assert!(at(gap) < 60, "gap {}", at(gap));
    assert_eq!(
        first_marker_at(&scene, gap).map(|h| h.1),
        Some(Surface::Interior)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Under any pose and the distorted camera, the ray through a truth corner, nudged towards
    /// the marker's centre, meets the marker's black border, and nudged outwards misses it
    /// (quiet zone): the truth is where the renderer puts the marker.
    #[test]
    fn truth_corners_follow_the_rendered_geometry(
        rx in -0.9f64..0.9, ry in -0.9f64..0.9, rz in -3.1f64..3.1,
        tx in -0.3f64..0.3, ty in -0.2f64..0.2, tz in 0.8f64..3.0,
    ) {
        let cam = Camera::new(650.0, 652.0, 321.0, 238.0).unwrap()
            .with_distortion(Distortion::new(&[-0.2, 0.05, 0.001, -0.001, 0.0]).unwrap());
        let tilt = Pose::from_rvec_tvec([rx, ry, 0.0], [0.0, 0.0, 0.0]).rotation;
        let base = face_on(tz, rz);
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| base.rotation[i][k] * tilt[k][j]).sum())
        });
        let pose = Pose::from_rotation_tvec(r, [tx, ty, tz]);
        let scene = clear_scene(cam, marker(5, 0.2, MarkerKind::Flat, pose), false);
        let corners = truth_corners(&scene, &scene.markers[0]);
        let centre = scene.camera.project_camera_point(pose.tvec);
        for c in &corners {
            let toward = [c[0] + (centre[0] - c[0]) * 0.02, c[1] + (centre[1] - c[1]) * 0.02];
            prop_assert_eq!(first_marker_at(&scene, toward), Some((0, Surface::Black)));
            // One cell outside the border lies the white quiet zone (side/6 wide): a little
            // beyond the corner along the diagonal is inside it.
            let away = [c[0] - (centre[0] - c[0]) * 0.05, c[1] - (centre[1] - c[1]) * 0.05];
            prop_assert_eq!(first_marker_at(&scene, away), Some((0, Surface::White)));
        }
    }
}

fn small_options() -> SimulationOptions {
    SimulationOptions {
        width: 320,
        height: 240,
        samples: 1,
        ..SimulationOptions::default()
    }
}

#[test]
fn sets_are_deterministic_per_seed_and_their_truth_is_in_view() {
    let a = Simulation::new(11, small_options()).unwrap();
    let b = Simulation::new(11, small_options()).unwrap();
    let c = Simulation::new(12, small_options()).unwrap();
    let (ia, ib, ic) = (a.image(2), b.image(2), c.image(2));
    assert_eq!(ia.image.as_raw(), ib.image.as_raw());
    assert_eq!(ia.truth, ib.truth);
    assert_ne!(ia.image.as_raw(), ic.image.as_raw());
    assert_ne!(a.image(3).image.as_raw(), ia.image.as_raw());
    let mut kinds = std::collections::BTreeSet::new();
    for i in 0..6 {
        let t = a.image(i).truth;
        let markers = t["markers"].as_array().unwrap();
        assert!(!markers.is_empty(), "image {i}: {t}");
        for m in markers {
            kinds.insert(m["kind"].as_str().unwrap().to_string());
            for p in m["corners"].as_array().unwrap() {
                let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                assert!(
                    (0.0..319.0).contains(&x) && (0.0..239.0).contains(&y),
                    "{p}"
                );
            }
            let r = m["range_m"].as_f64().unwrap();
            assert!((0.5..6.5).contains(&r), "range {r}");
        }
    }
    assert_eq!(kinds.len(), 2, "both kinds in six images: {kinds:?}");
}

#[test]
fn options_are_checked() {
    let bad = SimulationOptions {
        width: 10,
        ..SimulationOptions::default()
    };
    assert!(Simulation::new(1, bad).is_err());
    let none = SimulationOptions {
        kinds: vec![],
        ..SimulationOptions::default()
    };
    assert!(Simulation::new(1, none).is_err());
    assert!(KindChoice::from_name("3d").is_ok() && KindChoice::from_name("cube").is_err());
}

#[test]
fn camera_file_reads_back() {
    let sim = Simulation::new(4, small_options()).unwrap();
    let cam = sim.camera();
    let text = camera_file_yaml(cam, 320, 240);
    let back = parse_camera_file(&text, "camera.yml").unwrap();
    assert_eq!(back.matrix(), cam.matrix());
    assert_eq!(
        back.distortion().coefficients(),
        cam.distortion().coefficients()
    );
    assert_eq!(back.image_size(), Some((320, 240)));
}
