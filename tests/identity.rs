//! A render's identity is the scene's content, not the machine: checkpoints written with the
//! portable kernels resume with the AVX2 ones to the same bytes (and the other way round), and
//! the identity of a grouped, moving scene survives a change of BVH build parameters.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::cli::{assert_status, ok, render_command};
use glint::checkpoint::RenderIdentity;
use glint::scene_file::parse_scene_builder;

/// A mesh (read from `quad.obj`), an instanced group that moves, a glossy material (many Sobol
/// dimensions) and soft shadows: every vector kernel is on the path of some ray.
const SCENE: &str = r#"
[render]
width = 48
height = 32
spp = 8
glossy_samples = 2

[camera]
position = [0, 1.5, 6]
look_at = [0, 0.5, 0]
shutter = [0, 1]

[materials.floor]
kd = [0.7, 0.7, 0.7]
ks = [0.3, 0.3, 0.3]
gloss = 0.2

[materials.red]
kd = [0.8, 0.2, 0.1]

[[lights]]
type = "rect"
corner = [-1, 4, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0, 2]
radiance = [6, 6, 6]
samples = 2

[geometry.pair]
type = "group"
objects = [
  { type = "sphere", center = [-0.6, 0.5, 0], radius = 0.4 },
  { type = "mesh", file = "quad.obj", transform = [{ translate = [0.6, 0.5, 0] }] },
]

[[objects]]
type = "mesh"
file = "quad.obj"
material = "floor"
transform = [{ scale = 4 }, { rotate = { axis = [1, 0, 0], degrees = -90 } }]

[[objects]]
type = "instance"
geometry = "pair"
material = "red"
velocity = [0.3, 0, 0]
"#;

const QUAD_OBJ: &str = "v -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\n\
                        f 1 2 3\nf 1 3 4\n";

fn workspace() -> tempfile::TempDir {
    let dir = common::cli::workspace(SCENE);
    std::fs::write(dir.path().join("quad.obj"), QUAD_OBJ).unwrap();
    dir
}

fn run(dir: &Path, kernels: &str, output: &str, extra: &[&str]) -> Output {
    render_command(dir, output, extra)
        .env("GLINT_KERNELS", kernels)
        .output()
        .unwrap()
}

/// Interrupts a render with `first` kernels, resumes it with `second`, and returns the image.
fn interrupted_then_resumed(dir: &Path, first: &str, second: &str) -> Vec<u8> {
    let output = format!("{first}-{second}.png");
    let out = run(dir, first, &output, &["--test-cancel-after", "4"]);
    assert_status(&out, 130);
    let checkpoint = format!("{output}.ckpt");
    assert!(dir.join(&checkpoint).exists());
    ok(run(dir, second, &output, &["--resume", &checkpoint]));
    std::fs::read(dir.join(&output)).unwrap()
}

#[test]
fn checkpoints_move_between_the_portable_and_the_avx2_kernels_to_identical_bytes() {
    if !common::has_avx2() {
        println!("skipped: no AVX2");
        return;
    }
    let dir = workspace();
    ok(run(
        dir.path(),
        "auto",
        "reference.png",
        &["--stats", "auto.json"],
    ));
    let reference = std::fs::read(dir.path().join("reference.png")).unwrap();
    let stats = std::fs::read_to_string(dir.path().join("auto.json")).unwrap();
    assert!(stats.contains(r#""kernels": "avx2""#), "{stats}");
    let out = run(
        dir.path(),
        "portable",
        "portable.png",
        &["--stats", "portable.json"],
    );
    assert!(out.status.success());
    let stats = std::fs::read_to_string(dir.path().join("portable.json")).unwrap();
    assert!(stats.contains(r#""kernels": "portable""#), "{stats}");
    assert!(
        std::fs::read(dir.path().join("portable.png")).unwrap() == reference,
        "the portable kernels give the AVX2 kernels' image"
    );
    assert!(
        interrupted_then_resumed(dir.path(), "portable", "auto") == reference,
        "portable checkpoint resumed with AVX2"
    );
    assert!(
        interrupted_then_resumed(dir.path(), "auto", "portable") == reference,
        "AVX2 checkpoint resumed with the portable kernels"
    );
}

#[test]
fn an_unknown_kernel_selection_is_a_command_line_error() {
    let dir = workspace();
    let out = run(dir.path(), "sse9", "x.png", &[]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("GLINT_KERNELS must be `auto` or `portable`, got `sse9`"),
        "{message}"
    );
    assert!(!dir.path().join("x.png").exists());
}

fn scene_path(dir: &Path) -> PathBuf {
    dir.join("scene.toml")
}

#[test]
fn a_grouped_moving_scene_keeps_its_identity_when_bvh_build_parameters_change() {
    let dir = workspace();
    let build = |leaf: usize, bins: usize| {
        let mut builder = parse_scene_builder(SCENE, &scene_path(dir.path())).unwrap();
        builder.object_bvh.max_leaf_size = leaf;
        builder.object_bvh.bins = bins;
        builder.mesh_bvh.max_leaf_size = leaf;
        builder.mesh_bvh.bins = bins;
        builder.build().unwrap()
    };
    let default = parse_scene_builder(SCENE, &scene_path(dir.path()))
        .unwrap()
        .build()
        .unwrap();
    let other = build(1, 4);
    // the BVHs really differ (a group with two objects, leaves of one)
    assert_ne!(
        default.acceleration_bytes(),
        other.acceleration_bytes(),
        "the build parameter changed nothing"
    );
    assert!(default.counts().instances >= 2, "{:?}", default.counts());
    assert_eq!(default.content_hash(), other.content_hash());
    assert_eq!(
        RenderIdentity::of(&default, None, None),
        RenderIdentity::of(&other, None, None)
    );
    // while a change of content does change it
    let moved = parse_scene_builder(
        &SCENE.replace("velocity = [0.3, 0, 0]", "velocity = [0.3, 0, 1e-7]"),
        &scene_path(dir.path()),
    )
    .unwrap()
    .build()
    .unwrap();
    assert_ne!(moved.content_hash(), default.content_hash());
    assert!(RenderIdentity::of(&moved, None, None)
        .differences(&RenderIdentity::of(&default, None, None))
        .iter()
        .any(|d| d.contains("scene's content")));
}

#[test]
fn the_kernel_switch_does_not_change_the_identity() {
    let dir = workspace();
    let scene = || {
        parse_scene_builder(SCENE, &scene_path(dir.path()))
            .unwrap()
            .build()
            .unwrap()
    };
    let auto = scene();
    glint::accel::set_kernels(glint::accel::Kernels::Portable);
    assert_eq!(glint::accel::active_kernels(), "portable");
    let portable = scene();
    glint::accel::set_kernels(glint::accel::Kernels::Auto);
    assert_eq!(auto.content_hash(), portable.content_hash());
    assert_eq!(
        RenderIdentity::of(&auto, None, None),
        RenderIdentity::of(&portable, None, None)
    );
}
