//! Up to [`PACKET`] samples of one light at one shading point, as planes of lanes: the sampling
//! arithmetic of a rect light, the two horizon tests and the shadow rays' far ends, computed
//! eight lanes at a time instead of sample by sample.
//!
//! Each kernel is written once, as plain loops over the lanes that repeat the single-sample code
//! operation for operation ([`RectSampler::sample`], the integrator's horizon test,
//! [`crate::math::shadow_ray_limit`]): the same products and sums in the same order, no fused
//! multiply-add, the same comparisons, so every lane gets the bits the scalar code gives. The
//! loops are compiled twice: as they are (the portable kernels) and inside an
//! `#[target_feature(enable = "avx2")]` function, where they become eight-wide vector code. Which
//! one runs follows [`crate::accel::kernels`]; the tests check both against the scalar code.

use super::LightSample;
use crate::accel::PACKET;
use crate::color::Color;
use crate::math::{gamma, Vec2, Vec3};

/// A rect light with its per-light constants made once: the unit normal and the area, which
/// [`super::Light::sample`] would otherwise recompute for every sample.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RectSampler {
    corner: Vec3,
    edge1: Vec3,
    edge2: Vec3,
    /// `edge1 × edge2 / area`: the emitting side.
    normal: Vec3,
    area: f32,
    radiance: Color,
}

impl RectSampler {
    /// The constants of the rect light `corner + s·edge1 + t·edge2`.
    #[inline]
    pub fn new(corner: Vec3, edge1: Vec3, edge2: Vec3, radiance: Color) -> Self {
        let cross = edge1.cross(edge2);
        let area = cross.length();
        RectSampler {
            corner,
            edge1,
            edge2,
            normal: cross / area,
            area,
            radiance,
        }
    }

    /// The light as seen from `point`, sampled uniformly by area at `u`: `None` when the point is
    /// on the light or behind it. This is the rect arm of [`super::Light::sample`].
    #[inline]
    pub fn sample(&self, point: Vec3, u: Vec2) -> Option<LightSample> {
        let target = self.corner + self.edge1 * u.x + self.edge2 * u.y;
        super::area_sample(point, target, self.normal, self.area, self.radiance)
    }
}

/// The samples of one light at one shading point, lane `k` holding point `k` of the light's
/// sample set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightLanes {
    /// Unit directions towards the light, by axis.
    pub wi: [[f32; PACKET]; 3],
    /// Distances to the sampled points (infinite: a light at infinity).
    pub distance: [f32; PACKET],
    /// The samples' [`LightSample::radiance`], by channel.
    pub radiance: [[f32; PACKET]; 3],
    /// `n·wi` with the shading normal.
    pub cosine: [f32; PACKET],
    /// Where each lit lane's shadow ray stops (see [`LightLanes::limits`]).
    pub limit: [f32; PACKET],
    /// The lanes that hold a sample (the light's sampling gave one).
    pub valid: u32,
    /// The valid lanes above both horizons, `n·wi > 0` and `ng·wi > 0`: those that send a
    /// shadow ray.
    pub lit: u32,
}

/// Each lane's shading point and normals, as planes: the samples of a [`LightLanes`] may come
/// from as many shading points as there are lanes.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LaneFrames {
    /// The shading points, by axis.
    pub point: [[f32; PACKET]; 3],
    /// The shading normals on the incoming side, by axis.
    pub n: [[f32; PACKET]; 3],
    /// The geometric normals on the incoming side, by axis.
    pub ng: [[f32; PACKET]; 3],
}

impl LaneFrames {
    /// Every lane at `point` with normals `n` and `ng`.
    #[inline(always)]
    pub fn splat(point: Vec3, n: Vec3, ng: Vec3) -> Self {
        let plane = |v: Vec3| [[v.x; PACKET], [v.y; PACKET], [v.z; PACKET]];
        LaneFrames {
            point: plane(point),
            n: plane(n),
            ng: plane(ng),
        }
    }

