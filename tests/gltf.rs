//! glTF import end to end on small files written here: a quad with a directional light and an
//! orthographic camera (the energy check of the material mapping), its lights, instancing and
//! textures edited into it, placed from TOML scenes, and mutated without a panic; and the
//! example glTF scene.
//!
//! tests/gltf_assets.rs covers the third-party assets, valid and broken.

mod common;

use std::path::{Path, PathBuf};

use common::gltf::{base64, import_catching_panics, load_standalone, look};
use common::scenes::load_in;
use glint::color::Color;
use glint::math::Vec3;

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

/// quad.gltf as a TOML geometry, placed once where the file puts it.
const QUAD_INSTANCE: &str = r#"
[geometry.quad]
type = "gltf"
file = "quad.gltf"

[[objects]]
type = "instance"
geometry = "quad"
"#;

/// `[geometry.NAME] type = "gltf"` places the file's scene like any geometry: two instances,
/// one moved, one with a material override.
#[test]
fn gltf_geometry_in_a_toml_scene_is_instanced() {
    let dir = tempfile::tempdir().unwrap();
    quad_gltf(dir.path());
    let toml = format!(
        r#"
[camera]
position = [0, 0, 10]
look_at = [0, 0, 0]

[materials.red]
kd = [0.5, 0, 0]

[[lights]]
type = "directional"
direction = [0, 0, -1]
intensity = 1
{QUAD_INSTANCE}
[[objects]]
type = "instance"
geometry = "quad"
material = "red"
transform = [{{ translate = [5, 0, 0] }}]
"#
    );
    let scene = load_in(dir.path(), &toml);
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
    let toml = format!(
        r#"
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
{QUAD_INSTANCE}"#
    );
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
    let scene_text = |camera: &str| format!("{camera}{QUAD_INSTANCE}");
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
        match import_catching_panics(&path) {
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
    let scene = load_standalone(&file);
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
    let scene = load_standalone(&file);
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
    let scene = load_standalone(&file);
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
