//! Emissive surfaces (`ke`): irradiance from emissive meshes and shapes against values derived by
//! hand, what camera and mirror rays see, the two sampling strategies, and determinism.

mod common;

use common::cli::render_bytes;
use common::scenes::WHITE_FLOOR;
use common::{assert_close, mean_radiance, radiance_between};
use glint::color::Color;
use glint::math::{Ray, Vec3};
use glint::scene::Scene;

/// Parses `toml` as `dir/scene.toml`, after writing `files` (name, text) into `dir`.
fn scene_in(dir: &std::path::Path, toml: &str, files: &[(&str, String)]) -> Scene {
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    glint::scene_file::parse_scene(toml, &dir.join("scene.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Lambert's formula: the irradiance at `x` (normal `n`) from a uniform polygon of radiance `l`,
/// `E = (L/2) Σ Θ_i · n·γ_i`, Θ_i the angle the i-th edge subtends and γ_i the unit normal of the
/// plane through `x` and that edge. Exact for any fully visible planar polygon.
fn polygon_irradiance(x: Vec3, n: Vec3, polygon: &[Vec3], l: f64) -> f64 {
    let mut sum = 0.0f64;
    for i in 0..polygon.len() {
        let a = (polygon[i] - x).normalize().as_dvec3();
        let b = (polygon[(i + 1) % polygon.len()] - x)
            .normalize()
            .as_dvec3();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        let gamma = a.cross(b).normalize();
        sum += theta * n.as_dvec3().dot(gamma);
    }
    (l / 2.0 * sum).abs()
}

/// A white (kd = 1) floor, no ambient light, black background; the lamps come after it.
fn floor() -> String {
    format!(
        r#"
[render]
background = [0, 0, 0]
ambient = [0, 0, 0]
spp = 256
[camera]
position = [0, 5, 5]
look_at = [0, 0, 0]
[materials.white]
kd = [1, 1, 1]
{WHITE_FLOOR}"#
    )
}

/// A 2 × 2 square at height 1 over the origin, as two triangles of an OBJ mesh, wound downwards.
const SQUARE_OBJ: &str = "v -1 1 -1\nv 1 1 -1\nv 1 1 1\nv -1 1 1\nf 1 2 3\nf 1 3 4\n";

fn square() -> [Vec3; 4] {
    [
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(1.0, 1.0, -1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(-1.0, 1.0, 1.0),
    ]
}

fn lamp_scene(dir: &std::path::Path, extra_material: &str, object: &str) -> Scene {
    let toml = format!(
        "{}\n[materials.lamp]\nke = [3, 3, 3]\nemit_samples = 16\n{extra_material}\n{object}\n",
        floor()
    );
    scene_in(dir, &toml, &[("square.obj", SQUARE_OBJ.to_string())])
}

/// Mean radiance of the floor point `p` seen from above, over many pixel samples.
fn floor_radiance(s: &Scene, p: Vec3) -> f64 {
    // from below the lamps, so the camera ray reaches the floor
    let eye = p + Vec3::new(0.3, 0.5, 3.0);
    mean_radiance(s, Ray::new(eye, (p - eye).normalize()), 256).x as f64
}

#[test]
fn an_emissive_mesh_square_lights_a_white_floor_by_lamberts_formula() {
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "",
        "[[objects]]\ntype = \"mesh\"\nfile = \"square.obj\"\nmaterial = \"lamp\"\n",
    );
    assert_eq!(s.emitters().primitive_count(), 2);
    for p in [
        Vec3::ZERO,
        Vec3::new(0.7, 0.0, -0.4),
        Vec3::new(2.5, 0.0, 1.0),
    ] {
        // kd = 1, so the floor's radiance is the irradiance E
        let expected = polygon_irradiance(p, Vec3::Y, &square(), 3.0);
        let got = floor_radiance(&s, p);
        // 4096 stratified samples of a smooth integrand: well under 1.5 %
        assert!(
            (got - expected).abs() < 0.015 * expected,
            "at {p}: {got} vs {expected}"
        );
    }
}

#[test]
fn an_emissive_disk_gives_pi_l_sin_squared() {
    // E = π·L·sin²θ, sin²θ = R²/(R² + h²) on the axis of a disk of radius R at height h
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "",
        "[[objects]]\ntype = \"disk\"\ncenter = [0, 2, 0]\nnormal = [0, -1, 0]\nradius = 1.5\nmaterial = \"lamp\"\n",
    );
    let expected = std::f64::consts::PI * 3.0 * 2.25 / (2.25 + 4.0);
    let got = floor_radiance(&s, Vec3::ZERO);
    assert!(
        (got - expected).abs() < 0.015 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn an_emissive_sphere_lights_like_a_point_of_the_same_power() {
    // outside a uniform sphere of radiance L and radius r, E = π·L·r²/d² (cos = 1 on the axis)
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "",
        "[[objects]]\ntype = \"sphere\"\ncenter = [0, 3, 0]\nradius = 0.5\nmaterial = \"lamp\"\n",
    );
    let expected = std::f64::consts::PI * 3.0 * 0.25 / 9.0;
    let got = floor_radiance(&s, Vec3::ZERO);
    assert!(
        (got - expected).abs() < 0.03 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn an_instanced_emitter_lights_from_where_its_transform_puts_it() {
    // the square placed by an instance 2 units along x lights like the square moved there
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "[geometry.sq]\ntype = \"mesh\"\nfile = \"square.obj\"\n",
        "[[objects]]\ntype = \"instance\"\ngeometry = \"sq\"\nmaterial = \"lamp\"\n\
         transform = [ { translate = [2, 0, 0] } ]\n",
    );
    let moved: Vec<Vec3> = square().iter().map(|v| *v + Vec3::X * 2.0).collect();
    for p in [Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5)] {
        let expected = polygon_irradiance(p, Vec3::Y, &moved, 3.0);
        let got = floor_radiance(&s, p);
        assert!(
            (got - expected).abs() < 0.015 * expected,
            "at {p}: {got} vs {expected}"
        );
    }
}

#[test]
fn camera_and_mirror_rays_see_the_emitted_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "[materials.mirror]\nkm = [1, 1, 1]\n",
        "[[objects]]\ntype = \"mesh\"\nfile = \"square.obj\"\nmaterial = \"lamp\"\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-5, 0.5, 6]\nedge1 = [10, 0, 0]\nedge2 = [0, 0, 4]\nmaterial = \"mirror\"\n",
    );
    // from below, straight up at the lamp: exactly ke (it has no kd, and ambient is 0)
    assert_close(
        radiance_between(&s, Vec3::new(0.2, 0.2, 0.1), Vec3::new(0.2, 1.0, 0.1)),
        Color::splat(3.0),
        1e-6,
    );
    // from the top side too: emitters are two-sided
    assert_close(
        radiance_between(&s, Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, 1.0, 0.0)),
        Color::splat(3.0),
        1e-6,
    );
    // through the mirror (at y = 0.5, z in [6, 10]): the reflected ray from (0, 0.9, 11) hits
    // the mirror at z = 9.4 and arrives at the lamp's underside
    // the lamp's centre (0, 1, 0) mirrored in y = 0.5 is the origin: aim there, and the ray
    // reflected at y = 0.5 (t = 4/9 of the way) arrives at the lamp's centre
    let eye = Vec3::new(0.0, 0.9, 11.0);
    let on_mirror = eye + (Vec3::ZERO - eye) * (4.0 / 9.0);
    assert!(on_mirror.z > 6.0 && on_mirror.z < 10.0);
    assert_close(
        radiance_between(&s, eye, on_mirror),
        Color::splat(3.0),
        1e-5,
    );
}

