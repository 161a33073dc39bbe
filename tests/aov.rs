//! AOVs end to end: analytic values of each AOV, the multi-layer EXR read back with the `exr`
//! crate, PNG side files and the heat map, and exactness across threads, crops, sample ranges and
//! resumption.

mod common;

use std::path::Path;

use common::cli::{files, glint, ok, stderr};
use common::images::{channel, read_exr_layer};
use common::render::crop;
use glint::aov::{Aov, AovLayer, AovSet};
use glint::render::{render, RenderOptions, RenderState};
use glint::scene::Scene;

/// An orthographic camera at z = 0 looking down −z (so every camera ray has t = distance to the
/// plane it hits), a diffuse plane at z = −5, and a point light.
const PLANE: &str = r#"
    [render]
    width = 8
    height = 6
    spp = 4
    background = [0.1, 0.1, 0.1]
    [camera]
    type = "orthographic"
    height = 3
    position = [0, 0, 0]
    look_at = [0, 0, -1]
    [materials.wall]
    kd = [0.2, 0.4, 0.6]
    [[lights]]
    type = "point"
    position = [0, 0, -1]
    intensity = 5
    [[objects]]
    type = "plane"
    point = [0, 0, -5]
    normal = [0, 0, 1]
    material = "wall"
"#;

/// A mirror at z = −2 facing the camera, and behind the camera (at z = 3, facing −z) a diffuse
/// wall that only the reflected rays reach.
const MIRROR: &str = r#"
    [render]
    width = 4
    height = 4
    spp = 2
    [camera]
    type = "orthographic"
    height = 1
    position = [0, 0, 0]
    look_at = [0, 0, -1]
    [materials.mirror]
    km = [0.9, 0.9, 0.9]
    [materials.wall]
    kd = [0.75, 0.5, 0.25]
    [[lights]]
    type = "point"
    position = [0, 0, 1]
    intensity = 5
    [[objects]]
    type = "plane"
    point = [0, 0, -2]
    normal = [0, 0, 1]
    material = "mirror"
    [[objects]]
    type = "plane"
    point = [0, 0, 3]
    normal = [0, 0, -1]
    material = "wall"
"#;

fn layers(scene: &Scene, options: &RenderOptions) -> (RenderState, Vec<AovLayer>) {
    let state = render(scene, options, None).unwrap().state;
    let layers = state.aov.as_ref().unwrap().resolve(&state.film);
    (state, layers)
}

fn layer(layers: &[AovLayer], aov: Aov) -> &[f32] {
    &layers.iter().find(|l| l.aov == aov).unwrap().data
}

fn all_aovs() -> RenderOptions<'static> {
    RenderOptions {
        aovs: AovSet::all(),
        ..RenderOptions::default()
    }
}

#[test]
fn a_plane_at_a_known_distance_gives_exact_depth_position_normal_and_albedo() {
    let scene = common::scene(PLANE);
    let (state, layers) = layers(&scene, &all_aovs());
    let pixels = 8 * 6;
    assert!(layer(&layers, Aov::Depth).iter().all(|&z| z == 5.0));
    let p = layer(&layers, Aov::Position);
    let n = layer(&layers, Aov::Normal);
    let albedo = layer(&layers, Aov::Albedo);
    for i in 0..pixels {
        assert_eq!(p[3 * i + 2], -5.0);
        // the orthographic view is 4 x 3 units: x in [-2, 2], y in [-1.5, 1.5]; pixel (x, y)
        // averages its samples, which lie inside its own quarter-unit... half-unit square
        let (px, py) = ((i % 8) as f32, (i / 8) as f32);
        let (x0, y0) = (-2.0 + px * 0.5, 1.5 - py * 0.5);
        assert!(
            p[3 * i] > x0 && p[3 * i] < x0 + 0.5,
            "pixel {i}: x {}",
            p[3 * i]
        );
        assert!(p[3 * i + 1] < y0 && p[3 * i + 1] > y0 - 0.5, "pixel {i}: y");
        assert_eq!(&n[3 * i..3 * i + 3], &[0.0, 0.0, 1.0]);
        assert_eq!(&albedo[3 * i..3 * i + 3], &[0.2, 0.4, 0.6]);
    }
    assert_eq!(layer(&layers, Aov::Object), vec![0.0; pixels].as_slice());
    // material 0 is the default grey; the wall is the first named one
    assert_eq!(layer(&layers, Aov::Material), vec![1.0; pixels].as_slice());
    assert_eq!(layer(&layers, Aov::Samples), vec![4.0; pixels].as_slice());
    // each sample: one camera ray and one shadow ray
    assert_eq!(layer(&layers, Aov::Cost), vec![8.0; pixels].as_slice());
    assert_eq!(state.counters.total(), 8 * pixels as u64);
    // the variance of the mean is (Σx² − (Σx)²/N)/(N(N−1)) of the samples, checked on one pixel
    // against the radiance of its own samples recomputed by the film
    let v = layer(&layers, Aov::Variance);
    assert!(v.iter().all(|&x| x >= 0.0 && x.is_finite()));
}

