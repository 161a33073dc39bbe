//! Deterministic sample values for every pixel sample: independent, stratified or Owen-scrambled
//! Sobol.
//!
//! ```toml
//! [render]
//! spp = 64
//! sampler = "sobol"   # independent | stratified | sobol (the default)
//! seed = 0
//! ```
//!
//! # Determinism
//! Every value is a pure function of `(seed, pixel, sample index, dimension)`: the sampler keeps no
//! state between pixel samples and reads no clock, thread id or entropy. A [`SampleStream`] is
//! only a counter of the dimensions used so far by one pixel sample. So an image is bit-identical
//! for any thread count, tile order or crop window, and a render split into sample ranges
//! (`0..32` and `32..64`) sees exactly the values of the full render.
//!
//! # Dimensions
//! Each call of [`SampleStream::next_1d`], [`SampleStream::next_2d`] or
//! [`SampleStream::next_2d_set`] consumes one dimension. A dimension is stratified *across the
//! pixel's samples* (sample `i` of pixel p in dimension d is point `i` of a well-distributed set
//! that belongs to (p, d)), so consumers should use dimensions in the same order in every sample
//! (camera first, then each bounce). Different dimensions and different pixels use independently seeded
//! sets, so they are decorrelated.
//!
//! # Choice of default
//! Equal-sample RMS error of the three kinds on 2-D integrands with known integrals (1024 pixels,
//! see the test `sobol_and_stratified_beat_independent_and_sobol_converges_faster`) puts Sobol
//! first or level with stratified on every integrand and sample count, and unlike stratified it
//! needs no sample count in advance and keeps its stratification for any prefix of samples, so it
//! is the default.

mod batch;
mod hash;
mod sobol;
mod stratified;

use glam::Vec2;
use hash::{combine, mix64, unit_float};
use serde::{Deserialize, Serialize};
/// Points a set computes at once (see [`SampleSet2d::first_points`]).
pub(crate) use sobol::CHUNK;
use sobol::{sobol_1d, sobol_2d_with, SobolSeeds};
use stratified::{stratified_1d, stratified_2d, StrataGrid};

pub use batch::{SampleBatch, LANES};

/// Which point set the sampler draws from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Hashed uniform random values, independent for every (pixel, sample, dimension): the
    /// baseline, error ∝ 1/√N.
    Independent,
    /// Jittered strata: each 1-D dimension has `spp` strata, each 2-D dimension a near-square
    /// grid of at least `spp` cells; each sample index gets its own stratum, in an order shuffled
    /// per pixel and dimension. Sample indices beyond `spp` start a new pass.
    Stratified,
    /// Owen-scrambled Sobol (hash-based nested uniform scrambling, Burley 2020): every 2-D
    /// dimension is the (0, 2)-sequence of Sobol dimensions 0 and 1 with its own scramble and
    /// index shuffle, so every power-of-two prefix of a pixel's samples is a (0, m, 2)-net in every
    /// dimension, for any number of dimensions.
    #[default]
    Sobol,
}

/// A sample generator for one render: a kind, a scene seed and the number of samples per pixel.
/// Copy and cheap; [`Sampler::pixel_sample`] starts the values of one pixel sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    kind: SamplerKind,
    seed: u64,
    samples_per_pixel: u32,
    pixel_grid: StrataGrid,
    /// The hash of the seed that every pixel's key starts from.
    seed_key: u64,
    /// Whether the Sobol points come from the AVX2 kernels, decided when the sampler is made.
    avx2: bool,
}

impl Sampler {
    /// A sampler of `kind` for renders with `samples_per_pixel` samples (values below 1 count as
    /// 1). Only [`SamplerKind::Stratified`] uses the count, to size its strata; the other kinds
    /// give the same values for any count.
    pub fn new(kind: SamplerKind, seed: u64, samples_per_pixel: u32) -> Sampler {
        let samples_per_pixel = samples_per_pixel.max(1);
        Sampler {
            kind,
            seed,
            samples_per_pixel,
            pixel_grid: StrataGrid::for_count(samples_per_pixel),
            seed_key: mix64(seed ^ 0x243f_6a88_85a3_08d3),
            avx2: sobol::avx2_kernels(),
        }
    }

    /// The kind of point set.
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    /// The scene seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The samples per pixel the sampler was made for.
    pub fn samples_per_pixel(&self) -> u32 {
        self.samples_per_pixel
    }