    /// Puts lane `lane` at `point` with normals `n` and `ng`.
    #[inline(always)]
    pub fn set(&mut self, lane: usize, point: Vec3, n: Vec3, ng: Vec3) {
        for axis in 0..3 {
            self.point[axis][lane] = point[axis];
            self.n[axis][lane] = n[axis];
            self.ng[axis][lane] = ng[axis];
        }
    }
}

/// Points by axis, one per lane.
pub(crate) type LanePoints = [[f32; PACKET]; 3];

impl LightLanes {
    /// No samples.
    fn empty() -> Self {
        LightLanes {
            wi: [[0.0; PACKET]; 3],
            distance: [0.0; PACKET],
            radiance: [[0.0; PACKET]; 3],
            cosine: [0.0; PACKET],
            limit: [0.0; PACKET],
            valid: 0,
            lit: 0,
        }
    }

    /// The samples `sample(u)` of the points `us` (at most [`PACKET`]), drawn one by one, with
    /// the horizon tests against the shading normal `n` and the geometric normal `ng`.
    #[inline(always)]
    pub fn from_samples(
        us: &[Vec2],
        sample: impl Fn(Vec2) -> Option<LightSample>,
        n: Vec3,
        ng: Vec3,
    ) -> Self {
        let frames = LaneFrames::splat(Vec3::ZERO, n, ng);
        Self::from_samples_at(us.len(), |lane| sample(us[lane]), &frames)
    }

    /// The samples `sample(lane)` of the first `count` lanes, each drawn one by one, with the
    /// horizon tests against each lane's normals in `frames`.
    #[inline]
    pub fn from_samples_at(
        count: usize,
        sample: impl Fn(usize) -> Option<LightSample>,
        frames: &LaneFrames,
    ) -> Self {
        let mut lanes = LightLanes::empty();
        for lane in 0..count.min(PACKET) {
            let Some(s) = sample(lane) else { continue };
            lanes.valid |= 1 << lane;
            for axis in 0..3 {
                lanes.wi[axis][lane] = s.wi[axis];
                lanes.radiance[axis][lane] = s.radiance[axis];
            }
            lanes.distance[lane] = s.distance;
        }
        lanes.horizons(frames);
        lanes
    }

    /// The samples of `rect` from `point` at the points `us` (at most [`PACKET`]), bit for bit
    /// what [`RectSampler::sample`] gives for each, with the horizon tests against `n` and `ng`.
    #[inline(always)]
    pub fn rect(rect: &RectSampler, point: Vec3, us: &[Vec2], n: Vec3, ng: Vec3) -> Self {
        Self::rect_with(
            rect,
            point,
            us,
            n,
            ng,
            crate::accel::kernels::avx2_enabled(),
        )
    }

    /// [`LightLanes::rect`] with the kernel set chosen by the caller (`avx2`: the vector kernel,
    /// honoured only where the CPU has it).
    #[inline(always)]
    pub fn rect_with(
        rect: &RectSampler,
        point: Vec3,
        us: &[Vec2],
        n: Vec3,
        ng: Vec3,
        avx2: bool,
    ) -> Self {
        let count = us.len().min(PACKET);
        let mut u = [[0.0; PACKET]; 2];
        for (lane, point) in us.iter().take(count).enumerate() {
            u[0][lane] = point.x;
            u[1][lane] = point.y;
        }
        Self::rect_at(rect, &LaneFrames::splat(point, n, ng), &u, count, avx2)
    }

