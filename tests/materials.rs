//! End-to-end material features with analytic pixel values: alpha cut-outs (camera and shadow
//! rays), normal maps, textured ks/km/kt/gloss, in TOML scenes with small generated images.

mod common;

use std::path::Path;

use common::images::{checker_alpha, write_png};
use common::scenes::load_in;
use common::{assert_close, radiance_between};
use glint::color::Color;
use glint::math::{Ray, Vec3};
use glint::scene::Scene;

/// A white floor at y = 0 under a half-transparent checker quad at y = 1 spanning
/// x, z ∈ [−1, 1] (u = (x + 1)/2 along edge1, v = (z + 1)/2 along edge2), lit straight down
/// by a directional light of irradiance 1. The quad is grey (kd 0.5).
const CUT_OUT_SCENE: &str = r#"
[render]
ambient = [0, 0, 0]
background = [0, 0, 0]
[camera]
position = [0, 5, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
[materials.floor]
kd = [1, 1, 1]
[materials.leaf]
kd = [0.5, 0.5, 0.5]
alpha_mask = { type = "image", file = "checker.png", filter = "nearest", cutoff = 0.5 }
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[objects]]
type = "quad"
corner = [-1, 1, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0, 2]
material = "leaf"
[[lights]]
type = "directional"
direction = [0, -1, 0]
intensity = 1
"#;

/// Whether the checker texel over floor point (x, z) is opaque.
fn covered(x: f32, z: f32) -> bool {
    let (i, j) = (((x + 1.0) * 2.0) as i32, ((z + 1.0) * 2.0) as i32);
    (i + j) % 2 == 1
}

#[test]
fn a_checker_cut_out_casts_exactly_its_covered_fraction_of_shadow() {
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let scene = load_in(dir.path(), CUT_OUT_SCENE);
    // floor points seen from just above the floor (the eye rays do not cross the quad), one in
    // the middle of each of 16 × 16 cells: lit (1) under holes, in shadow (0) under opaque texels
    let n = 16;
    let mut lit = 0;
    for a in 0..n {
        for b in 0..n {
            let x = -1.0 + (a as f32 + 0.5) * 2.0 / n as f32;
            let z = -1.0 + (b as f32 + 0.5) * 2.0 / n as f32;
            let p = Vec3::new(x, 0.0, z);
            let c = radiance_between(&scene, p + Vec3::new(0.0, 0.5, 0.1), p);
            let want = if covered(x, z) { 0.0 } else { 1.0 };
            assert_close(c, Color::splat(want), 1e-5);
            lit += (c.x > 0.5) as usize;
        }
    }
    assert_eq!(
        lit,
        n * n / 2,
        "exactly half the floor under the quad is lit"
    );
    // outside the quad the floor is lit
    let p = Vec3::new(2.0, 0.0, 0.0);
    assert_close(radiance_between(&scene, p + Vec3::Y, p), Color::ONE, 1e-6);
}

#[test]
fn camera_rays_pass_through_cut_away_texels() {
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let scene = load_in(dir.path(), CUT_OUT_SCENE);
    for (x, z) in [(-0.75, -0.75), (-0.25, -0.75), (0.3, 0.6), (0.6, 0.6)] {
        let eye = Vec3::new(x, 3.0, z);
        let c = radiance_between(&scene, eye, Vec3::new(x, 0.0, z));
        // opaque texels show the grey quad, lit from above on the side the eye sees; holes show
        // the floor, lit through the same hole
        let want = if covered(x, z) { 0.5 } else { 1.0 };
        assert_close(c, Color::splat(want), 1e-5);
    }
}

