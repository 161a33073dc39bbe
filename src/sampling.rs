//! Stateless warps from `[0, 1)²` to the domains glint samples: the lens and disk lights (a
//! concentric disk), sphere lights (a cone) and glossy lobes (a power-cosine lobe). Rect lights
//! are sampled by area, directly in [`crate::light`] (solid-angle sampling lost at equal time:
//! BENCHMARKS.md, "Rect lights").
//!
//! Every `sample_*` function maps a uniform point `u` (from the [`crate::sampler`]) to a point of a
//! domain; its documentation states the density of the result with respect to **area** (per unit
//! area of the shape) or **solid angle** (per steradian). The warps are continuous and low in
//! distortion, so that stratified or low-discrepancy input stays well distributed in the domain.
//! Directions are in a local frame with `+z` as the axis (the cone axis or the lobe axis); use
//! [`crate::math::Frame`] to bring them to world space.

use crate::math::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `1/(2π)`.
const INV_TWO_PI: f32 = 0.5 / PI;

/// A unit vector around `+z` from `1 − cos θ` (passed instead of `cos θ` so that directions a
/// tiny angle off the axis keep their precision) and `u_phi ∈ [0, 1)` for the azimuth.
#[inline]
fn direction_from_one_minus_cos(one_minus_cos: f32, u_phi: f32) -> Vec3 {
    let one_minus_cos = one_minus_cos.clamp(0.0, 2.0);
    let cos_theta = 1.0 - one_minus_cos;
    let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (2.0 * PI * u_phi).sin_cos();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// A uniform point on the unit disk by Shirley and Chiu's concentric map (1997), which sends
/// concentric squares to concentric circles, so strata stay compact.
///
/// Density: `1/π` per unit **area** of the unit disk (`1/(π r²)` for a disk of radius `r`).
#[inline]
pub fn sample_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let offset = 2.0 * u - Vec2::ONE;
    if offset.x == 0.0 && offset.y == 0.0 {
        return Vec2::ZERO;
    }
    let (radius, angle) = if offset.x.abs() > offset.y.abs() {
        (offset.x, FRAC_PI_4 * (offset.y / offset.x))
    } else {
        (offset.y, FRAC_PI_2 - FRAC_PI_4 * (offset.x / offset.y))
    };
    let (sin, cos) = angle.sin_cos();
    Vec2::new(radius * cos, radius * sin)
}

/// A uniform direction in the cone of half-angle `θ_max` around `+z`, given `1 − cos θ_max` in
/// `(0, 2]` rather than the cosine, so that narrow cones keep their width in `f32`: e.g. the cone
/// a sphere light of radius `r` fills as seen from distance `d`, `sin² θ_max = r²/d²`, whose
/// `1 − cos θ_max` comes from [`one_minus_cos_from_sin_squared`].
///
/// Density: [`uniform_cone_pdf`] = `1/(2π(1 − cos θ_max))` per unit **solid angle** inside the cone.
#[inline]
pub fn sample_uniform_cone(u: Vec2, one_minus_cos_theta_max: f32) -> Vec3 {
    direction_from_one_minus_cos(u.x * one_minus_cos_theta_max, u.y)
}

/// Density of [`sample_uniform_cone`]: `1/(2π(1 − cos θ_max))` per unit **solid angle**, one over
/// the cone's solid angle, from `1 − cos θ_max`.
#[inline]
pub fn uniform_cone_pdf(one_minus_cos_theta_max: f32) -> f32 {
    INV_TWO_PI / one_minus_cos_theta_max
}

/// `1 − cos θ` of a cone given `sin² θ` (`θ ≤ 90°`) without the cancellation of `1 − √(1 − s)`,
/// for small, distant sphere lights: `1 − cos θ = s / (1 + √(1 − s))`.
#[inline]
pub fn one_minus_cos_from_sin_squared(sin_squared: f32) -> f32 {
    let sin_squared = sin_squared.clamp(0.0, 1.0);
    sin_squared / (1.0 + (1.0 - sin_squared).sqrt())
}

