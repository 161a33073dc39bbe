//! Interrupted, killed, time-limited and resumed renders, driven through the `glint` binary.
//!
//! The contract (docs/robustness.md): an interrupted render writes its image and `OUT.ckpt` and
//! exits 130; `--resume OUT.ckpt` then produces exactly the bytes of an uninterrupted render; a
//! damaged or foreign checkpoint is refused with exit status 2 and nothing is written; a killed
//! process never leaves a half-written output.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::cli::{assert_status, files, render_command, stderr, workspace};

/// Mirror, glass and a checkered floor: every kind of secondary ray, small enough to be quick.
const SCENE: &str = r#"
[render]
width = 64
height = 48
spp = 16
max_depth = 6
background = [0.3, 0.5, 0.8]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [0, 1.5, 6]
look_at = [0, 1, 0]
fov = 40

[materials.floor]
kd = { type = "checker", even = [0.9, 0.9, 0.9], odd = [0.2, 0.2, 0.2], size = 1 }

[materials.mirror]
kd = [0.05, 0.05, 0.05]
km = [0.9, 0.9, 0.9]

[materials.glass]
kd = [0, 0, 0]
kt = [1, 1, 1]
ior = 1.5

[[lights]]
type = "point"
position = [3, 6, 4]
intensity = 60

