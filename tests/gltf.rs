//! glTF import end to end, on the third-party assets that `scripts/fetch-test-assets.sh` puts in
//! tests/assets-external/ (each test prints "skipped: …" and passes when they are absent), and on
//! small files written here.
//!
//! - every valid asset renders through `glint render` with finite pixels;
//! - BoxTextured as .gltf, .glb and embedded .gltf gives identical images;
//! - TextureTransformTest shows its "correct" markers: see `texture_transform_test_markers`;
//! - every deliberately broken file fails with exit status 2 and one message naming the file and
//!   the problem, leaving no image.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glint::color::{luminance, Color};
use glint::integrator::{Integrator, RayCounters};
use glint::math::{Ray, Vec3};
use glint::sampler::Sampler;
use glint::scene::Scene;

use common::cli::GLINT;

fn external() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/assets-external")
}

/// The asset folder `sub`, or `None` after printing why the test is skipped.
fn assets(sub: &str) -> Option<PathBuf> {
    let dir = external().join(sub);
    if dir.is_dir() {
        Some(dir)
    } else {
        println!(
            "skipped: {} is absent (run scripts/fetch-test-assets.sh)",
            dir.display()
        );
        None
    }
}

fn render(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(GLINT)
        .arg("render")
        .arg(file)
        .arg("-o")
        .arg(out)
        .args(["--quiet", "--width", "64", "--height", "48"])
        .args(extra)
        .output()
        .unwrap()
}

fn render_exr(file: &Path) -> (u32, u32, Vec<Color>) {
    common::cli::render_file_exr(file, &["--width", "64", "--height", "48"])
}

const VALID: &[&str] = &[
    "assimp/glTF2/BoxTextured-glTF/BoxTextured.gltf",
    "assimp/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
    "assimp/glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf",
    "assimp/glTF2/BoxTexcoords-glTF/boxTexcoords.gltf",
    "assimp/glTF2/BoxBadNormals-glTF-Binary/BoxBadNormals.glb",
    "assimp/glTF2/cameras/Cameras.gltf",
    "assimp/glTF2/textureTransform/TextureTransformTest.gltf",
    "assimp/glTF2/ClearCoat-glTF/ClearCoatTest.gltf",
    "assimp/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
    "assimp/glTF2/simple_skin/simple_skin.gltf",
    "assimp/glTF2/issue_3269/texcoord_crash.gltf",
    "scena/khronos/TransmissionTest/TransmissionTest.glb",
    "scena/khronos/WaterBottle/WaterBottle.gltf",
    "scena/khronos/TextureTransformTest/TextureTransformTest.gltf",
    "scena/khronos/AlphaBlendModeTest/AlphaBlendModeTest.gltf",
    "scena/khronos/UnlitTest/UnlitTest.gltf",
    "scena/khronos/TextureSettingsTest/TextureSettingsTest.gltf",
    "scena/khronos/BrainStem/BrainStem.gltf",
];

#[test]
fn every_valid_asset_renders_with_finite_pixels() {
    if assets("assimp").is_none() || assets("scena").is_none() {
        return;
    }
    for rel in VALID {
        let file = external().join(rel);
        let (w, h, pixels) = render_exr(&file);
        assert_eq!((w, h), (64, 48), "{rel}");
        assert!(
            pixels.iter().all(|p| p.is_finite()),
            "{rel}: non-finite pixels"
        );
        assert!(
            pixels.iter().any(|p| luminance(*p) > 0.01),
            "{rel}: the image is black"
        );
    }
}

