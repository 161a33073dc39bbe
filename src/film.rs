//! The film: per-pixel sums of weighted samples in exact fixed-point arithmetic.
//!
//! Every sample adds `w·L` and `w` to its own pixel only (the filter is applied by importance
//! sampling the sample positions, see [`crate::filter`]), and the sums are kept as 128-bit
//! fixed-point integers. Integer addition is associative, so tiles, sample passes, threads, crop
//! windows, split sample ranges and resumed checkpoints all merge into exactly the same sums, bit
//! for bit, in whatever order they arrive.

use crate::color::Color;

/// Fixed-point scale: 2^40 units per radiance unit (resolution ≈ 1e-12, range ≈ 1.5e26).
pub(crate) const FIXED_ONE: f64 = (1u64 << 40) as f64;

/// Largest magnitude of one weighted sample (and of one weight). Far above any meaningful
/// radiance, and small enough that 2^20 samples per pixel (the scene format's spp limit) cannot
/// overflow the 128-bit sums: 2^20 · 1e20 · 2^40 ≈ 1.2e38 < 2^127. A scene with an absurdly bright
/// light (intensity = 3e38) would otherwise overflow them.
pub const MAX_SAMPLE_MAGNITUDE: f32 = 1e20;

/// Weighted sums of one pixel's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSum {
    /// Σ w·L per channel, fixed point.
    pub rgb: [i128; 3],
    /// Σ w, fixed point.
    pub weight: i128,
    /// Number of samples added.
    pub count: u32,
}

/// `v` (clamped to ±[`MAX_SAMPLE_MAGNITUDE`]) in fixed point, rounded half away from zero.
#[inline]
pub(crate) fn to_fixed(v: f32) -> i128 {
    let exact = v.clamp(-MAX_SAMPLE_MAGNITUDE, MAX_SAMPLE_MAGNITUDE) as f64 * FIXED_ONE;
    // The hot path avoids two library calls (`round`, and the 128-bit conversion) yet gives the
    // same integer: `exact` has at most 24 significant bits (an f32 times a power of two), so
    // below 2^52 adding ±0.5 is exact and truncation then rounds half away from zero, like `round`.
    if exact.abs() < (1u64 << 52) as f64 {
        (exact + 0.5f64.copysign(exact)) as i64 as i128
    } else {
        exact.round() as i128
    }
}

/// `w·L` (per channel) and `w` in fixed point ([`to_fixed`] of each), or `None` when one of them
/// is not finite: the reference that [`weighted_fixed`] must equal.
#[inline(always)]
fn weighted_fixed_scalar(value: Color, weight: f32) -> Option<[i128; 4]> {
    let weighted = value * weight;
    if !weighted.is_finite() || !weight.is_finite() {
        return None;
    }
    Some([
        to_fixed(weighted.x),
        to_fixed(weighted.y),
        to_fixed(weighted.z),
        to_fixed(weight),
    ])
}

/// [`weighted_fixed_scalar`], bit for bit, with the four values side by side in SSE2 registers
/// (part of every x86-64 CPU, so this is no optional kernel) when all are below 4096 in
/// magnitude, as nearly every sample is: then `v·2^40` is below 2^52, where [`to_fixed`] adds
/// ±0.5 and truncates, and the clamp changes nothing. One compare answers for all four whether
/// they are finite and that small; the rest takes the scalar path.
#[inline(always)]
fn weighted_fixed(value: Color, weight: f32) -> Option<[i128; 4]> {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of x86-64.
    unsafe {
        use std::arch::x86_64::*;
        // [x·w, y·w, z·w, 1·w]: the same products as `value * weight`, and `weight` itself
        let v = _mm_mul_ps(
            _mm_set_ps(1.0, value.z, value.y, value.x),
            _mm_set1_ps(weight),
        );
        let magnitude = _mm_andnot_ps(_mm_set1_ps(-0.0), v);
        // false for NaN and infinities too
        let small = _mm_cmplt_ps(magnitude, _mm_set1_ps(4096.0));
        if _mm_movemask_ps(small) == 0b1111 {
            let scale = _mm_set1_pd(FIXED_ONE);
            let round = |exact: __m128d| {
                let half = _mm_or_pd(_mm_and_pd(exact, _mm_set1_pd(-0.0)), _mm_set1_pd(0.5));
                _mm_add_pd(exact, half)
            };
            let low = round(_mm_mul_pd(_mm_cvtps_pd(v), scale));
            let high = round(_mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(v, v)), scale));
            return Some([
                _mm_cvttsd_si64(low) as i128,
                _mm_cvttsd_si64(_mm_unpackhi_pd(low, low)) as i128,
                _mm_cvttsd_si64(high) as i128,
                _mm_cvttsd_si64(_mm_unpackhi_pd(high, high)) as i128,
            ]);
        }
    }
    weighted_fixed_scalar(value, weight)
}

