//! The environment light: radiance arriving from infinitely far away in every direction the scene
//! leaves open, as a constant colour or an equirectangular (latitude–longitude) image; its lookup
//! (the background of every ray that leaves the scene) and its sampling for shadow rays.
//!
//! Conventions, stated once (also in `docs/scene-format.md`):
//! - `+Y` is up. The image's top row is the zenith (`+Y`), its bottom row the nadir, its middle
//!   row the horizon: row coordinate `v = θ/π` with `θ` the angle from `+Y`;
//! - the column coordinate is `u = ½ + φ/(2π)` with `φ = atan2(x, −z)`: the image's centre
//!   (`u = ½`) faces `−Z` (the way the default camera looks), `u = ¾` faces `+X`, `u = ¼` faces
//!   `−X`, and the left and right edges meet at `+Z`;
//! - `rotate` (degrees) turns the environment about `+Y`, counter-clockwise seen from above (the
//!   right-hand rule): with `rotate = 90` the image's centre faces `−X`;
//! - a lookup returns the texel the direction falls in (no filtering), so that the radiance is
//!   exactly the piecewise-constant function the importance sampling is built for: the estimator
//!   stays unbiased however small and bright a texel is.
//!
//! Sampling: an image is importance-sampled by luminance with a piecewise-constant 2-D
//! distribution over its texels, weighted by `sin θ` (the Jacobian `dω = 2π² sin θ du dv` of the
//! lat-long map): a marginal distribution over rows and a conditional one per row, built once
//! when the scene is built; the pdf returned is per unit solid angle. A constant environment is
//! sampled over the cosine-weighted hemisphere about the shading normal.

use std::f32::consts::PI;
use std::sync::Arc;

use crate::color::Color;
use crate::math::{Vec2, Vec3};
use crate::texture::ImageTexture;

/// Where the environment's radiance comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentSource {
    /// The same radiance in every direction.
    Constant(Color),
    /// An equirectangular image (linear RGB radiance).
    Image(Arc<ImageTexture>),
}

/// An environment light, ready to be looked up and sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    source: EnvironmentSource,
    intensity: f32,
    rotate_degrees: f32,
    samples: u32,
    /// `(cos, sin)` of the rotation.
    cos_sin: Vec2,
    /// Linear RGB of each texel times `intensity`, row-major, top row first (images only).
    texels: Vec<Color>,
    width: u32,
    height: u32,
    distribution: Option<Distribution2D>,
}

/// A direction drawn from the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentSample {
    /// Unit direction towards the environment.
    pub wi: Vec3,
    /// Radiance arriving from `wi`.
    pub radiance: Color,
    /// Probability density of `wi` per unit solid angle.
    pub pdf: f32,
}

impl Environment {
    /// An environment of `source` radiance scaled by `intensity`, turned by `rotate_degrees`
    /// about `+Y`, sending `samples` shadow rays per shading point.
    pub fn new(
        source: EnvironmentSource,
        intensity: f32,
        rotate_degrees: f32,
        samples: u32,
    ) -> Self {
        let (sin, cos) = rotate_degrees.to_radians().sin_cos();
        let (texels, width, height) = match &source {
            EnvironmentSource::Constant(_) => (Vec::new(), 0, 0),
            EnvironmentSource::Image(image) => {
                let (w, h) = (image.width(), image.height());
                let mut texels = Vec::with_capacity(w as usize * h as usize);
                for j in 0..h {
                    for i in 0..w {
                        let [r, g, b, _] = image.texel_linear(i, j);
                        texels.push(Color::new(r, g, b) * intensity);
                    }
                }
                (texels, w, h)
            }
        };
        let distribution = if texels.is_empty() {
            None
        } else {
            Distribution2D::new(&texels, width, height)
        };
        Environment {
            source,
            intensity,
            rotate_degrees,
            samples,
            cos_sin: Vec2::new(cos, sin),
            texels,
            width,
            height,
            distribution,
        }
    }

    /// The source of the radiance.
    pub fn source(&self) -> &EnvironmentSource {
        &self.source
    }

    /// The radiance scale.
    pub fn intensity(&self) -> f32 {
        self.intensity
    }

    /// The rotation about `+Y` in degrees.
    pub fn rotate_degrees(&self) -> f32 {
        self.rotate_degrees
    }

