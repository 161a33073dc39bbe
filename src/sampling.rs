//! Stateless warps from `[0, 1)²` to the domains glint samples: the lens and disk lights (a
//! concentric disk), sphere lights (a cone), glossy lobes (a power-cosine lobe) and rect lights
//! (a spherical rectangle, uniform in solid angle).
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

/// A rectangle as seen from a point, for sampling it uniformly by **solid angle** (Ureña, Fajardo
/// and King 2013, "An Area-Preserving Parametrization for Spherical Rectangles"). Compared with
/// sampling the area, this removes the `cos θ / distance²` variation from the estimate, which is
/// what makes the shadow of a large, close rectangle light smooth at few samples.
///
/// Computed in `f64`: the solid angle is a difference of angles near 2π, which would lose all its
/// digits in `f32` for small or distant rectangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalRectangle {
    origin: [f64; 3],
    axis_x: [f64; 3],
    axis_y: [f64; 3],
    axis_z: [f64; 3],
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    z0: f64,
    b0: f64,
    b1: f64,
    k: f64,
    solid_angle: f64,
}

/// `f64` vector helpers for [`SphericalRectangle`].
fn to_f64(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn normalized(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / dot(a, a).sqrt())
}

impl SphericalRectangle {
    /// The rectangle `corner + s·edge1 + t·edge2` (`s, t ∈ [0, 1]`) seen from `origin`. `None` when
    /// it cannot be sampled this way, and the caller should sample the area instead: edges not
    /// perpendicular (relative |cos| above 10⁻⁴), degenerate, the origin in the rectangle's plane,
    /// or a solid angle that is not a positive number.
    pub fn new(origin: Vec3, corner: Vec3, edge1: Vec3, edge2: Vec3) -> Option<SphericalRectangle> {
        let (edge1, edge2) = (to_f64(edge1), to_f64(edge2));
        let (length1, length2) = (dot(edge1, edge1).sqrt(), dot(edge2, edge2).sqrt());
        if !(length1 > 0.0 && length2 > 0.0) || dot(edge1, edge2).abs() > 1e-4 * length1 * length2 {
            return None;
        }
        let origin = to_f64(origin);
        let axis_x = scale(edge1, 1.0 / length1);
        let axis_y = scale(edge2, 1.0 / length2);
        let mut axis_z = cross(axis_x, axis_y);
        let to_corner = {
            let c = to_f64(corner);
            [c[0] - origin[0], c[1] - origin[1], c[2] - origin[2]]
        };
        let mut z0 = dot(to_corner, axis_z);
        // The parametrisation wants the rectangle on the −z side of the origin.
        if z0 > 0.0 {
            axis_z = scale(axis_z, -1.0);
            z0 = -z0;
        }
        if z0 == 0.0 || z0.is_nan() {
            return None;
        }
        let x0 = dot(to_corner, axis_x);
        let y0 = dot(to_corner, axis_y);
        let (x1, y1) = (x0 + length1, y0 + length2);
        let v00 = [x0, y0, z0];
        let v01 = [x0, y1, z0];
        let v10 = [x1, y0, z0];
        let v11 = [x1, y1, z0];
        // Normals of the planes through the origin and each edge: the sides of the spherical
        // rectangle, whose interior angles g0..g3 sum to 2π plus the solid angle.
        let n0 = normalized(cross(v00, v10));
        let n1 = normalized(cross(v10, v11));
        let n2 = normalized(cross(v11, v01));
        let n3 = normalized(cross(v01, v00));
        let angle = |a: [f64; 3], b: [f64; 3]| (-dot(a, b)).clamp(-1.0, 1.0).acos();
        let (g0, g1, g2, g3) = (angle(n0, n1), angle(n1, n2), angle(n2, n3), angle(n3, n0));
        let k = 2.0 * std::f64::consts::PI - g2 - g3;
        let solid_angle = g0 + g1 - k;
        if !(solid_angle > 0.0 && solid_angle.is_finite()) {
            return None;
        }
        Some(SphericalRectangle {
            origin,
            axis_x,
            axis_y,
            axis_z,
            x0,
            x1,
            y0,
            y1,
            z0,
            b0: n0[2],
            b1: n2[2],
            k,
            solid_angle,
        })
    }

    /// The solid angle the rectangle subtends, in steradians.
    #[inline]
    pub fn solid_angle(&self) -> f32 {
        self.solid_angle as f32
    }

    /// The density of [`SphericalRectangle::sample`]: one over the solid angle, per unit **solid
    /// angle** (of the direction from the origin to the sampled point).
    #[inline]
    pub fn pdf(&self) -> f32 {
        (1.0 / self.solid_angle) as f32
    }

