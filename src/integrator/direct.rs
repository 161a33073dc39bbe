//! Direct light at one shading point: each light's and emitter group's samples, their shadow rays
//! in packets ([`crate::scene::Scene::occluded_packet`]), and the environment's samples, as
//! [`Integrator::shade`] adds them (the sum of the crate-level formula over lights).

use super::{Integrator, RayCounters, RayObserver, ShadePoint};
use crate::accel::PACKET;
use crate::color::Color;
use crate::emitters::EmitterGroup;
use crate::environment::Environment;
use crate::explain::observer::{LightSampleRecord, LightSource, ShadowTest};
use crate::light::{Light, LightLanes, LightSample, RectSampler};
use crate::math::{offset_ray_origin, shadow_ray_limit, Ray, Vec2, Vec3};
use crate::sampler::{SampleSet2d, SampleStream, CHUNK};
use crate::scene::ShadowPacket;

impl<'a, O: RayObserver> Integrator<'a, O> {
    /// The light that arrives at `at`, hit by `ray`, from the lights, the emissive surfaces and
    /// the environment, reflected towards the ray: every light's `samples` shadow rays when
    /// `all_samples` (camera-ray hits), else one.
    #[inline(always)]
    pub(super) fn direct_light(
        &self,
        at: &ShadePoint,
        ray: &Ray,
        all_samples: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let mut total = Color::ZERO;
        let mut surface = ShadowOrigin::at(at, ray.time);
        let shading = SampleShading::at(at, ray.direction);
        for (light_index, light) in self.scene.lights().iter().enumerate() {
            let count = if all_samples { light.sample_count() } else { 1 };
            total += self.light_share(
                light_index,
                light,
                count,
                &mut surface,
                &shading,
                stream,
                counters,
            );
        }
        for group in self.scene.emitters().groups() {
            if group.samples == 0 {
                continue;
            }
            let count = if all_samples { group.samples } else { 1 };
            total += self.emitter_share(group, count, &mut surface, &shading, stream, counters);
        }
        if let Some(environment) = self.scene.environment() {
            total += self.environment_light(environment, at, ray, all_samples, stream, counters);
        }
        total
    }

