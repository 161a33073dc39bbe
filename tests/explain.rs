//! End-to-end checks of `glint explain`: the ray tree's total is exactly the sample radiance the
//! renderer puts on the film, on every example scene; hand-derived terms on small scenes; the
//! command line's JSON, SVG and bad-input messages.

mod common;

use std::path::Path;

use common::cli::{glint, ok};
use common::render::{crop, film};
use common::scenes::point_lit_white_floor;
use glint::color::Color;
use glint::explain::observer::{Fresnel, TracedKind};
use glint::explain::tree::LobeRole;
use glint::explain::{Explainer, Outcome, RayNode, SampleTree};
use glint::film::PixelSum;
use glint::math::Vec3;
use glint::render::RenderOptions;
use glint::scene::Scene;

fn bits(c: Color) -> [u32; 3] {
    c.to_array().map(f32::to_bits)
}

fn surface(node: &RayNode) -> &glint::explain::tree::SurfaceRecord {
    match &node.outcome {
        Outcome::Surface(s) => s,
        Outcome::Miss(_) => panic!("the ray missed"),
    }
}

/// The film's sum for sample `k` of pixel `(x, y)` alone, as `glint render` accumulates it.
fn rendered_sample(scene: &Scene, x: u32, y: u32, k: u32) -> PixelSum {
    let options = RenderOptions {
        threads: Some(1),
        crop: Some(crop(x, y, x + 1, y + 1)),
        sample_range: Some((k, k + 1)),
        ..RenderOptions::default()
    };
    *film(scene, &options).pixel(x, y)
}

/// Checks one tree: every node re-evaluates to the radiance the integrator returned for it, and
/// the sample's film sum is the one the renderer accumulates.
fn check_exact(scene: &Scene, tree: &SampleTree, label: &str) {
    assert_eq!(
        bits(tree.total()),
        bits(tree.radiance),
        "{label}: tree total {:?} vs integrator {:?}",
        tree.total(),
        tree.radiance
    );
    assert_eq!(bits(tree.root.radiance), bits(tree.radiance), "{label}");
    for node in tree.root.walk() {
        assert_eq!(
            bits(node.evaluate()),
            bits(node.radiance),
            "{label}: {node:?}"
        );
    }
    let mut expected = PixelSum::default();
    expected.add_sample(tree.radiance, tree.filter_weight);
    assert_eq!(
        rendered_sample(scene, tree.x, tree.y, tree.sample),
        expected,
        "{label}: the film holds another sample than the tree's"
    );
}

#[test]
fn on_every_example_the_tree_sums_to_what_the_renderer_accumulates() {
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir("examples")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    entries.sort();
    for path in entries {
        let scene = match glint::load_scene(&path) {
            Ok(scene) => scene,
            Err(glint::SceneError::Mesh { .. }) => {
                eprintln!(
                    "skipping {}: a mesh it needs is absent (scripts/fetch-assets.sh)",
                    path.display()
                );
                continue;
            }
            Err(e) => panic!("{}: {e}", path.display()),
        };
        let s = scene.settings();
        let explainer = Explainer::new(&scene);
        let mut kinds = std::collections::BTreeSet::new();
        // a spread of pixels (corners, centre, thirds) and the first, a middle and the last sample
        let xs = [0, s.width / 3, s.width / 2, 2 * s.width / 3, s.width - 1];
        let ys = [
            0,
            s.height / 3,
            s.height / 2,
            3 * s.height / 4,
            s.height - 1,
        ];
        for (i, &x) in xs.iter().enumerate() {
            for (j, &y) in ys.iter().enumerate() {
                let k = [0, s.spp / 2, s.spp - 1][(i + j) % 3];
                let tree = explainer.sample(x, y, k).unwrap();
                check_exact(&scene, &tree, &format!("{} {x},{y} #{k}", path.display()));
                kinds.extend(
                    tree.root
                        .walk()
                        .iter()
                        .map(|n| glint::explain::text::kind_name(n)),
                );
                checked += 1;
            }
        }
        eprintln!("{}: {kinds:?}", path.display());
    }
    assert!(checked >= 25 * 10, "only {checked} samples checked");
}

