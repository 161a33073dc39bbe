//! Stateless warps from `[0, 1)²` to disks, directions, triangles and rectangles, each with its
//! probability density.
//!
//! Every `sample_*` function maps a uniform point `u` (from the [`crate::sampler`]) to a point of a
//! domain, and the matching `*_pdf` function gives the density of the result with respect to the
//! measure stated in its documentation: **area** (per unit area of the shape) or **solid angle**
//! (per steradian). The warps are continuous and, where possible, low in distortion, so that
//! stratified or low-discrepancy input stays well distributed in the domain. Directions are in a
//! local frame with `+z` as the axis (the normal, the cone axis or the lobe axis); use
//! [`crate::math::Frame`] to bring them to world space.
//!
//! To turn an area density into a solid-angle density seen from a point, use
//! [`area_to_solid_angle_pdf`].

use crate::math::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `1/π`.
const INV_PI: f32 = 1.0 / PI;
/// `1/(2π)`.
const INV_TWO_PI: f32 = 0.5 / PI;
/// `1/(4π)`.
const INV_FOUR_PI: f32 = 0.25 / PI;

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
/// Density: [`uniform_disk_pdf`] = `1/π` per unit **area** of the unit disk (scale by `1/r²` for
/// a disk of radius `r`).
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

/// Density of [`sample_uniform_disk_concentric`]: `1/π` per unit **area** of the unit disk.
#[inline]
pub fn uniform_disk_pdf() -> f32 {
    INV_PI
}

/// A uniform direction on the unit sphere (`z = 1 − 2u.x`, Archimedes' hat-box theorem).
///
/// Density: [`uniform_sphere_pdf`] = `1/(4π)` per unit **solid angle**.
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    direction_from_one_minus_cos(2.0 * u.x, u.y)
}

/// Density of [`sample_uniform_sphere`]: `1/(4π)` per unit **solid angle**.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_FOUR_PI
}

/// A uniform direction on the hemisphere `z > 0`.
///
/// Density: [`uniform_hemisphere_pdf`] = `1/(2π)` per unit **solid angle**.
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    direction_from_one_minus_cos(u.x, u.y)
}

/// Density of [`sample_uniform_hemisphere`]: `1/(2π)` per unit **solid angle** (for `z > 0`).
#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    INV_TWO_PI
}

/// A cosine-weighted direction on the hemisphere `z ≥ 0` (Malley's method: a concentric disk
/// point lifted to the hemisphere). Ideal for Lambertian reflection: `f·cos θ / pdf` is constant.
///
/// Density: [`cosine_hemisphere_pdf`] = `cos θ / π` per unit **solid angle**.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let disk = sample_uniform_disk_concentric(u);
    let z = (1.0 - disk.length_squared()).max(0.0).sqrt();
    Vec3::new(disk.x, disk.y, z)
}

/// Density of [`sample_cosine_hemisphere`]: `cos θ / π` per unit **solid angle**, 0 below the
/// horizon.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

/// A uniform direction in the cone of half-angle `θ_max` around `+z` (`cos_theta_max` in
/// `[-1, 1)`), e.g. the cone a sphere light of radius `r` fills as seen from distance `d`:
/// `sin² θ_max = r²/d²`.
///
/// Density: [`uniform_cone_pdf`] = `1/(2π(1 − cos θ_max))` per unit **solid angle** inside the cone.
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    direction_from_one_minus_cos(u.x * (1.0 - cos_theta_max), u.y)
}

/// Density of [`sample_uniform_cone`]: `1/(2π(1 − cos θ_max))` per unit **solid angle**, i.e.
/// one over the cone's solid angle.
#[inline]
pub fn uniform_cone_pdf(cos_theta_max: f32) -> f32 {
    INV_TWO_PI / (1.0 - cos_theta_max)
}

/// `1 − cos θ` of a cone given `sin² θ` (`θ ≤ 90°`) without the cancellation of `1 − √(1 − s)`,
/// for small, distant sphere lights: `1 − cos θ = s / (1 + √(1 − s))`.
#[inline]
pub fn one_minus_cos_from_sin_squared(sin_squared: f32) -> f32 {
    let sin_squared = sin_squared.clamp(0.0, 1.0);
    sin_squared / (1.0 + (1.0 - sin_squared).sqrt())
}

/// Uniform barycentric coordinates `(b0, b1, b2)` (non-negative, summing to 1) on a triangle, by
/// Heitz's low-distortion square-to-triangle map (2019, "A Low-Distortion Map Between Triangle and
/// Square"): it shears one half of the square onto the triangle and keeps neighbouring strata
/// neighbours, unlike the square-root map. The point is `b0·p0 + b1·p1 + b2·p2`.
///
/// Density: `1/area` per unit **area** of the triangle (see [`triangle_area`]).
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> Vec3 {
    // Both halves of the square map affinely with Jacobian 1/2, the area of the
    // barycentric triangle, so the density is uniform.
    let (b0, b1) = if u.y > u.x {
        (0.5 * u.x, u.y - 0.5 * u.x)
    } else {
        (u.x - 0.5 * u.y, 0.5 * u.y)
    };
    Vec3::new(b0, b1, (1.0 - b0 - b1).max(0.0))
}