    /// The values of sample `sample_index` of pixel `(pixel_x, pixel_y)`, starting at dimension 0.
    /// They depend on nothing else (see the module documentation).
    #[inline]
    pub fn pixel_sample(&self, pixel_x: u32, pixel_y: u32, sample_index: u32) -> SampleStream {
        let pixel = ((pixel_y as u64) << 32) | pixel_x as u64;
        SampleStream {
            kind: self.kind,
            pixel_key: combine(self.seed_key, pixel),
            sample_index,
            samples_per_pixel: self.samples_per_pixel,
            pixel_grid: self.pixel_grid,
            dimension: 0,
            avx2: self.avx2,
        }
    }

    /// Samples `first_index .. first_index + count` of pixel `(pixel_x, pixel_y)` together
    /// (`count` clamped to `1..=`[`LANES`]), starting at dimension 0: the same values as their
    /// [`Sampler::pixel_sample`] streams, drawn one dimension at a time for all of them.
    #[inline]
    pub fn pixel_batch(
        &self,
        pixel_x: u32,
        pixel_y: u32,
        first_index: u32,
        count: u32,
    ) -> SampleBatch {
        SampleBatch::new(self.pixel_sample(pixel_x, pixel_y, first_index), count)
    }
}

/// The sample values of one pixel sample, handed out one dimension at a time. A plain value type:
/// no allocation, no shared state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleStream {
    kind: SamplerKind,
    pixel_key: u64,
    sample_index: u32,
    samples_per_pixel: u32,
    pixel_grid: StrataGrid,
    dimension: u32,
    /// The sampler's kernel choice ([`Sampler::new`]).
    avx2: bool,
}

impl SampleStream {
    /// The next dimension's key, derived from the pixel and the dimension number only.
    #[inline]
    fn take_dimension(&mut self) -> u64 {
        let key = combine(self.pixel_key, self.dimension as u64);
        self.dimension = self.dimension.wrapping_add(1);
        key
    }

    /// The next 1-D value, in `[0, 1)`.
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let key = self.take_dimension();
        match self.kind {
            SamplerKind::Independent => unit_float(combine(key, self.sample_index as u64) as u32),
            SamplerKind::Stratified => {
                stratified_1d(self.sample_index, self.samples_per_pixel, key)
            }
            SamplerKind::Sobol => sobol_1d(self.sample_index, key as u32),
        }
    }

    /// The next 2-D value, in `[0, 1)²`.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let key = self.take_dimension();
        match self.kind {
            SamplerKind::Independent => {
                let bits = combine(key, self.sample_index as u64);
                Vec2::new(unit_float(bits as u32), unit_float((bits >> 32) as u32))
            }
            SamplerKind::Stratified => stratified_2d(self.sample_index, self.pixel_grid, key),
            SamplerKind::Sobol => {
                sobol_2d_with(self.sample_index, SobolSeeds::from_key(key), self.avx2)
            }
        }
    }

    /// Reserves one 2-D dimension for `count` points used together at one shading event (the
    /// shadow rays to an area light, the rays of one glossy reflection). The points of one pixel
    /// sample are stratified among themselves, and over the pixel's samples they keep filling the
    /// square: for Sobol, point `j` is index `sample_index·count + j` of the dimension's sequence,
    /// so a power-of-two `count` gives a (0, m, 2)-net per sample and a bigger net over a
    /// power-of-two number of samples; for stratified, a jittered grid of `count` cells shuffled
    /// afresh per sample; for independent, independent points. (Sobol indices are 32-bit:
    /// `samples·count` should stay below 2³².) Always inlined, so that the render path's AVX2
    /// copies ([`mod@crate::accel::kernels`]) take it in.
    #[inline(always)]
    pub fn next_2d_set(&mut self, count: u32) -> SampleSet2d {
        let key = self.take_dimension();
        let rule = match self.kind {
            SamplerKind::Independent => SetRule::Independent {
                key: combine(key, self.sample_index as u64),
            },
            SamplerKind::Stratified => SetRule::Stratified {
                grid: StrataGrid::for_count(count),
                key: combine(key, self.sample_index as u64),
            },
            SamplerKind::Sobol => SetRule::Sobol {
                first_index: self.sample_index.wrapping_mul(count),
                seeds: SobolSeeds::from_key(key),
                avx2: self.avx2,
            },
        };
        SampleSet2d { rule, count }
    }

    /// Passes over `count` dimensions without computing them (for values that would not be used),
    /// so that the dimensions after them stay the same.
    #[inline]
    pub fn skip_dimensions(&mut self, count: u32) {
        self.dimension = self.dimension.wrapping_add(count);
    }

    /// The number of dimensions consumed so far.
    #[inline]
    pub fn dimension(&self) -> u32 {
        self.dimension
    }

    /// Continues at dimension `dimension` (the tests read one dimension across a pixel's samples).
    #[cfg(test)]
    pub(crate) fn seek_dimension(&mut self, dimension: u32) {
        self.dimension = dimension;
    }

    /// The sample index this stream belongs to.
    #[inline]
    pub fn sample_index(&self) -> u32 {
        self.sample_index
    }
}

