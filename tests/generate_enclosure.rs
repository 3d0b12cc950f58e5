//! The 3D binary marker's meshes (`seamark::generate::enclosure`) through their STL file: closed
//! 2-manifold solids with outward normals and the requested dimensions, for every shape and
//! pattern; and the round trip: the plate seen from the front, in front of its dark enclosure,
//! decodes as its id (normal detection would see nothing: the marker is inverted).

use crate::common;

use seamark::generate::mesh::{check_solid, parse_stl_binary, stl_binary, threemf_model};
use seamark::generate::preview::{View, render};
use seamark::generate::{BackPattern, EnclosureShape, EnclosureSpec, enclosure};
use seamark::{Detector, DetectorParameters, Method, PredefinedDictionary, Select};

const SHAPES: [EnclosureShape; 3] = [
    EnclosureShape::Square,
    EnclosureShape::Circle,
    EnclosureShape::Hexagon,
];

/// The outer half-widths the spec asks for: the inner cross-section clears the plate's corners by
/// the clearance, the wall adds its thickness along every side's normal.
fn expected_half_widths(spec: &EnclosureSpec) -> (f64, f64) {
    let h = spec.pattern_side / 2.0;
    match spec.shape {
        EnclosureShape::Square => {
            let a = h + spec.clearance + spec.wall;
            (a, a)
        }
        EnclosureShape::Circle => {
            let r = (h * 2f64.sqrt() + spec.clearance + spec.wall)
                / (std::f64::consts::PI / 96.0).cos();
            (r, r)
        }
        EnclosureShape::Hexagon => {
            let a = h * (3f64.sqrt() + 1.0) / 2.0 + spec.clearance + spec.wall;
            (a / (std::f64::consts::PI / 6.0).cos(), a)
        }
    }
}

/// Every coordinate of two boxes within 0.01 mm.
fn within_0_01(a: &[[f64; 3]; 2], b: &[[f64; 3]; 2]) -> bool {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .all(|(x, y)| (x - y).abs() <= 0.01)
}

#[test]
fn meshes_are_closed_outward_solids_of_the_requested_size() {
    let dict = PredefinedDictionary::Dict4x4_50.get();
    for shape in SHAPES {
        for (pattern, mount_holes) in [
            (BackPattern::None, false),
            (BackPattern::Triangles, false),
            (BackPattern::None, true),
            (BackPattern::Triangles, true),
        ] {
            for (side, depth, clearance, wall, plate) in
                [(100.0, 100.0, 10.0, 3.0, 1.0), (60.0, 45.5, 7.25, 2.0, 1.5)]
            {
                let spec = EnclosureSpec {
                    shape,
                    pattern,
                    pattern_side: side,
                    depth,
                    clearance,
                    wall,
                    plate,
                    mount_holes,
                    ..EnclosureSpec::paper_defaults(13)
                };
                let e = enclosure(dict, &spec).unwrap();
                let what = format!("{shape:?} {pattern:?} holes {mount_holes} {side} mm");
                // The whole STL: every edge used once each way, positive volume.
                let stl = stl_binary(&e.objects, "test");
                let faces = parse_stl_binary(&stl).unwrap();
                let all = check_solid(faces.iter().copied())
                    .unwrap_or_else(|err| panic!("{what}: {err}"));
                let (rx, ry) = expected_half_widths(&spec);
                let height = wall + depth + plate;
                let want = [[-rx, -ry, 0.0], [rx, ry, height]];
                assert!(
                    within_0_01(&all.bbox, &want),
                    "{what}: bbox {:?}, want {want:?}",
                    all.bbox
                );
                // Each object alone: the plate is `side × side × plate` at the rim.
                let plate_stats = check_solid(e.objects[0].faces()).unwrap();
                let h = side / 2.0;
                let want = [[-h, -h, height - plate], [h, h, height]];
                assert!(
                    within_0_01(&plate_stats.bbox, &want),
                    "{what}: plate {:?}",
                    plate_stats.bbox
                );
                let body = check_solid(e.objects[1].faces()).unwrap();
                // The cup alone holds at least its back wall's and side walls' volume.
                assert!(
                    body.volume > (2.0 * rx) * (2.0 * ry) * wall * 0.5,
                    "{what}: {}",
                    body.volume
                );
                assert!(
                    plate_stats.volume < side * side * plate,
                    "{what}: the plate has holes"
                );
                assert!((all.volume - body.volume - plate_stats.volume).abs() < 1e-6 * all.volume);
                // The 3MF model lists both objects with all their triangles.
                let model = threemf_model(&e.objects);
                assert_eq!(model.matches("<object ").count(), 2);
                assert_eq!(model.matches("<triangle ").count(), all.triangles);
            }
        }
    }
}