#[test]
fn box_textured_variants_give_identical_images() {
    let Some(dir) = assets("assimp/glTF2") else {
        return;
    };
    // assimp's .gltf variant differs from the other two in one thing, its sampler (wrapS
    // MIRRORED_REPEAT, wrapT CLAMP_TO_EDGE instead of REPEAT): a copy with the others' sampler
    // must then give the same image as they do
    let copy = tempfile::tempdir().unwrap();
    for name in ["BoxTextured0.bin", "CesiumLogoFlat.png"] {
        std::fs::copy(
            dir.join("BoxTextured-glTF").join(name),
            copy.path().join(name),
        )
        .unwrap();
    }
    let text = std::fs::read_to_string(dir.join("BoxTextured-glTF/BoxTextured.gltf")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["samplers"][0]["wrapS"], 33648, "the asset changed");
    json["samplers"][0]["wrapS"] = 10497.into();
    json["samplers"][0]["wrapT"] = 10497.into();
    let external = copy.path().join("BoxTextured.gltf");
    std::fs::write(&external, serde_json::to_string(&json).unwrap()).unwrap();
    let a = render_exr(&external);
    let b = render_exr(&dir.join("BoxTextured-glTF-Binary/BoxTextured.glb"));
    let c = render_exr(&dir.join("BoxTextured-glTF-Embedded/BoxTextured.gltf"));
    assert!(a.2 == b.2, ".gltf and .glb differ");
    assert!(a.2 == c.2, ".gltf and embedded .gltf differ");
    // and the original .gltf renders too, differing only where its sampler matters (edges)
    let original = render_exr(&dir.join("BoxTextured-glTF/BoxTextured.gltf"));
    let changed = original.2.iter().zip(&a.2).filter(|(x, y)| x != y).count();
    assert!(changed < a.2.len() / 4, "{changed} pixels differ");
    // the texture reached the image: its blue sky and green hills, not one flat colour
    let distinct: std::collections::BTreeSet<[u32; 3]> =
        a.2.iter()
            .map(|p| p.to_array().map(|v| (v * 64.0) as u32))
            .collect();
    assert!(distinct.len() > 10, "{} distinct colours", distinct.len());
}

/// Radiance seen looking straight down −Z at `(x, y)` of the glTF scene.
fn look(scene: &Scene, x: f32, y: f32) -> Color {
    let ray = Ray::new(Vec3::new(x, y, 5.0), -Vec3::Z);
    let s = scene.settings();
    let sampler = Sampler::new(s.sampler, s.seed, s.spp);
    let mut stream = sampler.pixel_sample(0, 0, 0);
    Integrator::new(scene).camera_radiance(&ray, &mut stream, &mut RayCounters::default())
}

/// How the markers of Khronos' TextureTransformTest are checked, without looking at a picture:
/// the scene is traced with rays straight down −Z (an orthographic view of its quads, which lie in
/// z = 0 with the markers at z = 0.01) and colours are sampled where the asset's README says what
/// should be seen:
/// - top row (offsets): a coloured "check" image; yellow would mean the offset was ignored. At
///   (−0.3, +0.3) from each quad's centre the colour must not be yellow or grey (red well below
///   the strongest channel);
/// - "Rotation": the arrow (dark) must point at the green marker, not the yellow (rotation
///   ignored) or the red one (rotation reversed). The rotation turns the texture about its
///   origin, the quad's top-left corner, where the arrow starts; so the shaft must cover the
///   point 70 % of the way from that corner to the green marker and leave bare the matching
///   points towards the other two;
/// - "Scale": with the scale applied the arrow is shorter and ends at the green marker near the
///   centre, so the point between it and the yellow marker must be bare, while the shaft covers
///   a point before the green marker.
#[test]
fn texture_transform_test_markers() {
    let Some(dir) = assets("scena/khronos/TextureTransformTest") else {
        return;
    };
    let (builder, _) =
        glint::scene_file::gltf::load_standalone(&dir.join("TextureTransformTest.gltf")).unwrap();
    let scene = builder.build().unwrap();
    for (name, cx) in [("Offset U", -1.1), ("Offset V", 0.0), ("Offset UV", 1.1)] {
        let c = look(&scene, cx - 0.3, 0.55 + 0.3);
        assert!(
            c.x < 0.6 * c.y.max(c.z),
            "{name}: {c:?} looks yellow or grey: the offset was not applied"
        );
    }
    // the arrow turns about the texture origin, the quad's top-left corner (−0.5, 0.5)
    let (cx, cy) = (-1.1f32 - 0.5, -0.55f32 + 0.5);
    let at = |mx: f32, my: f32| {
        let (dx, dy) = (mx + 0.5, my - 0.5);
        luminance(look(&scene, cx + 0.7 * dx, cy + 0.7 * dy))
    };
    let correct = at(-0.079, -0.516);
    let not_applied = at(0.278, -0.278);
    let reversed = at(0.516, 0.079);
    assert!(
        correct < 0.5 * not_applied && correct < 0.5 * reversed,
        "rotation: shaft towards green {correct}, yellow {not_applied}, red {reversed}"
    );
    let (cx, cy) = (0.0f32, -0.55f32);
    let shaft = luminance(look(&scene, cx - 0.1, cy + 0.1));
    let beyond = luminance(look(&scene, cx + 0.15, cy - 0.15));
    assert!(
        shaft < 0.5 * beyond,
        "scale: the arrow must end at the green marker (shaft {shaft}, beyond it {beyond})"
    );
}