    /// The samples of `rect` at the points `u` (by axis) of the first `count` lanes, each lane
    /// seen from its own point of `frames` and horizon-tested against its normals: bit for bit
    /// what [`RectSampler::sample`] gives for each (`avx2`: the vector kernel, honoured only
    /// where the CPU has it).
    #[inline(always)]
    pub fn rect_at(
        rect: &RectSampler,
        frames: &LaneFrames,
        u: &[[f32; PACKET]; 2],
        count: usize,
        avx2: bool,
    ) -> Self {
        #[cfg(target_arch = "x86_64")]
        if avx2 && crate::math::avx2_available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            let mut lanes = unsafe { rect_lanes_avx2(rect, frames, u) };
            lanes.keep(count);
            return lanes;
        }
        let _ = avx2;
        let mut lanes = rect_lanes(rect, frames, u);
        lanes.keep(count);
        lanes
    }

    /// The far ends of the lit lanes' shadow rays, which start at `origin` (the shading `point`
    /// moved off its surface): each lane's [`crate::math::shadow_ray_limit`] towards the sampled
    /// point `point + wi·distance`, or infinity for a light at infinity.
    #[inline(always)]
    pub fn limits(&mut self, point: Vec3, origin: Vec3) {
        self.limits_with(point, origin, crate::accel::kernels::avx2_enabled());
    }

    /// [`LightLanes::limits`] with the kernel set chosen by the caller.
    #[inline(always)]
    pub fn limits_with(&mut self, point: Vec3, origin: Vec3, avx2: bool) {
        let plane = |v: Vec3| [[v.x; PACKET], [v.y; PACKET], [v.z; PACKET]];
        self.limits_at(&plane(point), &plane(origin), avx2);
    }

    /// [`LightLanes::limits`] for lanes of different shading points: lane `k`'s sample is seen
    /// from point `k` of `point`, and its shadow ray starts at point `k` of `origin`.
    #[inline(always)]
    pub fn limits_at(&mut self, point: &LanePoints, origin: &LanePoints, avx2: bool) {
        #[cfg(target_arch = "x86_64")]
        if avx2 && crate::math::avx2_available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { limit_lanes_avx2(self, point, origin) };
            return;
        }
        let _ = avx2;
        limit_lanes(self, point, origin);
    }

    /// The sample in `lane`.
    #[inline]
    pub fn sample(&self, lane: usize) -> LightSample {
        LightSample {
            wi: Vec3::new(self.wi[0][lane], self.wi[1][lane], self.wi[2][lane]),
            distance: self.distance[lane],
            radiance: Color::new(
                self.radiance[0][lane],
                self.radiance[1][lane],
                self.radiance[2][lane],
            ),
        }
    }

    /// Keeps the first `count` lanes.
    #[inline]
    fn keep(&mut self, count: usize) {
        let used = (1u32 << count) - 1;
        self.valid &= used;
        self.lit &= used;
    }

    /// `cosine` and the lit lanes from `wi` and `valid`, lane by lane.
    #[inline]
    fn horizons(&mut self, frames: &LaneFrames) {
        let mut lit = [false; PACKET];
        horizon_lanes(&self.wi, frames, &mut self.cosine, &mut lit);
        self.lit = self.valid & mask(&lit);
    }
}

/// The bit mask of the true lanes.
#[inline(always)]
fn mask(lanes: &[bool; PACKET]) -> u32 {
    lanes
        .iter()
        .enumerate()
        .fold(0, |bits, (lane, &on)| bits | (on as u32) << lane)
}

/// `n·wi` for every lane, and whether the lane is above both horizons: the integrator sends no
/// shadow ray when `n·wi <= 0` or `ng·wi <= 0` (so a NaN cosine counts as above, as it does
/// there).
// the negated comparisons are the point: a NaN must go where the scalar code's `<=` sends it
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn horizon_lanes(
    wi: &[[f32; PACKET]; 3],
    frames: &LaneFrames,
    cosine: &mut [f32; PACKET],
    lit: &mut [bool; PACKET],
) {
    for lane in 0..PACKET {
        let (x, y, z) = (wi[0][lane], wi[1][lane], wi[2][lane]);
        let n = Vec3::new(frames.n[0][lane], frames.n[1][lane], frames.n[2][lane]);
        let ng = Vec3::new(frames.ng[0][lane], frames.ng[1][lane], frames.ng[2][lane]);
        // Vec3::dot's order: (x·x' + y·y') + z·z'
        let shading = n.x * x + n.y * y + n.z * z;
        let geometric = ng.x * x + ng.y * y + ng.z * z;
        cosine[lane] = shading;
        // `&`, not `&&`: both tests in every lane, without a branch
        lit[lane] = !(shading <= 0.0) & !(geometric <= 0.0);
    }
}