impl PixelSum {
    /// Adds one sample of radiance `value` with filter weight `weight`. Returns false (and adds
    /// nothing but the count) when the sample is not finite.
    // always: the render loop has two instantiations (with and without AOVs), and inlining
    // stops short of a function with several callers; the sample loop is measurably slower then
    #[inline(always)]
    pub fn add_sample(&mut self, value: Color, weight: f32) -> bool {
        self.count += 1;
        let Some(fixed) = weighted_fixed(value, weight) else {
            return false;
        };
        // saturating: unreachable within the spp limit (see MAX_SAMPLE_MAGNITUDE), but a library
        // caller beyond it gets a clamped pixel rather than a panic or a wrapped sign
        for (sum, v) in self.rgb.iter_mut().chain([&mut self.weight]).zip(fixed) {
            *sum = sum.saturating_add(v);
        }
        true
    }

    /// [`PixelSum::add_sample`] for the sums of one tile pass, which hold at most 2^20 samples
    /// (the spp limit): their sums cannot reach 2^127 (see [`MAX_SAMPLE_MAGNITUDE`]), so plain
    /// wrapping additions give exactly the saturating ones, at a quarter of the instructions.
    #[inline(always)]
    pub(crate) fn add_tile_sample(&mut self, value: Color, weight: f32) -> bool {
        debug_assert!(self.count < 1 << 20, "a tile pass of over 2^20 samples");
        self.count += 1;
        let Some(fixed) = weighted_fixed(value, weight) else {
            return false;
        };
        for (sum, v) in self.rgb.iter_mut().chain([&mut self.weight]).zip(fixed) {
            *sum = sum.wrapping_add(v);
        }
        true
    }

    /// Adds another pixel's sums.
    #[inline]
    pub fn merge(&mut self, other: &PixelSum) {
        // wrapping sums and one test of their overflow flags: the saturating path (which never
        // runs within the spp limit) only when one of them overflowed
        let add = |a: i128, b: i128| a.overflowing_add(b);
        let sums = [
            add(self.rgb[0], other.rgb[0]),
            add(self.rgb[1], other.rgb[1]),
            add(self.rgb[2], other.rgb[2]),
            add(self.weight, other.weight),
        ];
        if sums.iter().any(|&(_, overflowed)| overflowed) {
            self.merge_saturating(other);
            return;
        }
        self.rgb = [sums[0].0, sums[1].0, sums[2].0];
        self.weight = sums[3].0;
        self.count = self.count.saturating_add(other.count);
    }

    /// [`PixelSum::merge`] clamping each sum to the `i128` range.
    #[cold]
    fn merge_saturating(&mut self, other: &PixelSum) {
        for c in 0..3 {
            self.rgb[c] = self.rgb[c].saturating_add(other.rgb[c]);
        }
        self.weight = self.weight.saturating_add(other.weight);
        self.count = self.count.saturating_add(other.count);
    }

    /// The pixel's value: Σ w·L / Σ w (black while no weight has arrived).
    #[inline]
    pub fn value(&self) -> Color {
        if self.weight == 0 {
            return Color::ZERO;
        }
        let w = fixed_to_f64(self.weight);
        Color::new(
            (fixed_to_f64(self.rgb[0]) / w) as f32,
            (fixed_to_f64(self.rgb[1]) / w) as f32,
            (fixed_to_f64(self.rgb[2]) / w) as f32,
        )
    }
}

/// `x as f64`, by one hardware conversion when `x` fits in an `i64` (every sum but a huge
/// one): both conversions round to nearest, so they give the same value, and the 128-bit one
/// is a library call that took a third of writing a 512² image.
#[inline]
fn fixed_to_f64(x: i128) -> f64 {
    match i64::try_from(x) {
        // through black_box: knowing that the value fits, LLVM would turn the narrow
        // conversion back into the 128-bit library call
        Ok(narrow) => std::hint::black_box(narrow) as f64,
        Err(_) => x as f64,
    }
}

