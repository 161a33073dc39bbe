//! Scene text and scene files shared by the tests: the floor most hand-derived scenes stand on,
//! the example scenes, and scene text written into a folder and loaded from there (so that the
//! files it names resolve beside it).

use std::path::{Path, PathBuf};

use glint::scene::Scene;

/// The plane y = 0, facing up, of material `white` (each scene defines `white` itself).
pub const WHITE_FLOOR: &str = r#"[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "white"
"#;

/// A point light of intensity 8 at (0, 2, 0) over [`WHITE_FLOOR`]: the set-up whose Lambert
/// values (kd·8·cosθ/r²) the hand-derived tests work out.
pub fn point_lit_white_floor() -> String {
    format!("[[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = 8\n{WHITE_FLOOR}")
}

/// The path of `examples/NAME`.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

/// The text of `examples/NAME`.
pub fn example_text(name: &str) -> String {
    std::fs::read_to_string(example(name)).unwrap()
}

/// Writes `text` as `dir/scene.toml` and loads it (panicking with the loader's message).
pub fn load_in(dir: &Path, text: &str) -> Scene {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    glint::load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}