#[test]
fn shadows_from_a_tilted_light_fall_through_the_holes_they_cross() {
    // the light comes in at 45° along +x: floor point (x, z) sees the quad at (x − 1, z)
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let text = CUT_OUT_SCENE.replace("direction = [0, -1, 0]", "direction = [1, -1, 0]");
    let scene = load_in(dir.path(), &text);
    let cos = std::f32::consts::FRAC_1_SQRT_2;
    for (x, z) in [
        (0.2, -0.6),
        (0.7, -0.6),
        (0.45, 0.1),
        (1.9, 0.3),
        (-0.5, 0.5),
    ] {
        let p = Vec3::new(x, 0.0, z);
        let c = radiance_between(&scene, p + Vec3::new(0.0, 0.5, 0.05), p);
        let (qx, qz) = (x - 1.0, z);
        let inside = (-1.0..1.0).contains(&qx) && (-1.0..1.0).contains(&qz);
        let want = if inside && covered(qx, qz) { 0.0 } else { cos };
        assert_close(c, Color::splat(want), 1e-5);
    }
}

/// A quad in z = 0.5 facing +z (u along +x, v down the image along −y), kd 1, lit by a
/// directional light travelling along `direction`, with a 1×1 normal map of texel `rgb`. (Not
/// z = 0: there the quad's hit points are exact, their error bound is zero, and a shadow ray
/// leaving at a slant starts on the quad and hits it again; a pre-existing edge case of the
/// offsets, noted for the coordinator.)
fn normal_mapped(dir: &Path, rgb: [u8; 3], direction: &str, strength: f32) -> Scene {
    write_png(&dir.join("n.png"), 1, 1, vec![rgb[0], rgb[1], rgb[2], 255]);
    load_in(
        dir,
        &format!(
            r#"
[render]
ambient = [0, 0, 0]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.bumpy]
kd = [1, 1, 1]
normal_map = {{ type = "image", file = "n.png", strength = {strength} }}
[[objects]]
type = "quad"
corner = [-1, -1, 0.5]
edge1 = [2, 0, 0]
edge2 = [0, 2, 0]
material = "bumpy"
[[lights]]
type = "directional"
direction = {direction}
intensity = 1
"#
        ),
    )
}

#[test]
fn a_normal_map_tilts_the_shading_normal_by_its_texel() {
    let dir = tempfile::tempdir().unwrap();
    let decode = |c: u8| 2.0 * c as f32 / 255.0 - 1.0;
    // texel (218, 128, 218): tangent-space normal ∝ (x, y, z) = (2c/255 − 1, …)
    let rgb = [218u8, 128, 218];
    let (x, y, z) = (decode(rgb[0]), decode(rgb[1]), decode(rgb[2]));
    let len = (x * x + y * y + z * z).sqrt();
    // the quad's edge1 (u) is +x; v runs along edge2 = +y, so the image's up is −y and the
    // bitangent w·(n × t) = −y: the map's +y tilts towards −y
    let mapped = Vec3::new(x, -y, z) / len;
    for direction in ["[0, 0, -1]", "[-1, 0, -1]", "[1, 0, -1]", "[0, 1, -1]"] {
        let scene = normal_mapped(dir.path(), rgb, direction, 1.0);
        let d: Vec<f32> = direction
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect();
        let l = -Vec3::new(d[0], d[1], d[2]).normalize();
        let c = radiance_between(&scene, Vec3::new(0.2, 0.3, 5.0), Vec3::new(0.2, 0.3, 0.5));
        // glint's diffuse term is kd·E·max(0, n·l), E = 1
        assert_close(c, Color::splat(mapped.dot(l).max(0.0)), 1e-4);
    }
    // strength 0 flattens any map: the geometric normal again
    let scene = normal_mapped(dir.path(), rgb, "[-1, 0, -1]", 0.0);
    let c = radiance_between(&scene, Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, 0.5));
    assert_close(c, Color::splat(std::f32::consts::FRAC_1_SQRT_2), 1e-4);
}