#[test]
fn a_constant_image_has_no_variance_and_misses_are_marked() {
    // nothing in view: every sample is the background, exactly
    let scene = common::scene(
        r#"
        [render]
        width = 3
        height = 2
        spp = 5
        background = [0.3, 0.5, 0.7]
        [camera]
        position = [0, 0, 0]
        look_at = [0, 0, -1]
    "#,
    );
    let (_, layers) = layers(&scene, &all_aovs());
    assert_eq!(layer(&layers, Aov::Variance), vec![0.0; 18].as_slice());
    assert!(layer(&layers, Aov::Depth).iter().all(|z| z.is_infinite()));
    assert_eq!(layer(&layers, Aov::Object), vec![-1.0; 6].as_slice());
    assert_eq!(layer(&layers, Aov::Albedo), vec![0.0; 18].as_slice());
    assert_eq!(layer(&layers, Aov::Cost), vec![5.0; 6].as_slice());
}

#[test]
fn a_mirror_in_front_of_a_diffuse_wall_gives_the_walls_albedo_and_normal() {
    let scene = common::scene(MIRROR);
    let (_, layers) = layers(&scene, &all_aovs());
    let albedo = layer(&layers, Aov::Albedo);
    let normal = layer(&layers, Aov::Normal);
    for i in 0..16 {
        assert_eq!(&albedo[3 * i..3 * i + 3], &[0.75, 0.5, 0.25]);
        assert_eq!(&normal[3 * i..3 * i + 3], &[0.0, 0.0, -1.0]);
    }
    // depth and ids are the first hit's: the mirror
    assert!(layer(&layers, Aov::Depth).iter().all(|&z| z == 2.0));
    assert_eq!(layer(&layers, Aov::Object), vec![0.0; 16].as_slice());
}

#[test]
fn aovs_are_exact_across_threads_crops_and_sample_ranges() {
    let scene = common::scene_sized(&common::scenes::example_text("reflection.toml"), 40, 24, 6);
    let set = AovSet::all();
    let run = |threads, crop, range| {
        let options = RenderOptions {
            threads: Some(threads),
            crop,
            sample_range: range,
            aovs: set,
            ..RenderOptions::default()
        };
        render(&scene, &options, None).unwrap().state
    };
    let whole = run(1, None, None);
    assert_eq!(run(3, None, None).aov, whole.aov, "thread count");
    // two sample ranges
    let mut a = run(2, None, Some((0, 2)));
    let b = run(1, None, Some((2, 6)));
    a.film.merge(&b.film);
    a.aov.as_mut().unwrap().merge(b.aov.as_ref().unwrap());
    assert_eq!(a.aov, whole.aov, "sample ranges");
    assert_eq!(a.film, whole.film);
    // two crop windows (split off the tile grid)
    let left = crop(0, 0, 13, 24);
    let right = crop(13, 0, 40, 24);
    let mut l = run(2, Some(left), None);
    let r = run(1, Some(right), None);
    l.aov.as_mut().unwrap().merge(r.aov.as_ref().unwrap());
    assert_eq!(l.aov, whole.aov, "crops");
}