/// How the points of a [`SampleSet2d`] are made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SetRule {
    Independent {
        key: u64,
    },
    Stratified {
        grid: StrataGrid,
        key: u64,
    },
    Sobol {
        first_index: u32,
        seeds: SobolSeeds,
        avx2: bool,
    },
}

/// `count` 2-D points reserved together by [`SampleStream::next_2d_set`]; points are computed on
/// demand by [`SampleSet2d::point`], nothing is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleSet2d {
    rule: SetRule,
    count: u32,
}

impl SampleSet2d {
    /// The number of points reserved.
    #[inline]
    pub fn len(&self) -> u32 {
        self.count
    }

    /// Whether no point was reserved.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Point `j` (meant for `j < len()`; larger `j` still give valid uniform points, but they
    /// overlap other samples' points under Sobol), in `[0, 1)²`.
    #[inline]
    pub fn point(&self, j: u32) -> Vec2 {
        debug_assert!(j < self.count, "point {j} of a set of {}", self.count);
        match self.rule {
            SetRule::Independent { key } => {
                let bits = combine(key, j as u64);
                Vec2::new(unit_float(bits as u32), unit_float((bits >> 32) as u32))
            }
            SetRule::Stratified { grid, key } => stratified_2d(j, grid, key),
            SetRule::Sobol {
                first_index,
                seeds,
                avx2,
            } => sobol_2d_with(first_index.wrapping_add(j), seeds, avx2),
        }
    }

    /// All points in order, the same values as [`SampleSet2d::point`]; the Sobol points of a set
    /// of several come up to eight at a time from a vectorised kernel.
    #[inline(always)]
    pub fn points(&self) -> SetPoints {
        // the first chunk is made before the record, not by `SetPoints::fill` on it: a record
        // copied out right after `fill` stores its end reads that store back straddled
        let mut chunk = [Vec2::ZERO; CHUNK];
        self.first_points(&mut chunk);
        SetPoints {
            set: *self,
            next: 0,
            chunk,
            chunk_end: CHUNK as u32,
        }
    }

    /// The first `min(len(), CHUNK)` points of [`SampleSet2d::points`] into the start of `chunk`
    /// (the rest is left alone): for sets of at most eight points, without the iterator's record.
    #[inline(always)]
    pub(crate) fn first_points(&self, chunk: &mut [Vec2; CHUNK]) {
        self.fill_chunk(0, self.count.min(CHUNK as u32), chunk);
    }

    /// Points `start .. start + used` of the set (`used ≤ CHUNK`) into the start of `chunk`.
    #[inline(always)]
    fn fill_chunk(&self, start: u32, used: u32, chunk: &mut [Vec2; CHUNK]) {
        match self.rule {
            SetRule::Sobol {
                first_index,
                seeds,
                avx2,
            } => sobol::sobol_2d_fill(first_index.wrapping_add(start), seeds, used, avx2, chunk),
            _ => self.fill_chunk_one_by_one(start, used, chunk),
        }
    }

    /// [`SampleSet2d::fill_chunk`] for the kinds without a vector kernel, kept out of line so
    /// that the integrator's loops stay small.
    #[inline(never)]
    fn fill_chunk_one_by_one(&self, start: u32, used: u32, chunk: &mut [Vec2; CHUNK]) {
        for (k, p) in chunk[..used as usize].iter_mut().enumerate() {
            *p = self.point(start + k as u32);
        }
    }
}

/// The points of a [`SampleSet2d`] in order, computed a chunk at a time ([`SampleSet2d::points`]).
#[derive(Clone, Debug)]
pub struct SetPoints {
    set: SampleSet2d,
    /// The index of the next point.
    next: u32,
    /// Points `chunk_end - CHUNK .. chunk_end` (the chunks start at multiples of [`CHUNK`]).
    chunk: [Vec2; CHUNK],
    chunk_end: u32,
}