    /// Shadow rays per shading point (camera-ray hits; deeper hits send one).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Bytes held (texels and distribution), for memory budgets.
    pub fn memory_bytes(&self) -> usize {
        let image = match &self.source {
            EnvironmentSource::Image(image) => image.memory_bytes(),
            EnvironmentSource::Constant(_) => 0,
        };
        image
            + self.texels.len() * std::mem::size_of::<Color>()
            + self.distribution.as_ref().map_or(0, |d| d.memory_bytes())
    }

    /// Feeds everything that determines the environment's radiance and sampling to `feed`.
    pub fn hash_content(&self, feed: &mut dyn FnMut(&[u8])) {
        match &self.source {
            EnvironmentSource::Constant(c) => {
                feed(&[0]);
                for v in c.to_array() {
                    feed(&v.to_bits().to_le_bytes());
                }
            }
            EnvironmentSource::Image(image) => {
                feed(&[1]);
                image.hash_content(feed);
            }
        }
        feed(&self.intensity.to_bits().to_le_bytes());
        feed(&self.rotate_degrees.to_bits().to_le_bytes());
        feed(&self.samples.to_le_bytes());
    }

    /// World direction → the environment's own frame (undoing `rotate`).
    #[inline]
    fn to_local(&self, d: Vec3) -> Vec3 {
        let (c, s) = (self.cos_sin.x, self.cos_sin.y);
        // R_y(−α)
        Vec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z)
    }

    /// The environment's frame → world (applying `rotate`).
    #[inline]
    fn to_world(&self, d: Vec3) -> Vec3 {
        let (c, s) = (self.cos_sin.x, self.cos_sin.y);
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// Radiance arriving from unit direction `d` (the background of rays leaving the scene).
    #[inline]
    pub fn radiance(&self, d: Vec3) -> Color {
        match &self.source {
            EnvironmentSource::Constant(c) => *c * self.intensity,
            EnvironmentSource::Image(_) => {
                let uv = direction_to_uv(self.to_local(d));
                self.texels[self.texel_index(uv)]
            }
        }
    }

    #[inline]
    fn texel_index(&self, uv: Vec2) -> usize {
        let i = ((uv.x * self.width as f32) as u32).min(self.width - 1);
        let j = ((uv.y * self.height as f32) as u32).min(self.height - 1);
        j as usize * self.width as usize + i as usize
    }

    /// Draws a direction for a shading point with unit normal `n` from the stateless 2-D sample
    /// `u ∈ [0, 1)²`: by luminance for an image, over the cosine hemisphere about `n` for a
    /// constant. `None` when the environment is black.
    #[inline]
    pub fn sample(&self, n: Vec3, u: Vec2) -> Option<EnvironmentSample> {
        match &self.distribution {
            None => {
                let radiance = self.radiance(n);
                if radiance == Color::ZERO {
                    return None;
                }
                let (wi, pdf) = cosine_hemisphere(n, u);
                (pdf > 0.0).then_some(EnvironmentSample { wi, radiance, pdf })
            }
            Some(dist) => {
                let (uv, pdf_uv, index) = dist.sample(u);
                let theta = uv.y * PI;
                let sin_theta = theta.sin();
                if sin_theta <= 0.0 || pdf_uv <= 0.0 {
                    return None;
                }
                let wi = self.to_world(uv_to_direction(uv));
                Some(EnvironmentSample {
                    wi,
                    radiance: self.texels[index],
                    pdf: pdf_uv / (2.0 * PI * PI * sin_theta),
                })
            }
        }
    }

    /// The density per unit solid angle with which [`Environment::sample`] draws the unit
    /// direction `wi` at a point with normal `n`.
    pub fn pdf(&self, n: Vec3, wi: Vec3) -> f32 {
        match &self.distribution {
            None => (n.dot(wi).max(0.0)) / PI,
            Some(dist) => {
                let local = self.to_local(wi);
                let uv = direction_to_uv(local);
                let sin_theta = (1.0 - local.y * local.y).max(0.0).sqrt();
                if sin_theta <= 0.0 {
                    return 0.0;
                }
                dist.pdf(self.texel_index(uv)) / (2.0 * PI * PI * sin_theta)
            }
        }
    }
}

/// Unit direction (environment frame) → lat-long coordinates in `[0, 1]²`.
#[inline]
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.x.atan2(-d.z);
    Vec2::new(0.5 + phi / (2.0 * PI), theta / PI)
}

/// Lat-long coordinates → unit direction (environment frame); the inverse of
/// [`direction_to_uv`].
#[inline]
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let theta = uv.y * PI;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p)
}