fn decode_front(e: &seamark::generate::Enclosure, dict: &seamark::Dictionary) -> Vec<u32> {
    // Plate white-ish, enclosure dark, outside mid-grey: straight from the front, 3 px/mm.
    let img = render(&e.objects, &[230, 40], 128, View::FRONT, 3.0, 15.0);
    let params = DetectorParameters {
        detect_inverted_marker: true,
        ..Default::default()
    };
    Detector::new(dict, params)
        .unwrap()
        .detect(&img)
        .unwrap()
        .markers
        .iter()
        .map(|m| m.id)
        .collect()
}

#[test]
fn the_plate_seen_from_the_front_decodes_as_its_id() {
    // Every id of DICT_4X4_50 in the square enclosure (islands of every kind), every shape with
    // the relief for a few, and one id of each marker size.
    let d4 = PredefinedDictionary::Dict4x4_50.get();
    let mut bridged = 0;
    for id in 0..d4.len() {
        let e = enclosure(d4, &EnclosureSpec::paper_defaults(id)).unwrap();
        bridged += e.islands;
        assert_eq!(decode_front(&e, d4), vec![id as u32], "DICT_4X4_50 id {id}");
    }
    assert!(
        bridged > 0,
        "no island among 50 markers: the rib code went untested"
    );
    for shape in SHAPES {
        for id in [0, 17, 49] {
            let spec = EnclosureSpec {
                shape,
                pattern: BackPattern::Triangles,
                mount_holes: true,
                ..EnclosureSpec::paper_defaults(id)
            };
            let e = enclosure(d4, &spec).unwrap();
            assert_eq!(decode_front(&e, d4), vec![id as u32], "{shape:?} id {id}");
        }
    }
    for d in [
        PredefinedDictionary::Dict5x5_100,
        PredefinedDictionary::Dict6x6_250,
        PredefinedDictionary::Dict7x7_1000,
        PredefinedDictionary::ArucoOriginal,
        PredefinedDictionary::AprilTag36h11,
    ] {
        let dict = d.get();
        let id = dict.len() / 3;
        let spec = EnclosureSpec {
            shape: EnclosureShape::Hexagon,
            ..EnclosureSpec::paper_defaults(id)
        };
        let e = enclosure(dict, &spec).unwrap();
        assert_eq!(decode_front(&e, dict), vec![id as u32], "{d} id {id}");
    }
}