/// A kd 0.5 floor under the point light of intensity 8 at (0, 2, 0), ambient 0.1, seen in a
/// narrow view from (0, 3, 3); `ball` is for a blocker.
fn shadowed() -> String {
    format!(
        r#"
[render]
width = 9
height = 9
spp = 2
ambient = [0.1, 0.1, 0.1]
[camera]
position = [0, 3, 3]
look_at = [0, 0, 0]
fov = 5
[materials.white]
kd = [0.5, 0.5, 0.5]
[materials.ball]
kd = [0.2, 0.2, 0.2]
{}"#,
        point_lit_white_floor()
    )
}

#[test]
fn a_lit_plane_has_the_hand_derived_terms() {
    let scene = common::scene(&shadowed());
    let tree = Explainer::new(&scene).sample(4, 4, 1).unwrap();
    check_exact(&scene, &tree, "lit plane");
    let s = surface(&tree.root);
    assert_eq!(tree.root.kind, TracedKind::Camera);
    assert_eq!(s.object, Some(0));
    assert_eq!(s.object_name, "objects[0] (plane)");
    assert_eq!(s.material, "white");
    assert!(s.point.length() < 0.05, "{:?}", s.point);
    assert_eq!(s.geometric_normal, Vec3::Y);
    assert!(s.entering);
    // ka defaults to kd: ka·A = 0.05
    assert_eq!(s.ambient.2, Color::splat(0.5 * 0.1));
    let direct = s.direct.as_ref().unwrap();
    assert_eq!(direct.sources.len(), 1);
    let group = &direct.sources[0];
    assert_eq!(group.name, "lights[0] (point)");
    let sample = &group.samples[0].record;
    let to_light = Vec3::new(0.0, 2.0, 0.0) - s.point;
    common::assert_close(
        sample.radiance,
        Color::splat(8.0 / to_light.length_squared()),
        1e-5,
    );
    let cosine = to_light.normalize().y;
    assert!((sample.cosine - cosine).abs() < 1e-5);
    assert!(!sample.shadow.unwrap().blocked);
    assert_eq!(group.samples[0].blocker, None);
    // E·kd·cosθ + ka·A
    common::assert_close(
        tree.radiance,
        Color::splat(8.0 / to_light.length_squared() * 0.5 * cosine + 0.05),
        1e-5,
    );
    assert_eq!(tree.root.throughput, Color::ONE);
    assert_eq!(bits(tree.root.contribution()), bits(tree.radiance));
}

#[test]
fn a_blocked_shadow_ray_names_its_blocker() {
    let toml = format!(
        "{}\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.3\nmaterial = \"ball\"\n",
        shadowed()
    );
    let scene = common::scene(&toml);
    let tree = Explainer::new(&scene).sample(4, 4, 0).unwrap();
    check_exact(&scene, &tree, "shadowed plane");
    let s = surface(&tree.root);
    assert_eq!(s.material, "white");
    let view = &s.direct.as_ref().unwrap().sources[0].samples[0];
    assert!(view.record.shadow.unwrap().blocked);
    assert_eq!(view.blocker.as_deref(), Some("objects[1] (sphere)"));
    assert_eq!(view.record.value, Some(Color::ZERO));
    // only the ambient term is left
    assert_eq!(tree.radiance, Color::splat(0.05));
}

