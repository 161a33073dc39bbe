//! Animation end to end: keyframes read from TOML, motion blur that follows them (checked
//! against the analytic fraction of the shutter an object covers), frames through the binary
//! (alone, in a `--frames` range, and as merged parts give the same bytes), and bad keyframe
//! input refused with the file, line and key.

mod common;

use std::path::{Path, PathBuf};

use common::cli::{glint, ok, strings};
use glint::math::{Ray, Vec2, Vec3};
use glint::scene::Scene;

fn frame_of(toml: &str, frame: Option<u32>) -> Scene {
    glint::scene_file::parse_scene_builder_at(toml, Path::new("anim.toml"), frame)
        .and_then(|d| d.build())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn error_of(toml: &str, frame: Option<u32>) -> String {
    match glint::scene_file::parse_scene_builder_at(toml, Path::new("anim.toml"), frame)
        .and_then(|d| d.build())
    {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e.to_string(),
    }
}

/// A bar along +x from the origin (2 long, 0.1 wide), lit only by ambient light (radiance 1 on
/// it, 0 beside it), turning 90° about z from frame 0 to frame 1.
const SPINNING_BAR: &str = r#"
[animation]
frames = [0, 10]

[render]
width = 1
height = 1
spp = 64
background = [0, 0, 0]
ambient = [1, 1, 1]

[camera]
type = "orthographic"
position = [0, 0, 5]
look_at = [0, 0, 0]
height = 0.001
shutter = [0, 1]

[materials.flat]
ka = [1, 1, 1]
kd = [0, 0, 0]
ks = [0, 0, 0]

[[objects]]
type = "box"
min = [0, -0.05, -0.05]
max = [2, 0.05, 0.05]
material = "flat"
keyframes = [
  { frame = 0, rotate = { axis = [0, 0, 1], degrees = 0 } },
  { frame = 1, rotate = { axis = [0, 0, 1], degrees = 90 } },
]
"#;

/// The mean radiance of a ray down −z through `(x, y)` over `n` evenly spread shutter times.
fn shutter_average(scene: &Scene, x: f32, y: f32, n: u32) -> f32 {
    let mut sum = 0.0f64;
    for k in 0..n {
        let time = (k as f32 + 0.5) / n as f32;
        let ray = Ray::with_time(Vec3::new(x, y, 5.0), -Vec3::Z, time);
        sum += common::radiance(scene, ray).x as f64;
    }
    (sum / n as f64) as f32
}

/// The radiance of a ray down −z through `(x, y)` at shutter time 0 (a closed shutter's rays).
fn at_open(scene: &Scene, x: f32, y: f32) -> f32 {
    let ray = Ray::with_time(Vec3::new(x, y, 5.0), -Vec3::Z, 0.0);
    common::radiance(scene, ray).x
}

#[test]
fn a_rotating_bar_blurs_along_its_arc_by_the_analytic_fraction_of_the_shutter() {
    let scene = frame_of(SPINNING_BAR, Some(0));
    // at radius r the bar (half-width w) covers a point while its angle is within asin(w/r)
    // of the point's: a fraction 2·asin(w/r) / (π/2) of the quarter turn
    for (r, phi_degrees) in [(1.0f32, 45.0f32), (1.5, 30.0), (0.5, 60.0)] {
        let phi = phi_degrees.to_radians();
        let expected = 2.0 * (0.05 / r).asin() / std::f32::consts::FRAC_PI_2;
        let got = shutter_average(&scene, r * phi.cos(), r * phi.sin(), 20_000);
        assert!(
            (got - expected).abs() < 0.01 * expected + 2e-4,
            "r {r}, φ {phi_degrees}°: {got} vs {expected}"
        );
    }
    // beyond the bar's length, and outside the swept quarter, nothing
    assert_eq!(shutter_average(&scene, 1.6, 1.6, 2000), 0.0);
    assert_eq!(shutter_average(&scene, -0.7, 0.7, 2000), 0.0);
}

#[test]
fn the_camera_sees_the_blur_through_render_and_later_frames_hold_the_last_key() {
    let mut toml = SPINNING_BAR.replace("position = [0, 0, 5]", "position = [0.7071, 0.7071, 5]");
    toml = toml.replace("look_at = [0, 0, 0]", "look_at = [0.7071, 0.7071, 0]");
    toml = toml.replace("spp = 64", "spp = 4096");
    let scene = frame_of(&toml, Some(0));
    let out = glint::render(&scene, &glint::RenderOptions::default(), None).unwrap();
    let value = out.state.film.to_rgb()[0].x;
    let expected = 2.0 * 0.05f32.asin() / std::f32::consts::FRAC_PI_2;
    assert!(
        (value - expected).abs() < 0.05 * expected,
        "{value} vs {expected}"
    );
    // frame 5 is after the last key: the bar stands at 90°, along +y
    let later = frame_of(SPINNING_BAR, Some(5));
    assert_eq!(shutter_average(&later, 0.0, 1.0, 100), 1.0);
    assert_eq!(shutter_average(&later, 1.0, 0.0, 100), 0.0);
}

#[test]
fn a_still_shutter_sees_the_keys_at_the_frame_and_linear_keys_interpolate() {
    let toml = SPINNING_BAR
        .replace("shutter = [0, 1]", "shutter = [0, 0]")
        .replace("frame = 1, rotate", "frame = 10, rotate");
    // frame 5 of 0..10: 45°, so the bar covers the diagonal and not the axes
    let scene = frame_of(&toml, Some(5));
    let diagonal = std::f32::consts::FRAC_1_SQRT_2;
    assert_eq!(at_open(&scene, diagonal, diagonal), 1.0);
    assert_eq!(at_open(&scene, 1.0, 0.0), 0.0);
    // the default frame of an animated file is its first
    let first = frame_of(&toml, None);
    assert_eq!(first.frame(), Some(0));
    assert_eq!(at_open(&first, 1.0, 0.0), 1.0);
    assert_eq!(at_open(&first, diagonal, diagonal), 0.0);
}

#[test]
fn camera_keys_move_the_eye_over_the_shutter_and_set_the_frame_camera() {
    let toml = r#"
[render]
width = 10
height = 10
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
shutter = [0, 1]
interpolation = "linear"
keyframes = [ { frame = 2, position = [0, 0, 5], fov = 30 }, { frame = 3, position = [2, 0, 5], fov = 50 } ]
"#;
    let scene = frame_of(toml, Some(2));
    let camera = scene.camera();
    let at = |u: f32| camera.generate_ray(Vec2::splat(0.5), Vec2::ZERO, u).origin;
    assert!((at(0.0) - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-6);
    assert!(
        (at(0.5) - Vec3::new(1.0, 0.0, 5.0)).length() < 1e-6,
        "{}",
        at(0.5)
    );
    assert!((at(0.25) - Vec3::new(0.5, 0.0, 5.0)).length() < 1e-6);
    // the frame's own camera (for summaries and projection) is the one at shutter open
    assert_eq!(scene.camera_description().fov_degrees, 30.0);
    // the top edge at mid-shutter is 20° up (fov 40 = the lerp of 30 and 50)
    let top = camera
        .generate_ray(Vec2::new(0.5, 0.0), Vec2::ZERO, 0.5)
        .direction;
    let looking = Vec3::new(-1.0, 0.0, -5.0).normalize();
    let angle = top.dot(looking).acos().to_degrees();
    assert!((angle - 20.0).abs() < 1e-3, "{angle}");
}

#[test]
fn light_keys_are_evaluated_at_mid_shutter_and_smooth_passes_through_keys() {
    let toml = r#"
[animation]
frames = [0, 30]
interpolation = "smooth"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[[lights]]
type = "point"
position = [0, 5, 0]
keyframes = [
  { frame = 0, position = [0, 5, 0], intensity = 1 },
  { frame = 10, position = [10, 5, 0], intensity = 4 },
  { frame = 20, position = [20, 5, 0], intensity = 9 },
  { frame = 30, position = [30, 5, 0], intensity = 16, color = [1, 0.5, 0] },
]
"#;
    let light_at = |frame| match frame_of(toml, Some(frame)).lights()[0].clone() {
        glint::light::Light::Point {
            position,
            intensity,
        } => (position, intensity),
        other => panic!("{other:?}"),
    };
    let (p, i) = light_at(10);
    assert_eq!(p, Vec3::new(10.0, 5.0, 0.0));
    // one colour key holds for every frame (each channel is keyed on its own): 4 · (1, 0.5, 0)
    assert_eq!(i, Vec3::new(4.0, 2.0, 0.0));
    // intensities (k/10 + 1)² keyed every 10 frames: Catmull–Rom is exact on the inner segment
    let (p, i) = light_at(15);
    assert!((p.x - 15.0).abs() < 1e-4);
    assert!((i.x - 6.25).abs() < 1e-4, "{i}");
    let (_, i) = light_at(0);
    assert_eq!(i, Vec3::new(1.0, 0.5, 0.0));
}

#[test]
fn frames_enter_the_identity_even_of_a_still_scene() {
    let still = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    let id = |frame| glint::scene::identity::scene_hash(&frame_of(still, frame));
    assert_eq!(id(None), id(None));
    assert_ne!(id(Some(3)), id(Some(4)));
    assert_ne!(id(None), id(Some(0)));
    let animated = |frame| glint::scene::identity::scene_hash(&frame_of(SPINNING_BAR, frame));
    assert_ne!(animated(Some(0)), animated(Some(1)));
    assert_eq!(animated(None), animated(Some(0)));
}

#[test]
fn bad_keyframes_are_refused_with_file_line_and_key() {
    let unsorted = SPINNING_BAR.replace("frame = 1, rotate", "frame = 0, rotate");
    let e = error_of(&unsorted, Some(0));
    assert!(e.starts_with("anim.toml:"), "{e}");
    assert!(e.contains("objects[0].keyframes[1].frame"), "{e}");
    assert!(e.contains("increasing"), "{e}");
    let line = unsorted
        .lines()
        .position(|l| l.contains("frame = 0, rotate = { axis = [0, 0, 1], degrees = 90"))
        .unwrap()
        + 1;
    assert!(
        e.starts_with(&format!("anim.toml:{line}:")),
        "line {line}: {e}"
    );

    let outside = SPINNING_BAR.replace("frame = 1, rotate", "frame = 11, rotate");
    let e = error_of(&outside, Some(0));
    assert!(e.contains("objects[0].keyframes[1].frame"), "{e}");
    assert!(e.contains("outside animation.frames [0, 10]"), "{e}");

    let unknown = SPINNING_BAR.replace("keyframes = [", "interpolation = \"cubic\"\nkeyframes = [");
    let e = error_of(&unknown, Some(0));
    assert!(e.contains("objects[0].interpolation"), "{e}");
    assert!(
        e.contains("unknown interpolation `cubic` (linear, smooth)"),
        "{e}"
    );
    let line = unknown.lines().position(|l| l.contains("cubic")).unwrap() + 1;
    assert!(
        e.starts_with(&format!("anim.toml:{line}:")),
        "line {line}: {e}"
    );

    let e = error_of(SPINNING_BAR, Some(11));
    assert!(e.contains("animation.frames: frame 11 is outside"), "{e}");

    let typo = SPINNING_BAR.replace("{ frame = 1, rotate", "{ frame = 1, rotat");
    let e = error_of(&typo, Some(0));
    assert!(e.contains("objects[0].keyframes[1].rotat"), "{e}");

    let zero_scale = SPINNING_BAR.replace("degrees = 90 }", "degrees = 90 }, scale = 0");
    let e = error_of(&zero_scale, Some(0));
    assert!(e.contains("objects[0].keyframes[1].scale"), "{e}");

    let bad_fov = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
                   keyframes = [ { frame = 0, fov = 200 } ]\n";
    let e = error_of(bad_fov, None);
    assert!(e.contains("anim.toml:4:"), "{e}");
    assert!(
        e.contains("camera.keyframes[0].fov: must be in (0, 180)"),
        "{e}"
    );
}

// ---- through the binary ----

fn example() -> PathBuf {
    common::scenes::example("animation.toml")
}

const SMALL: [&str; 7] = ["--width", "24", "--height", "16", "--spp", "3", "--quiet"];

#[test]
fn a_frame_alone_in_a_range_and_from_merged_parts_has_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = example();
    let scene = scene.to_str().unwrap();
    let with = |extra: &[&'static str]| [&["render", scene], &SMALL[..], extra].concat();
    ok(glint(
        d,
        &with(&["--frames", "3..=5", "-o", "shot_####.png"]),
    ));
    for n in 3..=5 {
        assert!(d.join(format!("shot_{n:04}.png")).exists());
    }
    ok(glint(d, &with(&["--frame", "4", "-o", "alone.png"])));
    let alone = std::fs::read(d.join("alone.png")).unwrap();
    assert_eq!(alone, std::fs::read(d.join("shot_0004.png")).unwrap());
    assert_ne!(
        alone,
        std::fs::read(d.join("shot_0003.png")).unwrap(),
        "frames differ"
    );
    ok(glint(
        d,
        &with(&["--frame", "4", "--crop", "0,0,24,9", "-o", "a.glpart"]),
    ));
    ok(glint(
        d,
        &with(&["--frame", "4", "--crop", "0,9,24,16", "-o", "b.glpart"]),
    ));
    ok(glint(
        d,
        &["merge", "a.glpart", "b.glpart", "-o", "merged.png"],
    ));
    assert_eq!(alone, std::fs::read(d.join("merged.png")).unwrap());
    // a part of another frame does not merge with them
    ok(glint(
        d,
        &with(&["--frame", "5", "--crop", "0,9,24,16", "-o", "c.glpart"]),
    ));
    let refused = glint(d, &["merge", "a.glpart", "c.glpart", "-o", "mixed.png"]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("c.glpart"));
    assert!(!d.join("mixed.png").exists());
}

#[test]
fn plan_frames_jobs_render_and_merge_to_each_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = example();
    let scene = scene.to_str().unwrap();
    let size = &SMALL[..6];
    let plan = ok(glint(
        d,
        &[&["plan", scene, "--parts", "2", "--frames", "1..3"], size].concat(),
    ));
    let plan: serde_json::Value = serde_json::from_slice(&plan.stdout).unwrap();
    for job in plan["jobs"].as_array().unwrap() {
        let args = strings(&job["args"]);
        assert!(args.contains(&"--frame"));
        ok(glint(d, &[&args[..], &["--quiet"]].concat()));
    }
    for merge in plan["merges"].as_array().unwrap() {
        let frame = merge["frame"].as_u64().unwrap();
        let out = format!("plan_{frame}.png");
        let inputs = strings(&merge["inputs"]);
        ok(glint(d, &[&["merge"], &inputs[..], &["-o", &out]].concat()));
        let single = format!("single_{frame}.png");
        let frame_text = frame.to_string();
        ok(glint(
            d,
            &[
                &["render", scene, "--frame", &frame_text, "-o", &single],
                &SMALL[..],
            ]
            .concat(),
        ));
        assert_eq!(
            std::fs::read(d.join(&out)).unwrap(),
            std::fs::read(d.join(&single)).unwrap(),
            "frame {frame}"
        );
    }
}

#[test]
fn frames_without_a_number_in_the_name_and_frames_outside_the_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = example();
    let scene = scene.to_str().unwrap();
    let out = glint(
        d,
        &[
            &["render", scene, "--frames", "0..2", "-o", "x.png"],
            &SMALL[..],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("run of #"));
    let out = glint(
        d,
        &[
            &["render", scene, "--frame", "9999", "-o", "x.png"],
            &SMALL[..],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("animation.toml:") && message.contains("animation.frames"),
        "{message}"
    );
    assert!(!d.join("x.png").exists());
}
