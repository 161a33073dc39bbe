//! Owen-scrambled Sobol points in two dimensions, padded by index shuffling.
//!
//! The first two Sobol dimensions (the van der Corput sequence and the "Pascal" dimension) form a
//! (0, 2)-sequence: every aligned block of 2^m consecutive points is a (0, m, 2)-net, i.e. it
//! puts exactly one point into each of the 2^m rectangles of every shape `2^-a × 2^-(m-a)`.
//! Each 2-D dimension of a pixel sample uses this pair afresh with its own seeds (Burley 2020,
//! "Practical Hash-based Owen Scrambling", section 4, "padding"):
//! - the point index is shuffled by a nested uniform scramble, which maps each aligned block of
//!   2^m indices onto another aligned block, so nets stay nets while the pairing between
//!   dimensions becomes random;
//! - each coordinate is Owen-scrambled, which keeps nets nets and makes every point uniformly
//!   distributed (so estimates are unbiased).

use super::hash::{hash32, laine_karras_permutation, unit_float};
use glam::Vec2;

/// The 32 direction numbers of Sobol dimension 1 (primitive polynomial x + 1, m₁ = 1): column k
/// of its generator matrix is the Pascal triangle's row k mod 2, as a 32-bit fraction.
#[cfg(test)]
const fn pascal_directions() -> [u32; 32] {
    let mut directions = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut k = 0;
    while k < 32 {
        directions[k] = v;
        v ^= v >> 1;
        k += 1;
    }
    directions
}

/// Sobol dimension 1 of point `index` (as a 32-bit fraction) by its definition: the xor of the
/// direction numbers selected by the bits of `index`.
#[cfg(test)]
const fn sobol_dimension_1_by_definition(index: u32) -> u32 {
    let directions = pascal_directions();
    let mut value = 0u32;
    let mut bit = 0;
    while bit < 32 {
        if index & (1 << bit) != 0 {
            value ^= directions[bit];
        }
        bit += 1;
    }
    value
}

/// `rev(sobol₁(q))`, Sobol dimension 1 of `q` bit-reversed, without tables or reversals.
///
/// Column k of dimension 1's generator matrix is row k of Pascal's triangle mod 2, and by Lucas's
/// theorem `C(k, j)` is odd exactly when the bits of `j` are a subset of those of `k`. So bit `j`
/// of `rev(sobol₁(q))` is the xor of the bits `k ⊇ j` of `q` (bit positions read as 5-bit
/// sets): a superset-sum transform, five xor-shift steps, one per bit of the position. Unlike
/// table lookups these vectorise, and they save the reversal that the lookups needed.
#[inline(always)]
fn reversed_sobol_dimension_1(mut q: u32) -> u32 {
    q ^= (q >> 1) & 0x5555_5555;
    q ^= (q >> 2) & 0x3333_3333;
    q ^= (q >> 4) & 0x0f0f_0f0f;
    q ^= (q >> 8) & 0x00ff_00ff;
    q ^ (q >> 16)
}

/// The three seeds of one padded 2-D dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SobolSeeds {
    /// Shuffles the point index.
    pub index: u32,
    /// Scrambles the first coordinate.
    pub x: u32,
    /// Scrambles the second coordinate.
    pub y: u32,
}

impl SobolSeeds {
    /// Splits a well-mixed 64-bit key into three seeds (the third is a re-hash of both halves, so
    /// it is independent of the other two).
    #[inline]
    pub(crate) fn from_key(key: u64) -> Self {
        let (low, high) = (key as u32, (key >> 32) as u32);
        SobolSeeds {
            index: low,
            x: high,
            y: hash32(low ^ high.rotate_left(16) ^ 0x5851_f42d),
        }
    }
}

/// Point `index` of the scrambled, shuffled 2-D sequence.
#[inline]
pub(crate) fn sobol_2d(index: u32, seeds: SobolSeeds) -> Vec2 {
    let (x, y) = scrambled_bits(shuffled_index(index, seeds), seeds);
    // the two final reversals as one of 64 bits: half the operations of two 32-bit ones
    let reversed = ((x as u64) << 32 | y as u64).reverse_bits();
    Vec2::new(
        unit_float(reversed as u32),
        unit_float((reversed >> 32) as u32),
    )
}

/// The shuffled index `owen_scramble(index, seeds.index) = rev(LK(rev(index)))`.
#[inline(always)]
fn shuffled_index(index: u32, seeds: SobolSeeds) -> u32 {
    laine_karras_permutation(index.reverse_bits(), seeds.index).reverse_bits()
}