/// A cosine-distributed direction about unit `n` and its pdf `cos θ / π`.
#[inline]
pub fn cosine_hemisphere(n: Vec3, u: Vec2) -> (Vec3, f32) {
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let (x, y) = (r * phi.cos(), r * phi.sin());
    let z = (1.0 - u.x).max(0.0).sqrt();
    let (t, b) = n.any_orthonormal_pair();
    let wi = (t * x + b * y + n * z).normalize();
    (wi, z / PI)
}

/// A piecewise-constant distribution over a `width × height` grid: the marginal over rows and
/// the conditional over each row's columns, as cumulative sums.
#[derive(Clone, Debug, PartialEq)]
struct Distribution2D {
    width: u32,
    height: u32,
    /// `height + 1` entries, from 0 to 1.
    marginal_cdf: Vec<f32>,
    /// `height × (width + 1)` entries, each row from 0 to 1.
    conditional_cdf: Vec<f32>,
    /// Probability of each cell (row-major), summing to 1.
    probability: Vec<f32>,
}

impl Distribution2D {
    /// Weights `luminance × sin θ` of each texel; `None` when all are zero.
    fn new(texels: &[Color], width: u32, height: u32) -> Option<Self> {
        let (w, h) = (width as usize, height as usize);
        let mut weights = vec![0.0f64; w * h];
        for j in 0..h {
            let sin_theta = (PI as f64 * (j as f64 + 0.5) / h as f64).sin();
            for i in 0..w {
                let c = texels[j * w + i];
                let luminance = 0.2126 * c.x as f64 + 0.7152 * c.y as f64 + 0.0722 * c.z as f64;
                weights[j * w + i] = luminance.max(0.0) * sin_theta;
            }
        }
        let total: f64 = weights.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let mut marginal_cdf = Vec::with_capacity(h + 1);
        let mut conditional_cdf = Vec::with_capacity(h * (w + 1));
        marginal_cdf.push(0.0);
        let mut running = 0.0f64;
        for j in 0..h {
            let row = &weights[j * w..(j + 1) * w];
            let row_sum: f64 = row.iter().sum();
            running += row_sum;
            marginal_cdf.push((running / total) as f32);
            let mut acc = 0.0f64;
            conditional_cdf.push(0.0);
            for (i, &x) in row.iter().enumerate() {
                acc += x;
                let value = if row_sum > 0.0 {
                    acc / row_sum
                } else {
                    (i + 1) as f64 / w as f64
                };
                conditional_cdf.push(value as f32);
            }
            // exact ends whatever the rounding
            *conditional_cdf.last_mut().unwrap() = 1.0;
        }
        *marginal_cdf.last_mut().unwrap() = 1.0;
        let probability = weights.iter().map(|x| (x / total) as f32).collect();
        Some(Distribution2D {
            width,
            height,
            marginal_cdf,
            conditional_cdf,
            probability,
        })
    }

    fn memory_bytes(&self) -> usize {
        (self.marginal_cdf.len() + self.conditional_cdf.len() + self.probability.len()) * 4
    }

    /// `(uv, pdf per unit uv area, cell index)` for `u ∈ [0, 1)²`.
    #[inline]
    fn sample(&self, u: Vec2) -> (Vec2, f32, usize) {
        let (w, h) = (self.width as usize, self.height as usize);
        let (j, fy) = sample_cdf(&self.marginal_cdf, u.y);
        let row = &self.conditional_cdf[j * (w + 1)..(j + 1) * (w + 1)];
        let (i, fx) = sample_cdf(row, u.x);
        let index = j * w + i;
        let uv = Vec2::new((i as f32 + fx) / w as f32, (j as f32 + fy) / h as f32);
        (uv, self.pdf(index), index)
    }

    /// Density per unit uv area over cell `index`.
    #[inline]
    fn pdf(&self, index: usize) -> f32 {
        self.probability[index] * (self.width as f32 * self.height as f32)
    }
}

