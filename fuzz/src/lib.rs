//! The fuzz targets of glint, as plain functions: the libFuzzer entry points in `fuzz_targets/`
//! and the stable-toolchain runner (`src/bin/stable_fuzz.rs`) call the same code.
//!
//! Each target must never panic, whatever the bytes: bad input is an `Err` with a message.

use std::path::Path;
use std::sync::OnceLock;

use glint::checkpoint::{self, RenderIdentity};
use glint::mesh_io::{parse_mesh, LoadOptions, MeshFormat};
use glint::render::{render, RenderOptions, RenderState};
use glint::scene::Scene;
use glint::scene_file::{parse_scene, parse_scene_builder};

/// The names of the targets, as the runner and `cargo fuzz` know them.
pub const TARGETS: [&str; 5] = [
    "scene_parser",
    "render_tiny",
    "checkpoint_decoder",
    "obj_loader",
    "ply_loader",
];

/// Runs the target called `name` on `data`; `false` for an unknown name.
pub fn run_target(name: &str, data: &[u8]) -> bool {
    match name {
        "scene_parser" => scene_parser(data),
        "render_tiny" => render_tiny(data),
        "checkpoint_decoder" => checkpoint_decoder(data),
        "obj_loader" => mesh_loader(data, MeshFormat::Obj),
        "ply_loader" => mesh_loader(data, MeshFormat::Ply),
        _ => return false,
    }
    true
}

/// The text of a scene input, or `None` for bytes that are not UTF-8 or that could name a file
/// (`file = …` reads meshes from disk, which would make the targets depend on the machine; the
/// mesh targets cover the loaders instead).
fn hermetic_text(data: &[u8]) -> Option<&str> {
    let text = std::str::from_utf8(data).ok()?;
    let could_name_a_file = text.contains("file") || text.contains("\\u") || text.contains("\\U");
    (!could_name_a_file).then_some(text)
}

/// Parses and validates the bytes as a scene file (building its BVH); the error, if any, must
/// format without panicking.
pub fn scene_parser(data: &[u8]) {
    let Some(text) = hermetic_text(data) else {
        return;
    };
    if let Err(error) = parse_scene(text, Path::new("fuzz.toml")) {
        let _ = error.to_string();
    }
}

/// Renders a 4×4 image at 2 spp of the scene the bytes describe, if it is valid, and checks that
/// every pixel is finite (two samples, so that the film's sums are added up, not just stored). Costs that are legitimately large (depth, light and glossy samples) are
/// capped so that each input stays fast.
pub fn render_tiny(data: &[u8]) {
    let Some(text) = hermetic_text(data) else {
        return;
    };
    let Ok(mut builder) = parse_scene_builder(text, Path::new("fuzz.toml")) else {
        return;
    };
    let settings = &mut builder.settings;
    settings.width = 4;
    settings.height = 4;
    settings.spp = 2;
    settings.max_depth = settings.max_depth.min(4);
    settings.glossy_samples = settings.glossy_samples.min(2);
    // a builder's lights are fixed once added (their emitters are made from them): skip costly ones
    if builder.lights().iter().any(|light| light.sample_count() > 2) {
        return;
    }
    let Ok(scene) = builder.build() else {
        return;
    };
    let output = render(&scene, &RenderOptions::default(), None).expect("a fresh render starts");
    let pixels = output.state.film.to_rgb();
    assert!(
        pixels.iter().all(|p| p.is_finite()),
        "a valid scene rendered a non-finite pixel: {pixels:?}"
    );
    let _ = glint::image_io::encode_png(4, 4, &pixels);
}

/// The scene every checkpoint input is decoded against: 20×10 pixels (two tiles), 4 spp.
fn checkpoint_scene() -> &'static (Scene, RenderIdentity) {
    static SCENE: OnceLock<(Scene, RenderIdentity)> = OnceLock::new();
    SCENE.get_or_init(|| {
        let text = "[render]\nwidth = 20\nheight = 10\nspp = 4\n\
                    [camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
                    [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";
        let scene = parse_scene(text, Path::new("checkpoint.toml")).expect("a valid scene");
        let identity = RenderIdentity::of(&scene, None, None);
        (scene, identity)
    })
}