/// The rect kernel: [`RectSampler::sample`] (through `area_sample`) and the horizon tests, lane
/// by lane on the points `u` (by axis).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // as in horizon_lanes
#[inline(always)]
fn rect_lanes(rect: &RectSampler, frames: &LaneFrames, u: &[[f32; PACKET]; 2]) -> LightLanes {
    let (c, e1, e2, nl) = (rect.corner, rect.edge1, rect.edge2, rect.normal);
    // every lane of these is written below: no zeroing first
    let (mut wi, mut distance, mut radiance) =
        ([[0.0; PACKET]; 3], [0.0; PACKET], [[0.0; PACKET]; 3]);
    let mut valid = [false; PACKET];
    for lane in 0..PACKET {
        let (s, t) = (u[0][lane], u[1][lane]);
        let point = Vec3::new(
            frames.point[0][lane],
            frames.point[1][lane],
            frames.point[2][lane],
        );
        // target = corner + edge1·s + edge2·t, minus the shading point
        let lx = (c.x + e1.x * s) + e2.x * t - point.x;
        let ly = (c.y + e1.y * s) + e2.y * t - point.y;
        let lz = (c.z + e1.z * s) + e2.z * t - point.z;
        let distance_squared = lx * lx + ly * ly + lz * lz;
        let length = distance_squared.sqrt();
        let (wx, wy, wz) = (lx / length, ly / length, lz / length);
        let cos_light = -(wx * nl.x + wy * nl.y + wz * nl.z);
        // area_sample returns None on the light (zero distance) and behind it
        valid[lane] = (distance_squared != 0.0) & !(cos_light <= 0.0);
        let scale = cos_light * rect.area / distance_squared;
        wi[0][lane] = wx;
        wi[1][lane] = wy;
        wi[2][lane] = wz;
        distance[lane] = length;
        radiance[0][lane] = rect.radiance.x * scale;
        radiance[1][lane] = rect.radiance.y * scale;
        radiance[2][lane] = rect.radiance.z * scale;
    }
    let (mut cosine, mut lit) = ([0.0; PACKET], [false; PACKET]);
    horizon_lanes(&wi, frames, &mut cosine, &mut lit);
    let valid = mask(&valid);
    LightLanes {
        wi,
        distance,
        radiance,
        cosine,
        limit: [0.0; PACKET],
        valid,
        lit: valid & mask(&lit),
    }
}