/// The scrambled point of shuffled index `q`, each coordinate still bit-reversed:
/// - van der Corput is the bit reversal of the index, so its Owen scramble
///   `rev(LK(rev(rev(q))))` is a plain LK permutation of `q` before the final reversal;
/// - dimension 1 scrambled is `rev(LK(rev(sobol₁(q))))`, and `rev(sobol₁(q))` is
///   [`reversed_sobol_dimension_1`].
#[inline(always)]
fn scrambled_bits(q: u32, seeds: SobolSeeds) -> (u32, u32) {
    (
        laine_karras_permutation(q, seeds.x),
        laine_karras_permutation(reversed_sobol_dimension_1(q), seeds.y),
    )
}

/// Points per chunk of the kernels ([`sobol_2d_fill`]).
pub(crate) const CHUNK: usize = 8;

/// Whether the AVX2 kernels of this module may run (the CPU has them and they are not switched
/// off): decided once per sampler, so that drawing a point costs no feature test.
#[inline]
pub(crate) fn avx2_kernels() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        crate::accel::kernels::avx2_enabled()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`sobol_2d`], by the AVX2 kernel [`sobol_2d_avx2`] when `avx2` (see [`avx2_kernels`]).
#[inline(always)]
pub(crate) fn sobol_2d_with(index: u32, seeds: SobolSeeds, avx2: bool) -> Vec2 {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is only true where the CPU has AVX2 (`avx2_kernels`).
        return unsafe { sobol_2d_avx2(index, seeds) };
    }
    let _ = avx2;
    sobol_2d(index, seeds)
}

/// Points `first .. first + used` of [`sobol_2d`] (`used ≤ 8`) into the start of `points`, by
/// the narrowest kernel that holds them: one point alone, up to four in half a register (an area
/// light's shadow rays, which would waste half of the eight lanes), else eight. Lanes beyond
/// `used` hold other points of the sequence or are left as they were.
#[inline(always)]
pub(crate) fn sobol_2d_fill(
    first: u32,
    seeds: SobolSeeds,
    used: u32,
    avx2: bool,
    points: &mut [Vec2; CHUNK],
) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is only true where the CPU has AVX2 (`avx2_kernels`).
        unsafe {
            if used > CHUNK as u32 / 2 {
                sobol_2d_chunk_avx2(first, seeds, points);
            } else if used > 1 {
                sobol_2d_half_chunk_avx2(first, seeds, points);
            } else {
                points[0] = sobol_2d_avx2(first, seeds);
            }
        }
        return;
    }
    let _ = avx2;
    if used > CHUNK as u32 / 2 {
        *points = sobol_2d_lanes(first, seeds);
    } else if used > 1 {
        points[..CHUNK / 2].copy_from_slice(&sobol_2d_lanes::<{ CHUNK / 2 }>(first, seeds));
    } else {
        points[0] = sobol_2d(first, seeds);
    }
}