impl SetPoints {
    /// Computes the chunk that starts at the next point.
    #[inline(always)]
    fn fill(&mut self) {
        let used = self.set.count.saturating_sub(self.next).min(CHUNK as u32);
        self.set.fill_chunk(self.next, used, &mut self.chunk);
        self.chunk_end = self.next + CHUNK as u32;
    }

    /// [`SetPoints::fill`] for the chunks after the first (sets of more than eight points).
    #[inline(never)]
    fn fill_next(&mut self) {
        self.fill();
    }
}

impl Iterator for SetPoints {
    type Item = Vec2;

    #[inline]
    fn next(&mut self) -> Option<Vec2> {
        if self.next >= self.set.count {
            return None;
        }
        if self.next >= self.chunk_end {
            self.fill_next();
        }
        let point = self.chunk[self.next as usize % CHUNK];
        self.next += 1;
        Some(point)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.set.count - self.next) as usize;
        (left, Some(left))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [SamplerKind; 3] = [
        SamplerKind::Independent,
        SamplerKind::Stratified,
        SamplerKind::Sobol,
    ];

    fn draw(stream: &mut SampleStream, n: usize) -> Vec<f32> {
        let mut values = Vec::new();
        for d in 0..n {
            if d % 3 == 0 {
                values.push(stream.next_1d());
            } else {
                let v = stream.next_2d();
                values.extend([v.x, v.y]);
            }
        }
        values
    }

    #[test]
    fn kinds_parse_from_lowercase_names_and_sobol_is_the_default() {
        #[derive(Deserialize)]
        struct Settings {
            sampler: SamplerKind,
        }
        for (name, kind) in [
            ("independent", KINDS[0]),
            ("stratified", KINDS[1]),
            ("sobol", KINDS[2]),
        ] {
            let parsed: Settings = toml::from_str(&format!("sampler = \"{name}\"")).unwrap();
            assert_eq!(parsed.sampler, kind);
        }
        assert!(toml::from_str::<Settings>("sampler = \"Sobol\"").is_err());
        assert!(toml::from_str::<Settings>("sampler = \"halton\"").is_err());
        assert_eq!(SamplerKind::default(), SamplerKind::Sobol);
    }

    #[test]
    fn values_depend_only_on_seed_pixel_sample_and_dimension() {
        for kind in KINDS {
            let sampler = Sampler::new(kind, 7, 16);
            let first = draw(&mut sampler.pixel_sample(3, 4, 5), 12);
            // Other pixels and samples in between, and a fresh sampler value, change nothing.
            for y in 0..4 {
                for x in 0..4 {
                    draw(&mut sampler.pixel_sample(x, y, 2), 5);
                }
            }
            let again = draw(&mut Sampler::new(kind, 7, 16).pixel_sample(3, 4, 5), 12);
            assert_eq!(first, again, "{kind:?}");
            // A different seed, pixel or sample gives different values.
            let other_seed = draw(&mut Sampler::new(kind, 8, 16).pixel_sample(3, 4, 5), 12);
            let other_pixel = draw(&mut sampler.pixel_sample(4, 3, 5), 12);
            let other_sample = draw(&mut sampler.pixel_sample(3, 4, 6), 12);
            for other in [other_seed, other_pixel, other_sample] {
                assert!(first.iter().zip(&other).all(|(a, b)| a != b), "{kind:?}");
            }
            // Seeking back to a dimension repeats it.
            let mut stream = sampler.pixel_sample(3, 4, 5);
            let d0 = stream.next_1d();
            stream.next_2d();
            stream.seek_dimension(0);
            assert_eq!(stream.next_1d(), d0);
        }
    }