    /// Light `light` (index `light_index`) at the point of `surface`, shaded by `shading`: the
    /// mean of `count` samples drawn from `stream`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn light_share(
        &self,
        light_index: usize,
        light: &Light,
        count: u32,
        surface: &mut ShadowOrigin,
        shading: &SampleShading,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        self.observer
            .light_begin(LightSource::Light(light_index), count);
        let set = stream.next_2d_set(count);
        let point = surface.point;
        let sample = |u| light.sample(point, u);
        // a rect light's constants, made once for the several samples of a packet
        let rect = if count > 1 {
            light.rect_sampler()
        } else {
            None
        };
        let lit = Some(light_index);
        let sum = self.sample_set(&set, sample, rect.as_ref(), lit, surface, shading, counters);
        sum / count as f32
    }

    /// [`Integrator::light_share`] for the emissive surfaces of `group`.
    #[inline]
    pub(super) fn emitter_share(
        &self,
        group: &EmitterGroup,
        count: u32,
        surface: &mut ShadowOrigin,
        shading: &SampleShading,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let ke = &self.scene.material(group.material).ke;
        self.observer
            .light_begin(LightSource::Emitter(group.material), count);
        let set = stream.next_2d_set(count);
        let point = surface.point;
        // the ray stops short of the sampled point, so the emitter does not shadow itself
        let sample = |u| group.sample(point, u, ke);
        let sum = self.sample_set(&set, sample, None, None, surface, shading, counters);
        sum / count as f32
    }

    /// The sum of the shaded, unshadowed values of `sample(u)` over the points of `set` of one
    /// light (`light`: its index) or emitter group (`None`), handed to
    /// [`Integrator::shadowed_samples`] in packets of up to [`PACKET`] points, in order. `rect`:
    /// the light's rect sampling constants, when `sample` is a rect light's.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn sample_set(
        &self,
        set: &SampleSet2d,
        sample: impl Fn(Vec2) -> Option<LightSample> + Copy,
        rect: Option<&RectSampler>,
        light: Option<usize>,
        surface: &mut ShadowOrigin,
        shading: &SampleShading,
        counters: &mut RayCounters,
    ) -> Color {
        let mut sum = Color::ZERO;
        let (mut us, mut drawn) = ([Vec2::ZERO; PACKET], 0);
        let count = set.len() as usize;
        const _: () = assert!(PACKET == CHUNK, "a packet of points is a chunk");
        if count <= PACKET {
            // one packet: the points straight from the kernel, without the iterator's record
            set.first_points(&mut us);
            drawn = count;
        } else {
            for u in set.points() {
                us[drawn] = u;
                drawn += 1;
                if drawn == PACKET {
                    self.shadowed_samples(
                        &us, sample, rect, light, surface, shading, counters, &mut sum,
                    );
                    drawn = 0;
                }
            }
        }
        self.shadowed_samples(
            &us[..drawn],
            sample,
            rect,
            light,
            surface,
            shading,
            counters,
            &mut sum,
        );
        sum
    }

    /// The shadow loop of [`Integrator::direct_light`] for up to [`PACKET`] points `us` of one
    /// light (`light`: its index) or one emitter group (`None`): adds the shaded, unshadowed
    /// value of each `sample(u)` to `sum`, in order. The shadow rays go through the scene as one
    /// packet ([`Scene::occluded_packet`], each answered as alone); the observer then hears of
    /// every sample in order, as when each was traced by itself. Several samples are drawn,
    /// horizon-tested and given their shadow rays' far ends as lanes ([`LightLanes`]; a rect
    /// light's, `rect`, by its vector kernel), bit for bit as one by one.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn shadowed_samples(
        &self,
        us: &[Vec2],
        sample: impl Fn(Vec2) -> Option<LightSample>,
        rect: Option<&RectSampler>,
        light: Option<usize>,
        surface: &mut ShadowOrigin,
        shading: &SampleShading,
        counters: &mut RayCounters,
        sum: &mut Color,
    ) {
        let SampleShading { n, ng, kd, .. } = *shading;
        // a lit sample's record and value; `shadow` says what its ray found
        let finish = |s: &LightSample, cosine: f32, shadow: ShadowTest| -> Color {
            if shadow.blocked {
                self.observer.light_sample(&light_record(
                    s,
                    cosine,
                    Some(shadow),
                    Some(Color::ZERO),
                ));
                return Color::ZERO;
            }
            let (specular, value) = shading.lit_value(s, cosine);
            self.observer.light_sample(&LightSampleRecord {
                diffuse: kd * cosine,
                specular,
                ..light_record(s, cosine, Some(shadow), Some(value))
            });
            value
        };
        let ray_towards = |surface: &mut ShadowOrigin, s: &LightSample| {
            let origin = surface.origin(s.wi);
            let limit = if s.distance.is_finite() {
                shadow_ray_limit(
                    (surface.point + s.wi * s.distance - origin).length(),
                    surface.point + s.wi * s.distance,
                )
            } else {
                f32::INFINITY
            };
            (Ray::with_time(origin, s.wi, surface.time), limit)
        };
        let drawn = us.len();
        if drawn <= 1 {
            // one sample (past the first bounce, point lights): no packet to fill, whose eight
            // lanes would cost more to set up than the one ray
            let Some(&u) = us.first() else { return };
            let Some(s) = sample(u) else { return };
            let cosine = n.dot(s.wi);
            if cosine <= 0.0 || ng.dot(s.wi) <= 0.0 {
                self.observer
                    .light_sample(&light_record(&s, cosine, None, Some(Color::ZERO)));
                *sum += Color::ZERO;
                return;
            }
            let (ray, limit) = ray_towards(surface, &s);
            counters.shadow += 1;
            let blocked = match light {
                None => {
                    counters.emitter += 1;
                    self.scene.occluded(&ray, limit)
                }
                Some(light) => self.scene.occluded_towards_light(&ray, limit, light),
            };
            *sum += finish(
                &s,
                cosine,
                ShadowTest {
                    ray,
                    limit,
                    blocked,
                },
            );
            return;
        }
        let mut lanes = match rect {
            Some(rect) => LightLanes::rect(rect, surface.point, us, n, ng),
            None => LightLanes::from_samples(us, &sample, n, ng),
        };
        // packet_lane[k] is the packet lane of lit sample k
        let mut packet_lane = [usize::MAX; PACKET];
        let mut packet = ShadowPacket::new();
        if lanes.lit != 0 {
            let first = lanes.sample(lanes.lit.trailing_zeros() as usize);
            let origin = surface.origin(first.wi);
            lanes.limits(surface.point, origin);
            let mut lit = lanes.lit;
            while lit != 0 {
                let k = lit.trailing_zeros() as usize;
                lit &= lit - 1;
                let ray = Ray::with_time(origin, lanes.sample(k).wi, surface.time);
                packet_lane[k] = packet.push(ray, lanes.limit[k]);
            }
        }
        counters.shadow += packet.len() as u64;
        if light.is_none() {
            counters.emitter += packet.len() as u64;
        }
        let blocked_lanes = self.scene.occluded_packet(&packet, light);
        for (k, &lane) in packet_lane.iter().enumerate().take(drawn) {
            if lanes.valid & (1 << k) == 0 {
                continue;
            }
            let (s, cosine) = (lanes.sample(k), lanes.cosine[k]);
            if lane == usize::MAX {
                self.observer
                    .light_sample(&light_record(&s, cosine, None, Some(Color::ZERO)));
                *sum += Color::ZERO;
                continue;
            }
            let (ray, limit) = packet.ray(lane);
            let shadow = ShadowTest {
                ray: *ray,
                limit,
                blocked: blocked_lanes & (1 << lane) != 0,
            };
            *sum += finish(&s, cosine, shadow);
        }
    }

    /// The environment's share of [`Integrator::direct_light`]: `samples` shadow rays (one past
    /// camera-ray hits) in directions drawn by [`Environment::sample`], each weighted `L/pdf`.
    #[inline]
    pub(super) fn environment_light(
        &self,
        environment: &Environment,
        at: &ShadePoint,
        ray: &Ray,
        all_samples: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let (point, n, ng, error) = (at.point, at.n, at.ng, at.error);
        let (d, time) = (ray.direction, ray.time);
        let (kd, ks, shininess) = (at.material.kd, at.material.ks, at.material.shininess);
        let count = if all_samples {
            environment.samples()
        } else {
            1
        };
        self.observer.light_begin(LightSource::Environment, count);
        let set = stream.next_2d_set(count);
        let mut sum = Color::ZERO;
        for u in set.points() {
            let Some(sample) = environment.sample(n, u) else {
                continue;
            };
            let cosine = n.dot(sample.wi);
            let record = LightSampleRecord {
                pdf: sample.pdf,
                ..light_record(
                    &LightSample {
                        wi: sample.wi,
                        distance: f32::INFINITY,
                        radiance: sample.radiance,
                    },
                    cosine,
                    None,
                    None,
                )
            };
            if cosine <= 0.0 || ng.dot(sample.wi) <= 0.0 {
                self.observer.light_sample(&record);
                continue;
            }
            let origin = offset_ray_origin(point, ng, error, sample.wi);
            counters.shadow += 1;
            counters.environment += 1;
            let ray = Ray::with_time(origin, sample.wi, time);
            if self.scene.occluded(&ray, f32::INFINITY) {
                self.observer.light_sample(&LightSampleRecord {
                    shadow: Some(ShadowTest {
                        ray,
                        limit: f32::INFINITY,
                        blocked: true,
                    }),
                    ..record
                });
                continue;
            }
            let half = (sample.wi - d).normalize_or_zero();
            let specular = if ks == Color::ZERO {
                Color::ZERO
            } else {
                ks * n.dot(half).max(0.0).powf(shininess)
            };
            let value = sample.radiance * ((kd * cosine + specular) / sample.pdf);
            self.observer.light_sample(&LightSampleRecord {
                shadow: Some(ShadowTest {
                    ray,
                    limit: f32::INFINITY,
                    blocked: false,
                }),
                diffuse: kd * cosine,
                specular,
                value: Some(value),
                ..record
            });
            sum += value;
        }
        sum / count as f32
    }
}