/// Points `first .. first + 8` of the sequence of [`sobol_2d`], bit for bit the same, computed
/// eight at a time: the steps are written lane by lane so that the compiler turns them into vector
/// instructions (with AVX2, where bit reversal is a byte shuffle instead of a dozen scalar
/// operations).
#[cfg(test)]
pub(crate) fn sobol_2d_chunk(first: u32, seeds: SobolSeeds, avx2: bool) -> [Vec2; CHUNK] {
    let mut points = [Vec2::ZERO; CHUNK];
    sobol_2d_fill(first, seeds, CHUNK as u32, avx2, &mut points);
    points
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sobol_2d_chunk_avx2(first: u32, seeds: SobolSeeds, points: &mut [Vec2; CHUNK]) {
    *points = sobol_2d_lanes(first, seeds);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sobol_2d_half_chunk_avx2(first: u32, seeds: SobolSeeds, points: &mut [Vec2; CHUNK]) {
    points[..CHUNK / 2].copy_from_slice(&sobol_2d_lanes::<{ CHUNK / 2 }>(first, seeds));
}

/// One point of [`sobol_2d`], bit for bit, in SSE registers: the index's reversals and its
/// shuffle in lane 0, then both coordinates side by side in lanes 0 and 1, where a bit reversal
/// is a byte shuffle and two nibble lookups instead of about sixteen scalar operations. (The
/// compiler cannot find this itself for a single point.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sobol_2d_avx2(index: u32, seeds: SobolSeeds) -> Vec2 {
    use std::arch::x86_64::*;
    // reverses the bits of every 32-bit lane: bytes in reverse order, then each byte's nibbles
    // swapped and reversed by lookup
    let byte_swap = _mm_set_epi8(12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3);
    let nibble_low = _mm_set1_epi8(0x0f);
    // a nibble's bit reversal, in the high (`reversed_high`) or the low (`reversed_low`) nibble
    let table = |f: fn(u8) -> u8| {
        let bytes: [u8; 16] = std::array::from_fn(|n| f(n as u8));
        _mm_loadu_si128(bytes.as_ptr().cast())
    };
    let reversed_high = table(|n| n.reverse_bits());
    let reversed_low = table(|n| n.reverse_bits() >> 4);
    let reverse = |v: __m128i| {
        let v = _mm_shuffle_epi8(v, byte_swap);
        let low = _mm_and_si128(v, nibble_low);
        let high = _mm_and_si128(_mm_srli_epi16::<4>(v), nibble_low);
        _mm_or_si128(
            _mm_shuffle_epi8(reversed_high, low),
            _mm_shuffle_epi8(reversed_low, high),
        )
    };
    // `laine_karras_permutation` lane by lane, with each lane's own seed
    let permute = |mut x: __m128i, seed: __m128i| {
        x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(0x3d20_adea)));
        x = _mm_add_epi32(x, seed);
        let odd = _mm_or_si128(_mm_srli_epi32::<16>(seed), _mm_set1_epi32(1));
        x = _mm_mullo_epi32(x, odd);
        x = _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(0x0552_6c56)));
        _mm_xor_si128(x, _mm_mullo_epi32(x, _mm_set1_epi32(0x53a2_2864)))
    };
    let index_seed = _mm_set1_epi32(seeds.index as i32);
    let q = reverse(permute(
        reverse(_mm_cvtsi32_si128(index as i32)),
        index_seed,
    ));
    // lane 0: q, for x; lane 1: `reversed_sobol_dimension_1(q)`, for y
    let mut d = _mm_shuffle_epi32::<0>(q);
    d = _mm_xor_si128(
        d,
        _mm_and_si128(_mm_srli_epi32::<1>(d), _mm_set1_epi32(0x5555_5555)),
    );
    d = _mm_xor_si128(
        d,
        _mm_and_si128(_mm_srli_epi32::<2>(d), _mm_set1_epi32(0x3333_3333)),
    );
    d = _mm_xor_si128(
        d,
        _mm_and_si128(_mm_srli_epi32::<4>(d), _mm_set1_epi32(0x0f0f_0f0f)),
    );
    d = _mm_xor_si128(
        d,
        _mm_and_si128(_mm_srli_epi32::<8>(d), _mm_set1_epi32(0x00ff_00ff)),
    );
    d = _mm_xor_si128(d, _mm_srli_epi32::<16>(d));
    let both = _mm_blend_epi32::<0b0001>(d, q);
    let coordinate_seeds = _mm_set_epi32(0, 0, seeds.y as i32, seeds.x as i32);
    let bits = reverse(permute(both, coordinate_seeds));
    // `unit_float`: the top 24 bits, exactly representable, times 2^-24
    let values = _mm_mul_ps(
        _mm_cvtepi32_ps(_mm_srli_epi32::<8>(bits)),
        _mm_set1_ps(1.0 / 16_777_216.0),
    );
    let mut out = [0.0f32; 4];
    _mm_storeu_ps(out.as_mut_ptr(), values);
    Vec2::new(out[0], out[1])
}

/// [`sobol_2d`] for `N` consecutive indices, one step at a time over all lanes, so that every
/// step vectorises (no table lookups: see [`reversed_sobol_dimension_1`]).
#[inline(always)]
fn sobol_2d_lanes<const N: usize>(first: u32, seeds: SobolSeeds) -> [Vec2; N] {
    let mut x = [0u32; N];
    let mut y = [0u32; N];
    for lane in 0..N {
        let q = shuffled_index(first.wrapping_add(lane as u32), seeds);
        (x[lane], y[lane]) = scrambled_bits(q, seeds);
    }
    let mut points = [Vec2::ZERO; N];
    for (lane, p) in points.iter_mut().enumerate() {
        *p = Vec2::new(
            unit_float(x[lane].reverse_bits()),
            unit_float(y[lane].reverse_bits()),
        );
    }
    points
}