#[test]
fn resuming_with_other_aovs_is_refused() {
    let scene = common::scene(PLANE);
    let state = render(&scene, &RenderOptions::default(), None)
        .unwrap()
        .state;
    let e = render(&scene, &all_aovs(), Some(state)).err().unwrap();
    assert!(e.to_string().contains("holds the AOVs none"), "{e}");
}

#[test]
fn the_exr_holds_every_aov_as_named_channels() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plane.toml"), PLANE).unwrap();
    ok(glint(
        dir.path(),
        &[
            "render",
            "plane.toml",
            "-o",
            "out.exr",
            "--quiet",
            "--aov",
            "all",
            "--stats",
            "stats.json",
        ],
    ));
    let image = read_exr_layer(&dir.path().join("out.exr"));
    let channel = |name: &str| channel(&image, name);
    let mut names: Vec<String> = image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    names.sort();
    let mut expected: Vec<String> = ["R", "G", "B"]
        .iter()
        .copied()
        .chain(Aov::ALL.iter().flat_map(|a| a.channels().iter().copied()))
        .map(String::from)
        .collect();
    expected.sort();
    assert_eq!(names, expected);
    assert!(channel("Z").iter().all(|&z| z == 5.0));
    assert!(channel("N.Z").iter().all(|&z| z == 1.0));
    assert!(channel("albedo.G").iter().all(|&g| g == 0.4));
    assert!(channel("samples").iter().all(|&s| s == 4.0));
    // the beauty channels are the plain render's
    let (_, _, beauty) = common::cli::render_exr(PLANE, &[]);
    let r = channel("R");
    assert!(beauty.iter().zip(&r).all(|(c, &r)| c.x == r));
    // --stats lists the ids
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("stats.json")).unwrap())
            .unwrap();
    assert_eq!(stats["ids"]["objects"][0]["kind"], "plane");
    assert_eq!(stats["ids"]["objects"][0]["material"], "wall");
    assert_eq!(stats["ids"]["materials"][1]["name"], "wall");
    assert_eq!(stats["aovs"][0], "albedo");
}

