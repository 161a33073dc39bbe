//! The integrator's observer hooks: what [`crate::integrator::Integrator`] reports while it
//! traces, so that `glint explain` can rebuild the tree of rays behind one pixel sample.
//!
//! Every method has an empty default body. The renderer uses [`NoObserver`], a zero-sized type,
//! and the integrator is generic over the observer, so the calls are monomorphised away: the
//! render path computes nothing extra (the hooks receive only values the integrator already has).
//! Methods take `&self` so that the integrator's own methods keep `&self`; an observer that
//! records keeps its state in a `RefCell`.

use crate::color::Color;
use crate::geometry::SurfaceHit;
use crate::material::MaterialId;
use crate::math::{Ray, Vec3};
use crate::scene::Hit;

/// Why a ray was traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TracedKind {
    /// A primary ray from the camera.
    Camera,
    /// An ideal mirror reflection (from `km`, or the Fresnel-reflected part at a dielectric).
    Reflection,
    /// An ideal refraction.
    Refraction,
    /// A ray drawn from a glossy lobe (`gloss > 0`); see [`GlossyLobe`] for which one.
    Glossy,
}

/// Which ideal direction a glossy ray's lobe is centred on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GlossyLobe {
    /// Around the mirror direction.
    Reflection,
    /// Around the refracted direction.
    Refraction,
}

/// Where the light of a direct-lighting sample comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightSource {
    /// Light `index` of [`crate::scene::Scene::lights`].
    Light(usize),
    /// The emissive surfaces of one material ([`crate::emitters`]).
    Emitter(MaterialId),
    /// The environment light.
    Environment,
}

/// How a dielectric splits `kt` between reflection and refraction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum Fresnel {
    /// Total internal reflection: all of `kt` goes to the reflected lobe.
    TotalInternalReflection,
    /// Both lobes are traced: `R·reflected + (1 − R)·refracted`.
    Split {
        /// Schlick's reflectance.
        r: f32,
    },
    /// Past the first glossy event one lobe is followed: reflection when `u < R`.
    Choice {
        /// Schlick's reflectance.
        r: f32,
        /// The sample value drawn for the choice.
        u: f32,
    },
}

/// The shadow ray of one direct-lighting sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowTest {
    /// The ray as traced.
    pub ray: Ray,
    /// Its far end (infinite towards directional lights and the environment).
    pub limit: f32,
    /// Whether something blocked it.
    pub blocked: bool,
}

/// One light sample at a shading point, as the integrator shaded it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSampleRecord {
    /// Unit direction towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point (infinite for directional lights and the environment).
    pub distance: f32,
    /// The sample's radiance estimate `E` (for the environment: `L`, to be divided by `pdf`).
    pub radiance: Color,
    /// The environment sample's density (1 for other lights).
    pub pdf: f32,
    /// `n·wi`.
    pub cosine: f32,
    /// The shadow ray (`None`: the light is below the horizon and none was traced).
    pub shadow: Option<ShadowTest>,
    /// `kd·cosθ` (zero when below the horizon or blocked).
    pub diffuse: Color,
    /// `ks·max(0, n·h)^p` (zero when below the horizon or blocked).
    pub specular: Color,
    /// What was added to the light's sample sum (`None`: nothing was added).
    pub value: Option<Color>,
}

/// Hooks called by the integrator, in tracing order. See the module documentation.
pub trait RayObserver {
    /// A ray is about to be traced at recursion `depth` (camera rays: 0).
    #[inline(always)]
    fn ray_begin(&self, _kind: TracedKind, _lobe: Option<GlossyLobe>, _ray: &Ray, _depth: u32) {}
    /// The ray of the matching [`RayObserver::ray_begin`] returned `radiance`.
    #[inline(always)]
    fn ray_end(&self, _radiance: Color) {}
    /// The ray left the scene and returned `radiance` (the environment's, or the background).
    #[inline(always)]
    fn miss(&self, _radiance: Color) {}
    /// The ray hit a surface; `entering` is whether it hit the front (geometric normal side).
    #[inline(always)]
    fn hit(&self, _hit: &Hit, _surface: &SurfaceHit, _entering: bool) {}
    /// The surface hit is an area light's and the ray returns `radiance` (zero from the back).
    #[inline(always)]
    fn emitter_surface(&self, _radiance: Color) {}
    /// The ambient term `ka·A = value`.
    #[inline(always)]
    fn ambient(&self, _ka: Color, _ambient: Color, _value: Color) {}
    /// The emissive material's `ke` added to the radiance.
    #[inline(always)]
    fn emission(&self, _ke: Color) {}
    /// Direct lighting starts, with the surface's `kd`, `ks` and shininess.
    #[inline(always)]
    fn direct_begin(&self, _kd: Color, _ks: Color, _shininess: f32) {}
    /// The samples of one light source start; their sum is divided by `count`.
    #[inline(always)]
    fn light_begin(&self, _source: LightSource, _count: u32) {}
    /// One light sample was shaded.
    #[inline(always)]
    fn light_sample(&self, _record: &LightSampleRecord) {}
    /// The mirror term `km·L_reflected` follows (its lobe comes next).
    #[inline(always)]
    fn mirror(&self, _km: Color) {}
    /// The transmission term `kt·(…)` follows, split as `fresnel` says (its lobes come next).
    #[inline(always)]
    fn transmission(&self, _kt: Color, _fresnel: Fresnel) {}
    /// A lobe of `count` rays starts (one ray when `glossy` is false).
    #[inline(always)]
    fn lobe_begin(&self, _glossy: bool, _count: u32) {}
    /// The lobe's rays are traced.
    #[inline(always)]
    fn lobe_end(&self) {}
}

/// The observer of an ordinary render: sees nothing, costs nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl RayObserver for NoObserver {}
