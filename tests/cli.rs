//! The command line as a newcomer meets it, driven through the `glint` binary: one-line errors
//! for bad flags, outputs checked before rendering, `--stats` timings, `check`'s lighting
//! warnings, and the hint to fetch missing assets.

mod common;

use std::path::Path;

use common::cli::{assert_status, files, glint, one_line_error, stdout, workspace};

/// A small, quick scene: a lit sphere on a floor.
const SCENE: &str = r#"
[render]
width = 24
height = 16
spp = 2

[camera]
position = [0, 1, 4]
look_at = [0, 0.5, 0]

[materials.white]
kd = [0.8, 0.8, 0.8]

[[lights]]
type = "point"
position = [2, 4, 3]
intensity = 30

[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "white"

[[objects]]
type = "sphere"
center = [0, 0.5, 0]
radius = 0.5
material = "white"
"#;

#[test]
fn negative_and_out_of_range_sizes_are_one_line_with_glints_range() {
    let ws = workspace(SCENE);
    for args in [
        &["--width", "-5"][..],
        &["--width=-5"],
        &["--width", "0"],
        &["--height", "40000"],
    ] {
        let mut all = vec!["render", "scene.toml", "-o", "out.png"];
        all.extend_from_slice(args);
        let message = one_line_error(&glint(ws.path(), &all));
        assert!(message.contains("from 1 to 32768"), "{args:?}: {message}");
        assert!(
            !message.contains("4294967295") && !message.contains("-- -5"),
            "{args:?}: a contradicting range or a `-- -5` tip: {message}"
        );
    }
    let message = one_line_error(&glint(
        ws.path(),
        &["render", "scene.toml", "--spp", "many"],
    ));
    assert!(message.contains("expected a whole number"), "{message}");
    assert_eq!(files(ws.path()), ["scene.toml"], "nothing rendered");
}

#[test]
fn unknown_flags_and_missing_arguments_are_one_line() {
    let ws = workspace(SCENE);
    let message = one_line_error(&glint(ws.path(), &["render", "scene.toml", "--bogus"]));
    assert!(
        message.contains("--bogus") && message.contains("glint render --help"),
        "{message}"
    );
    let message = one_line_error(&glint(ws.path(), &["render"]));
    assert!(message.contains("SCENE"), "{message}");
    let message = one_line_error(&glint(ws.path(), &["draw", "scene.toml"]));
    assert!(message.contains("draw"), "{message}");
}

#[test]
fn help_and_version_still_print_and_exit_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = glint(dir.path(), &["--version"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(stdout(&out).starts_with("glint "), "{}", stdout(&out));
    let out = glint(dir.path(), &["render", "--help"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(stdout(&out).contains("--width"), "{}", stdout(&out));
}

#[test]
fn threads_zero_means_one_per_core_and_gives_the_same_image() {
    let ws = workspace(SCENE);
    for (threads, name) in [("0", "zero.png"), ("1", "one.png")] {
        let out = glint(
            ws.path(),
            &[
                "render",
                "scene.toml",
                "-o",
                name,
                "--threads",
                threads,
                "--quiet",
            ],
        );
        assert_status(&out, 0);
    }
    assert_eq!(
        std::fs::read(ws.path().join("zero.png")).unwrap(),
        std::fs::read(ws.path().join("one.png")).unwrap()
    );
    let message = one_line_error(&glint(
        ws.path(),
        &["render", "scene.toml", "--threads", "-1"],
    ));
    assert!(message.contains("from 0 to"), "{message}");
}

#[test]
fn outputs_that_cannot_be_created_fail_before_rendering() {
    // a render long enough (about a second) that failing after it would be noticed
    let ws = workspace(&SCENE.replace("spp = 2", "spp = 4096"));
    std::fs::create_dir(ws.path().join("image.png.ckpt")).unwrap();
    let cases: [(&[&str], &str); 4] = [
        (
            &["-o", "missing/out.png"],
            "the folder missing does not exist",
        ),
        (
            &["-o", "out.png", "--stats", "nowhere/stats.json"],
            "the folder nowhere does not exist",
        ),
        // the checkpoint is written beside the output on an interruption
        (
            &["-o", "image.png"],
            "image.png.ckpt: cannot create the checkpoint",
        ),
        (
            &["-o", "out.png", "--stats", "."],
            "cannot create the statistics",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["render", "scene.toml", "--quiet"];
        all.extend_from_slice(args);
        let started = std::time::Instant::now();
        let message = one_line_error(&glint(ws.path(), &all));
        assert!(message.contains(expected), "{args:?}: {message}");
        assert!(message.contains("nothing was rendered"), "{message}");
        assert!(
            started.elapsed() < std::time::Duration::from_millis(900),
            "{args:?} took {:?}: it rendered first",
            started.elapsed()
        );
        assert_eq!(
            files(ws.path()),
            ["image.png.ckpt", "scene.toml"],
            "{args:?}"
        );
    }
}

#[test]
fn stats_report_the_whole_run_and_each_part() {
    let ws = workspace(SCENE);
    let out = glint(
        ws.path(),
        &[
            "render",
            "scene.toml",
            "-o",
            "out.exr",
            "--stats",
            "stats.json",
            "--quiet",
        ],
    );
    assert_status(&out, 0);
    let text = std::fs::read_to_string(ws.path().join("stats.json")).unwrap();
    let stats: serde_json::Value = serde_json::from_str(&text).unwrap();
    let seconds = |key: &str| {
        stats[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing in {text}"))
    };
    let parts = [
        "parse_seconds",
        "build_seconds",
        "resume_seconds",
        "render_seconds",
        "write_seconds",
    ];
    let sum: f64 = parts.iter().map(|k| seconds(k)).sum();
    for key in parts {
        assert!(seconds(key) >= 0.0, "{key}");
    }
    assert!(seconds("render_seconds") > 0.0 && seconds("write_seconds") > 0.0);
    assert_eq!(seconds("resume_seconds"), 0.0, "no --resume");
    assert!(
        seconds("wall_seconds") >= sum,
        "wall {} < sum of parts {sum}",
        seconds("wall_seconds")
    );
    assert!(seconds("wall_seconds") > seconds("render_seconds"));
    assert!(seconds("build_seconds") >= seconds("acceleration_build_seconds"));
}

#[test]
fn a_missing_mesh_under_assets_names_the_fetch_script() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("examples")).unwrap();
    let scene =
        format!("{SCENE}\n[[objects]]\ntype = \"mesh\"\nfile = \"../assets/not-fetched.ply\"\n");
    std::fs::write(dir.path().join("examples/scene.toml"), &scene).unwrap();
    std::fs::write(
        dir.path().join("elsewhere.toml"),
        scene.replace("../assets/", ""),
    )
    .unwrap();
    for command in ["check", "render"] {
        let message = one_line_error(&glint(dir.path(), &[command, "examples/scene.toml"]));
        assert!(
            message.contains("not-fetched.ply") && message.contains("scripts/fetch-assets.sh"),
            "{command}: {message}"
        );
    }
    // a missing mesh elsewhere is the user's own file: no such hint
    let message = one_line_error(&glint(dir.path(), &["check", "elsewhere.toml"]));
    assert!(
        message.contains("not-fetched.ply") && !message.contains("fetch-assets"),
        "{message}"
    );
}

fn check(scene: &str) -> String {
    let ws = workspace(scene);
    let out = glint(ws.path(), &["check", "scene.toml"]);
    assert_status(&out, 0);
    stdout(&out)
}

/// `SCENE` lit by one rect light 3 units up, with `edge1 × edge2` along ±y.
fn rect_lit(facing_down: bool) -> String {
    let (e1, e2) = if facing_down {
        ("[1, 0, 0]", "[0, 0, 1]")
    } else {
        ("[0, 0, 1]", "[1, 0, 0]")
    };
    SCENE.replace(
        "[[lights]]\ntype = \"point\"\nposition = [2, 4, 3]\nintensity = 30",
        &format!(
            "[[lights]]\ntype = \"rect\"\ncorner = [-0.5, 3, -0.5]\nedge1 = {e1}\nedge2 = {e2}\n\
             radiance = [10, 10, 10]"
        ),
    )
}

#[test]
fn check_shows_where_area_lights_emit_and_warns_when_they_light_nothing() {
    let down = check(&rect_lit(true));
    assert!(
        down.contains("rect (16 samples) emitting towards [0, -1, 0]"),
        "{down}"
    );
    assert!(!down.contains("warning"), "{down}");

    // facing up, away from the floor (an infinite plane below it, parallel) and the sphere
    let up = rect_lit(false).replace(
        "type = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]",
        "type = \"box\"\nmin = [-5, -1, -5]\nmax = [5, 0, 5]",
    );
    let report = check(&up);
    assert!(report.contains("emitting towards [0, 1, 0]"), "{report}");
    assert!(
        report.contains(
            "warning:   lights[0] (rect) emits towards [0, 1, 0] and no object lies on that side"
        ),
        "{report}"
    );
    // an infinite plane that is not parallel reaches the light's front side
    let tilted = rect_lit(false).replace("normal = [0, 1, 0]", "normal = [0, 1, 0.1]");
    assert!(!check(&tilted).contains("warning"), "{}", check(&tilted));
    // a parallel plane below a light facing up is behind it
    assert!(check(&rect_lit(false)).contains("no object lies on that side"));
}

#[test]
fn check_warns_about_a_scene_without_lights_or_objects() {
    let no_lights = SCENE.replace(
        "[[lights]]\ntype = \"point\"\nposition = [2, 4, 3]\nintensity = 30",
        "",
    );
    let report = check(&no_lights);
    assert!(
        report.contains("warning:   the scene has no lights"),
        "{report}"
    );
    // an environment lights the scene: no warning
    let sky = format!("{no_lights}\n[environment]\ncolor = [0.5, 0.5, 0.5]\n");
    assert!(!check(&sky).contains("no lights"), "{}", check(&sky));
    assert!(!report.contains("no objects"), "{report}");

    let objects_start = SCENE.find("[[objects]]").unwrap();
    let report = check(&SCENE[..objects_start]);
    assert!(
        report.contains("warning:   the scene has no objects"),
        "{report}"
    );
    assert!(!report.contains("no lights"), "{report}");

    assert!(!check(SCENE).contains("warning"), "{}", check(SCENE));
}

#[test]
fn the_instancing_example_has_the_3200_instances_the_readme_promises_and_shows_its_mirrors() {
    // the bunny comes from scripts/fetch-assets.sh; any mesh gives the same counts
    let source = std::fs::read_to_string("examples/instancing.toml")
        .unwrap()
        .replace(
            "../assets/bunny.ply",
            "../tests/data/meshes/tetrahedron.ply",
        );
    let scene = glint::parse_scene(&source, Path::new("examples/instancing.toml")).unwrap();
    let counts = scene.counts();
    assert_eq!(counts.instances, 3200);
    assert_eq!(
        counts.geometries, 2,
        "one mesh and one sphere, each stored once"
    );
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(readme.contains("`instancing.toml`: 3,200 instances"));
    let mirror = scene
        .materials()
        .iter()
        .position(|m| m.name == "mirror")
        .unwrap();
    let mirrored = scene
        .objects()
        .iter()
        .filter(|o| o.material.is_some_and(|id| id.0 as usize == mirror))
        .count();
    assert_eq!(mirrored, 1600, "every sphere keeps the mirror material");
}

#[test]
fn the_minimal_scene_in_the_scene_format_guide_renders() {
    let guide = std::fs::read_to_string("docs/scene-format.md").unwrap();
    let section = &guide[guide.find("## A complete minimal scene").unwrap()..];
    let start = section.find("```toml\n").unwrap() + "```toml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    let ws = workspace(block);
    let out = glint(
        ws.path(),
        &["render", "scene.toml", "-o", "out.exr", "--quiet"],
    );
    assert_status(&out, 0);
    let (w, h, pixels) = glint::image_io::read_exr(&ws.path().join("out.exr")).unwrap();
    assert_eq!((w, h), (320, 240));
    // the comment's I/r² ≈ 1: kd·E peaks at 0.8 · 20 / 4.52² ≈ 0.78 where the ball faces the light
    let brightest = pixels.iter().map(|c| c.x).fold(0.0f32, f32::max);
    assert!(brightest > 0.5 && brightest < 0.8, "brightest {brightest}");
}