/// A uniform point on the triangle `p0 p1 p2`; density `1/area` per unit **area**.
#[inline]
pub fn sample_triangle_point(u: Vec2, p0: Vec3, p1: Vec3, p2: Vec3) -> Vec3 {
    let b = sample_uniform_triangle(u);
    p0 * b.x + p1 * b.y + p2 * b.z
}

/// The area of triangle `p0 p1 p2`, the reciprocal of the uniform density on it.
#[inline]
pub fn triangle_area(p0: Vec3, p1: Vec3, p2: Vec3) -> f32 {
    0.5 * (p1 - p0).cross(p2 - p0).length()
}

/// A uniform point `corner + u.x·edge1 + u.y·edge2` on a parallelogram (a rectangle when the
/// edges are perpendicular).
///
/// Density: [`parallelogram_pdf`] = `1/|edge1 × edge2|` per unit **area**.
#[inline]
pub fn sample_parallelogram(u: Vec2, corner: Vec3, edge1: Vec3, edge2: Vec3) -> Vec3 {
    corner + edge1 * u.x + edge2 * u.y
}

/// Density of [`sample_parallelogram`]: `1/|edge1 × edge2|` per unit **area**.
#[inline]
pub fn parallelogram_pdf(edge1: Vec3, edge2: Vec3) -> f32 {
    1.0 / edge1.cross(edge2).length()
}

