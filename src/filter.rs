//! Pixel reconstruction filters, applied by filter importance sampling.
//!
//! ```toml
//! [render]
//! filter = "gaussian"     # box (default), tent, gaussian, mitchell
//! ```
//!
//! Instead of splatting every sample into all the pixels its filter covers, each pixel sample
//! draws its position offset from the filter itself ([`Filter::sample`]) and carries the weight
//! `f/pdf` (Ernst et al. 2006, "Filter Importance Sampling"). The pixel's value is then the plain
//! average `(1/N) Σ weight_i · L_i` of its *own* `N` samples, an unbiased estimate of
//! `∫ f(x) L(x) dx / ∫ f`. No pixel depends on its neighbours' samples, so tiles, crop windows and
//! sample ranges merge exactly. For the non-negative filters the weight is exactly 1; Mitchell's
//! negative lobes give weights `±c` with a constant `c > 1`: divide by `N`, not by the sum of
//! weights, which could come near zero.
//!
//! All filters are separable, `f(x, y) = f₁(x)·f₁(y)`, with these shapes and default radii (the
//! half-width of the support, in pixels):
//! - **box** (radius 0.5): `f₁ = 1` on `[−r, r]`, the plain pixel average;
//! - **tent** (radius 1): `f₁ = 1 − |x|/r`;
//! - **gaussian** (radius 1.5): `f₁ = exp(−x²/(2σ²)) − exp(−r²/(2σ²))` with `σ = r/3` (0.5 at the
//!   default radius), shifted down to reach zero at the radius;
//! - **mitchell** (radius 2): Mitchell and Netravali's cubic with `B = C = 1/3`, stretched to
//!   `[−r, r]` (its natural support is `[−2, 2]`).
//!
//! Box and tent are inverted analytically. Gaussian and Mitchell have no closed-form inverse CDF;
//! they are tabulated once in [`Filter::new`] as piecewise-linear functions on 128 segments (plus a
//! node at each sign change), whose CDF is inverted exactly. The filter actually applied is that
//! piecewise-linear interpolant, within 3·10⁻⁴ of the formulas above.

use crate::math::Vec2;
use serde::{Deserialize, Serialize};

/// Which reconstruction filter to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    /// Uniform over the pixel (radius 0.5): each sample counts equally.
    #[default]
    Box,
    /// Linear falloff (radius 1): smoother edges than box, slightly softer.
    Tent,
    /// Truncated Gaussian, σ = radius/3 (radius 1.5): smooth, a little soft.
    Gaussian,
    /// Mitchell–Netravali cubic, B = C = 1/3 (radius 2): sharp with little ringing; has negative
    /// lobes.
    Mitchell,
}

impl FilterKind {
    /// The radius used when none is given: box 0.5, tent 1, gaussian 1.5, mitchell 2 (pixels).
    pub fn default_radius(self) -> f32 {
        match self {
            FilterKind::Box => 0.5,
            FilterKind::Tent => 1.0,
            FilterKind::Gaussian => 1.5,
            FilterKind::Mitchell => 2.0,
        }
    }
}

/// Where one pixel sample goes and what it weighs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterSample {
    /// Offset from the pixel centre, in pixels.
    pub offset: Vec2,
    /// `f(offset)/pdf(offset)`: 1 for non-negative filters, `±c` for Mitchell.
    pub weight: f32,
}

/// A reconstruction filter ready to be sampled. Construction tabulates what needs tabulating;
/// [`Filter::sample`] does not allocate.
#[derive(Clone, Debug, PartialEq)]
pub struct Filter {
    kind: FilterKind,
    radius: f32,
    /// The tabulated half-filter for the kinds without an analytic inverse.
    table: Option<HalfFilterTable>,
}