#[test]
fn area_and_power_sampling_agree_in_mean() {
    let object = "[[objects]]\ntype = \"quad\"\ncorner = [-1, 1, -1]\nedge1 = [2, 0, 0]\n\
                  edge2 = [0, 0, 2]\nmaterial = \"lamp\"\n";
    let checker =
        "ke = { type = \"checker\", even = [8, 8, 8], odd = [0.5, 0.5, 0.5], size = 0.25 }";
    let mean = |sampling: &str| {
        let dir = tempfile::tempdir().unwrap();
        let toml = format!(
            "{}\n[materials.lamp]\n{checker}\nemit_sampling = \"{sampling}\"\nemit_samples = 16\n{object}",
            floor()
        );
        let s = scene_in(dir.path(), &toml, &[]);
        floor_radiance(&s, Vec3::new(0.3, 0.0, 0.2))
    };
    let (area, power) = (mean("area"), mean("power"));
    // half the checks at 8, half at 0.5: between the two uniform bounds
    let bound = |l| polygon_irradiance(Vec3::new(0.3, 0.0, 0.2), Vec3::Y, &square(), l);
    assert!(area > bound(0.5) && area < bound(8.0), "{area}");
    assert!(
        (area - power).abs() < 0.03 * area,
        "area {area}, power {power}"
    );
}

