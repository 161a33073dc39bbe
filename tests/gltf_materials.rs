//! glTF material inputs per hit, with analytic pixel values: `COLOR_0` (normalised 8-bit RGBA
//! and float RGB), alphaMode MASK per texel, normalTexture with generated and given tangents,
//! and the metallicRoughness texture driving the mapping per texel.
//!
//! The scene is a 2×2 quad in z = 0 facing +Z with texture coordinates upright seen from +Z,
//! lit by a directional light of 1 lux shining down −Z; rays come straight down −Z. A white
//! rough dielectric there renders (0.96·ρ·cosθ + 0.04)/π (diffuse `(1 − F0)ρ/π`, and the
//! normalised highlight `F0·8/(8π)` at roughness 1, whose exponent is 0).

mod common;

use std::path::{Path, PathBuf};

use common::gltf::{asset, base64, load_standalone, look};
use common::images::write_png;
use glint::color::Color;
use glint::math::{Ray, Vec3};

const PI: f32 = std::f32::consts::PI;

/// An extra vertex attribute: name, accessor JSON fields (without bufferView) and its bytes.
struct Attribute<'a> {
    name: &'a str,
    accessor: serde_json::Value,
    bytes: Vec<u8>,
}

/// The quad with `material` (JSON), `images` (file names, one texture each, nearest filter)
/// and `extra` attributes, written to `dir/name`.
fn quad(
    dir: &Path,
    name: &str,
    material: serde_json::Value,
    images: &[&str],
    extra: Vec<Attribute>,
) -> PathBuf {
    let positions: [[f32; 3]; 4] = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let mut data: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    data.extend(uvs.iter().flatten().flat_map(|v| v.to_le_bytes()));
    for i in [0u16, 1, 2, 0, 2, 3, 0] {
        data.extend_from_slice(&i.to_le_bytes());
    }
    let mut views = vec![
        serde_json::json!({"buffer": 0, "byteOffset": 0, "byteLength": 48}),
        serde_json::json!({"buffer": 0, "byteOffset": 48, "byteLength": 32}),
        serde_json::json!({"buffer": 0, "byteOffset": 80, "byteLength": 12}),
    ];
    let mut accessors = vec![
        serde_json::json!({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}),
        serde_json::json!({"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}),
        serde_json::json!({"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}),
    ];
    let mut attributes = serde_json::json!({"POSITION": 0, "TEXCOORD_0": 1});
    for a in extra {
        // keep every view 4-byte aligned
        while data.len() % 4 != 0 {
            data.push(0);
        }
        views.push(
            serde_json::json!({"buffer": 0, "byteOffset": data.len(), "byteLength": a.bytes.len()}),
        );
        data.extend(a.bytes);
        let mut accessor = a.accessor;
        accessor["bufferView"] = serde_json::json!(views.len() - 1);
        accessors.push(accessor);
        attributes[a.name] = serde_json::json!(accessors.len() - 1);
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 1.0}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "translation": [0, 0, 5]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}}
        ],
        "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1.5, "ymag": 1.5, "znear": 0.1, "zfar": 100}}],
        "materials": [material],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "images": images.iter().map(|f| serde_json::json!({"uri": f})).collect::<Vec<_>>(),
        "textures": (0..images.len()).map(|i| serde_json::json!({"source": i, "sampler": 0})).collect::<Vec<_>>(),
        "meshes": [{"primitives": [{"attributes": attributes, "indices": 2, "material": 0}]}],
        "buffers": [{"byteLength": data.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&data))}],
        "bufferViews": views,
        "accessors": accessors,
    });
    let mut json = json;
    if images.is_empty() {
        let o = json.as_object_mut().unwrap();
        o.remove("images");
        o.remove("textures");
        o.remove("samplers");
    }
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    path
}

#[track_caller]
fn close(got: Color, want: Color) {
    assert!(
        (got - want).abs().max_element() < 1e-5,
        "got {got:?}, want {want:?}"
    );
}

fn white_rough() -> serde_json::Value {
    serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 1}})
}

/// The rough white dielectric's radiance for base colour `rho` and cosine `cos`.
fn dielectric(rho: Color, cos: f32) -> Color {
    (rho * (0.96 * cos) + Color::splat(0.04)) / PI
}