/// A tabulated half filter `|f₁|` on `[0, r]`, piecewise linear between `nodes`, with its
/// normalised CDF and the sign of each segment.
#[derive(Clone, Debug, PartialEq)]
struct HalfFilterTable {
    nodes: Vec<f32>,
    magnitudes: Vec<f32>,
    cdf: Vec<f32>,
    segment_is_negative: Vec<bool>,
    /// `∫₀^r |f₁|`, the CDF's normaliser.
    half_mass: f32,
    /// `∫|f₁| / ∫f₁` over the whole support: the weight magnitude per axis.
    abs_over_signed: f32,
}

/// Uniform segments of a tabulated filter (sign changes add one node each).
const TABLE_SEGMENTS: usize = 128;

impl HalfFilterTable {
    /// Tabulates `f` on `[0, radius]`, inserting each sign change as a node so that every
    /// segment has one sign and `|f|` stays piecewise linear across the change.
    fn new(f: impl Fn(f64) -> f64, radius: f32) -> Self {
        let radius = radius as f64;
        let mut nodes = vec![0.0f64];
        for i in 1..=TABLE_SEGMENTS {
            let (a, b) = (
                nodes[nodes.len() - 1],
                radius * i as f64 / TABLE_SEGMENTS as f64,
            );
            if f(a) * f(b) < 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if f(lo) * f(mid) <= 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                nodes.push(0.5 * (lo + hi));
            }
            nodes.push(b);
        }
        let values: Vec<f64> = nodes.iter().map(|&x| f(x)).collect();
        let mut cdf = vec![0.0f64];
        let mut signed = 0.0;
        let mut segment_is_negative = Vec::with_capacity(nodes.len() - 1);
        for i in 0..nodes.len() - 1 {
            let width = nodes[i + 1] - nodes[i];
            let mean = 0.5 * (values[i] + values[i + 1]);
            signed += width * mean;
            segment_is_negative.push(mean < 0.0);
            cdf.push(cdf[i] + width * mean.abs());
        }
        let absolute = cdf[cdf.len() - 1];
        HalfFilterTable {
            nodes: nodes.iter().map(|&x| x as f32).collect(),
            magnitudes: values.iter().map(|&v| v.abs() as f32).collect(),
            cdf: cdf.iter().map(|&c| (c / absolute) as f32).collect(),
            segment_is_negative,
            half_mass: absolute as f32,
            abs_over_signed: (absolute / signed) as f32,
        }
    }

    /// The offset along one axis for `u ∈ [0, 1)` and whether the filter is negative there.
    /// `u < 1/2` maps to the negative half, so the map is monotonic and keeps strata together.
    #[inline]
    fn sample(&self, u: f32) -> (f32, bool) {
        let (side, t) = if u < 0.5 {
            (-1.0, 1.0 - 2.0 * u)
        } else {
            (1.0, 2.0 * u - 1.0)
        };
        let last = self.cdf.len() - 1;
        let segment = self.cdf.partition_point(|&c| c <= t).clamp(1, last) - 1;
        let (a, b) = (self.magnitudes[segment], self.magnitudes[segment + 1]);
        let width = self.nodes[segment + 1] - self.nodes[segment];
        // Mass to cover inside the segment, over its width: solve a·s + (b − a)·s²/2 = c for
        // the fraction s in the stable form that also works for a = 0 and a = b.
        let c = (t - self.cdf[segment]) * self.half_mass / width;
        let denominator = a + (a * a + 2.0 * (b - a) * c).max(0.0).sqrt();
        let s = if denominator > 0.0 {
            (2.0 * c / denominator).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (
            side * (self.nodes[segment] + s * width),
            self.segment_is_negative[segment],
        )
    }
}

/// The Gaussian half-filter, shifted to vanish at the radius.
fn gaussian(x: f64, radius: f64) -> f64 {
    let sigma = radius / 3.0;
    let g = |x: f64| (-x * x / (2.0 * sigma * sigma)).exp();
    (g(x) - g(radius)).max(0.0)
}

