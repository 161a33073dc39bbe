//! The lecture's `ComputeShading`, with its distribution-ray-tracing extensions.
//!
//! For a ray that hits a surface with material `(ka, kd, ks, p, km, kt, η, gloss)` at point `x`
//! with shading normal `n` (turned towards the incoming ray) the radiance returned is
//!
//! ```text
//! L = ka·A
//!   + Σ_lights (1/N_l) Σ_samples V(x, y_j) · E_j · (kd·max(0, n·l_j) + ks·max(0, n·h_j)^p)
//!   + km · L_reflected
//!   + kt · (R·L_reflected' + (1 − R)·L_refracted)      (L_reflected' alone under total internal reflection)
//! ```
//!
//! where `A` is the ambient light, `E_j` the light sample's irradiance per unit cosine
//! ([`crate::light::LightSample::radiance`]), `V` the shadow-ray visibility, `h_j` the half vector
//! of `l_j` and the direction to the viewer, and `R` Schlick's reflectance. The reflection and
//! refraction terms do not depend on the shadow test. An environment light
//! ([`crate::environment`]) adds `(1/N) Σ_j V(x, ω_j) · L_env(ω_j)/pdf(ω_j) · (kd·max(0, n·ω_j) +
//! ks·max(0, n·h_j)^p)` over its `samples` directions. Rays that leave the scene return the
//! environment's radiance, or else the background; rays that hit an area light's surface from its emitting side return its radiance.
//! Secondary rays are traced while `depth < max_depth` (camera rays have depth 0); past that the
//! term is zero.
//!
//! With `gloss > 0`, reflected and refracted directions are drawn from a lobe around the ideal
//! ones ([`crate::optics::glossy_direction`]); at the first glossy event along a camera path
//! `glossy_samples` rays are averaged, later glossy events send one, and a glossy dielectric past
//! the first glossy event follows the reflected branch with probability `R` and the refracted one
//! otherwise (the same expectation as the weighted sum, without doubling the rays at every bounce).
//! Area lights send their `samples` shadow rays from camera-ray hits and one from deeper hits.
//!
//! The integrator is generic over a [`RayObserver`] that hears of every ray, hit, shading term and
//! light sample, in tracing order (`glint explain` records the ray tree with it, see
//! [`crate::explain`]). Renders use [`NoObserver`], zero-sized with empty hooks, so the render path
//! is monomorphised to the code it had without them; the hooks only receive values computed anyway.

use crate::accel::PACKET;
use crate::color::Color;
use crate::environment::Environment;
use crate::explain::observer::{
    Fresnel, GlossyLobe, LightSampleRecord, LightSource, ShadowTest, TracedKind,
};
pub use crate::explain::observer::{NoObserver, RayObserver};
use crate::light::{LightLanes, LightSample, RectSampler};
use crate::material::schlick_reflectance;
use crate::math::{offset_ray_origin, shadow_ray_limit, Ray, Vec2, Vec3};
use crate::optics::{gloss_exponent, glossy_direction, reflect, refract};
use crate::sampler::{SampleSet2d, SampleStream};
use crate::scene::{Hit, Scene, ShadowPacket};

mod counters;
pub use counters::RayCounters;

/// Which counter a secondary ray goes to.
#[derive(Clone, Copy)]
enum RayKind {
    Reflection,
    Refraction,
}

/// What the secondary rays leaving one hit share.
struct Bounce {
    point: Vec3,
    /// Geometric normal on the incoming side.
    ng: Vec3,
    error: Vec3,
    time: f32,
    depth: u32,
    /// Glossy lobe exponent (infinite: perfectly specular).
    exponent: f32,
    /// Rays per lobe.
    count: u32,
    /// Whether the next glossy event may still send several rays.
    may_split: bool,
}

/// Whitted-style shading with distribution effects over a [`Scene`], reporting to observer `O`
/// (none for a render: [`NoObserver`] compiles to nothing; `glint explain` records the ray tree).
pub struct Integrator<'a, O: RayObserver = NoObserver> {
    scene: &'a Scene,
    observer: O,
}