/// The deliberately broken files of assimp's test set: (file, substring of the message).
const BROKEN: &[(&str, &str)] = &[
    (
        "BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf",
        "extensionsRequired: the file requires the extension KHR_technique_webgl",
    ),
    (
        "draco/2CylinderEngine.gltf",
        "requires the extension KHR_draco_mesh_compression",
    ),
    (
        "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
        "POSITION",
    ),
    ("IncorrectVertexArrays/Cube.gltf", "POSITION"),
    (
        "IndexOutOfRange/IndexOutOfRange.gltf",
        "meshes[0].primitives[0].indices: index 255 is out of range for 24 vertices",
    ),
    (
        "IndexOutOfRange/AllIndicesOutOfRange.gltf",
        "meshes[0].primitives[0].indices: index 65535 is out of range",
    ),
    ("MissingBin/BoxTextured.gltf", "buffers[0].uri: cannot read"),
    (
        "RecursiveNodes/RecursiveNodes.gltf",
        "nodes[0]: is reached twice",
    ),
    ("SchemaFailures/sceneWrongType.gltf", "invalid type"),
    ("TestNoRootNode/NoScene.gltf", "scene"),
    (
        "TestNoRootNode/SceneWithoutNodes.gltf",
        "missing field `nodes`",
    ),
    ("wrongTypes/badArray.gltf", "invalid type"),
    ("wrongTypes/badExtension.gltf", "invalid type"),
    ("wrongTypes/badNumber.gltf", "invalid type"),
    ("wrongTypes/badObject.gltf", "invalid type"),
    ("wrongTypes/badString.gltf", "invalid type"),
    ("wrongTypes/badUint.gltf", "invalid type"),
];

#[test]
fn every_broken_file_fails_cleanly_with_status_2() {
    let Some(dir) = assets("assimp/glTF2") else {
        return;
    };
    for (rel, message) in BROKEN {
        let file = dir.join(rel);
        let out_dir = tempfile::tempdir().unwrap();
        for command in ["render", "check"] {
            let output = if command == "render" {
                render(&file, &out_dir.path().join("out.png"), &[])
            } else {
                Command::new(GLINT)
                    .arg("check")
                    .arg(&file)
                    .output()
                    .unwrap()
            };
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(2), "{command} {rel}: {stderr}");
            assert!(
                stderr.contains(&*file.to_string_lossy()) && stderr.contains(message),
                "{command} {rel}: `{stderr}` should name the file and say `{message}`"
            );
            assert_eq!(stderr.trim_end().lines().count(), 1, "{rel}: one line");
            assert!(!stderr.contains("panicked"), "{rel}");
        }
        assert_eq!(
            std::fs::read_dir(out_dir.path()).unwrap().count(),
            0,
            "{rel}: no output"
        );
    }
}

