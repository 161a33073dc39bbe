//! `glint explain`: the tree of rays behind one pixel sample — what each ray hit, every shading
//! term, the Fresnel split, the weights — as text ([`text`]), JSON ([`json`]) or a drawing over a
//! projection of the scene ([`svg`]).
//!
//! The integrator reports to a [`observer::RayObserver`]; [`tree::Recorder`] records the calls
//! into a [`tree::RayNode`] tree. The camera ray is made exactly as the renderer makes it (same
//! sampler dimensions, filter sample and camera call), so the recorded radiance is the one the
//! render adds to the film for that sample; `tests/explain.rs` checks this against the film.

pub mod json;
pub mod observer;
pub mod svg;
pub mod text;
pub mod tree;

use crate::color::Color;
use crate::filter::Filter;
use crate::integrator::{Integrator, RayCounters};
use crate::math::Vec2;
use crate::sampler::Sampler;
use crate::scene::Scene;

pub use tree::{Outcome, RayNode, Recorder};

/// One pixel sample explained.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleTree {
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// Sample index within the pixel.
    pub sample: u32,
    /// The filter's offset from the pixel centre, in pixels.
    pub filter_offset: Vec2,
    /// The filter weight the film multiplies the radiance by.
    pub filter_weight: f32,
    /// The film position handed to the camera (`[0, 1]²`).
    pub film: Vec2,
    /// The lens sample (zero for a pinhole camera).
    pub lens: Vec2,
    /// The shutter time.
    pub time: f32,
    /// The camera ray's tree.
    pub root: RayNode,
    /// The radiance the integrator returned: what the film accumulates, with `filter_weight`.
    pub radiance: Color,
    /// Rays traced for this sample.
    pub counters: RayCounters,
}

impl SampleTree {
    /// The radiance recomputed from the tree's terms ([`RayNode::evaluate`]); equals
    /// [`SampleTree::radiance`] bit for bit.
    pub fn total(&self) -> Color {
        self.root.evaluate()
    }
}

/// Why a sample cannot be explained.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ExplainError {
    /// The pixel is outside the image.
    #[error("pixel {x},{y} is outside the {width}x{height} image")]
    Pixel {
        /// Column asked for.
        x: u32,
        /// Row asked for.
        y: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The sample index is not below the scene's samples per pixel.
    #[error("sample {sample} is not below the scene's {spp} samples per pixel")]
    Sample {
        /// Sample asked for.
        sample: u32,
        /// Samples per pixel.
        spp: u32,
    },
}

/// Traces pixel samples of one scene with a recorder attached.
pub struct Explainer<'s> {
    scene: &'s Scene,
    sampler: Sampler,
    filter: Filter,
}

impl<'s> Explainer<'s> {
    /// An explainer with the scene's sampler and filter.
    pub fn new(scene: &'s Scene) -> Self {
        let s = scene.settings();
        Explainer {
            scene,
            sampler: Sampler::new(s.sampler, s.seed, s.spp),
            filter: Filter::new(s.filter, s.filter_radius),
        }
    }

    /// The scene.
    pub fn scene(&self) -> &'s Scene {
        self.scene
    }

    /// The tree of sample `sample` of pixel `(x, y)`.
    // `#[inline]` keeps the recording copy of the integrator (`Integrator<Recorder>`) out of the
    // library's own code: it is instantiated only in the crates that call this (the CLI, tests).
    // Inside the library it would share a codegen unit with the render's `Integrator<NoObserver>`,
    // and LLVM, seeing two callers of `Hit::surface_with`, `Light::sample` and others, stops
    // inlining them into the render path (+3.8% instructions on cornell 64², BENCHMARKS.md).
    #[inline]
    pub fn sample(&self, x: u32, y: u32, sample: u32) -> Result<SampleTree, ExplainError> {
        let s = self.scene.settings();
        if x >= s.width || y >= s.height {
            return Err(ExplainError::Pixel {
                x,
                y,
                width: s.width,
                height: s.height,
            });
        }
        if sample >= s.spp {
            return Err(ExplainError::Sample { sample, spp: s.spp });
        }
        let camera = self.scene.camera();
        // the same dimensions in the same order as `render::render_tile`
        let mut stream = self.sampler.pixel_sample(x, y, sample);
        let filter_sample = self.filter.sample(stream.next_2d());
        let film = Vec2::new(
            (x as f32 + 0.5 + filter_sample.offset.x) / s.width as f32,
            (y as f32 + 0.5 + filter_sample.offset.y) / s.height as f32,
        );
        let lens = if camera.uses_lens() {
            stream.next_2d()
        } else {
            stream.skip_dimensions(1);
            Vec2::ZERO
        };
        let time = if camera.uses_time() {
            stream.next_1d()
        } else {
            stream.skip_dimensions(1);
            0.0
        };
        let ray = camera.generate_ray(film, lens, time);
        let integrator = Integrator::with_observer(self.scene, Recorder::new(self.scene));
        let mut counters = RayCounters::default();
        let radiance = integrator.camera_radiance(&ray, &mut stream, &mut counters);
        let root = integrator
            .observer()
            .take()
            .expect("camera_radiance reports the camera ray");
        Ok(SampleTree {
            x,
            y,
            sample,
            filter_offset: filter_sample.offset,
            filter_weight: filter_sample.weight,
            film,
            lens,
            time,
            root,
            radiance,
            counters,
        })
    }
}