    /// A point on the rectangle whose direction from the origin is uniform in solid angle.
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let (u, v) = (u.x as f64, u.y as f64);
        // The area up to the sampled x is u·S: invert for the azimuthal plane, then for x.
        let area_angle = u * self.solid_angle + self.k;
        let (sin, cos) = area_angle.sin_cos();
        let fu = (cos * self.b0 - self.b1) / sin;
        let cu = ((fu * fu + self.b0 * self.b0).sqrt().recip())
            .copysign(fu)
            .clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).max(0.0).sqrt()).clamp(self.x0, self.x1);
        // Along that line of the rectangle, the projected height is uniform in solid angle.
        let d = (xu * xu + self.z0 * self.z0).sqrt();
        let h0 = self.y0 / (d * d + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d * d + self.y1 * self.y1).sqrt();
        let hv = h0 + v * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-12 {
            hv * d / (1.0 - hv2).sqrt()
        } else {
            self.y1
        };
        let yv = yv.clamp(self.y0, self.y1);
        let point = [
            self.origin[0] + xu * self.axis_x[0] + yv * self.axis_y[0] + self.z0 * self.axis_z[0],
            self.origin[1] + xu * self.axis_x[1] + yv * self.axis_y[1] + self.z0 * self.axis_z[1],
            self.origin[2] + xu * self.axis_x[2] + yv * self.axis_y[2] + self.z0 * self.axis_z[2],
        ];
        Vec3::new(point[0] as f32, point[1] as f32, point[2] as f32)
    }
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

    /// Solid angle of the rectangle `[0, a] × [0, b]` seen from height `h` above its corner.
    fn corner_solid_angle(a: f64, b: f64, h: f64) -> f64 {
        (a * b / (h * (a * a + b * b + h * h).sqrt())).atan()
    }

    #[test]
    fn spherical_rectangle_solid_angle_matches_the_analytic_formula() {
        // Above a corner.
        let r = SphericalRectangle::new(
            Vec3::new(0.0, 0.0, 1.5),
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        )
        .unwrap();
        assert!((r.solid_angle() as f64 / corner_solid_angle(2.0, 1.0, 1.5) - 1.0).abs() < 1e-6);
        // Above the centre (four corner rectangles), seen from below, with the edges swapped.
        let r = SphericalRectangle::new(
            Vec3::new(1.0, 0.5, -0.7),
            Vec3::ZERO,
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        )
        .unwrap();
        let exact = 4.0 * corner_solid_angle(1.0, 0.5, 0.7);
        assert!((r.solid_angle() as f64 / exact - 1.0).abs() < 1e-6);
        assert!((r.pdf() as f64 * exact - 1.0).abs() < 1e-6);
        // Small and far: still accurate thanks to f64.
        let r = SphericalRectangle::new(
            Vec3::new(0.0, 0.0, 1000.0),
            Vec3::ZERO,
            Vec3::new(0.01, 0.0, 0.0),
            Vec3::new(0.0, 0.01, 0.0),
        )
        .unwrap();
        assert!(
            (r.solid_angle() as f64 / corner_solid_angle(0.01, 0.01, 1000.0) - 1.0).abs() < 1e-4
        );
        // Cases that must fall back to area sampling.
        assert!(
            SphericalRectangle::new(Vec3::new(0.5, 0.5, 0.0), Vec3::ZERO, Vec3::X, Vec3::Y)
                .is_none()
        );
        assert!(
            SphericalRectangle::new(Vec3::Z, Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0))
                .is_none()
        );
        assert!(SphericalRectangle::new(Vec3::Z, Vec3::ZERO, Vec3::ZERO, Vec3::Y).is_none());
    }

    /// Splits an oblique, off-axis rectangle into cells; each cell must receive the fraction of
    /// samples equal to its own solid angle over the whole (area sampling would fail this).
    #[test]
    fn spherical_rectangle_samples_are_uniform_in_solid_angle() {
        let origin = Vec3::new(0.3, -0.2, 0.1);
        let corner = Vec3::new(-0.4, 0.3, 0.35);
        let e1 = Vec3::new(1.2, 0.0, 0.9);
        let e2 = Vec3::new(0.0, 0.8, 0.0);
        let rect = SphericalRectangle::new(origin, corner, e1, e2).unwrap();
        let cells = 5;
        let mut probabilities = Vec::new();
        for j in 0..cells {
            for i in 0..cells {
                let sub_corner =
                    corner + e1 * (i as f32 / cells as f32) + e2 * (j as f32 / cells as f32);
                let sub = SphericalRectangle::new(
                    origin,
                    sub_corner,
                    e1 / cells as f32,
                    e2 / cells as f32,
                )
                .unwrap();
                probabilities.push(sub.solid_angle() as f64 / rect.solid_angle() as f64);
            }
        }
        assert!((probabilities.iter().sum::<f64>() - 1.0).abs() < 1e-5);
        let (e1_len2, e2_len2) = (e1.length_squared(), e2.length_squared());
        let mut counts = vec![0u32; cells * cells];
        let mut area_counts = vec![0u32; cells * cells];
        for u in uniform_points(100_000, 8) {
            let p = rect.sample(u);
            let local = p - corner;
            let (s, t) = (local.dot(e1) / e1_len2, local.dot(e2) / e2_len2);
            let normal_offset = local.dot(e1.cross(e2).normalize());
            assert!(
                normal_offset.abs() < 1e-5
                    && (-1e-5..=1.0 + 1e-5).contains(&s)
                    && (-1e-5..=1.0 + 1e-5).contains(&t)
            );
            let cell = |v: f32| ((v * cells as f32) as usize).min(cells - 1);
            counts[cell(t) * cells + cell(s)] += 1;
            area_counts[cell(u.y) * cells + cell(u.x)] += 1;
        }
        let limit = chi2_limit(cells * cells - 1);
        let value = chi2(&counts, &probabilities);
        assert!(value < limit, "chi2 {value} (limit {limit})");
        assert!(
            chi2(&area_counts, &probabilities) > 10.0 * limit,
            "the test cannot tell area sampling apart"
        );
    }
}