/// `n` empty pixels, in memory that comes zeroed from the allocator. Writing
/// `PixelSum::default()` into each instead touched every 4 KiB page of the film, one fault each,
/// before the first ray: 20 ms for a 512² film's 21 MB. The fresh pages are asked for as huge
/// pages where the system offers them, so the tiles' first writes fault a few times, not
/// thousands. (A block the allocator hands out again is already backed and zeroed by `calloc`,
/// as before; the advice then changes nothing. `HugeArray` in `accel::mesh_accel` maps memory of
/// its own for the BVH's arrays, which are built once and never resized.)
fn empty_pixels(n: usize) -> Vec<PixelSum> {
    if n == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<PixelSum>(n).expect("film too large to address");
    // SAFETY: the layout has a nonzero size. A PixelSum whose bytes are all zero is
    // PixelSum::default() (its fields are integers; padding may hold anything). The memory
    // comes from the global allocator with the layout of a Vec<PixelSum> of capacity `n`, which
    // is what Vec::from_raw_parts requires, and all `n` elements are initialised.
    let pixels = unsafe {
        let pixels = std::alloc::alloc_zeroed(layout).cast::<PixelSum>();
        if pixels.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(pixels, n, n)
    };
    advise_huge_pages(pixels.as_ptr().cast(), layout.size());
    pixels
}

