//! Distribution ray tracing against analytic values: area-light irradiance, soft-shadow noise,
//! anti-aliasing coverage, glossy energy conservation, thin-lens optics, motion blur, and exact
//! merging of split renders.

mod common;

use common::cli::render_exr;
use common::render::{crop, film};
use common::scenes::{example_text, WHITE_FLOOR};
use common::{assert_close, mean_radiance, scene};
use glint::color::Color;
use glint::math::{Ray, Vec3};
use glint::render::RenderOptions;

/// Irradiance at a point a height `c` below one corner of a parallel `a × b` rectangle of radiance
/// `L`: `E = L/2 · [X/√(1+X²)·atan(Y/√(1+X²)) + Y/√(1+Y²)·atan(X/√(1+Y²))]`, `X = a/c`, `Y = b/c`
/// (the differential-area-to-rectangle form factor times πL).
fn rectangle_corner_irradiance(radiance: f64, a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let sx = (1.0 + x * x).sqrt();
    let sy = (1.0 + y * y).sqrt();
    radiance / 2.0 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
}

/// A white (kd = 1) floor so that the reflected radiance equals the irradiance, lit by `light`.
fn floor_under(light: &str) -> glint::scene::Scene {
    scene(&format!(
        r#"
[render]
sampler = "sobol"
[camera]
position = [4, 0.5, 0]
look_at = [0, 0, 0]
[materials.white]
kd = [1, 1, 1]
{WHITE_FLOOR}{light}
"#
    ))
}

fn ray_to(target: Vec3) -> Ray {
    let eye = Vec3::new(4.0, 0.5, 0.0);
    Ray::new(eye, (target - eye).normalize())
}

#[test]
fn rect_light_irradiance_matches_the_form_factor() {
    // a 1 × 2 rectangle at height 1.5, emitting downward (edge1 × edge2 = z × x = +y? no: x × z = −y)
    let s = floor_under(
        "[[lights]]\ntype = \"rect\"\ncorner = [-0.5, 1.5, -1]\nedge1 = [1, 0, 0]\nedge2 = [0, 0, 2]\nradiance = [3, 3, 3]\nsamples = 16\n",
    );
    // below the centre: four corner rectangles of 0.5 × 1
    let centre = 4.0 * rectangle_corner_irradiance(3.0, 0.5, 1.0, 1.5);
    let got = mean_radiance(&s, ray_to(Vec3::ZERO), 512);
    assert_close(got, Color::splat(centre as f32), 0.01);
    // below a corner of the light, off-centre
    let corner = rectangle_corner_irradiance(3.0, 1.0, 2.0, 1.5);
    let got = mean_radiance(&s, ray_to(Vec3::new(-0.5, 0.0, -1.0)), 512);
    assert_close(got, Color::splat(corner as f32), 0.01);
}

#[test]
fn disk_light_irradiance_on_its_axis() {
    // E = π L R² / (R² + h²)
    let s = floor_under("[[lights]]\ntype = \"disk\"\ncenter = [0, 2, 0]\nnormal = [0, -1, 0]\nradius = 0.75\nradiance = [2, 2, 2]\nsamples = 16\n");
    let expected = std::f32::consts::PI * 2.0 * 0.5625 / (0.5625 + 4.0);
    assert_close(
        mean_radiance(&s, ray_to(Vec3::ZERO), 512),
        Color::splat(expected),
        0.01,
    );
}

#[test]
fn sphere_light_irradiance_below_it() {
    // a sphere light fully above the horizon: E = π L (r/d)² cosθ
    let s = floor_under("[[lights]]\ntype = \"sphere\"\ncenter = [0, 2, 0]\nradius = 0.5\nradiance = [4, 4, 4]\nsamples = 8\n");
    let expected = std::f32::consts::PI * 4.0 * (0.5f32 / 2.0).powi(2);
    assert_close(
        mean_radiance(&s, ray_to(Vec3::ZERO), 256),
        Color::splat(expected),
        0.01,
    );
    // off-axis: the cosine and distance change
    let p = Vec3::new(1.0, 0.0, 0.5);
    let d = Vec3::new(0.0, 2.0, 0.0) - p;
    let expected = std::f32::consts::PI * 4.0 * 0.25 / d.length_squared() * (d.y / d.length());
    assert_close(
        mean_radiance(&s, ray_to(p), 256),
        Color::splat(expected),
        0.01,
    );
}