/// A direction from the power-cosine (Phong) lobe `∝ cos^n θ` around `+z`, `n = exponent ≥ 0`
/// (`n = 0` is the uniform hemisphere, `n = 1` the cosine lobe, `n = ∞` exactly `+z`). Inverting
/// the CDF gives `cos θ = ξ^(1/(n+1))`; `1 − cos θ` is computed as `−expm1(ln ξ / (n+1))` so
/// that very sharp lobes (n ≈ 10⁸) still spread instead of collapsing onto the axis.
///
/// # Glossy reflection and refraction
/// This is the lobe used for `gloss`, with `n = `[`crate::optics::gloss_exponent`]`(gloss) = 2/gloss² − 2`.
/// Near the axis `cos^n θ ≈ exp(−n θ²/2)`, a Gaussian with `E[θ²] ≈ 2/n`, so `gloss` reads as the
/// lobe's root-mean-square angle in radians (0.05 ≈ 3°, 0.2 ≈ 11°, 0.5 ≈ 29°);
/// `gloss = 0` is the perfect mirror or clear glass, and `gloss ≥ 1` gives the uniform
/// hemisphere around the mirror direction, so every `gloss ∈ [0, ∞)` is valid. Against the
/// alternative von Mises–Fisher lobe (the same Gaussian near the axis, `κ = 1/gloss²`) it has
/// the advantage of never straying more than 90° from the mirror or refracted direction, so at
/// most half of the rays need the integrator's below-the-surface handling (only at grazing
/// incidence) and no ray goes back against the ideal direction. GGX-like microfacet lobes would be
/// more physical, but they need a microfacet BSDF with shadowing terms that the lecture's
/// `km·reflected` model does not have.
///
/// Density: `(n + 1)/(2π) · cos^n θ` per unit **solid angle** (0 below the horizon).
#[inline]
pub fn sample_power_cosine(u: Vec2, exponent: f32) -> Vec3 {
    // ξ = 1 − u.x lies in (0, 1], so its logarithm is finite.
    let log_xi = (-u.x).ln_1p();
    let one_minus_cos = -(log_xi / (exponent + 1.0)).exp_m1();
    direction_from_one_minus_cos(one_minus_cos, u.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::{Sampler, SamplerKind};

    /// The density of [`sample_power_cosine`], per unit solid angle.
    fn power_cosine_pdf(cos_theta: f32, exponent: f32) -> f32 {
        if cos_theta <= 0.0 {
            return 0.0;
        }
        (exponent + 1.0) * INV_TWO_PI * cos_theta.powf(exponent)
    }

    /// Independent uniform points for statistical tests (a chi-square test assumes independence).
    fn uniform_points(n: u32, seed: u64) -> impl Iterator<Item = Vec2> {
        let sampler = Sampler::new(SamplerKind::Independent, seed, 1);
        (0..n).map(move |i| sampler.pixel_sample(i, 0, 0).next_2d())
    }

    /// Upper 0.1% quantile of chi-square with `df` degrees of freedom (Wilson–Hilferty).
    fn chi2_limit(df: usize) -> f64 {
        let df = df as f64;
        df * (1.0 - 2.0 / (9.0 * df) + 3.09 * (2.0 / (9.0 * df)).sqrt()).powi(3)
    }

    fn chi2(counts: &[u32], probabilities: &[f64]) -> f64 {
        let total: u32 = counts.iter().sum();
        counts
            .iter()
            .zip(probabilities)
            .map(|(&c, &p)| {
                let expected = p * total as f64;
                (c as f64 - expected).powi(2) / expected.max(1e-300)
            })
            .sum()
    }

    /// Composite Simpson integration of `f` over `[a, b]` with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut sum = f(a) + f(b);
        for i in 1..n {
            sum += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    }

    const Z_BINS: usize = 12;
    const PHI_BINS: usize = 6;

    /// Edges in `z = cos θ` of `Z_BINS` bands of equal probability under `pdf` over
    /// `[z_min, 1]`, so that sharp lobes are resolved as well as broad ones.
    fn equal_probability_edges(pdf: &dyn Fn(f64) -> f64, z_min: f64) -> Vec<f64> {
        let steps = 400_000;
        let h = (1.0 - z_min) / steps as f64;
        let mut cdf = Vec::with_capacity(steps + 1);
        cdf.push(0.0);
        for i in 0..steps {
            let z = z_min + i as f64 * h;
            cdf.push(cdf[i] + 0.5 * h * (pdf(z) + pdf(z + h)));
        }
        let total = cdf[steps];
        let mut edges = vec![z_min];
        for k in 1..Z_BINS {
            let target = total * k as f64 / Z_BINS as f64;
            let i = cdf.partition_point(|&c| c < target).clamp(1, steps);
            let fraction = (target - cdf[i - 1]) / (cdf[i] - cdf[i - 1]).max(1e-300);
            edges.push(z_min + (i as f64 - 1.0 + fraction) * h);
        }
        edges.push(1.0);
        edges
    }

    /// Bin probabilities of a density `pdf(cos θ)` (normalised here) for bands `edges` × equal φ
    /// sectors.
    fn bin_probabilities(pdf: &dyn Fn(f64) -> f64, edges: &[f64]) -> Vec<f64> {
        let bands: Vec<f64> = edges
            .windows(2)
            .map(|e| simpson(pdf, e[0], e[1], 4000))
            .collect();
        let total: f64 = bands.iter().sum();
        bands
            .iter()
            .flat_map(|&b| std::iter::repeat_n(b / total / PHI_BINS as f64, PHI_BINS))
            .collect()
    }

    /// Histogram of directions from `warp` over the bins of `edges` × φ sectors, checking that
    /// each is a unit vector in the band `z ≥ edges[0]`.
    fn direction_histogram(warp: &dyn Fn(Vec2) -> Vec3, edges: &[f64]) -> Vec<u32> {
        let mut counts = vec![0u32; Z_BINS * PHI_BINS];
        for u in uniform_points(120_000, 99) {
            let d = warp(u);
            assert!((d.length() - 1.0).abs() < 1e-5, "not unit: {d}");
            assert!(d.z as f64 >= edges[0] - 1e-6, "outside the domain: {d}");
            let z_bin = edges[1..Z_BINS].partition_point(|&e| e <= d.z as f64);
            let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI);
            let phi_bin = ((phi / (2.0 * PI) * PHI_BINS as f32) as usize).min(PHI_BINS - 1);
            counts[z_bin * PHI_BINS + phi_bin] += 1;
        }
        counts
    }

    /// `∫ pdf dω` over the band `z_min ≤ cos θ ≤ 1`.
    fn total_probability(pdf: &dyn Fn(f64) -> f64, z_min: f64) -> f64 {
        simpson(pdf, z_min, 1.0, 200_000) * 2.0 * std::f64::consts::PI
    }

    /// Checks a direction warp: unit vectors in the domain, a pdf integrating to 1, a histogram
    /// that matches the pdf, and one that does not match a wrong pdf (the test has teeth).
    fn check_direction_warp(
        name: &str,
        warp: &dyn Fn(Vec2) -> Vec3,
        pdf: &dyn Fn(f64) -> f64,
        wrong_pdf: &dyn Fn(f64) -> f64,
        z_min: f64,
    ) {
        let total = total_probability(pdf, z_min);
        assert!(
            (total - 1.0).abs() < 1e-4,
            "{name}: pdf integrates to {total}"
        );
        let edges = equal_probability_edges(pdf, z_min);
        let counts = direction_histogram(warp, &edges);
        let limit = chi2_limit(Z_BINS * PHI_BINS - 1);
        let good = chi2(&counts, &bin_probabilities(pdf, &edges));
        assert!(
            good < limit,
            "{name}: chi2 {good} against its own pdf (limit {limit})"
        );
        let wrong = chi2(&counts, &bin_probabilities(wrong_pdf, &edges));
        assert!(
            wrong > 10.0 * limit,
            "{name}: chi2 {wrong} against a wrong pdf is too small"
        );
    }

    #[test]
    fn uniform_cone_fills_its_cone() {
        for cos_max in [0.9f32, 0.2, -0.5] {
            check_direction_warp(
                "cone",
                &|u| sample_uniform_cone(u, 1.0 - cos_max),
                &|_| uniform_cone_pdf(1.0 - cos_max) as f64,
                &|z| z - cos_max as f64 + 0.1,
                cos_max as f64,
            );
        }
        // The stable 1 − cos for a sphere light seen from far away.
        let sin2 = 1e-8f32;
        let exact = 1.0 - (1.0 - 1e-8f64).sqrt();
        assert!((one_minus_cos_from_sin_squared(sin2) as f64 / exact - 1.0).abs() < 1e-6);
        // and its cone keeps its width: θ ≈ 1e-4, where cos θ alone would round to 1
        let d = sample_uniform_cone(Vec2::new(0.999, 0.25), one_minus_cos_from_sin_squared(sin2));
        let theta = (d.x * d.x + d.y * d.y).sqrt();
        assert!(
            (theta / (0.999f32.sqrt() * 1e-4) - 1.0).abs() < 1e-3,
            "{theta}"
        );
    }

    #[test]
    fn power_cosine_lobes_match_their_pdf() {
        for exponent in [0.0f32, 1.0, 10.0, 200.0] {
            check_direction_warp(
                "power cosine",
                &|u| sample_power_cosine(u, exponent),
                &|z| power_cosine_pdf(z as f32, exponent) as f64,
                // The classic slip, an exponent off by one (for sharp lobes, where one makes no
                // visible difference, a 30% error instead).
                &|z| {
                    z.max(0.0)
                        .powf((exponent as f64 + 1.0).max(1.3 * exponent as f64))
                },
                0.0,
            );
        }
    }

    #[test]
    fn power_cosine_keeps_tiny_spreads_and_limits() {
        // n = 1e8: a spread of ~1e-4 rad must survive f32 (cos θ alone would round to 1).
        let exponent = 1e8;
        let mut sum_theta_squared = 0.0f64;
        let n = 20_000;
        for u in uniform_points(n, 5) {
            let d = sample_power_cosine(u, exponent);
            let sin_theta = (d.x * d.x + d.y * d.y).sqrt() as f64;
            sum_theta_squared += sin_theta * sin_theta;
        }
        // E[θ²] = 2/n for the Gaussian limit: 2e-8.
        let mean = sum_theta_squared / n as f64;
        assert!((mean / 2e-8 - 1.0).abs() < 0.05, "E[θ²] = {mean}");
        assert_eq!(
            sample_power_cosine(Vec2::new(0.7, 0.3), f32::INFINITY),
            Vec3::Z
        );
        // Extreme inputs stay finite and unit length.
        for u in [Vec2::ZERO, Vec2::splat(0.999_999_9)] {
            for exponent in [0.0, 1e-6, 1e12] {
                let d = sample_power_cosine(u, exponent);
                assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0);
            }
        }
    }

    #[test]
    fn concentric_disk_is_uniform_in_area() {
        // Under a uniform disk density, r² and φ are independent and uniform: equal-probability bins.
        let bins = 8;
        let mut counts = vec![0u32; bins * bins];
        let mut wrong_counts = vec![0u32; bins * bins];
        for u in uniform_points(100_000, 3) {
            let p = sample_uniform_disk_concentric(u);
            let r2 = p.length_squared();
            assert!(r2 <= 1.0 + 1e-6);
            let phi = p.y.atan2(p.x).rem_euclid(2.0 * PI);
            let phi_bin = ((phi / (2.0 * PI) * bins as f32) as usize).min(bins - 1);
            counts[((r2 * bins as f32) as usize).min(bins - 1) * bins + phi_bin] += 1;
            // Binning by r instead of r² amounts to testing against the wrong density 1/(2πr).
            wrong_counts[((r2.sqrt() * bins as f32) as usize).min(bins - 1) * bins + phi_bin] += 1;
        }
        let equal = vec![1.0 / (bins * bins) as f64; bins * bins];
        let limit = chi2_limit(bins * bins - 1);
        assert!(chi2(&counts, &equal) < limit);
        assert!(chi2(&wrong_counts, &equal) > 10.0 * limit);
        assert_eq!(sample_uniform_disk_concentric(Vec2::splat(0.5)), Vec2::ZERO);
    }
}