/// Mitchell and Netravali's cubic (1988) with B = C = 1/3 on its natural support [−2, 2].
fn mitchell(x: f64) -> f64 {
    const B: f64 = 1.0 / 3.0;
    const C: f64 = 1.0 / 3.0;
    let x = x.abs();
    if x < 1.0 {
        ((12.0 - 9.0 * B - 6.0 * C) * x * x * x
            + (-18.0 + 12.0 * B + 6.0 * C) * x * x
            + (6.0 - 2.0 * B))
            / 6.0
    } else if x < 2.0 {
        ((-B - 6.0 * C) * x * x * x
            + (6.0 * B + 30.0 * C) * x * x
            + (-12.0 * B - 48.0 * C) * x
            + (8.0 * B + 24.0 * C))
            / 6.0
    } else {
        0.0
    }
}

impl Filter {
    /// A filter of `kind` with half-width `radius` in pixels (`None`: the kind's
    /// [`FilterKind::default_radius`]).
    ///
    /// # Panics
    /// If the radius is not a positive finite number (scene validation rejects such values first).
    pub fn new(kind: FilterKind, radius: Option<f32>) -> Filter {
        let radius = radius.unwrap_or(kind.default_radius());
        assert!(
            radius.is_finite() && radius > 0.0,
            "filter radius must be positive, got {radius}"
        );
        let r = radius as f64;
        let table = match kind {
            FilterKind::Box | FilterKind::Tent => None,
            FilterKind::Gaussian => Some(HalfFilterTable::new(|x| gaussian(x, r), radius)),
            FilterKind::Mitchell => Some(HalfFilterTable::new(|x| mitchell(2.0 * x / r), radius)),
        };
        Filter {
            kind,
            radius,
            table,
        }
    }

    /// The filter's kind.
    pub fn kind(&self) -> FilterKind {
        self.kind
    }

    /// The half-width of the support, in pixels.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// The (unnormalised) filter value `f₁(x)·f₁(y)` at an offset from the pixel centre, from the
    /// formulas in the module documentation; zero outside the support.
    pub fn evaluate(&self, offset: Vec2) -> f32 {
        let r = self.radius as f64;
        let f1 = |x: f32| -> f64 {
            let x = x as f64;
            if x.abs() > r {
                return 0.0;
            }
            match self.kind {
                FilterKind::Box => 1.0,
                FilterKind::Tent => 1.0 - x.abs() / r,
                FilterKind::Gaussian => gaussian(x.abs(), r),
                FilterKind::Mitchell => mitchell(2.0 * x / r),
            }
        };
        (f1(offset.x) * f1(offset.y)) as f32
    }

    /// [`Filter::sample`] of each of `N` points, the same values: the filter's kind is matched
    /// once for all of them, so that the box filter's lanes vectorise.
    #[inline]
    pub fn sample_lanes<const N: usize>(&self, u: &[Vec2; N]) -> [FilterSample; N] {
        if let (None, FilterKind::Box) = (&self.table, self.kind) {
            let r = self.radius;
            return std::array::from_fn(|k| FilterSample {
                offset: (2.0 * u[k] - Vec2::ONE) * r,
                weight: 1.0,
            });
        }
        std::array::from_fn(|k| self.sample(u[k]))
    }