#[test]
fn shadow_rays_to_emitters_are_counted_and_blocked_by_occluders() {
    let dir = tempfile::tempdir().unwrap();
    let s = lamp_scene(
        dir.path(),
        "[materials.black]\nkd = [0, 0, 0]\n",
        "[[objects]]\ntype = \"mesh\"\nfile = \"square.obj\"\nmaterial = \"lamp\"\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-3, 0.5, -3]\nedge1 = [6, 0, 0]\nedge2 = [0, 0, 6]\nmaterial = \"black\"\n",
    );
    // a black sheet between lamp and floor (the camera sees the floor from below it)
    let p = Vec3::new(0.0, 0.0, 0.0);
    let sampler = glint::sampler::Sampler::new(s.settings().sampler, 1, 1);
    let mut stream = sampler.pixel_sample(0, 0, 0);
    let mut counters = glint::integrator::RayCounters::default();
    let seen = glint::integrator::Integrator::new(&s).camera_radiance(
        &Ray::new(
            Vec3::new(0.0, 0.3, 1.0),
            (p - Vec3::new(0.0, 0.3, 1.0)).normalize(),
        ),
        &mut stream,
        &mut counters,
    );
    assert_eq!(seen, Color::ZERO);
    assert_eq!(counters.emitter, 16);
    assert_eq!(counters.shadow, 16);
}

#[test]
fn an_emissive_plane_is_refused_with_its_object() {
    let toml = format!("{}\n[materials.white2]\nke = [1, 1, 1]\n[[objects]]\ntype = \"plane\"\npoint = [0, 5, 0]\nnormal = [0, -1, 0]\nmaterial = \"white2\"\n", floor());
    let e = glint::scene_file::parse_scene(&toml, std::path::Path::new("test.toml")).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("infinite plane cannot emit"), "{text}");
    let toml = format!(
        "{}\n[materials.lamp]\nke = [1, 1, 1]\nemit_sampling = \"best\"\n",
        floor()
    );
    let e = glint::scene_file::parse_scene(&toml, std::path::Path::new("test.toml")).unwrap_err();
    assert!(e.to_string().contains("emit_sampling"), "{e}");
}

#[test]
fn emissive_renders_are_the_same_bytes_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("square.obj"), SQUARE_OBJ).unwrap();
    let toml = format!(
        "{}\n[materials.lamp]\nke = [3, 3, 3]\nemit_samples = 4\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"square.obj\"\nmaterial = \"lamp\"\n",
        floor()
    );
    std::fs::write(dir.path().join("scene.toml"), toml).unwrap();
    let render = |threads: &str| {
        let out = dir.path().join(format!("out{threads}.png"));
        let size = ["--width", "48", "--height", "32", "--spp", "4"];
        let extra = [&size[..], &["--threads", threads]].concat();
        render_bytes(&dir.path().join("scene.toml"), &out, &extra)
    };
    let one = render("1");
    assert_eq!(one, render("2"));
}