#[test]
fn cameras_file_uses_its_first_camera_and_check_summarises() {
    let Some(dir) = assets("assimp/glTF2/cameras") else {
        return;
    };
    let output = Command::new(GLINT)
        .arg("check")
        .arg(dir.join("Cameras.gltf"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}");
    assert!(
        stdout.contains("gltf:") && stdout.contains("triangles:"),
        "{stdout}"
    );
}

/// Standard base64 (tests only).
fn base64(bytes: &[u8]) -> String {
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

/// A 2×2 quad in z = 0 facing +Z, a white rough dielectric, a directional light of 1 lux
/// shining down −Z, and an orthographic camera 3 units tall looking down −Z from z = 5.
fn quad_gltf(dir: &Path) -> PathBuf {
    let positions: [[f32; 3]; 4] = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let mut data: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    for i in [0u16, 1, 2, 0, 2, 3] {
        data.extend_from_slice(&i.to_le_bytes());
    }
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual", "EXT_unknown_optional"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "directional", "intensity": 1.0}}]}}}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1, 2]}}],
  "nodes": [
    {{"mesh": 0}},
    {{"camera": 0, "translation": [0, 0, 5]}},
    {{"extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}
  ],
  "cameras": [{{"type": "orthographic", "orthographic": {{"xmag": 1.5, "ymag": 1.5, "znear": 0.1, "zfar": 100}}}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 1}}}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "material": 0}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#,
        len = data.len(),
        b64 = base64(&data)
    );
    let path = dir.join("quad.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

/// The mapping's energy check end to end: a white glTF dielectric lit head-on by 1 lux renders
/// 1/π (diffuse (1 − F0)/π plus the normalised highlight F0·8/(8π) at roughness 1), and the
/// background stays black around it under the orthographic camera of the file.
#[test]
fn white_quad_under_one_lux_renders_one_over_pi() {
    let dir = tempfile::tempdir().unwrap();
    let file = quad_gltf(dir.path());
    let (builder, summary) = glint::scene_file::gltf::load_standalone(&file).unwrap();
    assert_eq!(summary.triangles, (2, 2));
    assert!(
        builder
            .warnings
            .iter()
            .any(|w| w.contains("EXT_unknown_optional")),
        "{:?}",
        builder.warnings
    );
    let scene = builder.build().unwrap();
    let centre = look(&scene, 0.3, -0.2);
    let expected = 1.0 / std::f32::consts::PI;
    assert!(
        (centre - Color::splat(expected)).abs().max_element() < 1e-5,
        "{centre:?}"
    );
    assert_eq!(look(&scene, 1.2, 0.0), Color::ZERO);
    // the file's orthographic camera, 3 × 3 units: the image width follows its aspect ratio
    assert_eq!(
        (scene.settings().width, scene.settings().height),
        (480, 480)
    );
    let (w, _, pixels) = common::cli::render_file_exr(&file, &["--width", "30", "--height", "30"]);
    // the quad spans x ∈ [−1, 1] of the 3-unit view: pixels 5..25 of 30
    let row = &pixels[15 * w as usize..16 * w as usize];
    assert_eq!(row[2], Color::ZERO);
    assert!((row[15].x - expected).abs() < 1e-4, "{:?}", row[15]);
}

/// `[geometry.NAME] type = "gltf"` places the file's scene like any geometry: two instances,
/// one moved, one with a material override.
#[test]
fn gltf_geometry_in_a_toml_scene_is_instanced() {
    let dir = tempfile::tempdir().unwrap();
    quad_gltf(dir.path());
    let toml = r#"
[camera]
position = [0, 0, 10]
look_at = [0, 0, 0]

[materials.red]
kd = [0.5, 0, 0]

[[lights]]
type = "directional"
direction = [0, 0, -1]
intensity = 1

[geometry.quad]
type = "gltf"
file = "quad.gltf"

[[objects]]
type = "instance"
geometry = "quad"

[[objects]]
type = "instance"
geometry = "quad"
material = "red"
transform = [{ translate = [5, 0, 0] }]
"#;
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    let scene = glint::scene_file::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        scene.counts().instances,
        2 + 1,
        "two placements of a one-instance group"
    );
    let white = look(&scene, 0.0, 0.0);
    assert!(
        (white.x - 1.0 / std::f32::consts::PI).abs() < 1e-5,
        "{white:?}"
    );
    let red = look(&scene, 5.0, 0.0);
    assert!(
        (red - Color::new(0.5, 0.0, 0.0)).abs().max_element() < 1e-6,
        "{red:?}"
    );
    assert!(
        scene
            .warnings()
            .iter()
            .any(|w| w.contains("lights of the glTF file are not placed")),
        "{:?}",
        scene.warnings()
    );
}

#[test]
fn orthographic_camera_in_toml() {
    let dir = tempfile::tempdir().unwrap();
    quad_gltf(dir.path());
    let toml = r#"
[render]
width = 40
height = 20

[camera]
type = "orthographic"
height = 4
position = [0, 0, 10]
look_at = [0, 0, 0]

[[lights]]
type = "directional"
direction = [0, 0, -1]
intensity = 1

[geometry.quad]
type = "gltf"
file = "quad.gltf"

[[objects]]
type = "instance"
geometry = "quad"
"#;
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    let (w, h, pixels) = common::cli::render_file_exr(&path, &[]);
    assert_eq!((w, h), (40, 20));
    // 8 × 4 units over 40 × 20 pixels: the 2 × 2 quad covers columns 15..25 and rows 5..15
    let lit = |x: usize, y: usize| pixels[y * w as usize + x].x > 0.1;
    assert!(lit(15, 5) && lit(24, 14) && lit(20, 10));
    assert!(!lit(14, 10) && !lit(25, 10) && !lit(20, 4) && !lit(20, 15));
}

#[test]
fn toml_camera_from_a_gltf_geometry() {
    let dir = tempfile::tempdir().unwrap();
    quad_gltf(dir.path());
    let scene_text = |camera: &str| {
        format!(
            "{camera}\n[geometry.quad]\ntype = \"gltf\"\nfile = \"quad.gltf\"\n\n[[objects]]\ntype = \"instance\"\ngeometry = \"quad\"\n"
        )
    };
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene_text("[camera]\nfrom = \"quad\"\n")).unwrap();
    let scene = glint::scene_file::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let c = &scene.camera_description();
    assert_eq!(c.position, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(
        c.projection,
        glint::camera::Projection::Orthographic { height: 3.0 }
    );
    std::fs::write(&path, scene_text("[camera]\nfrom = \"nothing\"\n")).unwrap();
    let e = glint::scene_file::load_scene(&path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("camera.from") && e.contains("`nothing`"), "{e}");
    std::fs::write(&path, scene_text("[camera]\nlook_at = [0, 0, 0]\n")).unwrap();
    let e = glint::scene_file::load_scene(&path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing field `position`"), "{e}");
}

/// Deterministic mutations of a valid file (every digit turned to 9 or deleted, every
/// punctuation character deleted, truncations): the importer answers each with a scene or an
/// error, never a panic.
#[test]
fn mutated_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(quad_gltf(dir.path())).unwrap();
    let bytes = text.as_bytes();
    let mut variants: Vec<Vec<u8>> = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        if b.is_ascii_digit() {
            let mut v = bytes.to_vec();
            v[i] = b'9';
            variants.push(v);
        }
        if b.is_ascii_digit() || b"{}[],:\"".contains(&b) {
            let mut v = bytes.to_vec();
            v.remove(i);
            variants.push(v);
        }
    }
    for cut in (0..bytes.len()).step_by(97) {
        variants.push(bytes[..cut].to_vec());
    }
    let path = dir.path().join("mutant.gltf");
    let mut errors = 0;
    for (k, v) in variants.iter().enumerate() {
        std::fs::write(&path, v).unwrap();
        let result = std::panic::catch_unwind(|| {
            let mut builder = glint::scene::SceneBuilder::default();
            glint::scene_file::gltf::import(&path, None, &mut builder).map(|_| ())
        });
        match result {
            Ok(Err(e)) => {
                errors += 1;
                assert!(e.to_string().contains("mutant.gltf"), "{e}");
            }
            Ok(Ok(())) => {}
            Err(_) => panic!("variant {k} panicked: {}", String::from_utf8_lossy(v)),
        }
    }
    assert!(
        errors > variants.len() / 4,
        "{errors} of {}",
        variants.len()
    );
}

/// Byte mutations and truncations of BoxTextured.glb (header, JSON, binary chunk and PNG):
/// never a panic.
#[test]
fn mutated_glb_never_panics() {
    let Some(dir) = assets("assimp/glTF2/BoxTextured-glTF-Binary") else {
        return;
    };
    let bytes = std::fs::read(dir.join("BoxTextured.glb")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("mutant.glb");
    let mut variants: Vec<Vec<u8>> = Vec::new();
    for i in (0..bytes.len()).step_by(5) {
        for value in [0x00, 0xff, bytes[i] ^ 0x10] {
            let mut v = bytes.clone();
            v[i] = value;
            variants.push(v);
        }
    }
    for cut in (0..bytes.len()).step_by(61) {
        variants.push(bytes[..cut].to_vec());
    }
    for (k, v) in variants.iter().enumerate() {
        std::fs::write(&path, v).unwrap();
        let result = std::panic::catch_unwind(|| {
            let mut builder = glint::scene::SceneBuilder::default();
            glint::scene_file::gltf::import(&path, None, &mut builder).map(|_| ())
        });
        assert!(result.is_ok(), "variant {k} panicked");
    }
}

/// The quad file with `edit` applied to its JSON, written as `name`.
fn edited_quad(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let text = std::fs::read_to_string(quad_gltf(dir)).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut json);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    path
}

/// A spot light 2 units in front of the quad, pointing at it (a light shines down its node's
/// −Z), 4 cd with cones of 0.2 and 0.4 rad: 1 lux on axis, so 1/π as in the directional case;
/// nothing outside the outer cone; and a ranged point light fades as glTF's window says.
#[test]
fn gltf_spot_and_ranged_point_lights() {
    let dir = tempfile::tempdir().unwrap();
    let file = edited_quad(dir.path(), "spot.gltf", |j| {
        j["extensions"]["KHR_lights_punctual"]["lights"] = serde_json::json!([
            {"type": "spot", "intensity": 4.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}}
        ]);
        j["nodes"][2]["translation"] = serde_json::json!([0, 0, 2]);
    });
    let (builder, _) = glint::scene_file::gltf::load_standalone(&file).unwrap();
    let scene = builder.build().unwrap();
    let pi = std::f32::consts::PI;
    assert!((look(&scene, 0.0, 0.0).x - 1.0 / pi).abs() < 1e-5);
    // 0.3 off axis at distance 2: tan⁻¹(0.15) ≈ 0.149 rad < inner: full intensity, I/r² times
    // kd·cosθ + ks (glint's highlight term has no cosine; p = 0 at roughness 1)
    let r2 = 4.0f32 + 0.09;
    let expected = 4.0 / r2 * (0.96 / pi * (2.0 / r2.sqrt()) + 0.04 / pi);
    assert!((look(&scene, 0.3, 0.0).x - expected).abs() < 1e-5);
    // 0.9 off axis: tan⁻¹(0.45) ≈ 0.42 rad > outer: dark
    assert_eq!(look(&scene, 0.9, 0.0), Color::ZERO);

    let file = edited_quad(dir.path(), "ranged.gltf", |j| {
        j["extensions"]["KHR_lights_punctual"]["lights"] =
            serde_json::json!([{"type": "point", "intensity": 4.0, "range": 4.0}]);
        j["nodes"][2]["translation"] = serde_json::json!([0, 0, 2]);
    });
    let (builder, _) = glint::scene_file::gltf::load_standalone(&file).unwrap();
    let scene = builder.build().unwrap();
    let window = (1.0f32 - 0.5f32.powi(4)).powi(2);
    assert!((look(&scene, 0.0, 0.0).x - window / pi).abs() < 1e-5);
}