/// Asks Linux to back the whole pages of `len` bytes at `start` with transparent huge pages (a
/// hint: nothing changes where they are off or unavailable).
#[cfg(target_os = "linux")]
fn advise_huge_pages(start: *const u8, len: usize) {
    const PAGE: usize = 4096;
    let first = (start as usize).next_multiple_of(PAGE);
    let end = (start as usize + len) / PAGE * PAGE;
    if end > first {
        // SAFETY: madvise only reads the range's addresses, which lie inside the allocation;
        // MADV_HUGEPAGE does not change the memory's contents.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_start: *const u8, _len: usize) {}

/// A width × height grid of [`PixelSum`]s: the whole image, or a window of it whose top-left
/// pixel is the film's origin (a farm part holds only its crop). Pixels are addressed in image
/// coordinates either way.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Film {
    x0: u32,
    y0: u32,
    width: u32,
    height: u32,
    pixels: Vec<PixelSum>,
}

impl Film {
    /// Bytes a film of this size needs (saturating at `u64::MAX`).
    pub fn bytes_for(width: u32, height: u32) -> u64 {
        (width as u64 * height as u64).saturating_mul(std::mem::size_of::<PixelSum>() as u64)
    }

    /// An empty film of the whole image.
    pub fn new(width: u32, height: u32) -> Self {
        Film::window(0, 0, width, height)
    }

    /// An empty film of the `width × height` window of an image whose top-left pixel is
    /// `(x0, y0)`.
    pub fn window(x0: u32, y0: u32, width: u32, height: u32) -> Self {
        Film {
            x0,
            y0,
            width,
            height,
            pixels: empty_pixels(width as usize * height as usize),
        }
    }

    /// The image coordinates of the film's top-left pixel (`(0, 0)` for a whole image).
    pub fn origin(&self) -> (u32, u32) {
        (self.x0, self.y0)
    }

    /// True when the film holds pixel `(x, y)` of the image.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..self.x0 + self.width).contains(&x)
            && (self.y0..self.y0 + self.height).contains(&y)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The sums of pixel `(x, y)` of the image, which the film must hold.
    pub fn pixel(&self, x: u32, y: u32) -> &PixelSum {
        &self.pixels[self.index(x, y)]
    }

    /// Mutable sums of pixel `(x, y)` of the image, which the film must hold.
    pub fn pixel_mut(&mut self, x: u32, y: u32) -> &mut PixelSum {
        let i = self.index(x, y);
        &mut self.pixels[i]
    }

    fn index(&self, x: u32, y: u32) -> usize {
        debug_assert!(self.contains(x, y), "pixel ({x}, {y}) outside the film");
        (y - self.y0) as usize * self.width as usize + (x - self.x0) as usize
    }

    /// All pixel sums of the film's window in row-major order.
    pub fn pixels(&self) -> &[PixelSum] {
        &self.pixels
    }

    /// Mutable pixel sums in row-major order.
    pub fn pixels_mut(&mut self) -> &mut [PixelSum] {
        &mut self.pixels
    }

    /// Adds a rectangle of sums (row-major, `w × h`) at `(x0, y0)` in image coordinates.
    pub fn merge_block(&mut self, x0: u32, y0: u32, w: u32, h: u32, block: &[PixelSum]) {
        if w == 0 || h == 0 {
            return;
        }
        // once per block, what indexing checked per pixel before
        assert!(
            self.contains(x0, y0) && self.contains(x0 + w - 1, y0 + h - 1),
            "block outside the film"
        );
        assert!(block.len() >= (w * h) as usize, "block smaller than w × h");
        let (width, w) = (self.width as usize, w as usize);
        // row by row over slices: one bounds check per row instead of two per pixel
        let start = self.index(x0, y0);
        let rows = self.pixels[start..].chunks_mut(width);
        for (row, sums) in rows.zip(block.chunks_exact(w)).take(h as usize) {
            for (pixel, sum) in row[..w].iter_mut().zip(sums) {
                pixel.merge(sum);
            }
        }
    }

    /// Adds another film of the same size and origin.
    pub fn merge(&mut self, other: &Film) {
        assert_eq!(
            (self.x0, self.y0, self.width, self.height),
            (other.x0, other.y0, other.width, other.height),
            "films must have the same size and origin"
        );
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            a.merge(b);
        }
    }

    /// The image (of the film's window): linear RGB per pixel, row-major from the top-left.
    pub fn to_rgb(&self) -> Vec<Color> {
        use rayon::prelude::*;
        // pixel by pixel, so how the threads split the work does not change a value
        self.pixels.par_iter().map(PixelSum::value).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Finite values at the edges of the conversion: signed zeros, ties of the rounding, either
    /// side of the fast path's bound, the largest magnitudes.
    fn awkward_values() -> Vec<f32> {
        let half_ulp = (0.5 / FIXED_ONE) as f32;
        vec![
            0.0,
            -0.0,
            half_ulp,
            -half_ulp,
            3.0 * half_ulp,
            1e-30,
            4096.0,
            1e20,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            4095.9998,
            -4095.9998,
            4194303.8,
        ]
    }

    #[test]
    fn a_new_film_holds_empty_pixels() {
        for (w, h) in [(0, 0), (0, 5), (1, 1), (3, 2), (512, 512)] {
            let film = Film::new(w, h);
            assert_eq!(film.pixels().len(), (w * h) as usize);
            assert!(film.pixels().iter().all(|p| *p == PixelSum::default()));
        }
        let mut film = Film::window(2, 3, 4, 4);
        film.pixel_mut(3, 4)
            .add_sample(Color::new(1.0, 2.0, 3.0), 1.0);
        assert_eq!(film.pixel(3, 4).value(), Color::new(1.0, 2.0, 3.0));
        assert_eq!(film.pixel(2, 3).count, 0);
    }

    #[test]
    fn fixed_sums_convert_to_f64_like_the_128_bit_conversion() {
        // the i64 bounds, either side of them, ties of the 53-bit rounding, and a spread of
        // magnitudes and signs
        let mut values: Vec<i128> = vec![
            0,
            1,
            -1,
            i64::MAX as i128,
            i64::MIN as i128,
            i64::MAX as i128 + 1,
            i64::MIN as i128 - 1,
            (1 << 53) + 1,
            -((1 << 53) + 1),
            (1 << 54) + 2,
            (1 << 54) + 6,
            i128::MAX,
            i128::MIN,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for shift in 0..127 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let v = (state as i128) << (shift % 64) | (state >> 7) as i128;
            values.extend([v, -v, v >> shift, -(v >> shift)]);
        }
        for v in values {
            assert_eq!(fixed_to_f64(v).to_bits(), (v as f64).to_bits(), "{v}");
        }
    }

    #[test]
    fn fixed_point_conversion_rounds_like_round_everywhere() {
        let reference = |v: f32| {
            (v.clamp(-MAX_SAMPLE_MAGNITUDE, MAX_SAMPLE_MAGNITUDE) as f64 * FIXED_ONE).round()
                as i128
        };
        let mut values = awkward_values();
        let mut bits = 0x1234_5678u32;
        for _ in 0..100_000 {
            bits = bits.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            let v = f32::from_bits(bits);
            if v.is_finite() {
                values.push(v);
            }
        }
        for v in values {
            assert_eq!(to_fixed(v), reference(v), "{v:e}");
        }
    }

    /// The SSE2 conversion of a sample equals the scalar one bit for bit: values on both sides of
    /// its 4096 bound, ties of the rounding, signed zeros, huge, infinite and NaN values.
    #[test]
    fn vector_fixed_conversion_equals_the_scalar_one() {
        let mut values = awkward_values();
        values.extend([-4096.0, 3e38, f32::INFINITY, f32::NEG_INFINITY, f32::NAN]);
        let mut bits = 0x9e37_79b9u32;
        for _ in 0..20_000 {
            bits = bits.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            // mostly magnitudes a radiance has, some anything at all
            let v = f32::from_bits(bits);
            values.push(if bits % 4 == 0 {
                v
            } else {
                (bits >> 8) as f32 * 1e-6 * v.signum()
            });
        }
        for (i, &v) in values.iter().enumerate() {
            let value = Color::new(
                v,
                values[(i + 1) % values.len()],
                values[(i * 7) % values.len()],
            );
            for weight in [
                1.0,
                -0.5,
                0.0,
                -0.0,
                1.7,
                4095.0,
                5000.0,
                f32::NAN,
                values[(i * 3) % values.len()],
            ] {
                assert_eq!(
                    weighted_fixed(value, weight),
                    weighted_fixed_scalar(value, weight),
                    "{value:?} × {weight:e}"
                );
            }
        }
    }

    #[test]
    fn tile_sums_equal_saturating_sums() {
        let mut tile = PixelSum::default();
        let mut plain = PixelSum::default();
        for i in 0..64 {
            let v = Color::new(i as f32 * 0.37, -(i as f32), 1e20);
            let w = if i % 5 == 0 {
                f32::NAN
            } else {
                1.0 - i as f32 * 0.01
            };
            assert_eq!(tile.add_tile_sample(v, w), plain.add_sample(v, w));
        }
        assert_eq!(tile, plain);
    }

    #[test]
    fn merging_in_any_order_is_exact() {
        let values: Vec<f32> = (0..1000)
            .map(|i| ((i * 7919) % 1000) as f32 * 0.001_37 + 1e-6 * i as f32)
            .collect();
        let mut forward = PixelSum::default();
        for v in &values {
            forward.add_sample(Color::splat(*v), 1.0);
        }
        let mut a = PixelSum::default();
        let mut b = PixelSum::default();
        for (i, v) in values.iter().enumerate().rev() {
            if i % 3 == 0 {
                a.add_sample(Color::splat(*v), 1.0)
            } else {
                b.add_sample(Color::splat(*v), 1.0)
            };
        }
        b.merge(&a);
        assert_eq!(forward, b);
        let mean = values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64;
        assert!((forward.value().x as f64 - mean).abs() < 1e-6);
    }

    #[test]
    fn non_finite_samples_are_dropped_and_negative_weights_allowed() {
        let mut p = PixelSum::default();
        assert!(!p.add_sample(Color::splat(f32::NAN), 1.0));
        assert!(p.add_sample(Color::splat(2.0), 1.5));
        assert!(p.add_sample(Color::splat(4.0), -0.5));
        assert_eq!(p.count, 3);
        assert!((p.value().x - (3.0 - 2.0)).abs() < 1e-6);
    }

    #[test]
    fn the_brightest_finite_samples_cannot_overflow_the_sums() {
        // 2^20 samples (the spp limit) of the largest finite radiance
        let mut p = PixelSum::default();
        p.add_sample(Color::splat(f32::MAX), 1.0);
        let one = p;
        for _ in 0..20 {
            let copy = p;
            p.merge(&copy);
        }
        assert_eq!(p.count, 1 << 20);
        assert_eq!(p.rgb[0], one.rgb[0] * (1 << 20), "exact, no saturation");
        assert!((p.value().x - MAX_SAMPLE_MAGNITUDE).abs() <= MAX_SAMPLE_MAGNITUDE * 1e-6);
        let mut negative = PixelSum::default();
        negative.add_sample(Color::splat(-f32::MAX), 1.0);
        assert!(negative.value().x < 0.0 && negative.value().x.is_finite());
    }

    #[test]
    fn a_window_film_is_addressed_in_image_coordinates() {
        let mut window = Film::window(16, 32, 3, 2);
        assert_eq!(
            (window.origin(), window.width(), window.height()),
            ((16, 32), 3, 2)
        );
        assert!(window.contains(16, 32) && window.contains(18, 33));
        assert!(!window.contains(15, 32) && !window.contains(19, 33) && !window.contains(16, 34));
        window.pixel_mut(18, 33).add_sample(Color::splat(1.0), 1.0);
        // the last pixel of the window's row-major storage
        assert_eq!(window.pixels()[5].count, 1);
        assert_eq!(window.pixels()[..5].iter().map(|p| p.count).sum::<u32>(), 0);
        // a block merged at image coordinates lands where the whole image's film has it
        let block = vec![window.pixels()[5]; 2];
        let mut whole = Film::new(40, 40);
        whole.merge_block(17, 33, 2, 1, &block);
        window.merge_block(17, 33, 2, 1, &block);
        assert_eq!(window.pixel(18, 33).count, 2);
        assert_eq!(window.pixel(17, 33), whole.pixel(17, 33));
        assert_eq!(Film::new(3, 2).origin(), (0, 0));
    }
}