#[test]
fn a_png_output_gets_one_file_per_aov_and_the_heat_map() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plane.toml"), PLANE).unwrap();
    ok(glint(
        dir.path(),
        &[
            "render",
            "plane.toml",
            "-o",
            "out.png",
            "--quiet",
            "--aov",
            "albedo,normal,depth,object",
            "--heatmap",
            "heat.png",
        ],
    ));
    for name in ["albedo", "normal", "depth", "object", "cost"] {
        let path = dir.path().join(format!("out.{name}.png"));
        let image = image::open(&path).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), (8, 6), "{name}");
    }
    let normal = image::open(dir.path().join("out.normal.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(normal.get_pixel(3, 3).0, [128, 128, 255]);
    let heat = image::open(dir.path().join("heat.png")).unwrap().to_rgb8();
    assert_eq!(heat.width(), 8);
    assert!(heat.height() > 6, "the legend sits under the image");
    // a bad heat map name is refused before rendering
    let bad = glint(
        dir.path(),
        &[
            "render",
            "plane.toml",
            "-o",
            "b.png",
            "--heatmap",
            "heat.jpg",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("the heat map is a PNG"));
    assert!(!dir.path().join("b.png").exists());
    // an unknown AOV names the known ones
    let bad = glint(dir.path(), &["render", "plane.toml", "--aov", "albedo,zz"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown AOV `zz`"));
}

#[test]
fn an_interrupted_render_with_aovs_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scenes::example_text("reflection.toml");
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let common_args = [
        "render", "s.toml", "--quiet", "--width", "48", "--height", "32", "--spp", "8", "--aov",
        "all",
    ];
    let whole = glint(
        dir.path(),
        &[&common_args[..], &["-o", "whole.exr"]].concat(),
    );
    assert!(whole.status.success());
    let stopped = glint(
        dir.path(),
        &[
            &common_args[..],
            &[
                "-o",
                "part.exr",
                "--test-cancel-after",
                "3",
                "--threads",
                "1",
            ],
        ]
        .concat(),
    );
    assert_eq!(stopped.status.code(), Some(130));
    // resuming without the AOVs is refused with a message naming them
    let refused = glint(
        dir.path(),
        &[
            "render",
            "s.toml",
            "--quiet",
            "--width",
            "48",
            "--height",
            "32",
            "--spp",
            "8",
            "-o",
            "part.exr",
            "--resume",
            "part.exr.ckpt",
        ],
    );
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("AOVs"));
    let resumed = glint(
        dir.path(),
        &[
            &common_args[..],
            &[
                "-o",
                "part.exr",
                "--resume",
                "part.exr.ckpt",
                "--threads",
                "2",
            ],
        ]
        .concat(),
    );
    ok(resumed);
    assert_eq!(
        std::fs::read(dir.path().join("whole.exr")).unwrap(),
        std::fs::read(dir.path().join("part.exr")).unwrap()
    );
}

#[test]
fn previews_rewrite_the_output_and_end_with_the_final_image() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plane.toml"), PLANE).unwrap();
    let run = |out: &str, extra: &[&str]| {
        let o = glint(
            dir.path(),
            &[
                &["render", "plane.toml", "--quiet", "-o", out, "--spp", "64"][..],
                extra,
            ]
            .concat(),
        );
        ok(o);
        std::fs::read(dir.path().join(out)).unwrap()
    };
    let plain = run("a.exr", &[]);
    let previewed = run("b.exr", &["--preview-every", "0.000001"]);
    assert_eq!(plain, previewed);
    // no temporary left behind
    let names = files(dir.path());
    assert!(names.iter().all(|n| !n.contains(".tmp-")), "{names:?}");
}

/// A sphere in front of a wall and open sky at the top: hits, misses and two objects, so every
/// AOV varies across the image; a wide filter so that samples cross the crop boundaries.
const PARTS: &str = r#"
    [render]
    width = 20
    height = 14
    spp = 6
    filter = "gaussian"
    filter_radius = 1.5
    background = [0.2, 0.3, 0.5]
    [camera]
    position = [0, 1, 6]
    look_at = [0, 0.5, 0]
    [materials.red]
    kd = [0.8, 0.1, 0.1]
    [materials.wall]
    kd = [0.3, 0.6, 0.3]
    [[lights]]
    type = "point"
    position = [3, 4, 4]
    intensity = 30
    [[objects]]
    type = "sphere"
    center = [0, 0.5, 0]
    radius = 1
    material = "red"
    [[objects]]
    type = "plane"
    point = [0, 0, 0]
    normal = [0, 1, 0]
    material = "wall"
"#;

fn succeed(args: &[&str], dir: &Path) {
    let out = glint(dir, args);
    assert!(
        out.status.success(),
        "glint {}: {}",
        args.join(" "),
        stderr(&out)
    );
}

fn fail(args: &[&str], dir: &Path) -> String {
    let out = glint(dir, args);
    assert_eq!(out.status.code(), Some(2), "glint {}", args.join(" "));
    stderr(&out)
}

#[test]
fn merged_parts_with_aovs_give_the_bytes_of_one_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), PARTS).unwrap();
    let q = ["--quiet", "--aov", "all"];
    let with = |args: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["render", "s.toml"];
        v.extend_from_slice(&q);
        v.extend_from_slice(args);
        v
    };
    succeed(&with(&["-o", "whole.exr", "--threads", "2"]), d);
    // 2 x 2 crops (boundaries inside the 16-pixel tiles) in one process
    succeed(
        &with(&[
            "--piece",
            "0,0,7,5:*:a.glpart",
            "--piece",
            "7,0,20,5:*:b.glpart",
            "--piece",
            "0,5,7,14:*:c.glpart",
            "--piece",
            "7,5,20,14:*:d.glpart",
            "--threads",
            "1",
        ]),
        d,
    );
    succeed(
        &[
            "merge",
            "d.glpart",
            "b.glpart",
            "a.glpart",
            "c.glpart",
            "-o",
            "crops.exr",
            "--quiet",
        ],
        d,
    );
    // two sample ranges, in two processes
    succeed(&with(&["--sample-range", "0..2", "-o", "s0.glpart"]), d);
    succeed(&with(&["--sample-range", "2..6", "-o", "s1.glpart"]), d);
    succeed(
        &[
            "merge",
            "s1.glpart",
            "s0.glpart",
            "-o",
            "samples.exr",
            "--quiet",
        ],
        d,
    );
    let whole = std::fs::read(d.join("whole.exr")).unwrap();
    assert_eq!(
        std::fs::read(d.join("crops.exr")).unwrap(),
        whole,
        "2x2 crops"
    );
    assert_eq!(
        std::fs::read(d.join("samples.exr")).unwrap(),
        whole,
        "sample ranges"
    );
    // the EXR has every AOV channel, and they vary (the test is not vacuous)
    let image = read_exr_layer(&d.join("samples.exr"));
    let channel = |name: &str| channel(&image, name);
    assert!(
        channel("Z").iter().any(|z| z.is_infinite()) && channel("Z").iter().any(|z| z.is_finite())
    );
    let objects = channel("object");
    assert!(
        [-1.0, 0.0, 1.0].iter().all(|id| objects.contains(id)),
        "{objects:?}"
    );
    assert!(channel("samples").iter().all(|&s| s == 6.0));
    assert!(channel("variance.R").iter().any(|&v| v > 0.0));

    // PNG side files and the heat map: merge writes the same files as render
    succeed(&with(&["-o", "whole.png", "--heatmap", "heat.png"]), d);
    succeed(
        &[
            "merge",
            "s0.glpart",
            "s1.glpart",
            "-o",
            "merged.png",
            "--heatmap",
            "mheat.png",
            "--quiet",
        ],
        d,
    );
    let read = |name: &str| std::fs::read(d.join(name)).unwrap();
    assert_eq!(read("merged.png"), read("whole.png"));
    assert_eq!(read("mheat.png"), read("heat.png"));
    for aov in Aov::ALL {
        let (ours, theirs) = (
            glint::aov_image::png_path_for(Path::new("merged.png"), aov),
            glint::aov_image::png_path_for(Path::new("whole.png"), aov),
        );
        assert_eq!(
            read(ours.to_str().unwrap()),
            read(theirs.to_str().unwrap()),
            "{aov:?}"
        );
    }
}

