//! Helpers shared by the end-to-end tests. This folder is compiled into every test binary, and
//! no binary uses all of it: hence `allow(dead_code)` here, which covers the submodules too.
//!
//! This file holds the scene parsing and radiance queries through the library; the submodules
//! hold the rest by topic.
#![allow(dead_code)]

pub mod cli;
pub mod gltf;
pub mod images;
pub mod render;
pub mod scenes;

use std::path::Path;

use glint::color::Color;
use glint::integrator::{Integrator, RayCounters};
use glint::math::{Ray, Vec3};
use glint::sampler::Sampler;
use glint::scene::Scene;

/// True when the CPU has AVX2 and FMA, so that the AVX2 kernels and the render path's AVX2 copy
/// can run (and be compared with the portable ones).
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Parses scene text (panicking with the loader's message on error).
pub fn scene(toml: &str) -> Scene {
    glint::scene_file::parse_scene(toml, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses a scene given as TOML text with the image size and samples per pixel replaced.
pub fn scene_sized(toml: &str, width: u32, height: u32, spp: u32) -> Scene {
    let mut builder = glint::scene_file::parse_scene_builder(toml, Path::new("test.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    builder.settings.width = width;
    builder.settings.height = height;
    builder.settings.spp = spp;
    builder.build().unwrap_or_else(|e| panic!("{e}"))
}

/// Radiance along the ray from `from` towards `to`, as `ComputeShading` returns it for a camera ray.
pub fn radiance_between(scene: &Scene, from: Vec3, to: Vec3) -> Color {
    radiance(scene, Ray::new(from, (to - from).normalize()))
}

/// Radiance along a camera ray, with the scene's sampler at pixel (0, 0), sample 0.
pub fn radiance(scene: &Scene, ray: Ray) -> Color {
    radiance_sample(scene, ray, 0)
}

/// Radiance along a camera ray for pixel sample `index` of pixel (0, 0).
pub fn radiance_sample(scene: &Scene, ray: Ray, index: u32) -> Color {
    let s = scene.settings();
    let sampler = Sampler::new(s.sampler, s.seed, s.spp);
    let mut stream = sampler.pixel_sample(0, 0, index);
    let mut counters = RayCounters::default();
    Integrator::new(scene).camera_radiance(&ray, &mut stream, &mut counters)
}

/// Mean radiance along one ray over pixel samples `0..count` (so area lights and glossy lobes are
/// integrated by the sampler).
pub fn mean_radiance(scene: &Scene, ray: Ray, count: u32) -> Color {
    let mut sum = glam::DVec3::ZERO;
    for i in 0..count {
        sum += radiance_sample(scene, ray, i).as_dvec3();
    }
    (sum / count as f64).as_vec3()
}

/// Asserts that two colours agree within a relative tolerance (plus a tiny absolute one).
#[track_caller]
pub fn assert_close(actual: Color, expected: Color, relative: f32) {
    let tolerance = expected.abs().max_element() * relative + 1e-6;
    assert!(
        (actual - expected).abs().max_element() <= tolerance,
        "got {actual:?}, expected {expected:?} (±{tolerance})"
    );
}
