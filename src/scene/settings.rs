//! Image and sampling settings: the scene file's `[render]` table.

use crate::color::Color;
use crate::filter::FilterKind;
use crate::sampler::SamplerKind;
use serde::{Deserialize, Serialize};

/// What a dielectric (`kt`) does with the reflected and refracted rays that Schlick's
/// reflectance `R` divides it between (the scene file's `[render] fresnel`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FresnelMode {
    /// Whitted's way: trace both rays and add them weighted by `R` and `1 − R`. Noise-free at
    /// glass, but the rays double at every dielectric bounce: a ray that stays inside a glass
    /// sphere makes a binary tree up to `max_depth`.
    #[default]
    Split,
    /// Trace one of them, the reflected ray with probability `R`, weighted by `kt` alone: the
    /// same mean image with one ray per bounce, as path tracers (pbrt, Mitsuba, Cycles) do,
    /// with the noise of that choice. (Past a path's first glossy event glint always chooses.)
    Choose,
}

/// Image and sampling settings (the scene file's `[render]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Recursion limit for reflection and refraction rays (camera rays are depth 0).
    pub max_depth: u32,
    /// Radiance of rays that leave the scene.
    pub background: Color,
    /// Ambient light, scaled by each material's `ka`.
    pub ambient: Color,
    /// Rays per glossy reflection or refraction event at the first glossy bounce.
    pub glossy_samples: u32,
    /// Reconstruction filter.
    pub filter: FilterKind,
    /// Filter radius in pixels (`None`: the filter's default).
    pub filter_radius: Option<f32>,
    /// Sample generator.
    pub sampler: SamplerKind,
    /// Seed of every random decision.
    pub seed: u64,
    /// Whether a dielectric traces both its reflected and refracted rays, or one of them.
    pub fresnel: FresnelMode,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 1,
            max_depth: 8,
            background: Color::ZERO,
            ambient: Color::ZERO,
            glossy_samples: 1,
            filter: FilterKind::Box,
            filter_radius: None,
            sampler: SamplerKind::default(),
            seed: 0,
            fresnel: FresnelMode::Split,
        }
    }
}