impl<'a> Integrator<'a> {
    /// An integrator over `scene`.
    pub fn new(scene: &'a Scene) -> Self {
        Integrator {
            scene,
            observer: NoObserver,
        }
    }
}

impl<'a, O: RayObserver> Integrator<'a, O> {
    /// An integrator over `scene` that reports what it traces to `observer`.
    pub fn with_observer(scene: &'a Scene, observer: O) -> Self {
        Integrator { scene, observer }
    }

    /// The observer.
    pub fn observer(&self) -> &O {
        &self.observer
    }

    /// Radiance arriving along a camera ray.
    #[inline]
    pub fn camera_radiance(
        &self,
        ray: &Ray,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let hit = self.scene.intersect(ray, f32::INFINITY);
        self.camera_radiance_from(ray, hit, stream, counters)
    }

    /// [`Integrator::camera_radiance`] for a camera ray whose closest hit `hit` was already found
    /// (by [`Scene::intersect_packet`], with the camera rays of a pixel): the same radiance.
    #[inline]
    pub fn camera_radiance_from(
        &self,
        ray: &Ray,
        hit: Option<Hit<'_>>,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        counters.camera += 1;
        self.observer.ray_begin(TracedKind::Camera, None, ray, 0);
        let radiance = self.shade(ray, hit, 0, true, stream, counters);
        self.observer.ray_end(radiance);
        radiance
    }

    /// `ComputeShading`: radiance arriving along `ray` (unit direction) at recursion `depth`.
    /// `may_split` is true until the first glossy event of the path.
    pub fn radiance(
        &self,
        ray: &Ray,
        depth: u32,
        may_split: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let hit = self.scene.intersect(ray, f32::INFINITY);
        self.shade(ray, hit, depth, may_split, stream, counters)
    }