#[test]
fn textured_ks_km_kt_and_gloss() {
    let dir = tempfile::tempdir().unwrap();
    // left texel black, right texel white
    write_png(
        &dir.path().join("lr.png"),
        2,
        1,
        vec![0, 0, 0, 255, 255, 255, 255, 255],
    );
    let scene = |key: &str, extra: &str| {
        load_in(
            dir.path(),
            &format!(
                r#"
[render]
ambient = [0, 0, 0]
background = [0.25, 0.5, 1]
max_depth = 1
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.m]
kd = [0, 0, 0]
{key} = {{ type = "image", file = "lr.png", filter = "nearest" }}
{extra}
[[objects]]
type = "quad"
corner = [-1, -1, 0]
edge1 = [2, 0, 0]
edge2 = [0, 2, 0]
material = "m"
"#
            ),
        )
    };
    let left =
        |s: &Scene| radiance_between(s, Vec3::new(-0.5, 0.0, 5.0), Vec3::new(-0.5, 0.0, 0.0));
    let right = |s: &Scene| radiance_between(s, Vec3::new(0.5, 0.0, 5.0), Vec3::new(0.5, 0.0, 0.0));
    let background = Color::new(0.25, 0.5, 1.0);
    // km: the mirror sends the camera ray back to the background where the texel is white
    let s = scene("km", "");
    assert_eq!(left(&s), Color::ZERO);
    assert_close(right(&s), background, 1e-6);
    // kt with ior 1: the background behind shows through the white half
    let s = scene("kt", "ior = 1");
    assert_eq!(left(&s), Color::ZERO);
    assert_close(right(&s), background, 1e-6);
    // ks: a light along the mirror direction gives (n·h)^p = 1: radiance ks·E
    let s = scene(
        "ks",
        "shininess = 10\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\nintensity = 2",
    );
    assert_eq!(left(&s), Color::ZERO);
    assert_close(right(&s), Color::splat(2.0), 1e-6);
    // gloss: 0 on the left is a perfect mirror (exactly the background), 1 on the right a
    // uniform lobe; the material's constant gloss is the mean, 0.5
    let s = scene("gloss", "km = [1, 1, 1]");
    assert_close(left(&s), background, 1e-6);
    assert_eq!(
        s.materials().iter().find(|m| m.name == "m").unwrap().gloss,
        0.5
    );
    let _ = right(&s);
}

#[test]
fn material_maps_change_the_scene_identity() {
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let with = load_in(dir.path(), CUT_OUT_SCENE);
    let without = load_in(
        dir.path(),
        &CUT_OUT_SCENE.replace(
            "alpha_mask = { type = \"image\", file = \"checker.png\", filter = \"nearest\", cutoff = 0.5 }",
            "",
        ),
    );
    let other_cutoff = load_in(
        dir.path(),
        &CUT_OUT_SCENE.replace("cutoff = 0.5", "cutoff = 0.25"),
    );
    let h = glint::scene::identity::scene_hash;
    assert_ne!(h(&with), h(&without));
    assert_ne!(h(&with), h(&other_cutoff));
    // and a ray that misses everything still returns the background
    let ray = Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::Y);
    assert_eq!(common::radiance(&with, ray), Color::ZERO);
}

/// The AOV first-hit query passes through the cut-away texels like camera rays do: it reports
/// the floor (object 0) under a cut-away texel and the quad (object 1) under an opaque one, with
/// the `t` of the surface it returns.
#[test]
fn the_aov_first_hit_query_passes_through_cut_outs() {
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let s = load_in(dir.path(), CUT_OUT_SCENE);
    for (x, z) in [(-0.8f32, -0.8f32), (-0.3, -0.8), (0.2, 0.7), (0.7, 0.7)] {
        let ray = Ray::new(Vec3::new(x, 5.0, z), -Vec3::Y);
        let (object, hit) = s.intersect_with_object(&ray, f32::INFINITY).unwrap();
        let plain = s.intersect(&ray, f32::INFINITY).unwrap();
        if covered(x, z) {
            assert_eq!(object, 1, "at ({x}, {z})");
            assert!((hit.t - 4.0).abs() < 1e-4, "{}", hit.t);
        } else {
            assert_eq!(object, 0, "at ({x}, {z})");
            assert!((hit.t - 5.0).abs() < 1e-4, "{}", hit.t);
        }
        assert_eq!(hit.t, plain.t);
        assert_eq!(hit.material, plain.material);
    }
}