#[test]
fn small_and_far_sphere_lights_keep_their_irradiance() {
    // A unit sphere light straight above the floor at 10 to 10⁶ radii, its radiance set so that
    // E = π·L·sin²θmax = 1; the white floor reflects E. In f32, 1 − √(1 − sin²θmax) gave 1.073 at
    // 10³ radii and 0 from 10⁴ on.
    for radii in [10.0f64, 1e2, 1e3, 1e4, 1e5, 1e6] {
        let radiance = radii * radii / std::f64::consts::PI;
        let s = floor_under(&format!("[[lights]]\ntype = \"sphere\"\ncenter = [0, {radii}, 0]\nradius = 1\nradiance = [{radiance}, {radiance}, {radiance}]\nsamples = 4\n"));
        let got = mean_radiance(&s, ray_to(Vec3::ZERO), 16);
        assert_close(got, Color::ONE, 5e-3);
    }
}

#[test]
fn a_point_light_is_the_limit_of_a_small_area_light() {
    // a tiny disk of radiance L and area A acts like a point of intensity L·A (facing down)
    let (radius, radiance) = (0.01f32, 1000.0f32);
    let area = std::f32::consts::PI * radius * radius;
    let disk = floor_under(&format!("[[lights]]\ntype = \"disk\"\ncenter = [0, 2, 0]\nnormal = [0, -1, 0]\nradius = {radius}\nradiance = [{radiance}, {radiance}, {radiance}]\nsamples = 4\n"));
    let point = floor_under(&format!(
        "[[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = {}\n",
        radiance * area
    ));
    for p in [Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0)] {
        // a disk's intensity falls with cosθ_light, a point's does not: compare the disk to I·cos
        let cos_light = 2.0 / (Vec3::new(0.0, 2.0, 0.0) - p).length();
        let expected = mean_radiance(&point, ray_to(p), 1) * cos_light;
        assert_close(mean_radiance(&disk, ray_to(p), 64), expected, 2e-3);
    }
}

#[test]
fn glossy_mirrors_conserve_energy_in_a_uniform_surrounding() {
    for gloss in [0.05, 0.3, 1.0, 3.0] {
        for glossy_samples in [1, 8] {
            let s = scene(&format!(
                r#"
[render]
background = [0.3, 0.6, 0.9]
glossy_samples = {glossy_samples}
[camera]
position = [0, 1, 4]
look_at = [0, 0, 0]
[materials.brushed]
km = [1, 1, 1]
gloss = {gloss}
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "brushed"
[[objects]]
type = "sphere"
center = [0, 1, 0]
radius = 0.5
material = "brushed"
"#
            ));
            // grazing on the plane, and on the sphere
            for target in [
                Vec3::new(0.0, 0.0, -30.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.3, 1.2, 0.4),
            ] {
                let got = mean_radiance(
                    &s,
                    Ray::new(
                        Vec3::new(0.0, 1.0, 4.0),
                        (target - Vec3::new(0.0, 1.0, 4.0)).normalize(),
                    ),
                    64,
                );
                // rays from the plane may hit the sphere, which reflects to the background too
                assert_close(got, Color::new(0.3, 0.6, 0.9), 1e-4);
            }
        }
    }
}

#[test]
fn glossy_samples_per_event_and_per_pixel_converge_to_the_same_value() {
    let make = |glossy_samples: u32| {
        scene(&format!(
            r#"
[render]
glossy_samples = {glossy_samples}
[camera]
position = [0, 1, 4]
look_at = [0, 0, 0]
[materials.brushed]
km = [0.9, 0.9, 0.9]
gloss = 0.3
[materials.check]
kd = {{ type = "checker", even = [1, 1, 1], odd = [0, 0, 0], size = 0.25 }}
[[lights]]
type = "point"
position = [0, 3, 0]
intensity = 10
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "check"
[[objects]]
type = "sphere"
center = [0, 0.6, 0]
radius = 0.5
material = "brushed"
"#
        ))
    };
    let ray = Ray::new(
        Vec3::new(0.0, 1.0, 4.0),
        (Vec3::new(0.1, 0.5, 0.45) - Vec3::new(0.0, 1.0, 4.0)).normalize(),
    );
    let one = mean_radiance(&make(1), ray, 4096);
    let many = mean_radiance(&make(16), ray, 256);
    assert_close(many, one, 0.02);
}