    /// Draws a pixel-sample offset from the filter for a uniform `u ∈ [0, 1)²` (the sampler's
    /// first 2-D dimension), with its weight `f/pdf`.
    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        let r = self.radius;
        match (&self.table, self.kind) {
            (None, FilterKind::Tent) => {
                // Half-tent CDF 1 − (1 − x/r)², inverted; u < 1/2 mirrors to the left half.
                let tent = |u: f32| {
                    let (side, t) = if u < 0.5 {
                        (-1.0, 1.0 - 2.0 * u)
                    } else {
                        (1.0, 2.0 * u - 1.0)
                    };
                    side * r * (1.0 - (1.0 - t).max(0.0).sqrt())
                };
                FilterSample {
                    offset: Vec2::new(tent(u.x), tent(u.y)),
                    weight: 1.0,
                }
            }
            (None, _) => FilterSample {
                offset: (2.0 * u - Vec2::ONE) * r,
                weight: 1.0,
            },
            (Some(table), _) => {
                let (x, x_negative) = table.sample(u.x);
                let (y, y_negative) = table.sample(u.y);
                let magnitude = table.abs_over_signed * table.abs_over_signed;
                let weight = if x_negative != y_negative {
                    -magnitude
                } else {
                    magnitude
                };
                FilterSample {
                    offset: Vec2::new(x, y),
                    weight,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::{Sampler, SamplerKind};

    const KINDS: [FilterKind; 4] = [
        FilterKind::Box,
        FilterKind::Tent,
        FilterKind::Gaussian,
        FilterKind::Mitchell,
    ];

    fn uniform_points(n: u32, seed: u64) -> impl Iterator<Item = Vec2> {
        let sampler = Sampler::new(SamplerKind::Independent, seed, 1);
        (0..n).map(move |i| sampler.pixel_sample(i, 0, 0).next_2d())
    }

    fn chi2_limit(df: usize) -> f64 {
        let df = df as f64;
        df * (1.0 - 2.0 / (9.0 * df) + 3.09 * (2.0 / (9.0 * df)).sqrt()).powi(3)
    }

    /// Composite Simpson integration over `[a, b]` with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut sum = f(a) + f(b);
        for i in 1..n {
            sum += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    }

    #[test]
    fn kinds_parse_from_lowercase_names_and_box_is_the_default() {
        #[derive(Deserialize)]
        struct Settings {
            filter: FilterKind,
        }
        for (name, kind) in ["box", "tent", "gaussian", "mitchell"]
            .into_iter()
            .zip(KINDS)
        {
            let parsed: Settings = toml::from_str(&format!("filter = \"{name}\"")).unwrap();
            assert_eq!(parsed.filter, kind);
        }
        assert!(toml::from_str::<Settings>("filter = \"lanczos\"").is_err());
        assert_eq!(FilterKind::default(), FilterKind::Box);
        assert_eq!(Filter::new(FilterKind::Gaussian, None).radius(), 1.5);
        assert_eq!(Filter::new(FilterKind::Mitchell, Some(3.0)).radius(), 3.0);
    }

    #[test]
    fn box_offsets_are_uniform_over_the_pixel() {
        let filter = Filter::new(FilterKind::Box, None);
        let bins = 10;
        let mut counts = vec![0u32; bins * bins];
        let n = 100_000;
        for u in uniform_points(n, 1) {
            let s = filter.sample(u);
            assert_eq!(s.weight, 1.0);
            assert!(
                s.offset.x >= -0.5 && s.offset.x < 0.5 && s.offset.y >= -0.5 && s.offset.y < 0.5
            );
            let cell = |v: f32| (((v + 0.5) * bins as f32) as usize).min(bins - 1);
            counts[cell(s.offset.y) * bins + cell(s.offset.x)] += 1;
        }
        let expected = n as f64 / (bins * bins) as f64;
        let chi2: f64 = counts
            .iter()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < chi2_limit(bins * bins - 1), "chi2 {chi2}");
        assert_eq!(filter.sample(Vec2::ZERO).offset, Vec2::splat(-0.5));
    }

    /// The 2-D histogram of offsets must match `|f|` normalised (so the marginals are right and
    /// the axes independent), and the weight must be `sign(f)·c` with one constant `c`.
    #[test]
    fn offsets_follow_the_filter_shape() {
        for kind in [FilterKind::Tent, FilterKind::Gaussian, FilterKind::Mitchell] {
            let filter = Filter::new(kind, None);
            let r = filter.radius() as f64;
            let bins = 12;
            let f1 = |x: f64| (filter.evaluate(Vec2::new(x as f32, 0.0)) as f64).abs();
            let bin_mass: Vec<f64> = (0..bins)
                .map(|i| {
                    let a = -r + 2.0 * r * i as f64 / bins as f64;
                    simpson(f1, a, a + 2.0 * r / bins as f64, 2000)
                })
                .collect();
            let total: f64 = bin_mass.iter().sum();
            let mut counts = vec![0u32; bins * bins];
            let n = 200_000;
            let mut weight_magnitude = None;
            for u in uniform_points(n, 2) {
                let s = filter.sample(u);
                assert!(s.offset.abs().max_element() <= filter.radius());
                let cell =
                    |v: f32| (((v as f64 + r) / (2.0 * r) * bins as f64) as usize).min(bins - 1);
                counts[cell(s.offset.y) * bins + cell(s.offset.x)] += 1;
                let magnitude = *weight_magnitude.get_or_insert(s.weight.abs());
                assert_eq!(
                    s.weight.abs(),
                    magnitude,
                    "{kind:?}: the weight magnitude must be constant"
                );
                let value = filter.evaluate(s.offset);
                // The sign follows the filter (away from its zeros, where the table may round).
                if value.abs() > 1e-4 {
                    assert_eq!(s.weight > 0.0, value > 0.0, "{kind:?} at {}", s.offset);
                }
            }
            let mut chi2 = 0.0;
            for j in 0..bins {
                for i in 0..bins {
                    let expected = n as f64 * bin_mass[i] * bin_mass[j] / (total * total);
                    chi2 += (counts[j * bins + i] as f64 - expected).powi(2) / expected;
                }
            }
            assert!(chi2 < chi2_limit(bins * bins - 1), "{kind:?}: chi2 {chi2}");
            if kind == FilterKind::Mitchell {
                assert!(weight_magnitude.unwrap() > 1.0);
            } else {
                assert_eq!(weight_magnitude, Some(1.0));
            }
        }
    }

    /// A smooth, asymmetric test image around the pixel centre.
    fn test_image(p: Vec2) -> f64 {
        let (x, y) = (p.x as f64, p.y as f64);
        (-(x - 0.3).powi(2) - 0.7 * (y + 0.2).powi(2)).exp() + 0.5 * x * y + 0.2 * x * x + 0.1 * x
    }

    /// E[weight · g(offset)] over a fine grid of `u` (a quadrature of the sampling map, free of
    /// Monte Carlo noise) must equal `∫ f g / ∫ f` computed directly from the filter formula.
    #[test]
    fn weighted_offsets_reproduce_the_normalised_filter_integral() {
        for kind in KINDS {
            for radius in [None, Some(1.25)] {
                let filter = Filter::new(kind, radius);
                let r = filter.radius() as f64;
                let steps = 600;
                let h = 2.0 * r / steps as f64;
                let (mut fg, mut f) = (0.0, 0.0);
                for j in 0..steps {
                    for i in 0..steps {
                        let p = Vec2::new(
                            (-r + (i as f64 + 0.5) * h) as f32,
                            (-r + (j as f64 + 0.5) * h) as f32,
                        );
                        let w = filter.evaluate(p) as f64;
                        fg += w * test_image(p);
                        f += w;
                    }
                }
                let exact = fg / f;
                // The sampling map is separable: one row of samples (the other coordinate at the
                // centre, where the filter is positive) serves for both axes. The row is a
                // midpoint rule split at the u where the weight changes sign, so the jumps cost no
                // accuracy.
                let mut breaks = vec![0.0f64, 1.0];
                if let Some(table) = &filter.table {
                    for i in 1..table.segment_is_negative.len() {
                        if table.segment_is_negative[i] != table.segment_is_negative[i - 1] {
                            let c = table.cdf[i] as f64;
                            breaks.extend([(1.0 - c) / 2.0, (1.0 + c) / 2.0]);
                        }
                    }
                }
                breaks.sort_by(f64::total_cmp);
                let per_interval = 600;
                let mut axis: Vec<(f32, f32, f64)> = Vec::new();
                for interval in breaks.windows(2) {
                    let du = (interval[1] - interval[0]) / per_interval as f64;
                    for i in 0..per_interval {
                        let u = (interval[0] + (i as f64 + 0.5) * du) as f32;
                        let s = filter.sample(Vec2::new(u, 0.5));
                        axis.push((s.offset.x, s.weight, du));
                    }
                }
                let (mut estimate, mut unsigned_estimate) = (0.0, 0.0);
                for &(y, weight_y, du_y) in &axis {
                    for &(x, weight_x, du_x) in &axis {
                        // weight_x = c²·sign(x) and |weight_y| = c², so the 2-D weight
                        // c²·sign(x)·sign(y) is weight_x·signum(weight_y).
                        let g = test_image(Vec2::new(x, y)) * du_x * du_y;
                        estimate += (weight_x * weight_y.signum()) as f64 * g;
                        unsigned_estimate += weight_x.abs() as f64 * g;
                    }
                }
                println!("{kind:?} r={r}: E[w·g] = {estimate:.6}, ∫fg/∫f = {exact:.6}");
                assert!(
                    (estimate - exact).abs() < 1e-4,
                    "{kind:?} r={r}: {estimate} vs {exact}"
                );
                if kind == FilterKind::Mitchell {
                    // Dropping the negative lobes' sign is a visible error: the test can tell.
                    assert!(
                        (unsigned_estimate - exact).abs() > 1e-2,
                        "{unsigned_estimate} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn tabulated_filters_match_their_formulas() {
        for kind in [FilterKind::Gaussian, FilterKind::Mitchell] {
            let filter = Filter::new(kind, None);
            let table = filter.table.as_ref().unwrap();
            let peak = filter.evaluate(Vec2::ZERO).sqrt();
            for k in 0..=1000 {
                let x = filter.radius() * k as f32 / 1000.0;
                let segment = table
                    .nodes
                    .partition_point(|&n| n <= x)
                    .clamp(1, table.nodes.len() - 1)
                    - 1;
                let t =
                    (x - table.nodes[segment]) / (table.nodes[segment + 1] - table.nodes[segment]);
                let interpolated =
                    table.magnitudes[segment] * (1.0 - t) + table.magnitudes[segment + 1] * t;
                let exact = (filter.evaluate(Vec2::new(x, 0.0)) / peak).abs();
                assert!(
                    (interpolated - exact).abs() < 3e-4 * peak,
                    "{kind:?} at {x}: {interpolated} vs {exact}"
                );
            }
        }
        // Mitchell's zero crossing is a node, so no segment straddles it.
        let mitchell_table = Filter::new(FilterKind::Mitchell, None).table.unwrap();
        assert_eq!(mitchell_table.nodes.len(), TABLE_SEGMENTS + 2);
        assert!(mitchell_table.segment_is_negative.iter().any(|&n| n));
    }

    #[test]
    fn lanes_sample_like_single_points() {
        for kind in KINDS {
            for radius in [None, Some(0.7), Some(3.0)] {
                let filter = Filter::new(kind, radius);
                let points: Vec<Vec2> = uniform_points(800, 5).collect();
                for chunk in points.chunks_exact(8) {
                    let u: [Vec2; 8] = chunk.try_into().unwrap();
                    let lanes = filter.sample_lanes(&u);
                    for (k, lane) in lanes.iter().enumerate() {
                        let single = filter.sample(u[k]);
                        let bits = |v: Vec2| v.to_array().map(f32::to_bits);
                        assert_eq!(bits(lane.offset), bits(single.offset), "{kind:?}");
                        assert_eq!(lane.weight.to_bits(), single.weight.to_bits());
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "filter radius must be positive")]
    fn a_zero_radius_is_refused() {
        Filter::new(FilterKind::Tent, Some(0.0));
    }
}