/// The generated plate (its ribs and corner fills included) rendered by the scene simulator in
/// its enclosure, with the relief, in turbid water, face-on and 20° and 40° from the side: the
/// underwater method (both polarities, every threshold) decodes it as its id at every angle, and
/// OpenCV's default inverted detection face-on. (Obliquely the default detection can lose it:
/// at 20° the square and hexagonal enclosures show the lit relief through the side gap, which
/// breaks the dark ring around the plate — measured when this test was written.)
#[test]
fn the_plate_rendered_by_the_simulator_in_water_at_an_angle_decodes_as_its_id() {
    use seamark::pose::{Camera, Pose};
    use seamark::simulate::rng::Rng;
    use seamark::simulate::{
        Enclosure, MarkerKind, MarkerModel, PlacedMarker, Scene, Sensor, Spotlight, Structure,
        Water, render_radiance,
    };
    let dict = PredefinedDictionary::Dict4x4_50.get();
    let gray = common::gray_of_rgb;
    // Id 0 has an island (bridged); id 17 none. Emulated suites (SEAMARK_TEST_STRIDE) take every
    // N-th view, at most every third: four views, so that id 17 and an oblique view stay in.
    let views: Vec<(EnclosureShape, usize, f64)> = SHAPES
        .iter()
        .flat_map(|&shape| {
            [(0, 0.0), (0, 20.0), (0, 40.0), (17, 20.0)].map(|(id, angle)| (shape, id, angle))
        })
        .collect();
    let stride = common::stride().min(3);
    let mut rendered = 0;
    for &(shape, id, angle) in views.iter().step_by(stride) {
        rendered += 1;
        {
            let spec = EnclosureSpec {
                shape,
                pattern: BackPattern::Triangles,
                ..EnclosureSpec::paper_defaults(id)
            };
            let e = enclosure(dict, &spec).unwrap();
            let kind = MarkerKind::Binary3d(Enclosure {
                shape: match shape {
                    EnclosureShape::Square => seamark::simulate::EnclosureShape::Square,
                    EnclosureShape::Circle => seamark::simulate::EnclosureShape::Circle,
                    EnclosureShape::Hexagon => seamark::simulate::EnclosureShape::Hexagon,
                },
                clearance: spec.clearance / 1000.0,
                depth: spec.depth / 1000.0,
                wall: spec.wall / 1000.0,
                relief_period: Some(0.02),
            });
            let model = MarkerModel::from_modules(
                e.plate_mask.clone(),
                e.mask_side,
                spec.pattern_side / 1000.0,
                kind,
            );
            // About the marker's vertical axis, 0.5 m away.
            let (c, s) = (angle.to_radians().cos(), angle.to_radians().sin());
            let r = [[c, 0.0, s], [0.0, -1.0, 0.0], [s, 0.0, -c]];
            let pose = Pose::from_rotation_tvec(r, [0.0, 0.0, 0.5]);
            let standoff = model.standoff();
            let mut structure_pose = pose;
            structure_pose.tvec[2] += standoff;
            let scene = Scene {
                width: 640,
                height: 480,
                camera: Camera::new(700.0, 700.0, 319.5, 239.5).unwrap(),
                markers: vec![PlacedMarker {
                    model,
                    pose,
                    fouling: 0.0,
                    fouling_seed: 0,
                }],
                structure: Structure {
                    pose: structure_pose,
                    albedo: [0.3, 0.3, 0.3],
                    texture_seed: 3,
                    fouling: 0.0,
                },
                water: Water {
                    attenuation: [0.4, 0.2, 0.3],
                    veil: [0.05, 0.12, 0.1],
                    ambient: [0.6, 0.9, 0.8],
                },
                spotlight: Some(Spotlight {
                    position: [0.05, -0.05, 0.0],
                    direction: [0.0, 0.0, 1.0],
                    half_angle: 0.8,
                    intensity: 2.0,
                    backscatter: 0.1,
                }),
                up: [0.0, -1.0, 0.0],
            };
            let sensor = Sensor {
                blur_sigma: 0.5,
                snow_per_mpx: 0.0,
                exposure: 1.0,
                noise_sigma: 2.0,
            };
            let rgb = seamark::simulate::sensor::expose(
                render_radiance(&scene, 2),
                scene.width,
                scene.height,
                &sensor,
                &mut Rng::new(id as u64),
            );
            let img = gray(&rgb);
            let ids = |d: Detector| -> Vec<u32> {
                d.detect(&img)
                    .unwrap()
                    .markers
                    .iter()
                    .map(|m| m.id)
                    .collect()
            };
            let underwater = Detector::new(dict, DetectorParameters::default())
                .unwrap()
                .with_method(Method::Underwater, Select::First);
            assert_eq!(
                ids(underwater),
                vec![id as u32],
                "{shape:?} id {id} at {angle}°"
            );
            if angle == 0.0 {
                let params = DetectorParameters {
                    detect_inverted_marker: true,
                    ..Default::default()
                };
                let inverted = Detector::new(dict, params).unwrap();
                assert_eq!(ids(inverted), vec![id as u32], "{shape:?} id {id} face-on");
            }
        }
    }
    assert!(rendered >= 12 / stride, "{rendered} views");
}