#[test]
fn an_aperture_of_zero_is_exactly_the_pinhole() {
    let base = example_text("whitted.toml");
    let mut pinhole = scene(&base);
    let mut lens = scene(&base.replace("fov = 38", "fov = 38\naperture = 0\nfocus_distance = 3"));
    pinhole.set_resolution(40, 30);
    lens.set_resolution(40, 30);
    let a = film(&pinhole, &RenderOptions::default());
    let b = film(&lens, &RenderOptions::default());
    assert_eq!(a, b);
}

/// Weighted centroid and RMS radius (in pixels) of an image's energy.
fn spot(width: u32, pixels: &[Color]) -> (f64, f64, f64) {
    let (mut w, mut x, mut y) = (0.0, 0.0, 0.0);
    for (i, p) in pixels.iter().enumerate() {
        let v = p.x as f64;
        w += v;
        x += v * ((i as u32 % width) as f64 + 0.5);
        y += v * ((i as u32 / width) as f64 + 0.5);
    }
    let (cx, cy) = (x / w, y / w);
    let mut second = 0.0;
    for (i, p) in pixels.iter().enumerate() {
        let dx = (i as u32 % width) as f64 + 0.5 - cx;
        let dy = (i as u32 / width) as f64 + 0.5 - cy;
        second += p.x as f64 * (dx * dx + dy * dy);
    }
    (cx, cy, (second / w).sqrt())
}

#[test]
fn in_focus_points_stay_sharp_and_out_of_focus_points_spread_into_the_predicted_disk() {
    // a small emitting sphere on the axis, seen through a pinhole and through a lens focused at 5
    let make = |depth: f32, aperture: f32| {
        scene(&format!(
            r#"
[render]
width = 65
height = 65
spp = 256
[camera]
position = [0, 0, 0]
look_at = [0, 0, -1]
fov = 20
aperture = {aperture}
focus_distance = 5
[[lights]]
type = "sphere"
center = [0, 0, -{depth}]
radius = {radius}
radiance = [1000, 1000, 1000]
samples = 1
"#,
            radius = 0.006 * depth
        ))
    };
    let tan_half = (10f64).to_radians().tan();
    for depth in [5.0f32, 2.5, 10.0] {
        let lens = make(depth, 1.0);
        let (cx, cy, rms_lens) = spot(65, &film(&lens, &RenderOptions::default()).to_rgb());
        let (_, _, rms_pinhole) = spot(
            65,
            &film(&make(depth, 0.0), &RenderOptions::default()).to_rgb(),
        );
        assert!(
            (cx - 32.5).abs() < 0.3 && (cy - 32.5).abs() < 0.3,
            "centred: {cx} {cy}"
        );
        // predicted blur radius in pixels: R·|z − f| / (z·f) on the unit image plane
        let radius =
            0.5 * (depth as f64 - 5.0).abs() / (depth as f64 * 5.0) * 65.0 / (2.0 * tan_half);
        let predicted = lens.camera().circle_of_confusion(depth) as f64 * 65.0;
        assert!(
            (radius - predicted).abs() < 1e-3 * radius.max(1.0),
            "camera's own prediction agrees: {radius} vs {predicted}"
        );
        if depth == 5.0 {
            assert!((rms_lens - rms_pinhole).abs() < 0.05, "in focus the lens image is as sharp as the pinhole's: {rms_lens} vs {rms_pinhole} px");
        } else {
            // blurring convolves the pinhole image with a uniform disk of radius ρ, adding ρ²/2 to
            // the second moment
            let measured = (2.0 * (rms_lens * rms_lens - rms_pinhole * rms_pinhole)).sqrt();
            assert!(
                (measured - radius).abs() < 0.04 * radius,
                "blur radius {measured} px, predicted {radius}"
            );
        }
    }
}

