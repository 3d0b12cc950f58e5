//! Readers and writers: image decoding as OpenCV's `imread` does it ([`decode`]),
//! y4m video ([`y4m`]), OpenCV FileStorage camera and
//! rig files ([`filestorage`]) and annotated pictures ([`annotate`]). The detector's stages never
//! depend on this module; it depends on them only for drawing.

pub mod annotate;
pub mod decode;
pub mod filestorage;
pub mod y4m;
