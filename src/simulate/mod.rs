//! Underwater scene simulator with ground truth: the seed paper validated its 3D binary marker on
//! renders before the sea trials; this module makes such renders, deterministic per seed, for
//! tests and benchmarks.
//!
//! - [`model`]: marker geometry (flat printed markers; 3D binary markers as geometry: the plate
//!   with its holes, the enclosure's walls and back wall, optional relief).
//! - [`render`]: the ray caster: distorted camera, nearest surface, spotlight with shadows,
//!   ambient light, fouling, attenuation and backscatter.
//! - [`sensor`]: forward-scatter blur, marine snow, exposure, noise, quantisation.
//! - [`scene`]: random scenes from a seed and options, their truth, the set's camera file.
//! - [`rng`], [`noise`]: the deterministic random numbers and textures.
//!
//! The simulator depends on the detector's data types (dictionaries, camera model, poses),
//! never the reverse.

pub mod model;
pub mod noise;
pub mod render;
pub mod rng;
pub mod scene;
pub mod sensor;

pub use model::{Enclosure, EnclosureShape, MarkerKind, MarkerModel};
pub use render::{PlacedMarker, Scene, Spotlight, Structure, Water, render_radiance};
pub use scene::{
    KindChoice, SimulatedClip, SimulatedImage, Simulation, SimulationOptions, camera_file_yaml,
};
pub use sensor::Sensor;