/// A valid checkpoint of [`checkpoint_scene`] with the first tile one pass along: the seed of
/// the checkpoint corpus.
pub fn checkpoint_seed() -> Vec<u8> {
    let (scene, identity) = checkpoint_scene();
    let mut state = RenderState::new(scene, None, 0);
    let first = state.tiles[0];
    for y in first.y0..first.y0 + first.height {
        for x in first.x0..first.x0 + first.width {
            state
                .film
                .pixel_mut(x, y)
                .add_sample(glint::color::Color::new(0.25, 0.5, x as f32), 1.0);
        }
    }
    state.tile_samples[0] = 1;
    checkpoint::to_bytes(identity, &state)
}

/// Decodes the bytes as a checkpoint — with the trailing CRC-32 recomputed, so that mutations
/// reach the parser behind the checksum — and resumes the render from anything accepted.
pub fn checkpoint_decoder(data: &[u8]) {
    let (scene, identity) = checkpoint_scene();
    let mut bytes = data.to_vec();
    if bytes.len() >= 4 {
        let body = bytes.len() - 4;
        let crc = crc32(&bytes[..body]);
        bytes[body..].copy_from_slice(&crc.to_le_bytes());
    }
    match checkpoint::decode(&bytes, identity) {
        Ok(state) => {
            let output = render(scene, &RenderOptions::default(), Some(state))
                .expect("a decoded checkpoint fits its render");
            assert_eq!(output.outcome, glint::render::Outcome::Complete);
        }
        Err(problem) => {
            let _ = problem.to_string();
        }
    }
}

/// Parses the bytes as a mesh file of `format` (gzip recognised by its magic bytes), with smooth
/// normals, and checks what the loader promises of a mesh it accepts: indices in range, finite
/// positions, one unit normal per vertex, at least one triangle.
pub fn mesh_loader(data: &[u8], format: MeshFormat) {
    let path = Path::new(match format {
        MeshFormat::Obj => "fuzz.obj",
        MeshFormat::Ply => "fuzz.ply",
    });
    match parse_mesh(data, format, path, &LoadOptions { smooth: true }) {
        Ok(loaded) => {
            let mesh = &loaded.mesh;
            let vertices = mesh.positions.len();
            assert!(!mesh.triangles.is_empty(), "an accepted mesh has triangles");
            assert!(mesh.positions.iter().all(|p| p.is_finite()));
            assert!(mesh
                .triangles
                .iter()
                .flatten()
                .all(|&i| (i as usize) < vertices));
            let normals = mesh.normals.as_ref().expect("smooth meshes have normals");
            assert_eq!(normals.len(), vertices);
            assert!(normals
                .iter()
                .all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-3));
            if let Some(uvs) = &mesh.uvs {
                assert_eq!(uvs.len(), vertices);
            }
        }
        Err(error) => {
            let _ = error.to_string();
        }
    }
}

/// CRC-32 (IEEE), bitwise: small and independent of the code under test.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &byte in bytes {
        crc ^= byte as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checkpoint_seed_decodes_and_the_crc_matches_the_writer() {
        let seed = checkpoint_seed();
        let (_, identity) = checkpoint_scene();
        assert!(checkpoint::decode(&seed, identity).is_ok());
        let body = seed.len() - 4;
        assert_eq!(crc32(&seed[..body]).to_le_bytes(), seed[body..]);
        checkpoint_decoder(&seed);
    }

    #[test]
    fn the_targets_accept_empty_and_garbage_input() {
        for name in TARGETS {
            assert!(run_target(name, b""));
            assert!(run_target(name, &[0xff; 64]));
        }
        assert!(!run_target("nonsense", b""));
    }
}
