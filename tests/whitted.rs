//! End-to-end checks of the Whitted core against values derived by hand.

mod common;

use common::cli::{render_bytes, render_exr};
use common::images::pixel;
use common::scenes::{example, point_lit_white_floor, WHITE_FLOOR};
use common::{assert_close, radiance_between, scene};
use glint::color::Color;
use glint::math::Vec3;

/// A Lambertian plane `kd = 0.5` under a point light of intensity 8 at height 2, ambient 0.1.
fn lambert() -> String {
    format!(
        r#"
[render]
ambient = [0.1, 0.1, 0.1]
[camera]
position = [0, 3, 3]
look_at = [0, 0, 0]
[materials.white]
kd = [0.5, 0.5, 0.5]
{}"#,
        point_lit_white_floor()
    )
}

#[test]
fn lambert_plane_under_a_point_light() {
    let s = scene(&lambert());
    let eye = Vec3::new(0.0, 3.0, 3.0);
    for p in [
        Vec3::ZERO,
        Vec3::new(1.0, 0.0, 0.5),
        Vec3::new(-2.0, 0.0, -1.5),
    ] {
        // kd·I·cosθ/r² + ka·ambient, with ka = kd
        let to_light = Vec3::new(0.0, 2.0, 0.0) - p;
        let r2 = to_light.length_squared();
        let cos = to_light.y / r2.sqrt();
        let expected = 0.5 * 8.0 * cos / r2 + 0.5 * 0.1;
        assert_close(radiance_between(&s, eye, p), Color::splat(expected), 1e-4);
    }
}

#[test]
fn lambert_plane_through_the_binary() {
    // the centre pixel of an odd-sized image looks at the origin: 0.5·8·1/4 + 0.05 = 1.05
    let (w, h, pixels) = render_exr(
        &lambert(),
        &["--width", "33", "--height", "33", "--spp", "16"],
    );
    let centre = pixel(&pixels, w, w / 2, h / 2);
    // the pixel footprint spans ±0.005 rad around the centre, where the value varies by < 0.2%
    assert_close(centre, Color::splat(1.05), 3e-3);
}

#[test]
fn a_point_in_a_spheres_shadow_gets_ambient_only() {
    let s = scene(&format!(
        "{}\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.5\nmaterial = \"white\"\n",
        lambert()
    ));
    let eye = Vec3::new(0.0, 3.0, 3.0);
    assert_close(
        radiance_between(&s, eye, Vec3::new(0.1, 0.0, 0.1)),
        Color::splat(0.05),
        1e-5,
    );
    // outside the shadow the full Lambert value comes back
    let p = Vec3::new(1.5, 0.0, 0.0);
    let r2 = 1.5f32 * 1.5 + 4.0;
    assert_close(
        radiance_between(&s, eye, p),
        Color::splat(0.5 * 8.0 * (2.0 / r2.sqrt()) / r2 + 0.05),
        1e-4,
    );
}

#[test]
fn a_mirror_shows_the_background_scaled_by_km() {
    let s = scene(
        r#"
[render]
background = [0.2, 0.4, 0.8]
ambient = [1, 1, 1]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.mirror]
km = [0.9, 0.5, 0.25]
[[objects]]
type = "quad"
corner = [-1, -1, 0]
edge1 = [2, 0, 0]
edge2 = [0, 2, 0]
material = "mirror"
"#,
    );
    // the reflected ray leaves towards +z and sees the background; ka = kd = 0
    let got = radiance_between(&s, Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.3, 0.2, 0.0));
    assert_close(got, Color::new(0.9 * 0.2, 0.5 * 0.4, 0.25 * 0.8), 1e-6);
}

#[test]
fn blinn_phong_highlight_peaks_at_the_mirror_direction() {
    let s = scene(
        r#"
[camera]
position = [1, 1, 0]
look_at = [0, 0, 0]
[materials.shiny]
ks = [0.6, 0.6, 0.6]
shininess = 50
[[lights]]
type = "point"
position = [-1, 1, 0]
intensity = 4
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "shiny"
"#,
    );
    let eye = Vec3::new(1.0, 1.0, 0.0);
    // at the origin h = n: ks·I/r²·1 = 0.6·4/2
    let peak = radiance_between(&s, eye, Vec3::ZERO);
    assert_close(peak, Color::splat(1.2), 1e-4);
    // away from it (n·h)^50 falls off
    let p = Vec3::new(0.2, 0.0, 0.0);
    let l = (Vec3::new(-1.0, 1.0, 0.0) - p).normalize();
    let v = (eye - p).normalize();
    let nh = (l + v).normalize().y;
    let r2 = (Vec3::new(-1.0, 1.0, 0.0) - p).length_squared();
    assert_close(
        radiance_between(&s, eye, p),
        Color::splat(0.6 * 4.0 / r2 * nh.powf(50.0)),
        1e-3,
    );
    assert!(radiance_between(&s, eye, p).x < 0.9 * peak.x);
}