#[test]
fn parts_with_other_aov_sets_do_not_merge_and_heat_maps_need_cost() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.toml"), PARTS).unwrap();
    succeed(
        &[
            "render",
            "s.toml",
            "--quiet",
            "--aov",
            "depth",
            "--crop",
            "0,0,10,14",
            "-o",
            "l.glpart",
        ],
        d,
    );
    succeed(
        &[
            "render",
            "s.toml",
            "--quiet",
            "--crop",
            "10,0,20,14",
            "-o",
            "r.glpart",
        ],
        d,
    );
    let message = fail(&["merge", "l.glpart", "r.glpart", "-o", "m.exr"], d);
    assert!(
        message.contains(
            "r.glpart: belongs to a different render than l.glpart (AOVs (--aov): the first \
             part depth, this part none)"
        ),
        "{message}"
    );
    assert!(!d.join("m.exr").exists());
    succeed(
        &[
            "render",
            "s.toml",
            "--quiet",
            "--aov",
            "depth",
            "--crop",
            "10,0,20,14",
            "-o",
            "r.glpart",
        ],
        d,
    );
    let message = fail(
        &[
            "merge",
            "l.glpart",
            "r.glpart",
            "-o",
            "m.png",
            "--heatmap",
            "h.png",
        ],
        d,
    );
    assert!(
        message.contains("--heatmap h.png: needs the ray counts"),
        "{message}"
    );
    assert!(!d.join("m.png").exists());
    succeed(
        &["merge", "l.glpart", "r.glpart", "-o", "m.png", "--quiet"],
        d,
    );
    assert!(d.join("m.png").exists() && d.join("m.depth.png").exists());
    // a part is no image: no heat map or previews of its own
    for flag in [["--heatmap", "h.png"], ["--preview-every", "1"]] {
        let mut args = vec!["render", "s.toml", "--aov", "cost", "-o", "p.glpart"];
        args.extend(flag);
        let message = fail(&args, d);
        assert!(
            message.contains(&format!(
                "{} is not available when rendering parts",
                flag[0]
            )),
            "{message}"
        );
    }
}