#[test]
fn motion_blur_is_the_time_average() {
    // a constant-radiance sphere (ka·ambient = 1) sweeping 4 units along x during the shutter
    let text = r#"
[render]
ambient = [1, 1, 1]
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
shutter = [0, 1]
[materials.flat]
ka = [1, 1, 1]
[[objects]]
type = "sphere"
center = [-2, 0, 0]
radius = 0.5
material = "flat"
velocity = [4, 0, 0]
"#;
    let s = scene(text);
    // a ray straight down the z axis is covered while the centre is within ±0.5 of 0: 1/4 of the time
    let n = 4000;
    let mut covered = 0.0;
    for i in 0..n {
        let ray = Ray::with_time(
            Vec3::new(0.0, 0.0, 5.0),
            -Vec3::Z,
            (i as f32 + 0.5) / n as f32,
        );
        covered += common::radiance(&s, ray).x as f64;
    }
    assert!(
        (covered / n as f64 - 0.25).abs() < 1e-3,
        "{}",
        covered / n as f64
    );
    // and the camera samples the shutter uniformly: the rendered centre pixel converges too
    let small = common::scene_sized(text, 9, 9, 1024);
    let film = film(
        &small,
        &RenderOptions {
            crop: Some(crop(4, 4, 5, 5)),
            ..Default::default()
        },
    );
    let centre = film.pixel(4, 4).value().x;
    assert!((centre - 0.25).abs() < 0.02, "{centre}");
}