/// A unit glass sphere (`kt` 1, ior 1.5) before a white background, seen from z = 5, with
/// `max_depth` 2 and the given `fresnel` mode.
fn glass_sphere(fresnel: &str) -> String {
    format!(
        r#"
[render]
background = [1, 1, 1]
max_depth = 2
fresnel = "{fresnel}"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.glass]
kt = [1, 1, 1]
ior = 1.5
[[objects]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "glass"
"#
    )
}

#[test]
fn glass_sphere_at_normal_incidence_splits_by_fresnel_at_both_surfaces() {
    let s = scene(&glass_sphere("split"));
    // front: R·B + (1−R)·L_back; back (depth 1): its reflection reaches depth 2 and stops (0),
    // its refraction sees B. With R = 0.04: B·(R + (1 − R)²) = 0.9616.
    let got = radiance_between(&s, Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO);
    assert_close(got, Color::splat(0.04 + 0.96 * 0.96), 1e-4);
    // split is the default
    let default = scene(&glass_sphere("split").replace("fresnel = \"split\"\n", ""));
    assert_eq!(
        radiance_between(&default, Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO),
        got
    );
}

/// `fresnel = "choose"` at the sphere above: each sample follows one branch, the reflected one
/// with probability R, weighted by `kt` alone, so every sample is 0 or 1 and their mean is the
/// split value R + (1 − R)²; and each traces one secondary ray per dielectric event, where the
/// split traces two (and each branch of the refracted ray again two at the back).
#[test]
fn glass_sphere_with_fresnel_choose_follows_one_branch_with_the_split_mean() {
    use glint::integrator::{Integrator, RayCounters};
    use glint::math::Ray;
    use glint::sampler::Sampler;
    let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, -1.0));
    let samples = 4096;
    let trace = |fresnel: &str| {
        let s = scene(&glass_sphere(fresnel));
        let sampler = Sampler::new(s.settings().sampler, 0, samples);
        let integrator = Integrator::new(&s);
        let mut counters = RayCounters::default();
        let values: Vec<Color> = (0..samples)
            .map(|index| {
                let mut stream = sampler.pixel_sample(0, 0, index);
                integrator.camera_radiance(&ray, &mut stream, &mut counters)
            })
            .collect();
        (values, counters)
    };
    let (split, split_rays) = trace("split");
    let (chosen, chosen_rays) = trace("choose");
    let expected = 0.04 + 0.96 * 0.96;
    assert!(split
        .iter()
        .all(|&c| (c - Color::splat(expected)).abs().max_element() < 1e-4));
    let mut hits = 0;
    for c in &chosen {
        assert!(
            *c == Color::ONE || *c == Color::ZERO,
            "one branch, weight 1: {c:?}"
        );
        hits += (*c == Color::ONE) as u32;
    }
    // the Sobol points stratify the choices; even independent ones would be within 0.006 (1σ)
    let mean = hits as f32 / samples as f32;
    assert!((mean - expected).abs() < 0.01, "{mean} against {expected}");
    // split: front reflection and refraction, then both again at the back: 4 rays a sample
    assert_eq!(
        split_rays.reflection + split_rays.refraction,
        4 * samples as u64
    );
    // choose: one ray at the front, and one more at the back for the share 1 − R that went in
    let per_sample = (chosen_rays.reflection + chosen_rays.refraction) as f32 / samples as f32;
    assert!(
        (per_sample - (2.0 - 0.04)).abs() < 0.01,
        "{per_sample} rays a sample"
    );
}

#[test]
fn total_internal_reflection_sends_everything_back() {
    // A ray inside a glass box hits the top face at 60° from the normal (past the critical angle
    // 41.8°): all of it is reflected, down to the floor face, which sees the background from
    // below at 60° too and is reflected again... with max_depth 1 the chain stops at the second
    // face, so the radiance is exactly 0, whereas a (wrong) refraction would see the background.
    let s = scene(
        r#"
[render]
background = [1, 1, 1]
max_depth = 1
[camera]
position = [0, 0, 0]
look_at = [1, 0, 0]
[materials.glass]
kt = [1, 1, 1]
ior = 1.5
[[objects]]
type = "box"
min = [-10, -1, -10]
max = [10, 1, 10]
material = "glass"
"#,
    );
    let dir = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
    let got = radiance_between(&s, Vec3::ZERO, dir);
    assert_eq!(got, Color::ZERO);
    // at 30° (below critical) refraction escapes: (1 − R)·B with Schlick's R at the exit cosine
    let dir = Vec3::new(30f32.to_radians().sin(), 30f32.to_radians().cos(), 0.0);
    let cos_t = (1.0f32 - (1.5f32 * 0.5).powi(2)).sqrt();
    let r = glint::material::schlick_reflectance(cos_t, 1.5);
    assert_close(
        radiance_between(&s, Vec3::ZERO, dir),
        Color::splat(1.0 - r),
        1e-4,
    );
}