/// Point `index` of a scrambled 1-D van der Corput sequence (a shuffled index would add nothing:
/// in one dimension a shuffle followed by a scramble is just another scramble).
#[inline]
pub(crate) fn sobol_1d(index: u32, seed: u32) -> f32 {
    unit_float(laine_karras_permutation(index, seed).reverse_bits())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn unscrambled_dimension_1_matches_the_known_sequence() {
        // Sobol dimension 1 in index (not Gray-code) order: point i is the xor of the direction
        // numbers 1/2, 3/4, 5/8, 15/16, … selected by the bits of i.
        let expected = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, &e) in expected.iter().enumerate() {
            assert_eq!(
                sobol_dimension_1_by_definition(i as u32) as f64 / 4_294_967_296.0,
                e,
                "index {i}"
            );
        }
    }

    /// The table-driven form of `sobol_2d` equals the textbook one: shuffle the index by an Owen
    /// scramble, then Owen-scramble van der Corput and Sobol dimension 1 of it.
    #[test]
    fn sobol_2d_equals_the_direct_construction() {
        use super::super::hash::owen_scramble;
        let direct = |index: u32, seeds: SobolSeeds| {
            let shuffled = owen_scramble(index, seeds.index);
            let x = owen_scramble(shuffled.reverse_bits(), seeds.x);
            let y = owen_scramble(sobol_dimension_1_by_definition(shuffled), seeds.y);
            Vec2::new(unit_float(x), unit_float(y))
        };
        let mut key = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..20_000u32 {
            key = super::super::hash::mix64(key);
            let seeds = SobolSeeds::from_key(key);
            let index = if i < 10_000 { i } else { key as u32 };
            assert_eq!(
                sobol_2d(index, seeds),
                direct(index, seeds),
                "index {index}"
            );
        }
    }

    /// The transform is linear over GF(2), so agreeing on the 32 unit vectors proves it equal to
    /// the definition everywhere; random values check the linearity argument itself.
    #[test]
    fn the_superset_transform_is_sobol_dimension_1_reversed() {
        let mut key = 0x2545_f491_4f6c_dd1du64;
        let unit = (0..32).map(|bit| 1u32 << bit);
        let random = (0..10_000).map(|_| {
            key = super::super::hash::mix64(key);
            key as u32
        });
        for q in unit.chain(random).chain([0, u32::MAX]) {
            assert_eq!(
                reversed_sobol_dimension_1(q),
                sobol_dimension_1_by_definition(q).reverse_bits(),
                "q = {q:#x}"
            );
        }
    }

    /// Every kernel, AVX2 (where the CPU has it) and portable, gives the points of `sobol_2d`.
    #[test]
    fn chunks_equal_single_points() {
        let mut key = 0x0123_4567_89ab_cdefu64;
        for round in 0..2000u32 {
            key = super::super::hash::mix64(key);
            let seeds = SobolSeeds::from_key(key);
            let first = if round < 1000 { round * 8 } else { key as u32 };
            for avx2 in [false, avx2_kernels()] {
                let chunk = sobol_2d_chunk(first, seeds, avx2);
                let mut half = [Vec2::splat(7.0); CHUNK];
                sobol_2d_fill(first, seeds, 3, avx2, &mut half);
                let mut one = [Vec2::splat(7.0); CHUNK];
                sobol_2d_fill(first, seeds, 1, avx2, &mut one);
                assert_eq!(one[0], sobol_2d(first, seeds), "first {first} (one)");
                assert_eq!(sobol_2d_with(first, seeds, avx2), sobol_2d(first, seeds));
                assert_eq!(one[1..], [Vec2::splat(7.0); CHUNK - 1]);
                for lane in 0..CHUNK {
                    let single = sobol_2d(first.wrapping_add(lane as u32), seeds);
                    assert_eq!(chunk[lane], single, "first {first} lane {lane} ({avx2})");
                    if lane < CHUNK / 2 {
                        assert_eq!(half[lane], single, "first {first} lane {lane} (half)");
                    } else {
                        assert_eq!(half[lane], Vec2::splat(7.0));
                    }
                }
            }
        }
    }

    /// Counts points per elementary interval of every shape for 2^m points.
    pub(crate) fn is_net(points: &[Vec2]) -> bool {
        let n = points.len();
        assert!(n.is_power_of_two());
        let m = n.trailing_zeros();
        (0..=m).all(|a| {
            let columns = 1usize << a;
            let rows = 1usize << (m - a);
            let mut counts = vec![0u32; n];
            for p in points {
                let cx = (p.x * columns as f32) as usize;
                let cy = (p.y * rows as f32) as usize;
                counts[cy * columns + cx] += 1;
            }
            counts.iter().all(|&c| c == 1)
        })
    }

    #[test]
    fn every_aligned_power_of_two_block_is_a_net_after_scrambling() {
        let seeds = SobolSeeds::from_key(0x0123_4567_89ab_cdef);
        for m in 0..=10u32 {
            for block in [0u32, 1, 7] {
                let start = block << m;
                let points: Vec<Vec2> = (start..start + (1 << m))
                    .map(|i| sobol_2d(i, seeds))
                    .collect();
                assert!(is_net(&points), "m = {m}, block {block}");
            }
        }
    }

    #[test]
    fn random_points_are_not_nets() {
        // A sanity check on the net test itself.
        let random: Vec<Vec2> = (0..16u64)
            .map(|i| {
                let h = super::super::hash::mix64(i);
                Vec2::new(unit_float(h as u32), unit_float((h >> 32) as u32))
            })
            .collect();
        assert!(!is_net(&random));
    }
}