/// The limit kernel: [`crate::math::shadow_ray_limit`] of each lane, as the integrator calls it.
#[inline(always)]
fn limit_lanes(lanes: &mut LightLanes, point: &LanePoints, origin: &LanePoints) {
    let (near, far) = (gamma(3), gamma(4));
    // Vec3::max_element's own maximum (not f32::max): the larger, else the second
    let larger = |a: f32, b: f32| if a > b { a } else { b };
    for lane in 0..PACKET {
        let distance = lanes.distance[lane];
        let point = Vec3::new(point[0][lane], point[1][lane], point[2][lane]);
        let origin = Vec3::new(origin[0][lane], origin[1][lane], origin[2][lane]);
        let (wx, wy, wz) = (lanes.wi[0][lane], lanes.wi[1][lane], lanes.wi[2][lane]);
        let (tx, ty, tz) = (
            point.x + wx * distance,
            point.y + wy * distance,
            point.z + wz * distance,
        );
        let (dx, dy, dz) = (tx - origin.x, ty - origin.y, tz - origin.z);
        let length = (dx * dx + dy * dy + dz * dz).sqrt();
        let margin = far * larger(tx.abs(), larger(ty.abs(), tz.abs())) + near * length;
        let limit = (length - margin).max(0.0);
        lanes.limit[lane] = if distance.is_finite() {
            limit
        } else {
            f32::INFINITY
        };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rect_lanes_avx2(
    rect: &RectSampler,
    frames: &LaneFrames,
    u: &[[f32; PACKET]; 2],
) -> LightLanes {
    rect_lanes(rect, frames, u)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn limit_lanes_avx2(lanes: &mut LightLanes, point: &LanePoints, origin: &LanePoints) {
    limit_lanes(lanes, point, origin);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_util::TestRng;
    use crate::math::shadow_ray_limit;

    fn vec(rng: &mut TestRng, r: f32) -> Vec3 {
        rng.point_in(Vec3::splat(-r), Vec3::splat(r))
    }

    fn random_rect(rng: &mut TestRng) -> RectSampler {
        RectSampler::new(
            vec(rng, 2.0),
            vec(rng, 1.5),
            vec(rng, 1.5),
            Color::new(rng.range(0.0, 20.0), 3.0, rng.range(0.0, 1.0)),
        )
    }

    fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    /// Both kernel sets give, lane by lane, the bits of the scalar sample, horizon test and
    /// limit, over random lights and points, including points behind and on the light.
    #[test]
    fn rect_lanes_equal_the_scalar_sample_bit_for_bit() {
        let mut rng = TestRng::new(7);
        let (mut lit_lanes, mut unlit, mut invalid) = (0, 0, 0);
        for case in 0..3000 {
            let rect = random_rect(&mut rng);
            let count = 1 + case % PACKET;
            let us: Vec<Vec2> = (0..count)
                .map(|_| Vec2::new(rng.next_f32(), rng.next_f32()))
                .collect();
            let point = match case % 10 {
                // on the light, at a sampled point
                0 => rect.corner + rect.edge1 * us[0].x + rect.edge2 * us[0].y,
                _ => vec(&mut rng, 3.0),
            };
            let n = vec(&mut rng, 1.0).normalize_or(Vec3::Y);
            let ng = (n + vec(&mut rng, 0.3)).normalize_or(Vec3::Y);
            let origin = point + ng * 1e-4;
            for avx2 in [false, true] {
                let mut lanes = LightLanes::rect_with(&rect, point, &us, n, ng, avx2);
                lanes.limits_with(point, origin, avx2);
                for (lane, &u) in us.iter().enumerate() {
                    let expected = rect.sample(point, u);
                    assert_eq!(lanes.valid & (1 << lane) != 0, expected.is_some(), "{case}");
                    let Some(s) = expected else {
                        invalid += 1;
                        continue;
                    };
                    let got = lanes.sample(lane);
                    assert_eq!(bits(got.wi), bits(s.wi), "{case} lane {lane}");
                    assert_eq!(got.distance.to_bits(), s.distance.to_bits());
                    assert_eq!(bits(got.radiance), bits(s.radiance), "{case} lane {lane}");
                    let cosine = n.dot(s.wi);
                    assert_eq!(lanes.cosine[lane].to_bits(), cosine.to_bits());
                    let lit = !(cosine <= 0.0 || ng.dot(s.wi) <= 0.0);
                    assert_eq!(lanes.lit & (1 << lane) != 0, lit, "{case} lane {lane}");
                    if !lit {
                        unlit += 1;
                        continue;
                    }
                    lit_lanes += 1;
                    let target = point + s.wi * s.distance;
                    let limit = shadow_ray_limit((target - origin).length(), target);
                    assert_eq!(lanes.limit[lane].to_bits(), limit.to_bits(), "{case}");
                }
                assert_eq!(lanes.valid >> count, 0, "lanes past the points stay empty");
            }
        }
        assert!(
            lit_lanes > 2000 && unlit > 2000 && invalid > 300,
            "{lit_lanes} {unlit} {invalid}"
        );
    }

    /// With every lane at its own shading point, normals and shadow-ray origin, both kernel sets
    /// still give each lane the bits of the scalar sample, horizon test and limit at its point;
    /// so do samples drawn one by one.
    #[test]
    fn lanes_at_their_own_points_equal_the_scalar_sample_bit_for_bit() {
        let mut rng = TestRng::new(11);
        let mut lit_lanes = 0;
        for case in 0..1500 {
            let rect = random_rect(&mut rng);
            let count = 1 + case % PACKET;
            let mut frames = LaneFrames::default();
            let (mut u, mut origins) = ([[0.0; PACKET]; 2], [[0.0; PACKET]; 3]);
            let mut lanes_in = Vec::new();
            for lane in 0..count {
                let point = vec(&mut rng, 3.0);
                let n = vec(&mut rng, 1.0).normalize_or(Vec3::Y);
                let ng = (n + vec(&mut rng, 0.3)).normalize_or(Vec3::Y);
                let origin = point + ng * 1e-4;
                let uv = Vec2::new(rng.next_f32(), rng.next_f32());
                frames.set(lane, point, n, ng);
                (u[0][lane], u[1][lane]) = (uv.x, uv.y);
                for axis in 0..3 {
                    origins[axis][lane] = origin[axis];
                }
                lanes_in.push((point, n, ng, origin, uv));
            }
            for avx2 in [false, true] {
                let mut by_rect = LightLanes::rect_at(&rect, &frames, &u, count, avx2);
                let mut one_by_one = LightLanes::from_samples_at(
                    count,
                    |lane| rect.sample(lanes_in[lane].0, lanes_in[lane].4),
                    &frames,
                );
                by_rect.limits_at(&frames.point, &origins, avx2);
                one_by_one.limits_at(&frames.point, &origins, avx2);
                for lanes in [&by_rect, &one_by_one] {
                    assert_eq!(lanes.valid >> count, 0);
                    for (lane, &(point, n, ng, origin, uv)) in lanes_in.iter().enumerate() {
                        let expected = rect.sample(point, uv);
                        assert_eq!(lanes.valid & (1 << lane) != 0, expected.is_some(), "{case}");
                        let Some(s) = expected else { continue };
                        let got = lanes.sample(lane);
                        assert_eq!(bits(got.wi), bits(s.wi), "{case} lane {lane}");
                        assert_eq!(got.distance.to_bits(), s.distance.to_bits());
                        assert_eq!(bits(got.radiance), bits(s.radiance));
                        let cosine = n.dot(s.wi);
                        assert_eq!(lanes.cosine[lane].to_bits(), cosine.to_bits());
                        let lit = !(cosine <= 0.0 || ng.dot(s.wi) <= 0.0);
                        assert_eq!(lanes.lit & (1 << lane) != 0, lit, "{case} lane {lane}");
                        if lit {
                            lit_lanes += 1;
                            let target = point + s.wi * s.distance;
                            let limit = shadow_ray_limit((target - origin).length(), target);
                            assert_eq!(lanes.limit[lane].to_bits(), limit.to_bits(), "{case}");
                        }
                    }
                }
            }
        }
        assert!(lit_lanes > 2000, "{lit_lanes}");
    }

    /// Samples drawn one by one go into their lanes unchanged, and a light at infinity gets an
    /// infinite limit.
    #[test]
    fn sampled_lanes_keep_each_sample_and_an_infinite_light_has_no_limit() {
        let n = Vec3::Y;
        let us = [
            Vec2::new(0.25, 0.5),
            Vec2::new(0.75, 0.5),
            Vec2::new(0.5, 0.5),
        ];
        let sample = |u: Vec2| {
            (u.x < 0.6).then(|| LightSample {
                wi: Vec3::new(u.x - 0.5, 1.0, 0.0).normalize(),
                distance: if u.x < 0.3 { f32::INFINITY } else { 2.0 },
                radiance: Color::splat(u.x),
            })
        };
        for avx2 in [false, true] {
            let mut lanes = LightLanes::from_samples(&us, sample, n, n);
            assert_eq!(lanes.valid, 0b101);
            assert_eq!(lanes.lit, 0b101);
            lanes.limits_with(Vec3::ZERO, Vec3::new(0.0, 1e-4, 0.0), avx2);
            assert_eq!(lanes.limit[0], f32::INFINITY);
            assert!(lanes.limit[2] > 1.99 && lanes.limit[2] < 2.0);
            assert_eq!(bits(lanes.sample(2).radiance), bits(Color::splat(0.5)));
        }
    }
}
