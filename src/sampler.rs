//! Deterministic sample values (temporary independent sampler; being replaced).
use crate::math::Vec2;
use serde::Deserialize;

/// Which sample generator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Hashed uniform random.
    Independent,
    /// Jittered strata.
    Stratified,
    /// Owen-scrambled Sobol.
    #[default]
    Sobol,
}

/// Per-render sampler configuration.
#[derive(Clone, Copy, Debug)]
pub struct Sampler {
    seed: u64,
}

impl Sampler {
    /// A sampler.
    pub fn new(_kind: SamplerKind, seed: u64, _samples_per_pixel: u32) -> Self {
        Sampler { seed }
    }
    /// The stream of one pixel sample.
    pub fn pixel_sample(&self, x: u32, y: u32, index: u32) -> SampleStream {
        SampleStream {
            key: hash(self.seed ^ hash(((x as u64) << 32 | y as u64) ^ hash(index as u64))),
            dim: 0,
        }
    }
}

fn hash(mut x: u64) -> u64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ceb9fe1a85ec53);
    x ^ (x >> 33)
}

/// Sample values of one pixel sample.
pub struct SampleStream {
    key: u64,
    dim: u64,
}

impl SampleStream {
    /// One value in [0, 1).
    pub fn next_1d(&mut self) -> f32 {
        self.dim += 1;
        (hash(self.key ^ hash(self.dim)) >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Two values in [0, 1).
    pub fn next_2d(&mut self) -> Vec2 {
        Vec2::new(self.next_1d(), self.next_1d())
    }
    /// A set of points for one event.
    pub fn next_2d_set(&mut self, _count: u32) -> SampleSet2d {
        self.dim += 1;
        SampleSet2d {
            key: hash(self.key ^ hash(self.dim)),
        }
    }
}

/// Points used together at one shading event.
pub struct SampleSet2d {
    key: u64,
}

impl SampleSet2d {
    /// The j-th point.
    pub fn point(&self, j: u32) -> Vec2 {
        let h = hash(self.key ^ hash(j as u64 + 1));
        Vec2::new(
            (h >> 40) as f32 / (1u64 << 24) as f32,
            ((h >> 16) & 0xff_ffff) as f32 / (1u64 << 24) as f32,
        )
    }
}
