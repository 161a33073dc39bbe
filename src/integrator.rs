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
//! With `fresnel = "choose"` every dielectric event follows one branch so.
//! Area lights send their `samples` shadow rays from camera-ray hits and one from deeper hits.
//!
//! The integrator is generic over a [`RayObserver`] that hears of every ray, hit, shading term and
//! light sample, in tracing order (`glint explain` records the ray tree with it, see
//! [`crate::explain`]). Renders use [`NoObserver`], zero-sized with empty hooks, so the render path
//! is monomorphised to the code it had without them; the hooks only receive values computed anyway.

use crate::color::Color;
use crate::explain::observer::{Fresnel, GlossyLobe, TracedKind};
pub use crate::explain::observer::{NoObserver, RayObserver};
use crate::material::schlick_reflectance;
use crate::math::{offset_ray_origin, Ray, Vec3};
use crate::optics::{gloss_exponent, glossy_direction, reflect, refract};
use crate::sampler::SampleStream;
use crate::scene::{FresnelMode, Hit, RenderSettings, Scene};
use crate::shading::Shading;

mod bounce_packet;
mod camera_packet;
mod counters;
mod direct;
pub use counters::RayCounters;

/// Which counter a secondary ray goes to.
#[derive(Clone, Copy)]
enum RayKind {
    Reflection,
    Refraction,
}

/// What the secondary rays leaving one hit share.
#[derive(Clone, Copy)]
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
    /// Whether a dielectric here follows one Fresnel branch (past the path's first glossy event,
    /// or everywhere under `fresnel = "choose"`) rather than both.
    chooses_branch: bool,
}

impl RayKind {
    /// Counts one ray of this kind.
    #[inline(always)]
    fn count(self, counters: &mut RayCounters) {
        match self {
            RayKind::Reflection => counters.reflection += 1,
            RayKind::Refraction => counters.refraction += 1,
        }
    }
}

impl Bounce {
    /// What the rays leaving `point` (hit by `ray` at recursion `depth`) share; `may_split` is
    /// true until the path's first glossy event, which sends `settings.glossy_samples` rays per
    /// lobe.
    #[inline(always)]
    fn leaving(
        point: &ShadePoint,
        ray: &Ray,
        depth: u32,
        may_split: bool,
        settings: &RenderSettings,
    ) -> Bounce {
        let exponent = gloss_exponent(point.material.gloss);
        let glossy = exponent.is_finite();
        Bounce {
            point: point.point,
            ng: point.ng,
            error: point.error,
            time: ray.time,
            depth,
            exponent,
            count: if may_split && glossy {
                settings.glossy_samples.max(1)
            } else {
                1
            },
            may_split: may_split && !glossy,
            chooses_branch: (glossy && !may_split) || settings.fresnel == FresnelMode::Choose,
        }
    }

    /// The secondary ray leaving in `direction`, its origin offset to the direction's side.
    #[inline(always)]
    fn ray(&self, direction: Vec3) -> Ray {
        let origin = offset_ray_origin(self.point, self.ng, self.error, direction);
        Ray::with_time(origin, direction, self.time)
    }
}

/// How a transmissive surface divides `kt` between its reflected and refracted rays.
#[derive(Clone, Copy)]
enum Dielectric {
    /// Total internal reflection: all of it goes to the reflected ray.
    TotalInternalReflection,
    /// Schlick's reflectance `r` to the reflected ray, the rest along `refracted`.
    Split { refracted: Vec3, r: f32 },
}

impl Dielectric {
    /// The division for a ray of direction `d` meeting `material` where the shading normal on
    /// its side is `n`; `entering` says whether it arrives from outside.
    #[inline(always)]
    fn at(material: &Shading, d: Vec3, n: Vec3, entering: bool) -> Dielectric {
        let (eta_i, eta_t) = if entering {
            (1.0, material.ior)
        } else {
            (material.ior, 1.0)
        };
        match refract(d, n, eta_i, eta_t) {
            None => Dielectric::TotalInternalReflection,
            Some(t) => {
                // Schlick's cosine on the less dense side keeps R continuous up to the critical angle
                let cosine = if eta_i <= eta_t { -d.dot(n) } else { -t.dot(n) };
                Dielectric::Split {
                    refracted: t,
                    r: schlick_reflectance(cosine, material.ior),
                }
            }
        }
    }
}

/// A surface point that [`Integrator::shade`] lights: what its direct light and its bounces need.
struct ShadePoint {
    /// The material's coefficients at the point.
    material: Shading,
    point: Vec3,
    /// Shading normal on the incoming side.
    n: Vec3,
    /// Geometric normal on the incoming side.
    ng: Vec3,
    /// The point's rounding-error box.
    error: Vec3,
    /// Whether the ray arrived from the geometric normal's side.
    entering: bool,
    /// The radiance so far: ambient and emitted light.
    color: Color,
}

impl ShadePoint {
    /// Whether the point reflects light from the lights (diffusely or in a highlight).
    #[inline]
    fn needs_direct_light(&self) -> bool {
        self.material.kd != Color::ZERO || self.material.ks != Color::ZERO
    }
}

/// Whitted-style shading with distribution effects over a [`Scene`], reporting to observer `O`
/// (none for a render: [`NoObserver`] compiles to nothing; `glint explain` records the ray tree).
pub struct Integrator<'a, O: RayObserver = NoObserver> {
    scene: &'a Scene,
    observer: O,
    /// How [`Integrator::camera_radiance_packet`] shades a packet's camera hits together.
    packets: camera_packet::Together,
    /// Whether the render path runs its AVX2 copies ([`Scene::uses_avx2`]).
    avx2: bool,
}