#[test]
fn no_acne_and_no_lost_contact_shadows_at_any_scale() {
    for scale in [1e-3f32, 1.0, 1e4] {
        let toml = format!(
            r#"
[render]
ambient = [0.1, 0.1, 0.1]
[camera]
position = [0, {cam_y}, {cam_z}]
look_at = [0, 0, 0]
[materials.white]
kd = [0.5, 0.5, 0.5]
[[lights]]
type = "point"
position = [{lx}, {ly}, 0]
intensity = {intensity}
{WHITE_FLOOR}[[objects]]
type = "sphere"
center = [0, {r}, 0]
radius = {r}
material = "white"
"#,
            cam_y = 3.0 * scale,
            cam_z = 3.0 * scale,
            lx = 2.0 * scale,
            ly = 2.0 * scale,
            // radiance is scale-free when intensity grows with scale²
            intensity = 8.0 * scale * scale,
            r = 0.5 * scale,
        );
        let s = scene(&toml);
        let eye = Vec3::new(0.0, 3.0, 3.0) * scale;
        let light = Vec3::new(2.0, 2.0, 0.0) * scale;
        let lit = |p: Vec3, n: Vec3| {
            let d = light - p;
            0.5 * 8.0 * scale * scale * n.dot(d.normalize()).max(0.0) / d.length_squared() + 0.05
        };
        // open floor far from the sphere: exactly the Lambert value (acne would darken it)
        for p in [
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.5),
            Vec3::new(1.2, 0.0, -0.6),
        ] {
            let p = p * scale;
            assert_close(
                radiance_between(&s, eye, p),
                Color::splat(lit(p, Vec3::Y)),
                1e-3,
            );
        }
        // the sphere's lit side, sampled all over its upper hemisphere facing the light and eye
        for (theta, phi) in [(0.4f32, 0.3f32), (0.8, 0.1), (0.6, 0.6), (1.0, 0.4)] {
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let p = (Vec3::new(0.0, 0.5, 0.0) + n * 0.5) * scale;
            assert_close(radiance_between(&s, eye, p), Color::splat(lit(p, n)), 2e-3);
        }
        // a floor point right beside the contact point, on the side away from the light: in shadow
        let contact = Vec3::new(-0.02, 0.0, 0.0) * scale;
        assert_close(radiance_between(&s, eye, contact), Color::splat(0.05), 1e-4);
    }
}

#[test]
fn a_thin_slab_far_from_the_origin_keeps_its_contact_shadow() {
    // A 0.05-thick slab floats 0.01 above the floor at x = 10⁴ under a point light straight above.
    // The old offset (2⁻¹⁷·|x| ≈ 0.076) lifted shadow rays from the floor over the whole slab, so
    // the floor under it came out lit (1.05); an offset from the hit's own error bound keeps it
    // in shadow.
    let s = scene(&format!(
        r#"
[render]
ambient = [0.1, 0.1, 0.1]
[camera]
position = [9997, 1, 0]
look_at = [10000, 0, 0]
[materials.white]
kd = [0.5, 0.5, 0.5]
[[lights]]
type = "point"
position = [10000, 2, 0]
intensity = 8
{WHITE_FLOOR}[[objects]]
type = "box"
min = [9999, 0.01, -1]
max = [10001, 0.06, 1]
material = "white"
"#
    ));
    let light = Vec3::new(1e4, 2.0, 0.0);
    // kd·I·cosθ/r² + ka·ambient (ka = kd)
    let lit = |p: Vec3| {
        let d = light - p;
        0.5 * 8.0 * (d.y / d.length()) / d.length_squared() + 0.05
    };
    // the floor under the slab, seen through the 0.01 gap from the side: ambient only
    let low_eye = Vec3::new(1e4 - 3.0, 0.005, 0.0);
    for p in [Vec3::new(1e4, 0.0, 0.0), Vec3::new(1e4 - 0.9, 0.0, 0.2)] {
        assert_close(radiance_between(&s, low_eye, p), Color::splat(0.05), 1e-4);
    }
    // the floor beyond the slab's shadow, and the slab's top (no acne on either)
    let eye = Vec3::new(1e4 - 1.0, 1.0, 0.0);
    for p in [
        Vec3::new(1e4 + 1.5, 0.0, 0.0),
        Vec3::new(1e4 + 0.5, 0.06, 0.3),
    ] {
        assert_close(radiance_between(&s, eye, p), Color::splat(lit(p)), 1e-3);
    }
    assert!((lit(Vec3::new(1e4 + 1.5, 0.0, 0.0)) - 0.562).abs() < 1e-6);
}