#[test]
fn color_0_multiplies_the_base_colour_per_vertex() {
    let dir = tempfile::tempdir().unwrap();
    // normalised unsigned bytes, RGBA: red, green, blue, white
    let bytes = vec![
        255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255,
    ];
    let file = quad(
        dir.path(),
        "c.gltf",
        white_rough(),
        &[],
        vec![Attribute {
            name: "COLOR_0",
            accessor: serde_json::json!({"componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"}),
            bytes,
        }],
    );
    let scene = load_standalone(&file);
    // the centroid of triangle (0, 1, 2) mixes its three colours equally
    close(
        look(&scene, 1.0 / 3.0, -1.0 / 3.0),
        dielectric(Color::splat(1.0 / 3.0), 1.0),
    );
    // (0.9, −0.9) has barycentrics (0.05, 0.9, 0.05) on vertices 0, 1, 2
    close(
        look(&scene, 0.9, -0.9),
        dielectric(Color::new(0.05, 0.9, 0.05), 1.0),
    );

    // float RGB: one colour everywhere
    let bytes: Vec<u8> = [0.5f32, 0.25, 1.0]
        .repeat(4)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let file = quad(
        dir.path(),
        "f.gltf",
        white_rough(),
        &[],
        vec![Attribute {
            name: "COLOR_0",
            accessor: serde_json::json!({"componentType": 5126, "count": 4, "type": "VEC3"}),
            bytes,
        }],
    );
    close(
        look(&load_standalone(&file), -0.4, 0.6),
        dielectric(Color::new(0.5, 0.25, 1.0), 1.0),
    );
}

