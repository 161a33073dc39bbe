//! Running the `glint` binary from the tests: the command itself, the checks on its exit status
//! and stderr that many tests share, the folder a test renders in, and the images it writes.

use std::path::Path;
use std::process::{Command, Output};

use glint::color::Color;

/// The glint binary built for these tests.
pub const GLINT: &str = env!("CARGO_BIN_EXE_glint");

/// Runs the glint binary with `args` in the folder `dir`.
pub fn glint(dir: &Path, args: &[&str]) -> Output {
    Command::new(GLINT)
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

/// `glint render scene.toml -o OUTPUT --threads 2 --quiet EXTRA…` in `dir`, not yet run (so that a
/// test can set the environment or pipe stderr).
pub fn render_command(dir: &Path, output: &str, extra: &[&str]) -> Command {
    let mut command = Command::new(GLINT);
    command
        .current_dir(dir)
        .args([
            "render",
            "scene.toml",
            "-o",
            output,
            "--threads",
            "2",
            "--quiet",
        ])
        .args(extra);
    command
}

/// glint's stderr as text.
pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// glint's stdout as text.
pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Asserts that glint exited with `status` (showing its stderr if not).
#[track_caller]
pub fn assert_status(output: &Output, status: i32) {
    assert_eq!(
        output.status.code(),
        Some(status),
        "stderr: {}",
        stderr(output)
    );
}

/// Asserts that glint succeeded (showing its exit status and stderr if not); returns the output.
#[track_caller]
pub fn ok(output: Output) -> Output {
    assert!(
        output.status.success(),
        "exit {:?}: {}",
        output.status.code(),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Asserts exit status 2 and exactly one stderr line starting `glint: error:`; returns it.
#[track_caller]
pub fn one_line_error(output: &Output) -> String {
    let message = stderr(output);
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert_eq!(message.lines().count(), 1, "{message:?}");
    assert!(message.starts_with("glint: error: "), "{message:?}");
    message
}

/// [`one_line_error`] whose message contains every `needle`; returns the message.
#[track_caller]
pub fn refused(output: Output, needles: &[&str]) -> String {
    let message = one_line_error(&output);
    for needle in needles {
        assert!(message.contains(needle), "`{needle}` not in: {message}");
    }
    message
}

/// A temporary folder holding `scene` as `scene.toml`.
pub fn workspace(scene: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    dir
}

/// The names in `dir`, sorted.
pub fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The strings of a JSON array (a plan's job arguments, outputs or merge inputs).
pub fn strings(array: &serde_json::Value) -> Vec<&str> {
    array
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect()
}

/// `glint render SCENE -o OUT --quiet EXTRA…`, asserting success (with glint's stderr if not).
#[track_caller]
pub fn render_to(scene: &Path, out: &Path, extra: &[&str]) {
    let output = Command::new(GLINT)
        .arg("render")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "glint render {} failed ({}): {}",
        scene.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// [`render_to`], returning the bytes of the image it wrote.
#[track_caller]
pub fn render_bytes(scene: &Path, out: &Path, extra: &[&str]) -> Vec<u8> {
    render_to(scene, out, extra);
    std::fs::read(out).unwrap()
}

/// Renders the scene file `scene` to an EXR in a temporary folder and returns its width, height
/// and linear pixels (row-major; see [`crate::common::images::pixel`]).
#[track_caller]
pub fn render_file_exr(scene: &Path, extra: &[&str]) -> (u32, u32, Vec<Color>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.exr");
    render_to(scene, &out, extra);
    glint::image_io::read_exr(&out).unwrap()
}

/// Renders scene text through the binary and returns the linear pixels of the EXR it wrote.
#[track_caller]
pub fn render_exr(scene_toml: &str, extra_args: &[&str]) -> (u32, u32, Vec<Color>) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, scene_toml).unwrap();
    render_file_exr(&scene, extra_args)
}
