//! The bad-input corpus (`tests/bad-input/cases.toml`): every broken or hostile input gets its
//! documented exit status and one clear message, never a panic, and no output file appears. And
//! `tests/bad-input/valid/`: hostile but valid scenes (extreme values at the edge of `f32`) that
//! must render to finite images.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::cli::GLINT;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    /// The scene that references a mesh case's file as `{mesh}`.
    mesh_scene: String,
    case: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    file: String,
    status: i32,
    message: String,
    #[serde(default)]
    args: Vec<String>,
    #[serde(default)]
    env: BTreeMap<String, String>,
    #[serde(default)]
    render_only: bool,
    #[serde(default)]
    multi_line: bool,
    #[serde(default)]
    mesh: bool,
    /// `merge`: the file is a part, run as `glint merge <file> -o <out>/out.png <args>`.
    command: Option<String>,
    skip: Option<String>,
}

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-input")
}

fn manifest() -> Manifest {
    let path = corpus().join("cases.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// What is wrong with one run, if anything.
fn judge(case: &Case, what: &str, output: &Output, out_dir: &Path) -> Option<String> {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut problems = Vec::new();
    if output.status.code() != Some(case.status) {
        problems.push(format!(
            "exit status {:?}, expected {}",
            output.status.code(),
            case.status
        ));
    }
    if !stderr.contains(&case.message) {
        problems.push(format!("the message lacks `{}`", case.message));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("it panicked".into());
    }
    if !case.multi_line && stderr.trim_end().lines().count() != 1 {
        problems.push("the message is not one line".into());
    }
    let left: Vec<String> = std::fs::read_dir(out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    if !left.is_empty() {
        problems.push(format!("it left files behind: {left:?}"));
    }
    (!problems.is_empty()).then(|| {
        format!(
            "{} ({what}): {}\n    stderr: {}",
            case.file,
            problems.join("; "),
            stderr.trim_end().replace('\n', "\n            ")
        )
    })
}

#[test]
fn every_bad_input_gets_its_status_and_message_and_writes_nothing() {
    let manifest = manifest();
    let corpus = corpus();
    let mut failures = Vec::new();
    let mut skipped = BTreeMap::<&str, usize>::new();
    let mut ran = 0;
    for case in &manifest.case {
        if let Some(reason) = &case.skip {
            *skipped.entry(reason).or_default() += 1;
            continue;
        }
        let out_dir = tempfile::tempdir().unwrap();
        let scene_dir = tempfile::tempdir().unwrap();
        let file = corpus.join(&case.file);
        let scene = if case.mesh {
            let wrapper = scene_dir.path().join("mesh-scene.toml");
            let text = manifest
                .mesh_scene
                .replace("{mesh}", &file.to_string_lossy().replace('\\', "\\\\"));
            std::fs::write(&wrapper, text).unwrap();
            wrapper
        } else {
            file
        };
        let args: Vec<String> = case
            .args
            .iter()
            .map(|a| {
                a.replace("{corpus}", &corpus.to_string_lossy())
                    .replace("{out}", &out_dir.path().to_string_lossy())
            })
            .collect();
        let mut render = Command::new(GLINT);
        match case.command.as_deref() {
            None => render.arg("render").arg(&scene),
            Some("merge") => render.arg("merge").arg(&scene),
            Some(other) => panic!("{}: unknown command `{other}`", case.file),
        };
        if !args.iter().any(|a| a == "-o") {
            render.arg("-o").arg(out_dir.path().join("out.png"));
        }
        render
            .arg("--quiet")
            .args(&args)
            .envs(&case.env)
            .current_dir(out_dir.path());
        let output = render.output().unwrap();
        failures.extend(judge(case, "render", &output, out_dir.path()));
        ran += 1;

        if case.args.is_empty()
            && case.env.is_empty()
            && !case.render_only
            && case.command.is_none()
        {
            let output = Command::new(GLINT)
                .arg("check")
                .arg(&scene)
                .current_dir(out_dir.path())
                .output()
                .unwrap();
            failures.extend(judge(case, "check", &output, out_dir.path()));
        }
    }
    for (reason, count) in &skipped {
        eprintln!("note: skipped {count} bad-input cases: {reason}");
    }
    assert!(ran >= 60, "only {ran} cases ran");
    assert!(
        failures.is_empty(),
        "{} of {ran} bad-input cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn the_corpus_has_no_orphan_files_and_covers_every_format() {
    let manifest = manifest();
    let listed: BTreeSet<&str> = manifest.case.iter().map(|c| c.file.as_str()).collect();
    // files that scene cases refer to (a mesh path, a folder)
    let mentioned: String = listed
        .iter()
        .filter_map(|file| std::fs::read_to_string(corpus().join(file)).ok())
        .collect();
    let mut orphans = Vec::new();
    let mut formats = BTreeSet::new();
    for folder in ["scene", "obj", "ply", "checkpoint", "part"] {
        // (valid/ is covered by its own test)
        for entry in std::fs::read_dir(corpus().join(folder)).unwrap() {
            let name = format!("{folder}/{}", entry.unwrap().file_name().to_string_lossy());
            let file_name = name.rsplit('/').next().unwrap_or_default();
            let referenced = listed.contains(name.as_str())
                || mentioned.contains(&format!("\"{file_name}\""))
                || manifest
                    .case
                    .iter()
                    .any(|c| c.args.iter().any(|a| a.ends_with(&name)));
            if referenced {
                formats.insert(folder);
            } else {
                orphans.push(name);
            }
        }
    }
    assert!(orphans.is_empty(), "files no case uses: {orphans:?}");
    assert_eq!(
        formats.len(),
        5,
        "cases for scenes, OBJ, PLY, checkpoints and parts"
    );
    assert!(manifest.case.len() >= 60);
}

#[test]
fn hostile_but_valid_scenes_render_finite_images() {
    let mut failures = Vec::new();
    let mut count = 0;
    for entry in std::fs::read_dir(corpus().join("valid")).unwrap() {
        let scene = entry.unwrap().path();
        let out_dir = tempfile::tempdir().unwrap();
        let image = out_dir.path().join("out.exr");
        let output = Command::new(GLINT)
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&image)
            .args(["--quiet", "--threads", "2"])
            .output()
            .unwrap();
        count += 1;
        let name = scene.file_name().unwrap().to_string_lossy().into_owned();
        if !output.status.success() {
            failures.push(format!(
                "{name}: exit {:?}: {}",
                output.status.code(),
                String::from_utf8_lossy(&output.stderr).trim_end()
            ));
            continue;
        }
        let (_, _, pixels) = glint::image_io::read_exr(&image).unwrap();
        if let Some(bad) = pixels.iter().find(|p| !p.is_finite()) {
            failures.push(format!("{name}: a non-finite pixel {bad:?}"));
        }
    }
    assert!(count >= 10, "only {count} valid scenes");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The memory budget counts geometry too, before the BVHs are built: a tiny image of a big mesh is
/// refused under a small budget with a message naming geometry, and renders under a larger one.
#[test]
fn the_memory_budget_counts_meshes_before_building_them() {
    let dir = tempfile::tempdir().unwrap();
    // a 160 x 160 grid: 51,200 triangles, about 4 MiB once built
    let n = 160;
    let mut obj = String::new();
    for j in 0..=n {
        for i in 0..=n {
            obj.push_str(&format!(
                "v {} {} 0\n",
                i as f32 / n as f32,
                j as f32 / n as f32
            ));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i + 1;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            obj.push_str(&format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        }
    }
    std::fs::write(dir.path().join("grid.obj"), obj).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[render]\nwidth = 8\nheight = 8\n[camera]\nposition = [0.5, 0.5, 2]\nlook_at = [0.5, 0.5, 0]\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 0, 3]\nintensity = 5\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"grid.obj\"\n",
    )
    .unwrap();
    let image = dir.path().join("out.png");
    let run = |limit: &str| {
        Command::new(GLINT)
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&image)
            .args(["--quiet", "--memory-limit", limit])
            .output()
            .unwrap()
    };
    let refused = run("2M");
    let message = String::from_utf8_lossy(&refused.stderr).into_owned();
    assert_eq!(refused.status.code(), Some(2), "{message}");
    assert!(
        message.contains("for geometry and acceleration structures")
            && message.contains("more than the memory budget of 2.0 MiB (--memory-limit)")
            && message.contains("use fewer or smaller meshes"),
        "{message}"
    );
    assert!(!image.exists());
    let accepted = run("64M");
    assert_eq!(
        accepted.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&accepted.stderr)
    );
    assert!(image.exists());
}