#[test]
fn mask_cuts_per_texel_and_blend_is_documented() {
    let dir = tempfile::tempdir().unwrap();
    // left texel transparent, right opaque (both white)
    write_png(
        &dir.path().join("a.png"),
        2,
        1,
        vec![255, 255, 255, 0, 255, 255, 255, 255],
    );
    let mut material = white_rough();
    material["pbrMetallicRoughness"]["baseColorTexture"] = serde_json::json!({"index": 0});
    material["alphaMode"] = serde_json::json!("MASK");
    let file = quad(dir.path(), "m.gltf", material.clone(), &["a.png"], vec![]);
    let scene = load_standalone(&file);
    assert_eq!(
        look(&scene, -0.5, 0.0),
        Color::ZERO,
        "cut away: the black background"
    );
    close(look(&scene, 0.5, 0.0), dielectric(Color::ONE, 1.0));
    // a factor alpha of 0.4 takes the opaque texel below the cutoff too
    material["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([1, 1, 1, 0.4]);
    let scene = load_standalone(&quad(
        dir.path(),
        "m2.gltf",
        material.clone(),
        &["a.png"],
        vec![],
    ));
    assert_eq!(look(&scene, 0.5, 0.0), Color::ZERO);
    // BLEND: the texel alpha is cut at ½, and the factor's alpha is the covered fraction
    material["alphaMode"] = serde_json::json!("BLEND");
    material["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([1, 1, 1, 0.5]);
    let scene = load_standalone(&quad(dir.path(), "b.gltf", material, &["a.png"], vec![]));
    assert_eq!(look(&scene, -0.5, 0.0), Color::ZERO);
    close(look(&scene, 0.5, 0.0), dielectric(Color::ONE, 1.0) * 0.5);
}

#[test]
fn normal_texture_tilts_the_normal_with_generated_and_given_tangents() {
    let dir = tempfile::tempdir().unwrap();
    // texel (218, 128, 218) with scale 1: n ∝ (x, y, z) = 2c/255 − 1 in tangent space
    write_png(&dir.path().join("n.png"), 1, 1, vec![218, 128, 218, 255]);
    let decode = |c: f32| 2.0 * c / 255.0 - 1.0;
    let (x, y, z) = (decode(218.0), decode(128.0), decode(218.0));
    for scale in [1.0f32, 0.5] {
        let mut material = white_rough();
        material["normalTexture"] = serde_json::json!({"index": 0, "scale": scale});
        let file = quad(dir.path(), "n.gltf", material.clone(), &["n.png"], vec![]);
        let (sx, sy) = (x * scale, y * scale);
        let len = (sx * sx + sy * sy + z * z).sqrt();
        // the light shines down −Z: cosθ = n'·z
        close(
            look(&load_standalone(&file), 0.3, 0.2),
            dielectric(Color::ONE, z / len),
        );
    }
    // a given TANGENT along +y: the map's +x tilts towards +y, which the light does not see
    // (n'·z is the same) but a light from +y does
    let tangents: Vec<u8> = [0.0f32, 1.0, 0.0, 1.0]
        .repeat(4)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut material = white_rough();
    material["normalTexture"] = serde_json::json!({"index": 0});
    let file = quad(
        dir.path(),
        "t.gltf",
        material,
        &["n.png"],
        vec![Attribute {
            name: "TANGENT",
            accessor: serde_json::json!({"componentType": 5126, "count": 4, "type": "VEC4"}),
            bytes: tangents,
        }],
    );
    let scene = load_standalone(&file);
    let len = (x * x + y * y + z * z).sqrt();
    close(look(&scene, 0.3, 0.2), dielectric(Color::ONE, z / len));
    // the shading normal itself, through the library: tangent +y, bitangent n × t = −x (w = 1)
    let hit = scene
        .intersect(&Ray::new(Vec3::new(0.3, 0.2, 5.0), -Vec3::Z), f32::INFINITY)
        .unwrap();
    let mut surface = hit.surface();
    let material = scene.material(hit.material);
    let _ = material.shade(&hit, &mut surface);
    let want = Vec3::new(-y, x, z) / len;
    assert!(
        (surface.shading_normal - want).length() < 1e-5,
        "{} vs {want}",
        surface.shading_normal
    );
}

#[test]
fn metallic_roughness_texture_drives_the_mapping_per_texel() {
    let dir = tempfile::tempdir().unwrap();
    // left: dielectric (B = 0), right: metal (B = 255); both fully rough (G = 255)
    write_png(
        &dir.path().join("mr.png"),
        2,
        1,
        vec![0, 255, 0, 255, 0, 255, 255, 255],
    );
    let material = serde_json::json!({"pbrMetallicRoughness": {
        "baseColorFactor": [1, 0.5, 0.25, 1], "metallicFactor": 1, "roughnessFactor": 1,
        "metallicRoughnessTexture": {"index": 0}}});
    let scene = load_standalone(&quad(dir.path(), "mr.gltf", material, &["mr.png"], vec![]));
    let rho = Color::new(1.0, 0.5, 0.25);
    close(look(&scene, -0.5, 0.0), dielectric(rho, 1.0));
    // a rough metal: no diffuse; its highlight is ρ·8/(8π) and its uniform glossy lobe sees
    // only the black background
    close(look(&scene, 0.5, 0.0), rho / PI);
}

/// Khronos' WaterBottle ships TANGENT, a normal map and a metallic–roughness texture; its
/// materials get all three per hit, and it renders finite pixels where the bottle is.
#[test]
fn water_bottle_uses_its_tangents_normal_map_and_metal_roughness_per_texel() {
    let Some(path) = asset("scena/khronos/WaterBottle/WaterBottle.gltf") else {
        return;
    };
    let scene = load_standalone(&path);
    let m = scene
        .materials()
        .iter()
        .find(|m| m.normal_map().is_some())
        .expect("a normal-mapped material");
    let pbr = m
        .maps
        .as_ref()
        .unwrap()
        .pbr
        .as_ref()
        .expect("per-texel PBR");
    assert!(pbr.metal_rough.is_some() && pbr.base.is_some());
    for g in scene.geometries() {
        if let glint::scene::Geometry::Mesh(mesh, _) = g {
            assert!(mesh.data.tangents.is_some(), "the file's TANGENT is kept");
        }
    }
    let ray = Ray::new(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
    let v = common::radiance(&scene, ray);
    assert!(v.is_finite());
}

/// Khronos' AlphaBlendModeTest: its three MASK materials and its BLEND one, all textured,
/// become per-texel cut-outs (BLEND's at ½, as docs/gltf.md says).
#[test]
fn alpha_blend_mode_test_gets_per_texel_cut_outs() {
    let Some(path) = asset("scena/khronos/AlphaBlendModeTest/AlphaBlendModeTest.gltf") else {
        return;
    };
    let scene = load_standalone(&path);
    let cutoffs: Vec<f32> = scene
        .materials()
        .iter()
        .filter_map(|m| m.alpha_mask().map(|a| a.cutoff))
        .collect();
    let mut sorted = cutoffs.clone();
    sorted.sort_by(f32::total_cmp);
    // MatCutoff25, MatCutoffDefault, MatBlend (½), MatCutoff75
    assert_eq!(sorted, vec![0.25, 0.5, 0.5, 0.75], "{cutoffs:?}");
}