/// Where the shadow rays of one shading point start: the surface point moved out of its error
/// box along the geometric normal, computed once for all of them.
pub(super) struct ShadowOrigin {
    point: Vec3,
    /// Geometric normal on the incoming side.
    ng: Vec3,
    error: Vec3,
    time: f32,
    origin: Option<Vec3>,
}

impl ShadowOrigin {
    /// The shadow rays of `at`, at time `time`; no origin is made until one is asked for.
    #[inline]
    pub(super) fn at(at: &ShadePoint, time: f32) -> Self {
        ShadowOrigin {
            point: at.point,
            ng: at.ng,
            error: at.error,
            time,
            origin: None,
        }
    }

    /// The origin of a shadow ray towards `wi`, which must satisfy `ng·wi > 0`.
    /// [`offset_ray_origin`] depends on the direction only through the sign of `ng·wi`, the
    /// same for every shadow ray traced from this point, so the first one's origin serves all.
    #[inline]
    pub(super) fn origin(&mut self, wi: Vec3) -> Vec3 {
        debug_assert!(self.ng.dot(wi) > 0.0);
        let (point, ng, error) = (self.point, self.ng, self.error);
        let origin = *self
            .origin
            .get_or_insert_with(|| offset_ray_origin(point, ng, error, wi));
        debug_assert_eq!(
            origin.to_array().map(f32::to_bits),
            offset_ray_origin(point, ng, error, wi)
                .to_array()
                .map(f32::to_bits)
        );
        origin
    }
}