    #[test]
    fn values_lie_in_the_half_open_unit_interval() {
        for kind in KINDS {
            let sampler = Sampler::new(kind, 0, 7);
            for i in 0..2000 {
                let mut stream = sampler.pixel_sample(i % 13, i / 13, i);
                for v in draw(&mut stream, 6) {
                    assert!((0.0..1.0).contains(&v), "{kind:?}: {v}");
                }
                let set = stream.next_2d_set(5);
                assert!(set
                    .points()
                    .all(|p| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y)));
            }
        }
    }

    fn correlation(a: &[f32], b: &[f32]) -> f64 {
        let n = a.len() as f64;
        let mean_a = a.iter().map(|&v| v as f64).sum::<f64>() / n;
        let mean_b = b.iter().map(|&v| v as f64).sum::<f64>() / n;
        let mut cov = 0.0;
        let mut var_a = 0.0;
        let mut var_b = 0.0;
        for (&x, &y) in a.iter().zip(b) {
            let (dx, dy) = (x as f64 - mean_a, y as f64 - mean_b);
            cov += dx * dy;
            var_a += dx * dx;
            var_b += dy * dy;
        }
        cov / (var_a * var_b).sqrt()
    }

    /// Neighbouring pixels, and neighbouring dimensions of one pixel, must not share their values:
    /// a shared scramble would show as correlation near 1 (or as structured noise in images).
    #[test]
    fn pixels_and_dimensions_are_decorrelated() {
        let spp = 1024;
        for kind in KINDS {
            let sampler = Sampler::new(kind, 1, spp);
            let values = |x: u32, dimension: u32| -> Vec<f32> {
                (0..spp)
                    .map(|i| {
                        let mut s = sampler.pixel_sample(x, 9, i);
                        s.seek_dimension(dimension);
                        s.next_2d().x
                    })
                    .collect()
            };
            let base = values(10, 2);
            for other in [values(11, 2), values(10, 3)] {
                let r = correlation(&base, &other);
                // 4/√1024 is four standard deviations of r for independent values.
                assert!(r.abs() < 0.125, "{kind:?}: r = {r}");
            }
        }
    }

    /// One sample's value is uniform over the pixels, for every kind, even with a non-square spp
    /// whose grid leaves cells empty: otherwise estimates would be biased.
    #[test]
    fn each_sample_is_uniform_over_pixels() {
        for kind in KINDS {
            let sampler = Sampler::new(kind, 3, 7);
            let bins = 8usize;
            let mut counts = vec![0u32; bins * bins];
            let pixels = 256u32;
            for y in 0..pixels {
                for x in 0..pixels {
                    let mut s = sampler.pixel_sample(x, y, 5);
                    s.next_1d();
                    let p = s.next_2d();
                    counts[(p.y * bins as f32) as usize * bins + (p.x * bins as f32) as usize] += 1;
                }
            }
            let expected = (pixels * pixels) as f64 / (bins * bins) as f64;
            let chi2: f64 = counts
                .iter()
                .map(|&c| (c as f64 - expected).powi(2) / expected)
                .sum();
            // 63 degrees of freedom: 103 is beyond the 0.1% quantile.
            assert!(chi2 < 103.0, "{kind:?}: chi2 {chi2}");
        }
    }

    #[test]
    fn sobol_sets_are_nets_per_sample_and_over_samples() {
        let sampler = Sampler::new(SamplerKind::Sobol, 11, 8);
        let count = 16;
        let mut all = Vec::new();
        for i in 0..8 {
            let mut stream = sampler.pixel_sample(5, 6, i);
            stream.next_2d();
            let set = stream.next_2d_set(count);
            assert_eq!(set.len(), count);
            let points: Vec<Vec2> = set.points().collect();
            assert!(sobol::tests::is_net(&points), "sample {i}");
            all.extend(points);
        }
        assert!(sobol::tests::is_net(&all));
        // Pixel samples themselves: every power-of-two prefix of dimension 3 is a net.
        let prefix: Vec<Vec2> = (0..64)
            .map(|i| {
                let mut s = sampler.pixel_sample(1, 2, i);
                s.seek_dimension(3);
                s.next_2d()
            })
            .collect();
        for m in 0..=6 {
            assert!(
                sobol::tests::is_net(&prefix[..1 << m]),
                "prefix of {}",
                1 << m
            );
        }
    }

    #[test]
    fn stratified_sets_put_one_point_per_cell() {
        let sampler = Sampler::new(SamplerKind::Stratified, 11, 8);
        for i in 0..4 {
            let set = sampler.pixel_sample(5, 6, i).next_2d_set(12);
            let mut hits = [0u32; 12];
            for p in set.points() {
                hits[(p.y * 4.0) as usize * 3 + (p.x * 3.0) as usize] += 1;
            }
            assert_eq!(hits, [1; 12]);
        }
    }

    /// A named integrand on [0,1)² with its exact integral.
    type Integrand = (&'static str, fn(Vec2) -> f64, f64);

    /// The test integrands.
    fn integrands() -> [Integrand; 3] {
        [
            (
                "disk",
                |p| ((p - Vec2::splat(0.5)).length_squared() < 0.16) as u32 as f64,
                std::f64::consts::PI * 0.16,
            ),
            // Symmetric under (x, y) → (1 − x, 1 − y), which maps the step to one minus itself.
            (
                "soft step",
                |p| 1.0 / (1.0 + (-(p.x as f64 + p.y as f64 - 1.0) / 0.1).exp()),
                0.5,
            ),
            (
                "smooth bump",
                |p| {
                    let pi = std::f64::consts::PI;
                    (pi * p.x as f64).sin() * (pi * p.y as f64).sin() * pi * pi / 4.0
                },
                1.0,
            ),
        ]
    }

    /// RMS error over many pixels of the N-sample estimate of an integrand, drawn from dimension
    /// `dimension` (a padded dimension for dimension > 0).
    fn rms_error(kind: SamplerKind, n: u32, f: fn(Vec2) -> f64, exact: f64, dimension: u32) -> f64 {
        let sampler = Sampler::new(kind, 2024, n);
        let pixels = 1024u32;
        let mut sum_sq = 0.0;
        for pixel in 0..pixels {
            let mut estimate = 0.0;
            for i in 0..n {
                let mut stream = sampler.pixel_sample(pixel % 32, pixel / 32, i);
                stream.seek_dimension(dimension);
                estimate += f(stream.next_2d());
            }
            sum_sq += (estimate / n as f64 - exact).powi(2);
        }
        (sum_sq / pixels as f64).sqrt()
    }

    /// The measurement behind the default: equal-sample RMS error on integrands with known values.
    /// Run with `--nocapture` to see the table.
    #[test]
    fn sobol_and_stratified_beat_independent_and_sobol_converges_faster() {
        for (name, f, exact) in integrands() {
            for dimension in [0, 5] {
                let mut rows = Vec::new();
                for n in [16u32, 64, 256, 1024] {
                    let [independent, stratified, sobol] =
                        KINDS.map(|kind| rms_error(kind, n, f, exact, dimension));
                    println!(
                        "{name:>11} dim {dimension} N={n:>4}: independent {independent:.2e}  stratified {stratified:.2e} ({:.1}x)  sobol {sobol:.2e} ({:.1}x)",
                        independent / stratified,
                        independent / sobol
                    );
                    rows.push((n, independent, stratified, sobol));
                }
                for &(n, independent, stratified, sobol) in &rows[1..3] {
                    assert!(independent / stratified > 2.0, "{name} N={n}: stratified");
                    assert!(independent / sobol > 2.0, "{name} N={n}: sobol");
                }
                // From 64 to 256 samples 1/√N falls by 2; Sobol must fall clearly faster.
                let (sobol_64, sobol_256) = (rows[1].3, rows[2].3);
                assert!(
                    sobol_64 / sobol_256 > 2.4,
                    "{name}: sobol {sobol_64} → {sobol_256}"
                );
            }
        }
    }

    /// Nanoseconds this thread has spent on a CPU (Linux schedstat), so that the cost measurement
    /// below is not inflated by other processes on a busy machine; wall time elsewhere.
    fn thread_cpu_nanos(wall_start: std::time::Instant) -> f64 {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
            .unwrap_or_else(|| wall_start.elapsed().as_nanos() as f64)
    }

    /// Cost of sample values (`cargo test --release --lib sample_value_cost -- --ignored
    /// --nocapture`): not a pass/fail test, since the machine's load is unknown. Counts this
    /// thread's CPU time and reports the fastest of several interleaved rounds.
    #[test]
    #[ignore]
    fn sample_value_cost() {
        let mut best = [f64::INFINITY; 3];
        let wall_start = std::time::Instant::now();
        for _round in 0..7 {
            for (k, kind) in KINDS.into_iter().enumerate() {
                let sampler = Sampler::new(kind, 5, 64);
                let start = thread_cpu_nanos(wall_start);
                let mut sum = Vec2::ZERO;
                let samples = 100_000u32;
                for i in 0..samples {
                    let mut stream = sampler.pixel_sample(i % 512, i / 512, i % 64);
                    for _ in 0..8 {
                        sum += stream.next_2d();
                    }
                    sum.x += stream.next_1d();
                    let set = stream.next_2d_set(16);
                    for j in 0..16 {
                        sum += set.point(j);
                    }
                }
                std::hint::black_box(sum);
                let nanos = (thread_cpu_nanos(wall_start) - start) / (samples as f64 * 25.0);
                best[k] = best[k].min(nanos);
            }
        }
        for (kind, nanos) in KINDS.iter().zip(best) {
            println!("{kind:?}: {nanos:.1} ns per value");
        }
    }
}