impl<'a> Integrator<'a> {
    /// An integrator over `scene`.
    pub fn new(scene: &'a Scene) -> Self {
        Integrator {
            scene,
            observer: NoObserver,
            packets: camera_packet::Together::for_scene(scene),
            avx2: scene.uses_avx2(),
        }
    }
}

impl<'a, O: RayObserver> Integrator<'a, O> {
    /// An integrator over `scene` that reports what it traces to `observer`.
    pub fn with_observer(scene: &'a Scene, observer: O) -> Self {
        Integrator {
            scene,
            observer,
            packets: camera_packet::Together::for_scene(scene),
            avx2: scene.uses_avx2(),
        }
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
    #[inline(always)]
    fn shade(
        &self,
        ray: &Ray,
        hit: Option<Hit<'_>>,
        depth: u32,
        may_split: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let mut found = None;
        if let Some(radiance) = self.surface_point(ray, &hit, &mut found) {
            return radiance;
        }
        let point = found.as_mut().expect("surface_point found a point");
        if point.needs_direct_light() {
            self.observer.direct_begin(
                point.material.kd,
                point.material.ks,
                point.material.shininess,
            );
            point.color += self.direct_light(point, ray, depth == 0, stream, counters);
        }
        self.bounces(ray, point, depth, may_split, stream, counters)
    }

    crate::accel::kernels::avx2_twin! {
    /// The first part of [`Integrator::shade`]: the surface that `ray` hits (`hit`), its material
    /// shaded there and its ambient and emitted light, written to `point`; or the whole radiance
    /// when the ray escapes or meets an area light's surface (and `point` is left alone).
    ///
    /// The point is written in place rather than returned: a returned record is stored piece by
    /// piece and then copied whole, which reads it back straddling those stores and stalls.
    fn surface_point(&self, ray: &Ray, hit: &Option<Hit<'_>>, point: &mut Option<ShadePoint>)
        -> Option<Color>
        => surface_point_avx2, surface_point_baseline if self.avx2;
    {
        let scene = self.scene;
        let settings = &scene.settings();
        let Some(hit) = hit else {
            let escaped = match scene.environment() {
                Some(environment) => environment.radiance(ray.direction),
                None => settings.background,
            };
            self.observer.miss(escaped);
            return Some(escaped);
        };
        let known = scene.hit_material(hit.material);
        let surface = hit.surface_with(known.uses_uv);
        let d = ray.direction;
        let entering = d.dot(surface.geometric_normal) < 0.0;
        self.observer.hit(hit, &surface, entering);
        if hit.emission != Color::ZERO {
            // one-sided emitters light their front only; spheres are seen from outside
            let emitted = if entering { hit.emission } else { Color::ZERO };
            self.observer.emitter_surface(emitted);
            return Some(emitted);
        }
        // the per-hit coefficients (textures, vertex colour); a normal map bends the normal.
        // Only the shading call sees the surface by reference: a surface kept in memory for it
        // is stored and read back in differently split pieces, which stalls every hit.
        // A constant record is copied once, from the scene's table into the point: a copy
        // through a local would read its odd-sized tail back straddling two stores.
        let evaluated;
        let (material, shading_normal) = match &known.constant {
            Some(shading) if !hit.has_vertex_colors() => (shading, surface.shading_normal),
            _ => {
                let mut shaded = surface;
                evaluated = scene.material(hit.material).shade(hit, &mut shaded);
                (&evaluated, shaded.shading_normal)
            }
        };
        let (n, ng) = if entering {
            (shading_normal, surface.geometric_normal)
        } else {
            (-shading_normal, -surface.geometric_normal)
        };
        let ka = material.ka;
        let mut color = ka * settings.ambient;
        self.observer.ambient(ka, settings.ambient, color);
        if material.ke != Color::ZERO {
            // emissive surfaces emit from both sides (see crate::emitters)
            self.observer.emission(material.ke);
            color += material.ke;
        }
        *point = Some(ShadePoint {
            material: *material,
            point: surface.point,
            n,
            ng,
            error: surface.error,
            entering,
            color,
        });
        None
    }
    }

    /// The last part of [`Integrator::shade`]: `point.color` plus the mirror and transmitted
    /// light that arrives at `point` (hit by `ray` at recursion `depth`).
    #[inline(always)]
    fn bounces(
        &self,
        ray: &Ray,
        point: &ShadePoint,
        depth: u32,
        may_split: bool,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> Color {
        let settings = &self.scene.settings();
        let mut color = point.color;
        if depth >= settings.max_depth {
            return color;
        }
        let (material, d, n, ng, entering) = (
            &point.material,
            ray.direction,
            point.n,
            point.ng,
            point.entering,
        );
        let bounce = Bounce::leaving(point, ray, depth, may_split, settings);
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
            let transmitted = match Dielectric::at(material, d, n, entering) {
                // total internal reflection: all of kt goes to the reflected ray
                Dielectric::TotalInternalReflection => {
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
                Dielectric::Split { refracted: t, r } => {
                    if bounce.chooses_branch {
                        // follow one branch with probability R: the same expectation without
                        // doubling the rays at every bounce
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
            kind.count(counters);
            let ray = bounce.ray(direction);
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
}
