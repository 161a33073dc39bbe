//! Integer hashing and hash-based permutations: the only source of randomness in the sampler.
//!
//! Every sample value is a pure function of integers (scene seed, pixel, sample index,
//! dimension), mixed by the functions here. No state is carried between calls, which is what makes
//! images independent of threads, tile order and crop windows.

/// The largest `f32` below 1.0 (`1 − 2⁻²⁴`): sample values are clamped to it so that no sum or
/// product of strata rounds up to exactly 1.0.
pub(crate) const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// A 64-bit finaliser with full avalanche (the "mix13" variant of SplitMix64's output function,
/// D. Stafford 2011): every input bit flips every output bit with probability ≈ 1/2.
#[inline]
pub(crate) fn mix64(mut x: u64) -> u64 {
    x ^= x >> 30;
    x = x.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Hashes a key together with one more integer: element `value + 1` of the SplitMix64 sequence
/// that starts at `key` (Steele, Lea and Flood 2014), one multiply-xorshift finaliser per call.
/// Keys are themselves outputs of [`mix64`], so the sequences of different keys do not overlap in
/// practice, and nesting (`combine(combine(k, a), b)`) is not symmetric in `a` and `b`.
#[inline]
pub(crate) fn combine(key: u64, value: u64) -> u64 {
    mix64(key.wrapping_add(value.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15)))
}

/// Maps the high 24 bits of `bits` to an `f32` in `[0, 1)`; the result is at most
/// [`ONE_MINUS_EPSILON`] and exactly representable, so it is never rounded up to 1.0.
#[inline]
pub(crate) fn unit_float(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A hash-based permutation of 32-bit integers in which output bit `k` depends only on input bits
/// `0..=k` (every step is an addition, an odd multiplication, or an xor with an even multiple of
/// itself, none of which carries information downwards). Applied to bit-reversed numbers this is a
/// nested uniform (Owen) scramble: Laine and Karras 2011, "Stratified Sampling for Stochastic
/// Transparency", in the improved form of N. Vegdahl 2021, "Building a Better LK Hash", whose
/// constants these are. `seed` should itself be well mixed.
#[inline]
pub(crate) fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Owen scrambling of a 32-bit fixed-point fraction `x` (bit 31 is the first binary digit): each
/// digit is flipped by a pseudo-random function of the digits before it, so the set of points of
/// any elementary interval is mapped onto an elementary interval of the same size. This keeps a
/// (t, m, s)-net a net while randomising it (Burley 2020, "Practical Hash-based Owen Scrambling").
/// (The samplers apply it in pieces, see [`super::sobol::sobol_2d`]; this whole form is the
/// reference the tests compare them with.)
#[cfg(test)]
#[inline]
pub(crate) fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras_permutation(x.reverse_bits(), seed).reverse_bits()
}

/// A 32-bit integer hash with good avalanche (the "lowbias32" constants of C. Wellons' hash
/// prospector), used as the round function of [`permute`].
#[inline]
pub(crate) fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// Feistel rounds of [`permute`] for domains of at most 16 values, whose 1- and 2-bit halves mix
/// slowly (with eight rounds `n = 5` still fails the pair test below, with twelve it passes).
const FEISTEL_ROUNDS_SMALL: u32 = 12;
/// Feistel rounds for larger domains, which pass the pair test with six.
const FEISTEL_ROUNDS_LARGE: u32 = 6;