#[test]
fn one_thread_and_two_threads_give_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("w{threads}.png"));
        let size = ["--width", "96", "--height", "72", "--spp", "3"];
        let extra = [&size[..], &["--threads", threads]].concat();
        outputs.push(render_bytes(&example("whitted.toml"), &out, &extra));
    }
    assert_eq!(outputs[0], outputs[1]);
}

#[test]
fn awkward_but_valid_scenes_give_finite_radiance_everywhere() {
    // camera inside a glass sphere, an ior of exactly 1, grazing rays along a plane and a box face
    let s = scene(
        r#"
[render]
background = [0.3, 0.4, 0.5]
ambient = [0.1, 0.1, 0.1]
max_depth = 7
[camera]
position = [0, 1, 0]
look_at = [0, 1, -1]
[materials.glass]
kt = [1, 1, 1]
km = [0.2, 0.2, 0.2]
ior = 1.5
ks = [0.5, 0.5, 0.5]
shininess = 1000
[materials.air_glass]
kt = [1, 1, 1]
ior = 1
[materials.floor]
kd = [0.7, 0.7, 0.7]
ks = [0.3, 0.3, 0.3]
shininess = 0
[[lights]]
type = "point"
position = [0, 1, 0]
intensity = 5
[[lights]]
type = "rect"
corner = [-1, 0, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0, 2]
radiance = [1, 1, 1]
samples = 2
[[objects]]
type = "sphere"
center = [0, 1, 0]
radius = 2
material = "glass"
[[objects]]
type = "sphere"
center = [0.5, 1, -1]
radius = 0.3
material = "air_glass"
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[objects]]
type = "box"
min = [-0.5, 0, -0.5]
max = [0.5, 0.5, 0.5]
material = "glass"
"#,
    );
    let origins = [
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 1e-7, 3.0),
        Vec3::new(-3.0, 0.5, 0.0),
        Vec3::new(0.5, 1.0, -1.0),
    ];
    let mut count = 0;
    for origin in origins {
        for i in 0..24 {
            for j in 0..12 {
                let (phi, theta) = (
                    i as f32 / 24.0 * std::f32::consts::TAU,
                    (j as f32 + 0.5) / 12.0 * std::f32::consts::PI,
                );
                let direction = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                let l = common::radiance(&s, glint::math::Ray::new(origin, direction));
                assert!(
                    l.is_finite() && l.min_element() >= 0.0,
                    "{l:?} from {origin:?} along {direction:?}"
                );
                count += 1;
            }
        }
        // exactly grazing: along the floor and along the box's top face
        for direction in [Vec3::X, Vec3::Z, Vec3::new(1.0, 0.0, 1.0).normalize()] {
            for origin in [Vec3::new(-3.0, 0.0, 0.1), Vec3::new(-3.0, 0.5, 0.0)] {
                let l = common::radiance(&s, glint::math::Ray::new(origin, direction));
                assert!(l.is_finite() && l.min_element() >= 0.0, "grazing {l:?}");
                count += 1;
            }
        }
    }
    assert!(count > 1000);
}

/// A quad lying exactly in z = 0 has points with a zero rounding-error bound; their shadow rays
/// towards a point light must still leave the plane, so every point is lit by `kd·I·cosθ/r²`
/// (before, about 40% of them found their own quad at a rounding-sized t and came back black).
#[test]
fn a_quad_in_the_plane_z_0_is_lit_at_every_point() {
    let scene = scene(
        r#"
[render]
ambient = [0, 0, 0]
background = [0, 0, 0]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[materials.m]
kd = [1, 1, 1]
[[lights]]
type = "point"
position = [3, 1.5, 2]
intensity = 10
[[objects]]
type = "quad"
corner = [-1, -1, 0]
edge1 = [2, 0, 0]
edge2 = [0, 2, 0]
material = "m"
"#,
    );
    let eye = Vec3::new(0.0, 0.0, 5.0);
    let light = Vec3::new(3.0, 1.5, 2.0);
    for i in 0..16 {
        for j in 0..16 {
            let p = Vec3::new(-0.9 + 0.12 * i as f32, -0.9 + 0.12 * j as f32, 0.0);
            let to_light = light - p;
            let r2 = to_light.length_squared();
            let cos = to_light.z / r2.sqrt();
            let e = 10.0 * cos / r2;
            assert_close(radiance_between(&scene, eye, p), Color::new(e, e, e), 1e-3);
        }
    }
}