    /// [`Integrator::radiance`] given the closest hit `hit` of `ray`.
    #[inline(never)]
    fn shade(
        &self,
        ray: &Ray,
        hit: Option<Hit<'_>>,
        depth: u32,
        may_split: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let scene = self.scene;
        let settings = &scene.settings();
        let Some(hit) = hit else {
            let escaped = match scene.environment() {
                Some(environment) => environment.radiance(ray.direction),
                None => settings.background,
            };
            self.observer.miss(escaped);
            return escaped;
        };
        let material = scene.material(hit.material);
        let mut surface = hit.surface_with(material.uses_uv());
        let d = ray.direction;
        let entering = d.dot(surface.geometric_normal) < 0.0;
        self.observer.hit(&hit, &surface, entering);
        if hit.emission != Color::ZERO {
            // one-sided emitters light their front only; spheres are seen from outside
            let emitted = if entering { hit.emission } else { Color::ZERO };
            self.observer.emitter_surface(emitted);
            return emitted;
        }
        // the per-hit coefficients (textures, vertex colour); a normal map bends the normal
        let material = material.shade(&hit, &mut surface);
        let (n, ng) = if entering {
            (surface.shading_normal, surface.geometric_normal)
        } else {
            (-surface.shading_normal, -surface.geometric_normal)
        };
        let point = surface.point;
        let ka = material.ka;
        let mut color = ka * settings.ambient;
        self.observer.ambient(ka, settings.ambient, color);
        if material.ke != Color::ZERO {
            // emissive surfaces emit from both sides (see crate::emitters)
            self.observer.emission(material.ke);
            color += material.ke;
        }

        let kd = material.kd;
        if kd != Color::ZERO || material.ks != Color::ZERO {
            self.observer
                .direct_begin(kd, material.ks, material.shininess);
            color += self.direct_light(
                point,
                n,
                ng,
                surface.error,
                d,
                ray.time,
                depth == 0,
                kd,
                material.ks,
                material.shininess,
                stream,
                counters,
            );
        }

        if depth >= settings.max_depth {
            return color;
        }
        let exponent = gloss_exponent(material.gloss);
        let glossy = exponent.is_finite();
        let bounce = Bounce {
            point,
            ng,
            error: surface.error,
            time: ray.time,
            depth,
            exponent,
            count: if may_split && glossy {
                settings.glossy_samples.max(1)
            } else {
                1
            },
            may_split: may_split && !glossy,
        };
        let reflected_dir = reflect(d, n);

        if material.km != Color::ZERO {
            self.observer.mirror(material.km);
            color += material.km
                * self.lobe(
                    &bounce,
                    reflected_dir,
                    ng,
                    RayKind::Reflection,
                    stream,
                    counters,
                );
        }

        if material.kt != Color::ZERO {
            let (eta_i, eta_t) = if entering {
                (1.0, material.ior)
            } else {
                (material.ior, 1.0)
            };
            let transmitted = match refract(d, n, eta_i, eta_t) {
                // total internal reflection: all of kt goes to the reflected ray
                None => {
                    self.observer
                        .transmission(material.kt, Fresnel::TotalInternalReflection);
                    self.lobe(
                        &bounce,
                        reflected_dir,
                        ng,
                        RayKind::Reflection,
                        stream,
                        counters,
                    )
                }
                Some(t) => {
                    // Schlick's cosine on the less dense side keeps R continuous up to the critical angle
                    let cosine = if eta_i <= eta_t { -d.dot(n) } else { -t.dot(n) };
                    let r = schlick_reflectance(cosine, material.ior);
                    if glossy && !may_split {
                        // past the first glossy event, follow one branch with probability R: the
                        // same expectation without doubling the rays at every bounce
                        let u = stream.next_1d();
                        self.observer
                            .transmission(material.kt, Fresnel::Choice { r, u });
                        if u < r {
                            self.lobe(
                                &bounce,
                                reflected_dir,
                                ng,
                                RayKind::Reflection,
                                stream,
                                counters,
                            )
                        } else {
                            self.lobe(&bounce, t, -ng, RayKind::Refraction, stream, counters)
                        }
                    } else {
                        self.observer
                            .transmission(material.kt, Fresnel::Split { r });
                        let reflected = self.lobe(
                            &bounce,
                            reflected_dir,
                            ng,
                            RayKind::Reflection,
                            stream,
                            counters,
                        );
                        let refracted =
                            self.lobe(&bounce, t, -ng, RayKind::Refraction, stream, counters);
                        reflected * r + refracted * (1.0 - r)
                    }
                }
            };
            color += material.kt * transmitted;
        }
        color
    }

