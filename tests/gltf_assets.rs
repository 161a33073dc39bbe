//! glTF import end to end on the third-party assets that `scripts/fetch-test-assets.sh` puts in
//! tests/assets-external/ (each test prints "skipped: …" and passes when they are absent):
//!
//! - every valid asset renders through `glint render` with finite pixels;
//! - BoxTextured as .gltf, .glb and embedded .gltf gives identical images;
//! - TextureTransformTest shows its "correct" markers: see `texture_transform_test_markers`;
//! - every deliberately broken file fails with exit status 2 and one message naming the file and
//!   the problem, leaving no image, and mutations of a valid .glb never panic;
//! - `glint plan` and `glint check` list the files an asset reads, and `--verbose` shows the
//!   importer's notes.
//!
//! tests/gltf.rs covers the import on small files written by the tests themselves.

mod common;

use std::path::Path;
use std::process::Command;

use common::cli::{ok, stdout, strings, GLINT};
use common::gltf::{asset, external, import_catching_panics, load_standalone, look};
use glint::color::luminance;

/// `glint render FILE -o OUT --quiet` at 64 × 48, with `extra` arguments.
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

/// `glint check FLAGS… FILE`.
fn check(flags: &[&str], file: &Path) -> std::process::Output {
    Command::new(GLINT)
        .arg("check")
        .args(flags)
        .arg(file)
        .output()
        .unwrap()
}

/// The linear pixels of `file` rendered at 64 × 48.
fn render_exr(file: &Path) -> (u32, u32, Vec<glint::color::Color>) {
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
    if asset("assimp").is_none() || asset("scena").is_none() {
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
    let Some(dir) = asset("assimp/glTF2") else {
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
    let Some(dir) = asset("scena/khronos/TextureTransformTest") else {
        return;
    };
    let scene = load_standalone(&dir.join("TextureTransformTest.gltf"));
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
    let Some(dir) = asset("assimp/glTF2") else {
        return;
    };
    for (rel, message) in BROKEN {
        let file = dir.join(rel);
        let out_dir = tempfile::tempdir().unwrap();
        for command in ["render", "check"] {
            let output = if command == "render" {
                render(&file, &out_dir.path().join("out.png"), &[])
            } else {
                check(&[], &file)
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
    let Some(dir) = asset("assimp/glTF2/cameras") else {
        return;
    };
    let output = check(&[], &dir.join("Cameras.gltf"));
    let stdout = stdout(&output);
    assert!(output.status.success(), "{stdout}");
    assert!(
        stdout.contains("gltf:") && stdout.contains("triangles:"),
        "{stdout}"
    );
}

/// Byte mutations and truncations of BoxTextured.glb (header, JSON, binary chunk and PNG):
/// never a panic.
#[test]
fn mutated_glb_never_panics() {
    let Some(dir) = asset("assimp/glTF2/BoxTextured-glTF-Binary") else {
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
        let result = import_catching_panics(&path);
        assert!(result.is_ok(), "variant {k} panicked");
    }
}

/// `glint plan` ships a glTF file with its external buffer and image, standalone and as a TOML
/// geometry (`[camera] from`, which names such a geometry, is covered by references.rs's unit
/// test: BoxTextured has no camera).
#[test]
fn plan_inputs_include_gltf_buffers_and_images() {
    let Some(dir) = asset("assimp/glTF2/BoxTextured-glTF") else {
        return;
    };
    let plan = |scene: &Path| -> Vec<String> {
        let out = ok(Command::new(GLINT)
            .arg("plan")
            .arg(scene)
            .args(["--parts", "2"])
            .output()
            .unwrap());
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        strings(&json["inputs"])
            .into_iter()
            .map(String::from)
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
    let out = check(&["--verbose"], &scene);
    let text = stdout(&out);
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
    let Some(dir) = asset("assimp/glTF2/ClearCoat-glTF") else {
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
    assert!(stdout(&check(&[], &file)).contains(note));
}
