//! Image and sampling settings: the scene file's `[render]` table.

use crate::color::Color;
use crate::filter::FilterKind;
use crate::sampler::SamplerKind;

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
        }
    }
}
