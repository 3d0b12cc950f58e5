//! What seamark's benchmarks share: where the repository's fixtures are.
//!
//! The benchmarks are a workspace member of their own (`cargo bench -p seamark-benches --bench
//! NAME`), not bench targets of `seamark`: a dev-dependency is built with every test build, and
//! criterion and its dependencies (regex, ciborium, tinytemplate, ...) were compiled into each of
//! the three test builds CI makes (x86-64, aarch64, wasm32-wasip1) without being used there.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// The repository's root directory (this crate is its `benches/` folder).
pub fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// A path under the repository's root, e.g. `repo_file("tests/fixtures/gray/air_1080p_1.png")`.
pub fn repo_file(relative: &str) -> PathBuf {
    repo().join(relative)
}