/// A seeded bijection of `[0, n)` (`n ≥ 1`) whose outputs look independent for different seeds,
/// for shuffling strata.
///
/// The index is split into a high and a low half of the smallest power-of-two range holding `n`
/// values, and Feistel rounds alternately xor one half with a hash of the other: a bijection
/// whatever the hash, and close to a random permutation after a few rounds (Luby and Rackoff
/// 1988). Cycle walking (re-applying the map until the value falls below `n`, fewer than two steps
/// on average) keeps it a bijection of `[0, n)`. A final seeded rotation modulo `n` makes the image
/// of any single index exactly uniform over the seeds, which is what keeps a grid with more cells
/// than samples unbiased; the Feistel part decorrelates pairs (tested below).
#[inline]
pub(crate) fn permute(index: u32, n: u32, seed: u32) -> u32 {
    debug_assert!(index < n);
    if n <= 1 {
        return 0;
    }
    let bits = 32 - (n - 1).leading_zeros();
    let low_bits = bits / 2;
    let low_mask = (1u32 << low_bits) - 1;
    let high_mask = if bits - low_bits == 32 {
        u32::MAX
    } else {
        (1u32 << (bits - low_bits)) - 1
    };
    // Round keys only need to differ; the round function's avalanche makes them independent.
    let base_key = hash32(seed);
    let round_key = |round: u32| base_key.wrapping_add(round.wrapping_mul(0x9e37_79b9));
    let rounds = if bits <= 4 {
        FEISTEL_ROUNDS_SMALL
    } else {
        FEISTEL_ROUNDS_LARGE
    };
    let mut x = index;
    loop {
        let mut low = x & low_mask;
        let mut high = x >> low_bits;
        for round in (0..rounds).step_by(2) {
            high ^= hash32(low ^ round_key(round)) & high_mask;
            low ^= hash32(high ^ round_key(round + 1)) & low_mask;
        }
        x = (high << low_bits) | low;
        if x < n {
            break;
        }
    }
    // A uniform rotation in [0, n) by multiply-shift (bias below n/2³², negligible).
    let rotation = ((hash32(base_key ^ 0x5bd1_e995) as u64 * n as u64) >> 32) as u32;
    let rotated = x + rotation;
    if rotated >= n {
        rotated - n
    } else {
        rotated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_float_stays_below_one() {
        assert_eq!(unit_float(u32::MAX), ONE_MINUS_EPSILON);
        assert_eq!(unit_float(0), 0.0);
        assert_eq!(unit_float(1 << 31), 0.5);
    }

    #[test]
    fn permute_is_a_bijection_for_awkward_sizes() {
        for n in [1u32, 2, 3, 5, 7, 8, 12, 17, 63, 64, 100, 1000] {
            for seed in [0u32, 1, 0xdead_beef, 12345] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute(i, n, seed);
                    assert!(p < n);
                    assert!(!seen[p as usize], "n = {n}: {p} twice");
                    seen[p as usize] = true;
                }
            }
        }
    }

    /// Upper 0.1% quantile of chi-square with `df` degrees of freedom (Wilson–Hilferty).
    fn chi2_quantile_999(df: f64) -> f64 {
        let z = 3.09;
        df * (1.0 - 2.0 / (9.0 * df) + z * (2.0 / (9.0 * df)).sqrt()).powi(3)
    }

    /// Where one element goes, and which pair two neighbours become, must be uniform over the seeds;
    /// a structured permutation (e.g. an affine map, which keeps parity) fails the pair test badly.
    #[test]
    fn permute_looks_random_over_seeds() {
        for n in [2u32, 3, 5, 8, 13, 16, 17, 40, 64, 100] {
            let trials = 400 * n * (n - 1);
            let mut position = vec![0u32; n as usize];
            let mut pair = vec![0u32; (n * n) as usize];
            for t in 0..trials {
                let seed = (mix64(t as u64) >> 32) as u32;
                let (a, b) = (permute(0, n, seed), permute(1, n, seed));
                position[a as usize] += 1;
                pair[(a * n + b) as usize] += 1;
            }
            let expected = trials as f64 / n as f64;
            let chi2: f64 = position
                .iter()
                .map(|&c| (c as f64 - expected).powi(2) / expected)
                .sum();
            assert!(
                chi2 < chi2_quantile_999((n - 1) as f64),
                "n = {n}: position chi2 {chi2}"
            );
            let expected_pair = trials as f64 / (n * (n - 1)) as f64;
            let mut chi2_pair = 0.0;
            for a in 0..n {
                for b in 0..n {
                    let c = pair[(a * n + b) as usize] as f64;
                    if a == b {
                        assert_eq!(c, 0.0);
                    } else {
                        chi2_pair += (c - expected_pair).powi(2) / expected_pair;
                    }
                }
            }
            let df = (n * (n - 1) - 1) as f64;
            assert!(
                chi2_pair < chi2_quantile_999(df),
                "n = {n}: pair chi2 {chi2_pair}"
            );
        }
    }

    /// The defining property of an Owen scramble: the first k digits of the output depend only on
    /// the first k digits of the input, and the map is a bijection on them.
    #[test]
    fn owen_scramble_maps_elementary_intervals_to_elementary_intervals() {
        for seed in [1u32, 0x1234_5678, 0xffff_fff1] {
            for k in 1..=8u32 {
                let mut seen = vec![false; 1 << k];
                for prefix in 0..(1u32 << k) {
                    let low_bits = 0x0f0f_0f0f & (u32::MAX >> k);
                    let a = owen_scramble(prefix << (32 - k), seed) >> (32 - k);
                    let b = owen_scramble((prefix << (32 - k)) | low_bits, seed) >> (32 - k);
                    assert_eq!(a, b, "digits below {k} leak upwards");
                    assert!(!seen[a as usize]);
                    seen[a as usize] = true;
                }
            }
        }
    }
}