[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"

[[objects]]
type = "sphere"
center = [-1, 1, 0]
radius = 1
material = "mirror"

[[objects]]
type = "sphere"
center = [1.2, 0.8, 1]
radius = 0.8
material = "glass"
"#;

/// The same scene made slow per tile-pass by a soft light with many shadow rays, so that signals
/// reliably arrive while tiles are in progress.
fn slow_scene(light_samples: u32, spp: u32) -> String {
    SCENE.replace("spp = 16", &format!("spp = {spp}")).replace(
        "[[lights]]\ntype = \"point\"\nposition = [3, 6, 4]\nintensity = 60",
        &format!(
            "[[lights]]\ntype = \"rect\"\ncorner = [2, 6, 3]\nedge1 = [1, 0, 0]\nedge2 = [0, 0, 1]\n\
             radiance = [40, 40, 40]\nsamples = {light_samples}"
        ),
    )
}

struct Workspace {
    dir: tempfile::TempDir,
}

impl Workspace {
    fn new(scene: &str) -> Self {
        Workspace {
            dir: workspace(scene),
        }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn command(&self, output: &str, extra: &[&str]) -> Command {
        render_command(self.dir.path(), output, extra)
    }

    fn run(&self, output: &str, extra: &[&str]) -> Output {
        self.command(output, extra).output().unwrap()
    }

    fn spawn(&self, output: &str, extra: &[&str]) -> Child {
        self.command(output, extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    /// Names in the folder other than the scene, sorted.
    fn files(&self) -> Vec<String> {
        let mut names = files(self.dir.path());
        names.retain(|n| n != "scene.toml");
        names
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name} failed");
}

/// Waits until `path` exists (the render is under way: the handler is installed before it starts).
fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "glint finished before {} appeared",
            path.display()
        );
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The uninterrupted render's bytes.
fn reference(ws: &Workspace, output: &str) -> Vec<u8> {
    let out = ws.run(output, &[]);
    assert_status(&out, 0);
    let bytes = std::fs::read(ws.path(output)).unwrap();
    std::fs::remove_file(ws.path(output)).unwrap();
    bytes
}

#[test]
fn interrupting_at_several_points_and_resuming_gives_the_uninterrupted_bytes() {
    let ws = Workspace::new(SCENE);
    for output in ["image.png", "image.exr"] {
        let expected = reference(&ws, output);
        let checkpoint = format!("{output}.ckpt");
        // 12 tiles, 16 samples in passes of 1, 7, 8: 36 tile-passes in all (with two threads
        // one more may finish after the cancel, so stop short of the last)
        for after in [1, 7, 12, 13, 24, 33] {
            let out = ws.run(output, &["--test-cancel-after", &after.to_string()]);
            assert_status(&out, 130);
            let message = stderr(&out);
            assert!(message.contains("interrupted"), "{message}");
            assert!(
                message.contains(&format!("--resume {checkpoint}")),
                "the message gives the resume command: {message}"
            );
            assert!(
                !message.contains("--test-cancel-after"),
                "the resume command drops the test hook: {message}"
            );
            assert!(ws.path(output).exists() && ws.path(&checkpoint).exists());
            if after + 15 < 36 {
                // interrupt the resumed render once more, then finish it
                let out = ws.run(
                    output,
                    &["--resume", &checkpoint, "--test-cancel-after", "13"],
                );
                assert_status(&out, 130);
            }
            let out = ws.run(output, &["--resume", &checkpoint]);
            assert_status(&out, 0);
            assert!(
                std::fs::read(ws.path(output)).unwrap() == expected,
                "{output}: resumed after {after} tile-passes differs from the uninterrupted render"
            );
            assert_eq!(
                ws.files(),
                [output],
                "the checkpoint is removed on completion"
            );
            std::fs::remove_file(ws.path(output)).unwrap();
        }
    }
}

#[test]
fn sigint_saves_the_image_and_a_checkpoint_within_a_second_and_resume_matches() {
    // long enough (about 0.15 s here) that the signal sent right after the first checkpoint
    // arrives before the render ends, also on a faster machine
    let ws = Workspace::new(&slow_scene(32, 32));
    let expected = reference(&ws, "image.png");
    for name in ["INT", "TERM"] {
        let mut child = ws.spawn("image.png", &["--checkpoint-every", "0.001"]);
        wait_for(&ws.path("image.png.ckpt"), &mut child);
        signal(&child, name);
        let sent = Instant::now();
        let out = child.wait_with_output().unwrap();
        assert!(
            sent.elapsed() < Duration::from_secs(2),
            "SIG{name}: took {:?} to stop",
            sent.elapsed()
        );
        assert_status(&out, 130);
        let message = stderr(&out);
        assert!(
            message.contains("wrote image.png") && message.contains("image.png.ckpt"),
            "{message}"
        );
        // stderr is a pipe here, with no progress bar to end: no blank line before the notice
        assert!(message.starts_with("glint: stopping"), "{message:?}");
        assert!(image::open(ws.path("image.png")).is_ok(), "a complete PNG");
        let out = ws.run("image.png", &["--resume", "image.png.ckpt"]);
        assert_status(&out, 0);
        assert!(std::fs::read(ws.path("image.png")).unwrap() == expected);
        assert_eq!(ws.files(), ["image.png"]);
        std::fs::remove_file(ws.path("image.png")).unwrap();
    }
}

#[test]
fn a_second_sigint_aborts_at_once_without_writing() {
    // Looking straight down at the floor, every tile is slow: each tile-pass traces 256 pixels x
    // 4096 shadow rays (~0.1 s), so the tiles in progress are still running when the second signal lands
    // (a tile of sky would finish at once and let the save win the race).
    let scene = slow_scene(4096, 4)
        .replace("position = [0, 1.5, 6]", "position = [0, 5, 0.5]")
        .replace("look_at = [0, 1, 0]", "look_at = [0, 0, 0]");
    let ws = Workspace::new(&scene);
    let mut child = ws.spawn("image.png", &["--checkpoint-every", "0.001"]);
    wait_for(&ws.path("image.png.ckpt"), &mut child);
    signal(&child, "INT");
    // the second press follows the acknowledgement of the first, as a user's would
    let mut stderr_pipe = child.stderr.take().unwrap();
    let mut seen = Vec::new();
    let mut byte = [0u8; 1];
    while !String::from_utf8_lossy(&seen).contains("press Ctrl-C again") {
        let n = std::io::Read::read(&mut stderr_pipe, &mut byte).unwrap();
        assert!(
            n > 0,
            "glint closed stderr: {}",
            String::from_utf8_lossy(&seen)
        );
        seen.push(byte[0]);
    }
    signal(&child, "INT");
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr_pipe, &mut rest).unwrap();
    let status = child.wait().unwrap();
    let message = format!("{}{rest}", String::from_utf8_lossy(&seen));
    assert_eq!(status.code(), Some(130), "{message}");
    assert!(message.contains("aborted"), "{message}");
    assert!(!ws.path("image.png").exists(), "no image after an abort");
    assert!(
        !ws.files().iter().any(|f| f.contains(".tmp-")),
        "no temporaries left: {:?}",
        ws.files()
    );
}

#[test]
fn sigkill_leaves_no_half_written_output_and_the_last_periodic_checkpoint_resumes() {
    // 64 shadow rays per hit: the render runs about 0.25 s here, so the kill 20 ms after the first
    // checkpoint lands mid-render even on a machine several times faster
    let ws = Workspace::new(&slow_scene(64, 32));
    let expected = reference(&ws, "image.exr");
    let mut child = ws.spawn("image.exr", &["--checkpoint-every", "0.001"]);
    wait_for(&ws.path("image.exr.ckpt"), &mut child);
    std::thread::sleep(Duration::from_millis(20)); // a few more checkpoints, maybe mid-write
    signal(&child, "KILL");
    let _ = child.wait();
    assert!(
        !ws.path("image.exr").exists(),
        "the image appears only when complete"
    );
    // whatever was being written, the checkpoint in place is whole and resumes exactly
    let out = ws.run("image.exr", &["--resume", "image.exr.ckpt"]);
    assert_status(&out, 0);
    assert!(std::fs::read(ws.path("image.exr")).unwrap() == expected);
}

#[test]
fn a_time_limit_gives_a_complete_image_exit_0_and_a_resumable_checkpoint() {
    let ws = Workspace::new(&slow_scene(16, 32));
    let expected = reference(&ws, "image.exr");
    let out = ws.run("image.exr", &["--time-limit", "0.000001"]);
    assert_status(&out, 0);
    let message = stderr(&out);
    assert!(message.contains("time limit reached"), "{message}");
    assert!(message.contains("of 32 samples"), "{message}");
    // every pixel got at least its first sample: no black (unrendered) pixel
    let (_, _, pixels) = glint::image_io::read_exr(&ws.path("image.exr")).unwrap();
    assert!(pixels.iter().all(|p| p.max_element() > 0.0));
    let out = ws.run("image.exr", &["--resume", "image.exr.ckpt"]);
    assert_status(&out, 0);
    assert!(std::fs::read(ws.path("image.exr")).unwrap() == expected);
}

/// Saves an interrupted render's checkpoint and returns its bytes.
fn interrupted_checkpoint(ws: &Workspace) -> Vec<u8> {
    let out = ws.run("image.png", &["--test-cancel-after", "30"]);
    assert_status(&out, 130);
    std::fs::read(ws.path("image.png.ckpt")).unwrap()
}

#[test]
fn damaged_and_foreign_checkpoints_are_refused_and_nothing_is_written() {
    let ws = Workspace::new(SCENE);
    let good = interrupted_checkpoint(&ws);
    let image_before = std::fs::read(ws.path("image.png")).unwrap();
    let mut flipped = good.clone();
    let middle = flipped.len() / 2;
    flipped[middle] ^= 1;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.ckpt", good[..good.len() / 3].to_vec(), "damaged"),
        (
            "no-checksum.ckpt",
            good[..good.len() - 4].to_vec(),
            "damaged",
        ),
        ("flipped.ckpt", flipped, "checksum mismatch"),
        ("empty.ckpt", Vec::new(), "not a glint checkpoint"),
        (
            "garbage.ckpt",
            b"\x89PNG\r\n\x1a\n....".to_vec(),
            "not a glint checkpoint",
        ),
        ("magic-only.ckpt", b"GLINTC".to_vec(), "damaged"),
    ];
    for (name, bytes, message) in &cases {
        std::fs::write(ws.path(name), bytes).unwrap();
        let out = ws.run("image.png", &["--resume", name]);
        assert_status(&out, 2);
        assert!(stderr(&out).contains(message), "{name}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(name),
            "names the file: {}",
            stderr(&out)
        );
        std::fs::remove_file(ws.path(name)).unwrap();
    }
    let out = ws.run("image.png", &["--resume", "missing.ckpt"]);
    assert_status(&out, 2);
    assert!(stderr(&out).contains("missing.ckpt: cannot read the checkpoint"));

    // the same checkpoint with other settings or another scene
    for (flags, message) in [
        (vec!["--spp", "17"], "spp: checkpoint 16, this render 17"),
        (vec!["--seed", "5"], "seed: checkpoint 0, this render 5"),
        (
            vec!["--width", "65"],
            "width: checkpoint 64, this render 65",
        ),
        (
            vec!["--max-depth", "3"],
            "max_depth: checkpoint 6, this render 3",
        ),
        // a setting that the identity lists only when it is not the default
        (
            vec!["--fresnel", "choose"],
            "fresnel: checkpoint split, this render choose",
        ),
    ] {
        let mut args = vec!["--resume", "image.png.ckpt"];
        args.extend(flags);
        let out = ws.run("image.png", &args);
        assert_status(&out, 2);
        assert!(stderr(&out).contains(message), "{}", stderr(&out));
        assert!(stderr(&out).contains("belongs to a different render"));
    }
    std::fs::write(
        ws.path("scene.toml"),
        SCENE.replace("radius = 0.8", "radius = 0.81"),
    )
    .unwrap();
    let out = ws.run("image.png", &["--resume", "image.png.ckpt"]);
    assert_status(&out, 2);
    assert!(
        stderr(&out).contains("the scene's content differs"),
        "{}",
        stderr(&out)
    );

    // nothing was written or replaced by the refused runs
    assert_eq!(ws.files(), ["image.png", "image.png.ckpt"]);
    assert!(std::fs::read(ws.path("image.png")).unwrap() == image_before);
    assert!(std::fs::read(ws.path("image.png.ckpt")).unwrap() == good);
}

#[test]
fn a_reformatted_scene_still_resumes() {
    let ws = Workspace::new(SCENE);
    let expected = reference(&ws, "image.png");
    interrupted_checkpoint(&ws);
    // comments, spacing and table order do not change the scene's content
    let reformatted = format!("# reformatted\n{}", SCENE.replace(" = ", "   =   "));
    std::fs::write(ws.path("scene.toml"), reformatted).unwrap();
    let out = ws.run("image.png", &["--resume", "image.png.ckpt"]);
    assert_status(&out, 0);
    assert!(std::fs::read(ws.path("image.png")).unwrap() == expected);
}