    /// The average radiance over `bounce.count` rays in the lobe around `ideal`, kept on the side
    /// of the surface that `side` points to.
    #[inline]
    fn lobe(
        &self,
        bounce: &Bounce,
        ideal: Vec3,
        side: Vec3,
        kind: RayKind,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let mut trace = |direction: Vec3, stream: &mut SampleStream| {
            match kind {
                RayKind::Reflection => counters.reflection += 1,
                RayKind::Refraction => counters.refraction += 1,
            }
            let origin = offset_ray_origin(bounce.point, bounce.ng, bounce.error, direction);
            let ray = Ray::with_time(origin, direction, bounce.time);
            let (traced, lobe) = match (bounce.exponent.is_finite(), kind) {
                (false, RayKind::Reflection) => (TracedKind::Reflection, None),
                (false, RayKind::Refraction) => (TracedKind::Refraction, None),
                (true, RayKind::Reflection) => (TracedKind::Glossy, Some(GlossyLobe::Reflection)),
                (true, RayKind::Refraction) => (TracedKind::Glossy, Some(GlossyLobe::Refraction)),
            };
            self.observer
                .ray_begin(traced, lobe, &ray, bounce.depth + 1);
            let radiance =
                self.radiance(&ray, bounce.depth + 1, bounce.may_split, stream, counters);
            self.observer.ray_end(radiance);
            radiance
        };
        if !bounce.exponent.is_finite() {
            self.observer.lobe_begin(false, 1);
            let radiance = trace(ideal, stream);
            self.observer.lobe_end();
            return radiance;
        }
        self.observer.lobe_begin(true, bounce.count);
        let set = stream.next_2d_set(bounce.count);
        let mut sum = Color::ZERO;
        for u in set.points() {
            sum += trace(glossy_direction(ideal, bounce.exponent, side, u), stream);
        }
        self.observer.lobe_end();
        sum / bounce.count as f32
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn direct_light(
        &self,
        point: Vec3,
        n: Vec3,
        ng: Vec3,
        error: Vec3,
        d: Vec3,
        time: f32,
        all_samples: bool,
        kd: Color,
        ks: Color,
        shininess: f32,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let mut total = Color::ZERO;
        let mut surface = ShadowOrigin {
            point,
            ng,
            error,
            time,
            origin: None,
        };
        let shading = SampleShading {
            n,
            ng,
            d,
            kd,
            ks,
            shininess,
        };
        for (light_index, light) in self.scene.lights().iter().enumerate() {
            let count = if all_samples { light.sample_count() } else { 1 };
            self.observer
                .light_begin(LightSource::Light(light_index), count);
            let set = stream.next_2d_set(count);
            let sample = |u| light.sample(point, u);
            // a rect light's constants, made once for the several samples of a packet
            let rect = if count > 1 {
                light.rect_sampler()
            } else {
                None
            };
            let lit = Some(light_index);
            let sum = self.sample_set(
                &set,
                sample,
                rect.as_ref(),
                lit,
                &mut surface,
                &shading,
                counters,
            );
            total += sum / count as f32;
        }
        for group in self.scene.emitters().groups() {
            if group.samples == 0 {
                continue;
            }
            let ke = &self.scene.material(group.material).ke;
            let count = if all_samples { group.samples } else { 1 };
            self.observer
                .light_begin(LightSource::Emitter(group.material), count);
            let set = stream.next_2d_set(count);
            // the ray stops short of the sampled point, so the emitter does not shadow itself
            let sample = |u| group.sample(point, u, ke);
            let sum = self.sample_set(&set, sample, None, None, &mut surface, &shading, counters);
            total += sum / count as f32;
        }
        if let Some(environment) = self.scene.environment() {
            total += self.environment_light(
                environment,
                point,
                n,
                ng,
                error,
                d,
                time,
                all_samples,
                kd,
                ks,
                shininess,
                stream,
                counters,
            );
        }
        total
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
        let SampleShading {
            n,
            ng,
            d,
            kd,
            ks,
            shininess,
        } = *shading;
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
            let half = (s.wi - d).normalize_or_zero();
            let specular = if ks == Color::ZERO {
                Color::ZERO
            } else {
                ks * n.dot(half).max(0.0).powf(shininess)
            };
            let value = s.radiance * (kd * cosine + specular);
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
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn environment_light(
        &self,
        environment: &Environment,
        point: Vec3,
        n: Vec3,
        ng: Vec3,
        error: Vec3,
        d: Vec3,
        time: f32,
        all_samples: bool,
        kd: Color,
        ks: Color,
        shininess: f32,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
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
struct ShadowOrigin {
    point: Vec3,
    /// Geometric normal on the incoming side.
    ng: Vec3,
    error: Vec3,
    time: f32,
    origin: Option<Vec3>,
}

impl ShadowOrigin {
    /// The origin of a shadow ray towards `wi`, which must satisfy `ng·wi > 0`.
    /// [`offset_ray_origin`] depends on the direction only through the sign of `ng·wi`, the
    /// same for every shadow ray traced from this point, so the first one's origin serves all.
    #[inline]
    fn origin(&mut self, wi: Vec3) -> Vec3 {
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
struct SampleShading {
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