/// A 2 × 1 PNG, red left (u < ½) and blue right: sRGB 255 and 0 decode to 1 and 0 exactly.
fn red_blue_png(dir: &std::path::Path) {
    image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 0, 0, 255])
        .unwrap()
        .save(dir.join("rb.png"))
        .unwrap();
}

/// The lamp square as a quad whose `u` runs along +x: x < 0 is the red texel, x > 0 the blue one.
const RED_BLUE_LAMP: &str = "[materials.rb]\n\
    ke = { type = \"image\", file = \"rb.png\", filter = \"nearest\" }\nemit_samples = 16\n\
    [[objects]]\ntype = \"quad\"\ncorner = [-1, 1, -1]\nedge1 = [2, 0, 0]\nedge2 = [0, 0, 2]\n\
    material = \"rb\"\n";

#[test]
fn a_two_colour_emissive_texture_is_seen_at_its_texels() {
    let dir = tempfile::tempdir().unwrap();
    red_blue_png(dir.path());
    let toml = format!(
        "{}\n{RED_BLUE_LAMP}[materials.mirror]\nkm = [1, 1, 1]\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-5, 0.5, 6]\nedge1 = [10, 0, 0]\nedge2 = [0, 0, 4]\nmaterial = \"mirror\"\n",
        floor()
    );
    let s = scene_in(dir.path(), &toml, &[]);
    let red = Color::new(1.0, 0.0, 0.0);
    let blue = Color::new(0.0, 0.0, 1.0);
    // camera rays straight up: exactly the texel (no kd, ambient 0), close to the seam too
    for (x, want) in [
        (-0.9, red),
        (-0.5, red),
        (-0.02, red),
        (0.02, blue),
        (0.6, blue),
    ] {
        for z in [-0.8, 0.0, 0.7] {
            let got = radiance_between(&s, Vec3::new(x, 0.2, z), Vec3::new(x, 1.0, z));
            assert_eq!(got, want, "at x = {x}, z = {z}");
        }
    }
    // mirror rays: aimed at (x, 0, 0), the ray reflected at y = 0.5 arrives at (x, 1, 0)
    for (x, want) in [(-0.4, red), (0.4, blue)] {
        let eye = Vec3::new(x, 0.9, 11.0);
        let target = Vec3::new(x, 0.0, 0.0);
        let on_mirror = eye + (target - eye) * (4.0 / 9.0);
        assert!(on_mirror.z > 6.0 && on_mirror.z < 10.0);
        assert_close(radiance_between(&s, eye, on_mirror), want, 1e-5);
    }
}

#[test]
fn a_half_red_half_blue_emitter_gives_each_half_its_own_lamberts_formula() {
    let dir = tempfile::tempdir().unwrap();
    red_blue_png(dir.path());
    let s = scene_in(dir.path(), &format!("{}\n{RED_BLUE_LAMP}", floor()), &[]);
    assert_eq!(s.emitters().primitive_count(), 2);
    let left = [
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(0.0, 1.0, -1.0),
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(-1.0, 1.0, 1.0),
    ];
    let right = left.map(|v| v + Vec3::X);
    // each triangle of the quad spans both texels: an averaged `ke` would give red = blue here
    for p in [
        Vec3::new(-0.6, 0.0, 0.1),
        Vec3::new(0.7, 0.0, -0.4),
        Vec3::new(2.5, 0.0, 1.0),
    ] {
        let eye = p + Vec3::new(0.3, 0.5, 3.0);
        let got = mean_radiance(&s, Ray::new(eye, (p - eye).normalize()), 256);
        // kd = 1: the floor's radiance is the irradiance, per channel from its own half
        let e_red = polygon_irradiance(p, Vec3::Y, &left, 1.0);
        let e_blue = polygon_irradiance(p, Vec3::Y, &right, 1.0);
        assert_eq!(got.y, 0.0);
        for (channel, got, want) in [("red", got.x as f64, e_red), ("blue", got.z as f64, e_blue)] {
            // 4096 stratified samples: within 2 % (a sharp edge in the integrand)
            assert!(
                (got - want).abs() < 0.02 * want,
                "{channel} at {p}: {got} vs {want}"
            );
        }
    }
}
