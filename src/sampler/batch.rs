//! The camera dimensions of up to eight consecutive samples of one pixel, drawn together.
//!
//! A dimension's point set belongs to (pixel, dimension) and sample `i` is its point `i` (see the
//! sampler's module documentation), so the first dimensions of samples `i .. i + 8` of one pixel
//! are eight consecutive points of one sequence with one key: one hash for the pixel and one per
//! dimension instead of one of each per sample, and for Sobol the eight points come from the
//! vectorised kernel ([`super::sobol::sobol_2d_fill`]) instead of eight scalar evaluations.
//! [`SampleBatch::stream`] then hands each sample's [`SampleStream`] on to the integrator at the
//! dimension the batch has reached. Every value is bit for bit what a [`SampleStream`] of the same
//! sample gives (tested below), so images do not change.

use super::hash::{combine, unit_float};
use super::sobol::{self, sobol_1d, SobolSeeds};
use super::stratified::{stratified_1d, stratified_2d};
use super::{SampleStream, SamplerKind};
use glam::Vec2;

/// Samples per batch: one AVX2 register of 32-bit lanes.
pub const LANES: usize = sobol::CHUNK;

/// Up to [`LANES`] consecutive samples of one pixel ([`super::Sampler::pixel_batch`]), handed
/// out one dimension at a time for all of them. Lanes at and beyond [`SampleBatch::len`] hold
/// valid but meaningless values. A plain value type: no allocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleBatch {
    /// The stream of the first sample, at the batch's current dimension.
    first: SampleStream,
    count: u32,
}

impl SampleBatch {
    /// A batch of the `count` samples that start with `first` (`count` is clamped to `1..=8`).
    #[inline]
    pub(super) fn new(first: SampleStream, count: u32) -> Self {
        SampleBatch {
            first,
            count: count.clamp(1, LANES as u32),
        }
    }

    /// The number of samples in the batch.
    #[inline]
    pub fn len(&self) -> usize {
        self.count as usize
    }

    /// Always false: a batch holds at least one sample.
    #[inline]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The sample index of lane `lane`.
    #[inline]
    fn index(&self, lane: usize) -> u32 {
        self.first.sample_index.wrapping_add(lane as u32)
    }

    /// The next 2-D value of every sample: lane `k` is what [`SampleStream::next_2d`] gives
    /// sample `first + k`.
    #[inline]
    pub fn next_2d(&mut self) -> [Vec2; LANES] {
        let key = self.first.take_dimension();
        let mut points = [Vec2::ZERO; LANES];
        match self.first.kind {
            SamplerKind::Sobol => sobol::sobol_2d_fill(
                self.first.sample_index,
                SobolSeeds::from_key(key),
                self.count,
                self.first.avx2,
                &mut points,
            ),
            SamplerKind::Independent => {
                for (lane, p) in points.iter_mut().enumerate().take(self.len()) {
                    let bits = combine(key, self.index(lane) as u64);
                    *p = Vec2::new(unit_float(bits as u32), unit_float((bits >> 32) as u32));
                }
            }
            SamplerKind::Stratified => {
                for (lane, p) in points.iter_mut().enumerate().take(self.len()) {
                    *p = stratified_2d(self.index(lane), self.first.pixel_grid, key);
                }
            }
        }
        points
    }

    /// The next 1-D value of every sample: lane `k` is what [`SampleStream::next_1d`] gives
    /// sample `first + k`.
    #[inline]
    pub fn next_1d(&mut self) -> [f32; LANES] {
        let key = self.first.take_dimension();
        let mut values = [0.0; LANES];
        for (lane, v) in values.iter_mut().enumerate() {
            let index = self.index(lane);
            *v = match self.first.kind {
                SamplerKind::Independent => unit_float(combine(key, index as u64) as u32),
                SamplerKind::Stratified => stratified_1d(index, self.first.samples_per_pixel, key),
                SamplerKind::Sobol => sobol_1d(index, key as u32),
            };
        }
        values
    }

    /// Passes over `count` dimensions of every sample without computing them.
    #[inline]
    pub fn skip_dimensions(&mut self, count: u32) {
        self.first.skip_dimensions(count);
    }

    /// The stream of lane `lane`'s sample, continuing at the batch's current dimension.
    #[inline]
    pub fn stream(&self, lane: usize) -> SampleStream {
        debug_assert!(
            lane < self.len(),
            "lane {lane} of a batch of {}",
            self.count
        );
        SampleStream {
            sample_index: self.index(lane),
            ..self.first
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Sampler;
    use super::*;

    const KINDS: [SamplerKind; 3] = [
        SamplerKind::Independent,
        SamplerKind::Stratified,
        SamplerKind::Sobol,
    ];

    /// Every lane of every dimension, and the streams handed on, equal the scalar streams of the
    /// same samples, for all kinds, batch sizes, pixels and (wrapping) sample indices.
    #[test]
    fn batches_give_the_values_of_the_samples_own_streams() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = super::super::hash::mix64(state);
            state
        };
        for kind in KINDS {
            for round in 0..3000 {
                let sampler = Sampler::new(kind, next() % 5, 1 + (next() % 70) as u32);
                let (px, py) = ((next() % 3000) as u32, (next() % 3000) as u32);
                let first = if round % 3 == 0 {
                    next() as u32
                } else {
                    (next() % 200) as u32
                };
                let count = 1 + (round % LANES as u32);
                let mut batch = sampler.pixel_batch(px, py, first, count);
                assert_eq!(batch.len(), count as usize);
                let mut streams: Vec<SampleStream> = (0..count)
                    .map(|k| sampler.pixel_sample(px, py, first.wrapping_add(k)))
                    .collect();
                // a dimension pattern like the camera's: 2-D, then 2-D or skipped, 1-D or skipped
                for step in 0..5 {
                    match (step + round) % 3 {
                        0 => {
                            let points = batch.next_2d();
                            for (k, s) in streams.iter_mut().enumerate() {
                                assert_eq!(points[k], s.next_2d(), "{kind:?} lane {k}");
                            }
                        }
                        1 => {
                            let values = batch.next_1d();
                            for (k, s) in streams.iter_mut().enumerate() {
                                assert_eq!(values[k], s.next_1d(), "{kind:?} lane {k}");
                            }
                        }
                        _ => {
                            batch.skip_dimensions(2);
                            streams.iter_mut().for_each(|s| s.skip_dimensions(2));
                        }
                    }
                }
                for (k, s) in streams.iter().enumerate() {
                    assert_eq!(batch.stream(k), *s, "{kind:?} lane {k}");
                }
            }
        }
    }

    #[test]
    fn batch_sizes_are_clamped_to_the_lanes() {
        let sampler = Sampler::new(SamplerKind::Sobol, 0, 16);
        assert_eq!(sampler.pixel_batch(0, 0, 0, 0).len(), 1);
        assert_eq!(sampler.pixel_batch(0, 0, 0, 100).len(), LANES);
    }
}