/// EXT_mesh_gpu_instancing: three translations of the quad's node, one mesh stored.
#[test]
fn gpu_instancing_places_every_instance() {
    let dir = tempfile::tempdir().unwrap();
    let offsets: [[f32; 3]; 3] = [[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let data: Vec<u8> = offsets
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let file = edited_quad(dir.path(), "instanced.gltf", |j| {
        j["buffers"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({
                "byteLength": 36,
                "uri": format!("data:application/octet-stream;base64,{}", base64(&data))
            }));
        j["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"buffer": 1, "byteOffset": 0, "byteLength": 36}));
        j["accessors"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!(
                {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3"}
            ));
        j["nodes"][0]["extensions"] =
            serde_json::json!({"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 2}}});
        j["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual", "EXT_mesh_gpu_instancing"]);
    });
    let (builder, summary) = glint::scene_file::gltf::load_standalone(&file).unwrap();
    assert_eq!(summary.triangles, (2, 6), "one mesh stored, three drawn");
    let scene = builder.build().unwrap();
    let lit = 1.0 / std::f32::consts::PI;
    for x in [-3.0, 0.0, 3.0] {
        assert!(
            (look(&scene, x, 0.5).x - lit).abs() < 1e-5,
            "instance at {x}"
        );
    }
    assert_eq!(look(&scene, 1.5, 0.0), Color::ZERO, "between the instances");
}

/// The example glTF (written by examples/gltf/make.py) and the TOML scene that places it load,
/// with the file's camera, lights, texture and both copies.
#[test]
fn the_gltf_examples_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (builder, summary) =
        glint::scene_file::gltf::load_standalone(&root.join("examples/gltf/tiles.gltf")).unwrap();
    assert_eq!(summary.images.0, 1);
    assert_eq!(builder.lights().len(), 2);
    assert_eq!(
        (builder.settings.width, builder.settings.height),
        (720, 480)
    );
    let scene = glint::scene_file::load_scene(&root.join("examples/gltf.toml")).unwrap();
    // two placements of one group of three instances (the group is stored once)
    assert_eq!(scene.counts().instances, 2 + 3);
    assert_eq!(
        scene.camera_description().position,
        Vec3::new(0.0, 2.2, 5.5)
    );
}

/// `glint plan` ships a glTF file with its external buffer and image, standalone and as a TOML
/// geometry (`[camera] from`, which names such a geometry, is covered by references.rs's unit
/// test: BoxTextured has no camera).
#[test]
fn plan_inputs_include_gltf_buffers_and_images() {
    let Some(dir) = assets("assimp/glTF2/BoxTextured-glTF") else {
        return;
    };
    let plan = |scene: &Path| -> Vec<String> {
        let out = Command::new(GLINT)
            .arg("plan")
            .arg(scene)
            .args(["--parts", "2"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        json["inputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        plan(&dir.join("BoxTextured.gltf")),
        ["BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"]
    );
    let work = tempfile::tempdir().unwrap();
    let models = work.path().join("models");
    std::fs::create_dir(&models).unwrap();
    for name in ["BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"] {
        std::fs::copy(dir.join(name), models.join(name)).unwrap();
    }
    let scene = work.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[geometry.box]\ntype = \"gltf\"\nfile = \"models/BoxTextured.gltf\"\n\
         [camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0, -1, -1]\n\
         [[objects]]\ntype = \"instance\"\ngeometry = \"box\"\n",
    )
    .unwrap();
    assert_eq!(
        plan(&scene),
        [
            "scene.toml",
            "models/BoxTextured.gltf",
            "models/BoxTextured0.bin",
            "models/CesiumLogoFlat.png"
        ]
    );
    // check --verbose lists the same files
    let out = Command::new(GLINT)
        .args(["check", "--verbose"])
        .arg(&scene)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("reads:     models/CesiumLogoFlat.png"),
        "{text}"
    );
}

/// The importer's notes (here: an unknown optional extension) appear on stderr under `--verbose`
/// only; `glint check` prints them always.
#[test]
fn verbose_prints_the_importers_notes() {
    let Some(dir) = assets("assimp/glTF2/ClearCoat-glTF") else {
        return;
    };
    let file = dir.join("ClearCoatTest.gltf");
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("o.png");
    let note = "KHR_materials_clearcoat is not supported and is ignored";
    let quiet = render(&file, &out, &["--spp", "1"]);
    assert!(quiet.status.success());
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains(note));
    let verbose = render(&file, &out, &["--spp", "1", "--verbose"]);
    assert!(verbose.status.success());
    let stderr = String::from_utf8_lossy(&verbose.stderr);
    assert!(
        stderr.contains("glint: note: ") && stderr.contains(note),
        "{stderr}"
    );
    let check = Command::new(GLINT)
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&check.stdout).contains(note));
}

/// metallicRoughnessTexture (B = metal, G = roughness, linear) gives the per-material `km` and
/// `gloss` at its mean; emissiveTexture (sRGB) × emissiveFactor is `ke`, read per hit.
#[test]
fn metallic_roughness_means_and_a_per_hit_emissive_texture() {
    let dir = tempfile::tempdir().unwrap();
    // two texels: metal 1 and 0 (mean 0.5); roughness 1 and 0 (mean 0.5)
    image::RgbImage::from_raw(2, 1, vec![0, 255, 255, 0, 0, 0])
        .unwrap()
        .save(dir.path().join("mr.png"))
        .unwrap();
    // sRGB 255 and 0 decode to 1 and 0 exactly: mean (1, 0.5, 0)
    image::RgbImage::from_raw(2, 1, vec![255, 255, 0, 255, 0, 0])
        .unwrap()
        .save(dir.path().join("glow.png"))
        .unwrap();
    let file = edited_quad(dir.path(), "mr.gltf", |j| {
        j["images"] = serde_json::json!([{"uri": "mr.png"}, {"uri": "glow.png"}]);
        j["textures"] = serde_json::json!([{"source": 0}, {"source": 1}]);
        j["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = serde_json::json!(1.0);
        j["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] =
            serde_json::json!({"index": 0});
        j["materials"][0]["emissiveFactor"] = serde_json::json!([2.0, 2.0, 2.0]);
        j["materials"][0]["emissiveTexture"] = serde_json::json!({"index": 1});
    });
    let (builder, _) = glint::scene_file::gltf::load_standalone(&file).unwrap();
    let scene = builder.build().unwrap();
    let m = scene
        .materials()
        .iter()
        .find(|m| !m.name.starts_with('<'))
        .unwrap();
    // m = 0.5, ρ = 1: km = (1 − m)·0.04 + m = 0.52; r = 0.5, α = 0.25: gloss = 2α = 0.5
    assert!((m.km.x - 0.52).abs() < 1e-5, "{:?}", m.km);
    assert!((m.gloss - 0.5).abs() < 1e-5, "{}", m.gloss);
    // the emission is read per hit: factor 2 × the texel (bilinear at texel centres is exact)
    let glint::material::Texture::Image(_) = &m.ke else {
        panic!("emission is an image texture: {:?}", m.ke)
    };
    let at = |u: f32| m.ke.evaluate(glint::math::Vec2::new(u, 0.5));
    assert!(
        (at(0.25) - Color::new(2.0, 2.0, 0.0)).abs().max_element() < 1e-5,
        "{:?}",
        at(0.25)
    );
    assert!(
        (at(0.75) - Color::new(2.0, 0.0, 0.0)).abs().max_element() < 1e-5,
        "{:?}",
        at(0.75)
    );
    // and the plan ships both images
    assert_eq!(
        glint::scene_file::gltf_dependencies(&file),
        [PathBuf::from("mr.png"), PathBuf::from("glow.png")]
    );
}
