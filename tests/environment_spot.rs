//! End-to-end checks, through the TOML format, of the environment light, spot lights and image
//! textures against hand-derived values.

mod common;

use common::images::write_png;
use common::scenes::WHITE_FLOOR;
use common::{assert_close, radiance_between, scene};
use glint::color::Color;
use glint::math::Vec3;

/// A kd = 1/π white plane under a uniform environment of radiance L = 0.7: irradiance π·L, so
/// the plane renders L with every cosine-distributed sample (no noise at all).
#[test]
fn a_one_over_pi_plane_under_a_uniform_environment_renders_its_radiance() {
    let s = scene(&format!(
        r#"
[camera]
position = [0, 3, 3]
look_at = [0, 0, 0]
[environment]
color = [0.35, 0.35, 0.35]
intensity = 2
samples = 8
[materials.white]
kd = [0.3183099, 0.3183099, 0.3183099]
ka = [0, 0, 0]
{WHITE_FLOOR}"#
    ));
    let eye = Vec3::new(0.0, 3.0, 3.0);
    for p in [Vec3::ZERO, Vec3::new(1.0, 0.0, -2.0)] {
        assert_close(radiance_between(&s, eye, p), Color::splat(0.7), 1e-4);
    }
    // a ray that leaves the scene sees the environment
    let env = s.environment().unwrap();
    assert_eq!(env.radiance(Vec3::Y), Color::splat(0.7));
}

/// A spot light at height 2 pointing down, inner 20°, outer 40°: I·cosθ/r² inside the inner
/// cone, zero outside the outer one, the smoothstep of the cosine between.
#[test]
fn spot_light_through_the_toml() {
    let s = scene(&format!(
        r#"
[camera]
position = [0, 3, 3]
look_at = [0, 0, 0]
[materials.white]
kd = [0.5, 0.5, 0.5]
ka = [0, 0, 0]
[[lights]]
type = "spot"
position = [0, 2, 0]
direction = [0, -1, 0]
inner_angle = 20
outer_angle = 40
color = [1, 1, 1]
intensity = 8
{WHITE_FLOOR}"#
    ));
    let eye = Vec3::new(0.0, 3.0, 3.0);
    let light = Vec3::new(0.0, 2.0, 0.0);
    let (ci, co) = (20f32.to_radians().cos(), 40f32.to_radians().cos());
    // x = 2·tan(α) for angles inside, between and outside the cones
    for alpha in [0.0f32, 10.0, 30.0, 45.0] {
        let p = Vec3::new(2.0 * alpha.to_radians().tan(), 0.0, 0.0);
        let to_light = light - p;
        let r2 = to_light.length_squared();
        let cos = to_light.y / r2.sqrt();
        let f = if cos >= ci {
            1.0
        } else if cos <= co {
            0.0
        } else {
            let t = (cos - co) / (ci - co);
            t * t * (3.0 - 2.0 * t)
        };
        let expected = 0.5 * 8.0 * f * cos / r2;
        assert_close(radiance_between(&s, eye, p), Color::splat(expected), 1e-4);
    }
}

#[test]
fn image_textures_load_once_count_in_memory_and_fail_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("t.png"), 2, 2, vec![255; 16]);
    let scene_text = |file: &str| {
        format!(
            r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.a]
kd = {{ type = "image", file = "{file}", scale = [2, 3], wrap = "mirror", filter = "nearest" }}
[materials.b]
kd = {{ type = "image", file = "./{file}" }}
ka = {{ type = "image", file = "{file}", offset = [0.5, 0] }}
"#
        )
    };
    let path = dir.path().join("s.toml");
    let draft = glint::scene_file::parse_scene_builder(&scene_text("t.png"), &path).unwrap();
    let images: Vec<_> = draft.materials()[1..]
        .iter()
        .flat_map(|m| [&m.kd, &m.ka])
        .map(|t| match t {
            glint::material::Texture::Image(map) => map.image.clone(),
            other => panic!("{other:?}"),
        })
        .collect();
    assert!(
        images
            .windows(2)
            .all(|w| std::sync::Arc::ptr_eq(&w[0], &w[1])),
        "loaded once"
    );
    let without = glint::scene::SceneBuilder::default().memory_estimate();
    // one 2×2 RGBA8 image: 16 bytes, counted once
    assert_eq!(draft.memory_estimate(), without + 16);

    for (file, problem) in [
        ("missing.png", "cannot read image"),
        ("bad.png", "not an image"),
    ] {
        std::fs::write(dir.path().join("bad.png"), b"garbage").unwrap();
        let err = glint::scene_file::parse_scene_builder(&scene_text(file), &path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("s.toml"), "{err}");
        assert!(err.contains("materials.a.kd.file"), "{err}");
        assert!(err.contains(file) && err.contains(problem), "{err}");
    }
}

#[test]
fn environment_and_background_together_are_refused() {
    let text = r#"
[render]
background = [1, 1, 1]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[environment]
color = [1, 1, 1]
"#;
    let err = glint::scene_file::parse_scene(text, std::path::Path::new("e.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("e.toml") && err.contains("environment"),
        "{err}"
    );
}