const GLASS: &str = r#"
[render]
width = 11
height = 11
spp = 1
max_depth = 3
background = [0.2, 0.4, 0.6]
ambient = [0, 0, 0]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 2
[materials.glass]
ka = [0, 0, 0]
kd = [0, 0, 0]
kt = [1, 1, 1]
ior = 1.5
[[objects]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "glass"
"#;

#[test]
fn a_glass_ball_splits_by_fresnel_and_weighs_the_branches() {
    let scene = common::scene(GLASS);
    let tree = Explainer::new(&scene).sample(5, 5, 0).unwrap();
    check_exact(&scene, &tree, "glass");
    let s = surface(&tree.root);
    assert_eq!(s.material, "glass");
    assert!(s.direct.is_none(), "kd = ks = 0: no direct lighting");
    // at normal incidence Schlick's R is ((1 − 1.5)/(1 + 1.5))² = 0.04
    let Some((kt, Fresnel::Split { r })) = s.transmission else {
        panic!("{:?}", s.transmission)
    };
    assert_eq!(kt, Color::ONE);
    assert!((r - 0.04).abs() < 1e-4, "{r}");
    assert_eq!(s.lobes.len(), 2);
    assert_eq!(s.lobes[0].role, LobeRole::FresnelReflection);
    assert_eq!(s.lobes[1].role, LobeRole::FresnelRefraction);
    let reflected = &s.lobes[0].rays[0];
    let refracted = &s.lobes[1].rays[0];
    assert_eq!(reflected.kind, TracedKind::Reflection);
    assert_eq!(refracted.kind, TracedKind::Refraction);
    assert_eq!(reflected.depth, 1);
    // the reflected ray goes back to the camera's side and out to the background
    assert_eq!(reflected.outcome, Outcome::Miss(Color::new(0.2, 0.4, 0.6)));
    assert_eq!(reflected.throughput, Color::splat(r));
    assert_eq!(refracted.throughput, Color::splat(1.0 - r));
    // the refracted ray meets the back of the ball from inside
    let inside = surface(refracted);
    assert!(!inside.entering);
    assert!((inside.point.z + 1.0).abs() < 1e-3, "{:?}", inside.point);
    // rays at max_depth have their secondary rays cut
    let deepest = tree.root.walk().into_iter().map(|n| n.depth).max().unwrap();
    assert_eq!(deepest, 3);
    assert!(tree
        .root
        .walk()
        .iter()
        .filter(|n| n.depth == 3)
        .all(|n| match &n.outcome {
            Outcome::Surface(s) => s.depth_limited && s.lobes.is_empty(),
            Outcome::Miss(_) => true,
        }));
    // the per-branch contributions agree with the exact total to rounding
    let flat: Color = tree.root.walk().iter().map(|n| n.contribution()).sum();
    common::assert_close(flat, tree.radiance, 1e-5);
}

#[test]
fn the_json_tree_reparses_to_the_exact_radiance() {
    let out = ok(glint(
        Path::new("."),
        &[
            "explain",
            "examples/whitted.toml",
            "--pixel",
            "260,250",
            "--json",
        ],
    ));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["version"], 1);
    let sample = &doc["samples"][0];
    assert_eq!(sample["pixel"], serde_json::json!([260, 250]));
    assert_eq!(sample["exact"], true);
    assert_eq!(sample["tree"]["kind"], "camera");
    let colour = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect()
    };
    // the printed numbers are exact f32 values: the library's tree gives the same bits
    let scene = glint::load_scene(Path::new("examples/whitted.toml")).unwrap();
    let tree = Explainer::new(&scene).sample(260, 250, 0).unwrap();
    assert_eq!(colour(&sample["radiance"]), tree.radiance.to_array());
    assert_eq!(colour(&sample["total"]), tree.radiance.to_array());
    let hit = &sample["tree"]["hit"];
    assert!(hit["material"].is_string(), "{hit}");
}

#[test]
fn text_and_svg_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("tree.svg");
    let out = ok(glint(
        Path::new("."),
        &[
            "explain",
            "examples/whitted.toml",
            "--pixel",
            "250,230",
            "--samples",
            "2",
            "--svg",
            svg.to_str().unwrap(),
        ],
    ));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.matches("camera ray, depth 0").count(), 2, "{text}");
    assert_eq!(text.matches("matches bit for bit").count(), 2, "{text}");
    assert!(text.contains("material \""), "{text}");
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg"), "{drawing}");
    assert!(drawing.trim_end().ends_with("</svg>"));
    assert!(drawing.contains("<circle"), "spheres are drawn as circles");

    let crop = dir.path().join("crop.svg");
    let out = glint(
        Path::new("."),
        &[
            "explain",
            "examples/whitted.toml",
            "--crop",
            "300,200,304,203",
            "--json",
            "--svg",
            crop.to_str().unwrap(),
        ],
    );
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["samples"].as_array().unwrap().len(), 12);
    assert!(std::fs::read_to_string(&crop)
        .unwrap()
        .contains("first bounces"));
}