/// Converts a density per unit area at a point on a surface into a density per unit solid angle
/// as seen from another point: `pdf_area · distance² / |cos θ_surface|` (θ between the surface
/// normal and the line of sight). Infinite when the surface is seen edge-on.
#[inline]
pub fn area_to_solid_angle_pdf(pdf_area: f32, distance_squared: f32, cos_at_surface: f32) -> f32 {
    pdf_area * distance_squared / cos_at_surface.abs()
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
/// alternative [`sample_von_mises_fisher`] (the same Gaussian near the axis, `κ = 1/gloss²`) it has
/// the advantage of never straying more than 90° from the mirror or refracted direction, so at
/// most half of the rays need the integrator's below-the-surface handling (only at grazing
/// incidence) and no ray goes back against the ideal direction. GGX-like microfacet lobes would be
/// more physical, but they need a microfacet BSDF with shadowing terms that the lecture's
/// `km·reflected` model does not have.
///
/// Density: [`power_cosine_pdf`] = `(n + 1)/(2π) · cos^n θ` per unit **solid angle**.
#[inline]
pub fn sample_power_cosine(u: Vec2, exponent: f32) -> Vec3 {
    // ξ = 1 − u.x lies in (0, 1], so its logarithm is finite.
    let log_xi = (-u.x).ln_1p();
    let one_minus_cos = -(log_xi / (exponent + 1.0)).exp_m1();
    direction_from_one_minus_cos(one_minus_cos, u.y)
}

/// Density of [`sample_power_cosine`]: `(n + 1)/(2π) · cos^n θ` per unit **solid angle**, 0 for
/// `cos θ ≤ 0`. For finite exponents (an infinite one is a delta distribution).
#[inline]
pub fn power_cosine_pdf(cos_theta: f32, exponent: f32) -> f32 {
    if cos_theta <= 0.0 {
        return 0.0;
    }
    (exponent + 1.0) * INV_TWO_PI * cos_theta.powf(exponent)
}

/// A direction from the von Mises–Fisher distribution `∝ exp(κ cos θ)` on the whole sphere around
/// `+z`, concentration `kappa ≥ 0` (0 is the uniform sphere, ∞ exactly `+z`): the spherical
/// Gaussian, with angular standard deviation `≈ 1/√κ` per axis for large κ. Sampled by inverting
/// the CDF of `cos θ` in the numerically stable form of Jakob 2012 ("Numerically stable sampling
/// of the von Mises–Fisher distribution on S²"): `1 − cos θ = −ln(1 + u·(e^(−2κ) − 1))/κ`.
///
/// Density: [`von_mises_fisher_pdf`] = `κ/(2π(1 − e^(−2κ))) · e^(κ(cos θ − 1))` per unit
/// **solid angle**.
#[inline]
pub fn sample_von_mises_fisher(u: Vec2, kappa: f32) -> Vec3 {
    let one_minus_cos = if kappa > 0.0 {
        -(u.x * (-2.0 * kappa).exp_m1()).ln_1p() / kappa
    } else {
        2.0 * u.x
    };
    direction_from_one_minus_cos(one_minus_cos, u.y)
}

/// Density of [`sample_von_mises_fisher`]: `κ/(2π(1 − e^(−2κ))) · e^(κ(cos θ − 1))` per unit
/// **solid angle** (`1/(4π)` for κ = 0). For finite κ.
#[inline]
pub fn von_mises_fisher_pdf(cos_theta: f32, kappa: f32) -> f32 {
    if kappa <= 0.0 {
        return INV_FOUR_PI;
    }
    kappa * INV_TWO_PI / -(-2.0 * kappa).exp_m1() * (kappa * (cos_theta - 1.0)).exp()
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
    fn uniform_sphere_and_hemisphere() {
        check_direction_warp(
            "sphere",
            &sample_uniform_sphere,
            &|_| uniform_sphere_pdf() as f64,
            &|z| 1.0 + z,
            -1.0,
        );
        check_direction_warp(
            "hemisphere",
            &sample_uniform_hemisphere,
            &|_| uniform_hemisphere_pdf() as f64,
            &|z| z,
            0.0,
        );
    }

    #[test]
    fn cosine_hemisphere_needs_its_cosine() {
        check_direction_warp(
            "cosine",
            &sample_cosine_hemisphere,
            &|z| cosine_hemisphere_pdf(z as f32) as f64,
            &|_| 1.0,
            0.0,
        );
    }

    #[test]
    fn uniform_cone_fills_its_cone() {
        for cos_max in [0.9f32, 0.2, -0.5] {
            check_direction_warp(
                "cone",
                &|u| sample_uniform_cone(u, cos_max),
                &|_| uniform_cone_pdf(cos_max) as f64,
                &|z| z - cos_max as f64 + 0.1,
                cos_max as f64,
            );
        }
        // The stable 1 − cos for a sphere light seen from far away.
        let sin2 = 1e-8f32;
        let exact = 1.0 - (1.0 - 1e-8f64).sqrt();
        assert!((one_minus_cos_from_sin_squared(sin2) as f64 / exact - 1.0).abs() < 1e-6);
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
    fn von_mises_fisher_lobes_match_their_pdf() {
        for kappa in [0.0f32, 0.5, 5.0, 100.0] {
            check_direction_warp(
                "von Mises-Fisher",
                &|u| sample_von_mises_fisher(u, kappa),
                &|z| von_mises_fisher_pdf(z as f32, kappa) as f64,
                // A concentration off by half (κ = 0: a linear tilt instead).
                &|z| {
                    if kappa == 0.0 {
                        z + 2.0
                    } else {
                        (1.5 * kappa as f64 * (z - 1.0)).exp()
                    }
                },
                -1.0,
            );
        }
        for u in [Vec2::ZERO, Vec2::splat(0.999_999_9)] {
            for kappa in [1e-30, 1e-3, 1e9, f32::INFINITY] {
                let d = sample_von_mises_fisher(u, kappa);
                assert!(
                    d.is_finite() && (d.length() - 1.0).abs() < 1e-5,
                    "{kappa} {d}"
                );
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
        assert!((uniform_disk_pdf() * PI - 1.0).abs() < 1e-6);
    }

    #[test]
    fn triangle_barycentrics_are_uniform() {
        // Uniform on the triangle: b0 has density 2(1 − b0), and b1/(1 − b0) is uniform given b0.
        let bins = 8;
        let mut counts = vec![0u32; bins * bins];
        for u in uniform_points(100_000, 4) {
            let b = sample_uniform_triangle(u);
            assert!(b.min_element() >= 0.0 && (b.x + b.y + b.z - 1.0).abs() < 1e-6);
            let i = ((b.x * bins as f32) as usize).min(bins - 1);
            let j = ((b.y / (1.0 - b.x) * bins as f32) as usize).min(bins - 1);
            counts[i * bins + j] += 1;
        }
        let probabilities: Vec<f64> = (0..bins * bins)
            .map(|cell| {
                let (a, b) = (
                    (cell / bins) as f64 / bins as f64,
                    (cell / bins + 1) as f64 / bins as f64,
                );
                ((1.0 - a).powi(2) - (1.0 - b).powi(2)) / bins as f64
            })
            .collect();
        let value = chi2(&counts, &probabilities);
        assert!(value < chi2_limit(bins * bins - 1), "chi2 {value}");
        let (p0, p1, p2) = (
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0),
        );
        assert!((triangle_area(p0, p1, p2) - 3.0).abs() < 1e-6);
        let p = sample_triangle_point(Vec2::new(0.3, 0.8), p0, p1, p2);
        assert!(p.x >= 0.0 && p.y >= 0.0 && p.x / 2.0 + p.y / 3.0 <= 1.0 + 1e-6);
    }

    #[test]
    fn parallelogram_points_and_density() {
        let (corner, e1, e2) = (
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 3.0),
        );
        assert!((parallelogram_pdf(e1, e2) - 1.0 / 6.0).abs() < 1e-7);
        let p = sample_parallelogram(Vec2::new(0.25, 0.5), corner, e1, e2);
        assert!((p - Vec3::new(2.0, 2.0, 4.5)).length() < 1e-6);
        // 1/area per m² becomes distance²/cos per steradian.
        assert!((area_to_solid_angle_pdf(0.5, 4.0, -0.5) - 4.0).abs() < 1e-6);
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