#[test]
fn an_antialiased_silhouette_pixel_converges_to_the_covered_fraction() {
    let mut s = scene(
        r#"
[render]
ambient = [1, 1, 1]
spp = 1024
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 30
[materials.flat]
ka = [1, 1, 1]
[[objects]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "flat"
"#,
    );
    s.set_resolution(32, 32);
    // pixels across the silhouette on the middle row, right side
    let window = crop(16, 13, 32, 14);
    let film = film(
        &s,
        &RenderOptions {
            crop: Some(window),
            ..Default::default()
        },
    );
    let sphere = glint::geometry::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    let mut straddling = 0;
    for x in window.x0..window.x1 {
        // brute-force coverage on a 64 × 64 grid of camera rays through the pixel box
        let mut hits = 0;
        for j in 0..64 {
            for i in 0..64 {
                let film_pos = glint::math::Vec2::new(
                    (x as f32 + (i as f32 + 0.5) / 64.0) / 32.0,
                    (13.0 + (j as f32 + 0.5) / 64.0) / 32.0,
                );
                let ray = s
                    .camera()
                    .generate_ray(film_pos, glint::math::Vec2::ZERO, 0.0);
                hits += sphere.intersect(&ray, f32::INFINITY).is_some() as u32;
            }
        }
        let coverage = hits as f32 / 4096.0;
        if coverage > 0.02 && coverage < 0.98 {
            straddling += 1;
        }
        let got = film.pixel(x, 13).value().x;
        assert!(
            (got - coverage).abs() < 0.02,
            "pixel {x}: {got} vs covered fraction {coverage}"
        );
    }
    assert!(straddling >= 1, "the row crosses the silhouette");
}

#[test]
fn crops_and_sample_ranges_merge_into_the_full_render_exactly() {
    let base = example_text("whitted.toml");
    let s = common::scene_sized(&base, 48, 36, 6);
    let full = film(&s, &RenderOptions::default());
    let left = film(
        &s,
        &RenderOptions {
            crop: Some(crop(0, 0, 20, 36)),
            ..Default::default()
        },
    );
    let mut right = film(
        &s,
        &RenderOptions {
            crop: Some(crop(20, 0, 48, 36)),
            threads: Some(1),
            ..Default::default()
        },
    );
    right.merge(&left);
    assert_eq!(right, full, "two crop windows");
    let first = film(
        &s,
        &RenderOptions {
            sample_range: Some((0, 2)),
            ..Default::default()
        },
    );
    let mut second = film(
        &s,
        &RenderOptions {
            sample_range: Some((2, 6)),
            ..Default::default()
        },
    );
    second.merge(&first);
    assert_eq!(second, full, "two sample ranges");
}

/// RMS error of single-pixel-sample soft-shadow estimates with `samples` shadow rays, over points
/// across a penumbra, against a high-sample reference.
fn penumbra_rms(sampler: &str, samples: u32) -> f64 {
    let make = |sampler: &str, samples: u32| {
        let text = format!(
            "[render]\nsampler = \"{sampler}\"\n[camera]\nposition = [4, 0.5, 0]\nlook_at = [0, 0, 0]\n[materials.white]\nkd = [1, 1, 1]\n\
             {WHITE_FLOOR}[[lights]]\ntype = \"rect\"\ncorner = [-0.5, 2, -0.5]\nedge1 = [1, 0, 0]\nedge2 = [0, 0, 1]\nradiance = [4, 4, 4]\nsamples = {samples}\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.3\nmaterial = \"white\"\n"
        );
        scene(&text)
    };
    let reference = make("sobol", 64);
    let test = make(sampler, samples);
    let mut sum_squared = 0.0;
    let mut count = 0;
    // points from the umbra out through the penumbra
    for k in 0..12 {
        let p = Vec3::new(0.05 * k as f32, 0.0, 0.02 * k as f32);
        let truth = mean_radiance(&reference, ray_to(p), 1024).x as f64;
        for trial in 0..64 {
            let estimate = common::radiance_sample(&test, ray_to(p), trial).x as f64;
            sum_squared += (estimate - truth).powi(2);
            count += 1;
        }
    }
    (sum_squared / count as f64).sqrt()
}

#[test]
fn soft_shadow_noise_falls_at_least_as_fast_as_one_over_root_samples_and_stratification_wins() {
    let sobol_4 = penumbra_rms("sobol", 4);
    let sobol_16 = penumbra_rms("sobol", 16);
    let random_16 = penumbra_rms("independent", 16);
    let random_4 = penumbra_rms("independent", 4);
    eprintln!("penumbra RMS: sobol 4 {sobol_4:.4}, sobol 16 {sobol_16:.4}, independent 4 {random_4:.4}, independent 16 {random_16:.4}");
    // four times the samples: 1/√N predicts half the error
    assert!(sobol_4 / sobol_16 >= 2.0, "Sobol: {sobol_4} → {sobol_16}");
    assert!(
        random_4 / random_16 >= 1.6,
        "independent roughly follows 1/√N: {random_4} → {random_16}"
    );
    // at equal sample counts stratified (Sobol) sampling clearly beats independent sampling
    assert!(
        random_16 / sobol_16 >= 1.5,
        "independent {random_16} vs Sobol {sobol_16}"
    );
}

/// `--sampler` and `--filter` on the command line render exactly the pixels the `[render]` keys do,
/// and change the image (so they are not ignored).
#[test]
fn sampler_and_filter_flags_match_the_scene_keys() {
    let base = "[render]\nwidth = 24\nheight = 16\nspp = 4\n{extra}\n\
                [camera]\nposition = [0, 1, 4]\nlook_at = [0, 0.5, 0]\n\
                [[lights]]\ntype = \"rect\"\ncorner = [-0.5, 3, -0.5]\nedge1 = [1, 0, 0]\n\
                edge2 = [0, 0, 1]\nradiance = [8, 8, 8]\nsamples = 4\n\
                [[objects]]\ntype = \"sphere\"\ncenter = [0, 0.5, 0]\nradius = 0.5\n\
                [[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\n";
    let render = |extra: &str, flags: &[&str]| render_exr(&base.replace("{extra}", extra), flags);
    let by_keys = render("sampler = \"stratified\"\nfilter = \"tent\"", &[]);
    let by_flags = render("", &["--sampler", "stratified", "--filter", "tent"]);
    let overridden = render(
        "sampler = \"independent\"\nfilter = \"box\"",
        &["--sampler", "stratified", "--filter", "tent"],
    );
    let default = render("", &[]);
    assert!(by_keys == by_flags && by_keys == overridden);
    assert!(by_keys != default);
}