/// The cell of a cumulative table `cdf` (`n + 1` entries from 0 to 1) that `u` falls in, and
/// where in it (`[0, 1)`). Cells of zero probability are never chosen.
#[inline]
fn sample_cdf(cdf: &[f32], u: f32) -> (usize, f32) {
    let n = cdf.len() - 1;
    // the first k with cdf[k + 1] > u
    let k = cdf[1..].partition_point(|&c| c <= u).min(n - 1);
    let (lo, hi) = (cdf[k], cdf[k + 1]);
    let f = if hi > lo {
        ((u - lo) / (hi - lo)).clamp(0.0, 1.0 - f32::EPSILON)
    } else {
        0.5
    };
    (k, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w × h` float image, black but for one bright texel at `(bi, bj)`.
    fn patch(w: u32, h: u32, bi: u32, bj: u32, value: f32) -> Arc<ImageTexture> {
        let mut data = vec![[0.0, 0.0, 0.0, 1.0]; (w * h) as usize];
        data[(bj * w + bi) as usize] = [value, value, value, 1.0];
        Arc::new(ImageTexture::from_rgba32f("patch", w, h, data).unwrap())
    }

    fn gradient(w: u32, h: u32) -> Arc<ImageTexture> {
        let data = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                let v = 0.1 + (i as f32 * 0.37 + j as f32 * 1.3).sin().abs() * 5.0;
                [v, v * 0.5, v * 0.25, 1.0]
            })
            .collect();
        Arc::new(ImageTexture::from_rgba32f("g", w, h, data).unwrap())
    }

    /// Deterministic stratified points in `[0, 1)²`.
    fn grid(n: u32) -> impl Iterator<Item = Vec2> {
        (0..n * n).map(move |k| {
            let (a, b) = (k % n, k / n);
            // a fixed irrational jitter keeps the points off the cell edges
            let jx = ((k as f32 * 0.618_034) % 1.0) * 0.999;
            let jy = ((k as f32 * 0.414_213_6) % 1.0) * 0.999;
            Vec2::new((a as f32 + jx) / n as f32, (b as f32 + jy) / n as f32)
        })
    }

    #[test]
    fn directions_and_coordinates_round_trip_and_follow_the_convention() {
        assert!((uv_to_direction(Vec2::new(0.5, 0.5)) - Vec3::NEG_Z).length() < 1e-6);
        assert!((uv_to_direction(Vec2::new(0.75, 0.5)) - Vec3::X).length() < 1e-6);
        assert!((uv_to_direction(Vec2::new(0.25, 0.5)) - Vec3::NEG_X).length() < 1e-6);
        assert!((uv_to_direction(Vec2::new(0.3, 0.0)) - Vec3::Y).length() < 1e-6);
        // away from the poles and the seam, where (u, v) is not unique
        for uv in grid(9).filter(|uv| uv.min_element() > 0.01) {
            let back = direction_to_uv(uv_to_direction(uv));
            assert!((back - uv).length() < 1e-4, "{uv} → {back}");
        }
        // rotate = 90: the image centre faces −X
        let env = Environment::new(
            EnvironmentSource::Image(patch(8, 4, 4, 2, 1.0)),
            1.0,
            90.0,
            1,
        );
        let centre = uv_to_direction(Vec2::new(0.5 + 0.5 / 8.0, 0.5 + 0.5 / 4.0));
        let world = env.to_world(centre);
        assert_eq!(env.radiance(world), Color::ONE);
        assert!(world.x < -0.8 && world.z.abs() < 0.4, "{world}");
        assert!((env.to_local(world) - centre).length() < 1e-6);
    }

    #[test]
    fn image_pdf_integrates_to_one_over_the_sphere() {
        let env = Environment::new(EnvironmentSource::Image(gradient(16, 8)), 2.0, 33.0, 1);
        // midpoint quadrature in (u, v) with dω = 2π² sin θ du dv
        let (nu, nv) = (400, 200);
        let mut total = 0.0f64;
        for b in 0..nv {
            for a in 0..nu {
                let uv = Vec2::new((a as f32 + 0.5) / nu as f32, (b as f32 + 0.5) / nv as f32);
                let sin_theta = (uv.y * PI).sin();
                let d = env.to_world(uv_to_direction(uv));
                total += (env.pdf(Vec3::Y, d) * 2.0 * PI * PI * sin_theta) as f64
                    / (nu as f64 * nv as f64);
            }
        }
        assert!((total - 1.0).abs() < 2e-3, "∫ pdf dω = {total}");
    }

    #[test]
    fn sampled_pdf_matches_the_pdf_of_the_direction() {
        let env = Environment::new(EnvironmentSource::Image(gradient(16, 8)), 1.0, -20.0, 1);
        // (the zero-measure pole u.y = 0 gives no sample)
        for u in grid(20).filter(|u| u.y > 0.0) {
            let s = env.sample(Vec3::Y, u).unwrap();
            let p = env.pdf(Vec3::Y, s.wi);
            assert!((s.pdf - p).abs() <= 1e-3 * p, "{} vs {p}", s.pdf);
            assert_eq!(s.radiance, env.radiance(s.wi));
        }
    }

    /// Unoccluded irradiance at an up-facing point: the average of `L cos / pdf`.
    fn irradiance(env: &Environment, n: Vec3, samples: u32, cosine: bool) -> f64 {
        let mut sum = 0.0f64;
        let points: Vec<Vec2> = grid(samples).collect();
        for &u in &points {
            let (wi, radiance, pdf) = if cosine {
                let (wi, pdf) = cosine_hemisphere(n, u);
                (wi, env.radiance(wi), pdf)
            } else {
                match env.sample(n, u) {
                    Some(s) => (s.wi, s.radiance, s.pdf),
                    None => continue,
                }
            };
            let c = n.dot(wi);
            if c > 0.0 && pdf > 0.0 {
                sum += (radiance.x * c / pdf) as f64;
            }
        }
        sum / points.len() as f64
    }

    #[test]
    fn constant_environment_gives_pi_l_irradiance_with_every_sample() {
        let env = Environment::new(EnvironmentSource::Constant(Color::splat(0.5)), 2.0, 0.0, 4);
        let n = Vec3::new(0.3, 0.9, -0.2).normalize();
        for u in grid(8) {
            let s = env.sample(n, u).unwrap();
            // cosine sampling: L·cos/pdf = π·L exactly
            let e = s.radiance.x * n.dot(s.wi) / s.pdf;
            assert!((e - PI).abs() < 1e-4, "{e}");
        }
    }

    #[test]
    fn importance_sampling_a_small_bright_patch_converges_with_less_variance() {
        // one bright texel of a 64×32 map, above the horizon of an up-facing point
        let (w, h, bi, bj) = (64u32, 32u32, 20u32, 6u32);
        let value = 1000.0;
        let env = Environment::new(
            EnvironmentSource::Image(patch(w, h, bi, bj, value)),
            1.0,
            0.0,
            1,
        );
        // analytic: E = L ∫_texel cos θ dω = L · Δφ · ∫ cos θ sin θ dθ = L Δφ (sin²θ1 − sin²θ0)/2
        let dphi = 2.0 * std::f64::consts::PI / w as f64;
        let (t0, t1) = (
            std::f64::consts::PI * bj as f64 / h as f64,
            std::f64::consts::PI * (bj + 1) as f64 / h as f64,
        );
        let exact = value as f64 * dphi * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        let n = Vec3::Y;
        let importance = irradiance(&env, n, 32, false);
        assert!(
            (importance - exact).abs() < 1e-3 * exact,
            "importance {importance} vs exact {exact}"
        );
        // the variance of independent one-sample estimates, over many sample positions
        let variance = |cosine: bool| {
            let mut values = Vec::new();
            for u in grid(64).filter(|u| u.y > 0.0) {
                let v = if cosine {
                    let (wi, pdf) = cosine_hemisphere(n, u);
                    (env.radiance(wi).x * n.dot(wi) / pdf) as f64
                } else {
                    let s = env.sample(n, u).unwrap();
                    (s.radiance.x * n.dot(s.wi).max(0.0) / s.pdf) as f64
                };
                values.push(v);
            }
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
            (mean, var)
        };
        let (mean_cos, var_cos) = variance(true);
        let (mean_imp, var_imp) = variance(false);
        assert!((mean_imp - exact).abs() < 1e-3 * exact);
        // cosine sampling hits the patch rarely: unbiased on average, but a much noisier mean
        assert!(
            (mean_cos - exact).abs() < 0.5 * exact,
            "cosine {mean_cos} vs {exact}"
        );
        assert!(
            var_imp * 100.0 < var_cos,
            "importance variance {var_imp} vs cosine {var_cos}"
        );
    }

    #[test]
    fn black_image_is_never_sampled_and_memory_is_counted() {
        let data = vec![[0.0, 0.0, 0.0, 1.0]; 8];
        let image = Arc::new(ImageTexture::from_rgba32f("b", 4, 2, data).unwrap());
        let env = Environment::new(EnvironmentSource::Image(image), 1.0, 0.0, 1);
        assert!(env.sample(Vec3::Y, Vec2::splat(0.3)).is_none());
        assert_eq!(env.radiance(Vec3::X), Color::ZERO);
        assert!(env.memory_bytes() >= 8 * 16 + 8 * 12);
    }
}
