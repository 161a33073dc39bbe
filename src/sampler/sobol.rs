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

/// Points per call of [`sobol_2d_chunk`].
pub(crate) const CHUNK: usize = 8;

/// Points `first .. first + 8` of the sequence of [`sobol_2d`], bit for bit the same, computed
/// eight at a time: the steps are written lane by lane so that the compiler turns them into vector
/// instructions (with AVX2, where bit reversal is a byte shuffle instead of a dozen scalar
/// operations).
#[inline]
pub(crate) fn sobol_2d_chunk(first: u32, seeds: SobolSeeds) -> [Vec2; CHUNK] {
    #[cfg(target_arch = "x86_64")]
    if crate::accel::kernels::avx2_enabled() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { sobol_2d_chunk_avx2(first, seeds) };
    }
    sobol_2d_lanes(first, seeds)
}

/// Points `first .. first + 4` of [`sobol_2d`] in the first half of a chunk (the rest zero): the
/// kernel of [`sobol_2d_chunk`] four lanes wide, for sets of two to four points (an area light's
/// shadow rays), which would waste half of the eight lanes and their table lookups.
#[inline]
pub(crate) fn sobol_2d_half_chunk(first: u32, seeds: SobolSeeds) -> [Vec2; CHUNK] {
    #[cfg(target_arch = "x86_64")]
    if crate::accel::kernels::avx2_enabled() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { sobol_2d_half_chunk_avx2(first, seeds) };
    }
    widen(sobol_2d_lanes::<{ CHUNK / 2 }>(first, seeds))
}

/// A half chunk in a whole one.
#[inline(always)]
fn widen(half: [Vec2; CHUNK / 2]) -> [Vec2; CHUNK] {
    let mut points = [Vec2::ZERO; CHUNK];
    points[..CHUNK / 2].copy_from_slice(&half);
    points
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sobol_2d_chunk_avx2(first: u32, seeds: SobolSeeds) -> [Vec2; CHUNK] {
    sobol_2d_lanes(first, seeds)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sobol_2d_half_chunk_avx2(first: u32, seeds: SobolSeeds) -> [Vec2; CHUNK] {
    widen(sobol_2d_lanes::<{ CHUNK / 2 }>(first, seeds))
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

    #[test]
    fn chunks_equal_single_points() {
        let mut key = 0x0123_4567_89ab_cdefu64;
        for round in 0..2000u32 {
            key = super::super::hash::mix64(key);
            let seeds = SobolSeeds::from_key(key);
            let first = if round < 1000 { round * 8 } else { key as u32 };
            let chunk = sobol_2d_chunk(first, seeds);
            let lanes = sobol_2d_lanes::<CHUNK>(first, seeds);
            let half = sobol_2d_half_chunk(first, seeds);
            let half_lanes = sobol_2d_lanes::<{ CHUNK / 2 }>(first, seeds);
            for lane in 0..CHUNK {
                let single = sobol_2d(first.wrapping_add(lane as u32), seeds);
                assert_eq!(chunk[lane], single, "first {first} lane {lane}");
                assert_eq!(lanes[lane], single);
                if lane < CHUNK / 2 {
                    assert_eq!(half[lane], single, "first {first} lane {lane} (half)");
                    assert_eq!(half_lanes[lane], single);
                } else {
                    assert_eq!(half[lane], Vec2::ZERO);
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
