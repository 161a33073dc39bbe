//! glTF helpers: the third-party assets of `scripts/fetch-test-assets.sh` (absent on a fresh
//! checkout, so each test skips), the base64 that inlines a buffer into a file written here, and
//! loading and looking at a standalone glTF scene.

use std::path::{Path, PathBuf};

use glint::color::Color;
use glint::math::{Ray, Vec3};
use glint::scene::Scene;

/// Where `scripts/fetch-test-assets.sh` puts the third-party assets.
pub fn external() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/assets-external")
}

/// The asset file or folder `rel` under [`external`], or `None` after printing why the test is
/// skipped.
pub fn asset(rel: &str) -> Option<PathBuf> {
    let path = external().join(rel);
    if path.exists() {
        Some(path)
    } else {
        println!(
            "skipped: {} is absent (run scripts/fetch-test-assets.sh)",
            path.display()
        );
        None
    }
}

/// Standard base64 (tests only), for `data:` URIs.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The glTF file at `path` as a scene of its own (panicking with the importer's message).
pub fn load_standalone(path: &Path) -> Scene {
    let (builder, _) =
        glint::scene_file::gltf::load_standalone(path).unwrap_or_else(|e| panic!("{e}"));
    builder.build().unwrap_or_else(|e| panic!("{e}"))
}

/// Radiance seen looking straight down −Z at `(x, y)` from z = 5 (the test files' quads lie in
/// z = 0), as the first sample of pixel (0, 0) sees it.
pub fn look(scene: &Scene, x: f32, y: f32) -> Color {
    super::radiance(scene, Ray::new(Vec3::new(x, y, 5.0), -Vec3::Z))
}

/// Imports the glTF file at `path` into an empty builder, catching a panic (the mutation tests
/// ask that there be none): `Err` is a panic, `Ok(Err(…))` the importer's refusal.
pub fn import_catching_panics(
    path: &Path,
) -> std::thread::Result<Result<(), glint::scene_file::gltf::GltfError>> {
    std::panic::catch_unwind(|| {
        let mut builder = glint::scene::SceneBuilder::default();
        glint::scene_file::gltf::import(path, None, &mut builder).map(|_| ())
    })
}