/// What shading a light sample at one point needs besides the sample.
#[derive(Clone, Copy)]
pub(super) struct SampleShading {
    /// Shading normal on the incoming side.
    n: Vec3,
    /// Geometric normal on the incoming side.
    ng: Vec3,
    /// The incoming ray's direction.
    d: Vec3,
    kd: Color,
    ks: Color,
    shininess: f32,
}

impl SampleShading {
    /// The shading of light samples at `at`, seen along direction `d`.
    #[inline]
    pub(super) fn at(at: &ShadePoint, d: Vec3) -> Self {
        SampleShading {
            n: at.n,
            ng: at.ng,
            d,
            kd: at.material.kd,
            ks: at.material.ks,
            shininess: at.material.shininess,
        }
    }

    /// The Blinn–Phong highlight and the reflected value of the unblocked light sample `s`,
    /// whose cosine with the shading normal is `cosine`.
    #[inline]
    pub(super) fn lit_value(&self, s: &LightSample, cosine: f32) -> (Color, Color) {
        let specular = if self.ks == Color::ZERO {
            Color::ZERO
        } else {
            let half = (s.wi - self.d).normalize_or_zero();
            self.ks * self.n.dot(half).max(0.0).powf(self.shininess)
        };
        (specular, s.radiance * (self.kd * cosine + specular))
    }
}

/// The observer's record of a light sample, with no shading yet (zero diffuse and specular).
#[inline(always)]
fn light_record(
    sample: &LightSample,
    cosine: f32,
    shadow: Option<ShadowTest>,
    value: Option<Color>,
) -> LightSampleRecord {
    LightSampleRecord {
        wi: sample.wi,
        distance: sample.distance,
        radiance: sample.radiance,
        pdf: 1.0,
        cosine,
        shadow,
        diffuse: Color::ZERO,
        specular: Color::ZERO,
        value,
    }
}