#[test]
fn bad_requests_get_one_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (
            &["--pixel", "640,0"],
            "--pixel: pixel 640,0 is outside the 640x480 image of examples/whitted.toml",
        ),
        (&["--pixel", "3"], "--pixel: expected a pixel X,Y"),
        (
            &["--pixel", "1,1", "--sample", "4"],
            "--sample: sample 4 is not below the scene's 4 samples per pixel",
        ),
        (
            &["--pixel", "1,1", "--samples", "0"],
            "--samples: must be at least 1",
        ),
        (
            &["--crop", "5,5,5,9"],
            "--crop: the window 5,5,5,9 is empty",
        ),
        (
            &["--crop", "0,0,640,480"],
            "glint explain traces at most 4096",
        ),
        (&[], "give the pixel to explain with --pixel X,Y"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["explain", "examples/whitted.toml"];
        args.extend_from_slice(extra);
        let out = glint(Path::new("."), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(out.stdout.is_empty());
    }
    // an SVG that cannot be written: exit 1, nothing left behind
    let target = dir.path().join("missing").join("tree.svg");
    let out = glint(
        Path::new("."),
        &[
            "explain",
            "examples/whitted.toml",
            "--pixel",
            "1,1",
            "--svg",
            target.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot write"));
    assert!(!target.exists());
    // a missing scene
    let out = glint(Path::new("."), &["explain", "nope.toml", "--pixel", "1,1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}

/// Glossy glass (one branch chosen by R past the first glossy event), a glossy mirror, an
/// emissive quad and an environment light: every kind of term the integrator has.
const DISTRIBUTION: &str = r#"
[render]
width = 24
height = 16
spp = 6
max_depth = 5
glossy_samples = 2
ambient = [0.02, 0.02, 0.02]
[environment]
color = [0.3, 0.35, 0.4]
samples = 3
[camera]
position = [0, 1.2, 5]
look_at = [0, 0.8, 0]
fov = 40
[materials.frosted]
ka = [0, 0, 0]
ks = [0.3, 0.3, 0.3]
shininess = 40
kt = [0.9, 0.9, 0.9]
ior = 1.5
gloss = 0.15
[materials.brushed]
kd = [0.1, 0.1, 0.1]
km = [0.8, 0.7, 0.6]
gloss = 0.1
[materials.lamp]
ke = [4, 4, 3]
emit_samples = 2
[materials.floor]
kd = [0.6, 0.6, 0.6]
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[objects]]
type = "sphere"
center = [-0.7, 0.7, 0]
radius = 0.7
material = "frosted"
[[objects]]
type = "sphere"
center = [0.8, 0.6, -0.4]
radius = 0.6
material = "brushed"
[[objects]]
type = "quad"
corner = [-1, 2.5, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0, 2]
material = "lamp"
"#;

#[test]
fn glossy_dielectrics_emitters_and_the_environment_sum_exactly() {
    let scene = common::scene(DISTRIBUTION);
    let explainer = Explainer::new(&scene);
    let (mut choices, mut environment, mut emitters, mut glossy_refractions) = (0, 0, 0, 0);
    for y in (0..16).step_by(3) {
        for x in (0..24).step_by(3) {
            for k in 0..6 {
                let tree = explainer.sample(x, y, k).unwrap();
                check_exact(&scene, &tree, &format!("distribution {x},{y} #{k}"));
                for node in tree.root.walk() {
                    if node.lobe == Some(glint::explain::observer::GlossyLobe::Refraction) {
                        glossy_refractions += 1;
                    }
                    let Outcome::Surface(s) = &node.outcome else {
                        continue;
                    };
                    if matches!(s.transmission, Some((_, Fresnel::Choice { .. }))) {
                        choices += 1;
                    }
                    for group in s.direct.iter().flat_map(|d| &d.sources) {
                        match group.source {
                            glint::explain::observer::LightSource::Environment => environment += 1,
                            glint::explain::observer::LightSource::Emitter(_) => emitters += 1,
                            _ => {}
                        }
                    }
                }
            }
        }
    }
    assert!(choices > 0, "no glossy dielectric chose a branch");
    assert!(glossy_refractions > 0);
    assert!(environment > 0 && emitters > 0, "{environment} {emitters}");
}
