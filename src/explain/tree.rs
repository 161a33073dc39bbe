//! The ray tree of one pixel sample: its records, the [`Recorder`] observer that builds it from the
//! integrator's hooks, the exact re-evaluation of the sample's radiance from the recorded terms,
//! and each branch's weight in the pixel.
//!
//! **What is exact.** [`RayNode::evaluate`] recomputes a ray's radiance from the recorded terms
//! with the integrator's own f32 operations in the integrator's order (`ka·A`, `+ ke`, `+ Σ
//! lights (Σ samples)/N`, `+ km·lobe`, `+ kt·(R·refl + (1 − R)·refr)`, lobes averaged as traced), so
//! for the camera ray it equals, bit for bit, the radiance the integrator returned: the value the
//! renderer hands to the film (`PixelSum::add_sample(radiance, filter_weight)`; the filter weight
//! is reported beside it, not folded in). The per-branch contributions ([`RayNode::throughput`]
//! times a term) are for reading: a flat sum of products rounds differently from the nested
//! expression, so they agree with the total to rounding only.

use std::cell::RefCell;

use super::observer::{
    Fresnel, GlossyLobe, LightSampleRecord, LightSource, RayObserver, TracedKind,
};
use crate::color::Color;
use crate::geometry::SurfaceHit;
use crate::light::Light;
use crate::material::MaterialId;
use crate::math::{Ray, Vec2, Vec3};
use crate::scene::{Hit, ObjectKind, Scene};

/// One traced ray and everything below it.
#[derive(Clone, Debug, PartialEq)]
pub struct RayNode {
    /// Why it was traced.
    pub kind: TracedKind,
    /// For glossy rays, the lobe they were drawn from.
    pub lobe: Option<GlossyLobe>,
    /// Origin.
    pub origin: Vec3,
    /// Unit direction.
    pub direction: Vec3,
    /// Shutter time.
    pub time: f32,
    /// Recursion depth (camera rays: 0).
    pub depth: u32,
    /// What it hit.
    pub outcome: Outcome,
    /// The radiance the integrator returned for it.
    pub radiance: Color,
    /// Its weight in the sample's radiance: the product of the `km`, `kt`, Fresnel and lobe
    /// averaging factors on the way from the camera (1 for the camera ray).
    pub throughput: Color,
}

/// What a ray found.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The ray left the scene and returned the environment's radiance or the background.
    Miss(Color),
    /// The ray hit a surface.
    Surface(Box<SurfaceRecord>),
}

/// A hit and its shading.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceRecord {
    /// The top-level object hit (index into [`Scene::objects`]; `None` if it could not be told).
    pub object: Option<usize>,
    /// A readable name: `objects[i] (kind)`.
    pub object_name: String,
    /// The material's id.
    pub material_id: MaterialId,
    /// The material's name.
    pub material: String,
    /// Ray parameter of the hit.
    pub t: f32,
    /// The hit point.
    pub point: Vec3,
    /// Geometric normal as the shape reports it (outward).
    pub geometric_normal: Vec3,
    /// Shading normal as the shape reports it.
    pub shading_normal: Vec3,
    /// Texture coordinates.
    pub uv: Vec2,
    /// Whether the ray hit the front (the geometric normal's side).
    pub entering: bool,
    /// For an area light's surface, the radiance returned (and nothing else is shaded).
    pub emitter: Option<Color>,
    /// `(ka, A, ka·A)`.
    pub ambient: (Color, Color, Color),
    /// The material's `ke`, when it emits.
    pub emission: Option<Color>,
    /// Direct lighting, when `kd` or `ks` is non-zero.
    pub direct: Option<Direct>,
    /// Whether secondary rays were cut because the ray is at `max_depth`.
    pub depth_limited: bool,
    /// The mirror coefficient `km`, when a mirror lobe was traced.
    pub mirror: Option<Color>,
    /// `kt` and how it was split, when transmission was traced.
    pub transmission: Option<(Color, Fresnel)>,
    /// The lobes traced, in order (mirror first, then transmission's).
    pub lobes: Vec<Lobe>,
}

/// Direct lighting at a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct Direct {
    /// Diffuse coefficient.
    pub kd: Color,
    /// Specular coefficient.
    pub ks: Color,
    /// Phong exponent.
    pub shininess: f32,
    /// Each light source's samples, in the integrator's order.
    pub sources: Vec<LightGroup>,
}

/// The samples of one light source.
#[derive(Clone, Debug, PartialEq)]
pub struct LightGroup {
    /// Which source.
    pub source: LightSource,
    /// A readable name: `lights[i] (kind)`, `emitters of material "m"`, `environment`.
    pub name: String,
    /// The divisor of the sample sum.
    pub count: u32,
    /// The samples that produced a light sample (a light may decline one).
    pub samples: Vec<LightSampleView>,
}

/// One light sample with its blocker's name.
#[derive(Clone, Debug, PartialEq)]
pub struct LightSampleView {
    /// As the integrator shaded it.
    pub record: LightSampleRecord,
    /// What blocked the shadow ray, when it was blocked: `objects[i] (kind)`.
    pub blocker: Option<String>,
}

/// Which term a lobe's rays belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LobeRole {
    /// `km · L`.
    Mirror,
    /// `kt · L` under total internal reflection.
    TotalInternalReflection,
    /// `kt · R · L`.
    FresnelReflection,
    /// `kt · (1 − R) · L`.
    FresnelRefraction,
    /// `kt · L`, the reflected branch chosen with probability R.
    ChosenReflection,
    /// `kt · L`, the refracted branch chosen with probability 1 − R.
    ChosenRefraction,
}

/// The rays of one lobe: one ideal ray, or `count` glossy rays averaged.
#[derive(Clone, Debug, PartialEq)]
pub struct Lobe {
    /// Its term.
    pub role: LobeRole,
    /// Whether its rays are glossy (then averaged over `count`).
    pub glossy: bool,
    /// The divisor.
    pub count: u32,
    /// The rays.
    pub rays: Vec<RayNode>,
}

impl RayNode {
    /// The ray's radiance recomputed from the recorded terms with the integrator's operations
    /// (bit-identical to [`RayNode::radiance`] when the recording is complete).
    pub fn evaluate(&self) -> Color {
        let s = match &self.outcome {
            Outcome::Miss(radiance) => return *radiance,
            Outcome::Surface(s) => s,
        };
        if let Some(emitted) = s.emitter {
            return emitted;
        }
        let mut color = s.ambient.2;
        if let Some(ke) = s.emission {
            color += ke;
        }
        if let Some(direct) = &s.direct {
            color += direct.evaluate();
        }
        let mut lobes = s.lobes.iter();
        let mut next = || lobes.next().map_or(Color::ZERO, Lobe::evaluate);
        if let Some(km) = s.mirror {
            color += km * next();
        }
        if let Some((kt, fresnel)) = s.transmission {
            let transmitted = match fresnel {
                Fresnel::Split { r } => {
                    let reflected = next();
                    let refracted = next();
                    reflected * r + refracted * (1.0 - r)
                }
                _ => next(),
            };
            color += kt * transmitted;
        }
        color
    }

    /// The rays of the tree, depth first (this one first).
    pub fn walk(&self) -> Vec<&RayNode> {
        let mut out = vec![self];
        if let Outcome::Surface(s) = &self.outcome {
            for lobe in &s.lobes {
                for ray in &lobe.rays {
                    out.extend(ray.walk());
                }
            }
        }
        out
    }

    /// The terms this ray adds itself, before its secondary rays: `ka·A + ke + direct` (or what
    /// it returned when it missed or hit an emitter), in the integrator's order.
    pub fn local(&self) -> Color {
        match &self.outcome {
            Outcome::Miss(radiance) => *radiance,
            Outcome::Surface(s) => {
                if let Some(emitted) = s.emitter {
                    return emitted;
                }
                let mut color = s.ambient.2;
                if let Some(ke) = s.emission {
                    color += ke;
                }
                if let Some(direct) = &s.direct {
                    color += direct.evaluate();
                }
                color
            }
        }
    }

    /// This ray's own share of the sample's radiance: `throughput · local()`.
    pub fn contribution(&self) -> Color {
        self.throughput * self.local()
    }

    fn assign_throughput(&mut self, weight: Color) {
        self.throughput = weight;
        let Outcome::Surface(s) = &mut self.outcome else {
            return;
        };
        let (mirror, transmission) = (s.mirror, s.transmission);
        for lobe in &mut s.lobes {
            let factor = match (lobe.role, mirror, transmission) {
                (LobeRole::Mirror, Some(km), _) => km,
                (LobeRole::FresnelReflection, _, Some((kt, Fresnel::Split { r }))) => kt * r,
                (LobeRole::FresnelRefraction, _, Some((kt, Fresnel::Split { r }))) => {
                    kt * (1.0 - r)
                }
                (_, _, Some((kt, _))) => kt,
                _ => Color::ZERO,
            };
            let per_ray = weight * factor / lobe.count as f32;
            for ray in &mut lobe.rays {
                ray.assign_throughput(per_ray);
            }
        }
    }
}

impl Lobe {
    /// The lobe's radiance as the integrator averages it.
    pub fn evaluate(&self) -> Color {
        if !self.glossy {
            return self.rays.first().map_or(Color::ZERO, RayNode::evaluate);
        }
        let mut sum = Color::ZERO;
        for ray in &self.rays {
            sum += ray.evaluate();
        }
        sum / self.count as f32
    }
}

impl Direct {
    /// The direct-lighting sum as the integrator forms it.
    pub fn evaluate(&self) -> Color {
        let mut total = Color::ZERO;
        for group in &self.sources {
            total += group.evaluate();
        }
        total
    }
}

impl LightGroup {
    /// The source's sample mean, as the integrator forms it.
    pub fn evaluate(&self) -> Color {
        let mut sum = Color::ZERO;
        for sample in &self.samples {
            if let Some(value) = sample.record.value {
                sum += value;
            }
        }
        sum / self.count as f32
    }
}

/// A readable name for top-level object `index`.
pub fn object_name(scene: &Scene, index: usize) -> String {
    let kind = match &scene.objects()[index].kind {
        ObjectKind::Shape(shape) => shape.type_name(),
        ObjectKind::Mesh(_) => "mesh",
        ObjectKind::Instance { .. } => "instance",
    };
    format!("objects[{index}] ({kind})")
}

/// A readable name for a light source.
pub fn source_name(scene: &Scene, source: LightSource) -> String {
    match source {
        LightSource::Light(index) => {
            let kind = match &scene.lights()[index] {
                Light::Point { .. } => "point",
                Light::Directional { .. } => "directional",
                Light::Rect { .. } => "rect",
                Light::Disk { .. } => "disk",
                Light::Sphere { .. } => "sphere",
                Light::Spot(_) => "spot",
            };
            format!("lights[{index}] ({kind})")
        }
        LightSource::Emitter(material) => {
            format!("emitters of material \"{}\"", scene.material(material).name)
        }
        LightSource::Environment => "environment".to_string(),
    }
}

/// A ray being traced, with the lobe collecting its children.
struct Frame {
    node: RayNode,
    open_lobe: Option<Lobe>,
}

#[derive(Default)]
struct State {
    stack: Vec<Frame>,
    finished: Option<RayNode>,
}

/// The observer that records the ray tree of one camera ray.
pub struct Recorder<'s> {
    scene: &'s Scene,
    state: RefCell<State>,
}

impl<'s> Recorder<'s> {
    /// A recorder over `scene` (used to name objects, materials and blockers).
    pub fn new(scene: &'s Scene) -> Self {
        Recorder {
            scene,
            state: RefCell::new(State::default()),
        }
    }

    /// The tree of the last camera ray traced, with the throughputs filled in (`None` if no ray
    /// finished).
    pub fn take(&self) -> Option<RayNode> {
        let mut root = self.state.borrow_mut().finished.take()?;
        root.assign_throughput(Color::ONE);
        Some(root)
    }

    fn with_surface(&self, f: impl FnOnce(&mut SurfaceRecord)) {
        let mut state = self.state.borrow_mut();
        if let Some(Frame { node, .. }) = state.stack.last_mut() {
            if let Outcome::Surface(s) = &mut node.outcome {
                f(s);
            }
        }
    }
}

impl RayObserver for Recorder<'_> {
    fn ray_begin(&self, kind: TracedKind, lobe: Option<GlossyLobe>, ray: &Ray, depth: u32) {
        self.state.borrow_mut().stack.push(Frame {
            node: RayNode {
                kind,
                lobe,
                origin: ray.origin,
                direction: ray.direction,
                time: ray.time,
                depth,
                outcome: Outcome::Miss(Color::ZERO),
                radiance: Color::ZERO,
                throughput: Color::ZERO,
            },
            open_lobe: None,
        });
    }

    fn ray_end(&self, radiance: Color) {
        let mut state = self.state.borrow_mut();
        let Some(mut frame) = state.stack.pop() else {
            return;
        };
        frame.node.radiance = radiance;
        match state.stack.last_mut() {
            Some(parent) => {
                if let Some(lobe) = parent.open_lobe.as_mut() {
                    lobe.rays.push(frame.node);
                }
            }
            None => state.finished = Some(frame.node),
        }
    }

    fn miss(&self, radiance: Color) {
        if let Some(frame) = self.state.borrow_mut().stack.last_mut() {
            frame.node.outcome = Outcome::Miss(radiance);
        }
    }

    fn hit(&self, hit: &Hit, surface: &SurfaceHit, entering: bool) {
        let scene = self.scene;
        let mut state = self.state.borrow_mut();
        let Some(frame) = state.stack.last_mut() else {
            return;
        };
        let ray = Ray::with_time(frame.node.origin, frame.node.direction, frame.node.time);
        // the object whose own closest hit is this one (it also reports `t`)
        let object = scene
            .closest_object(&ray, f32::INFINITY, None)
            .filter(|&(_, t)| t == hit.t)
            .map(|(index, _)| index);
        let material = scene.material(hit.material);
        let depth_limited = frame.node.depth >= scene.settings().max_depth
            && (material.km != Color::ZERO || material.kt != Color::ZERO);
        frame.node.outcome = Outcome::Surface(Box::new(SurfaceRecord {
            object,
            object_name: object.map_or_else(
                || format!("a {}", hit.surface_kind()),
                |i| object_name(scene, i),
            ),
            material_id: hit.material,
            material: material.name.clone(),
            t: hit.t,
            point: surface.point,
            geometric_normal: surface.geometric_normal,
            shading_normal: surface.shading_normal,
            uv: surface.uv,
            entering,
            emitter: None,
            ambient: (Color::ZERO, Color::ZERO, Color::ZERO),
            emission: None,
            direct: None,
            depth_limited,
            mirror: None,
            transmission: None,
            lobes: Vec::new(),
        }));
    }

    fn emitter_surface(&self, radiance: Color) {
        self.with_surface(|s| {
            s.emitter = Some(radiance);
            s.depth_limited = false;
        });
    }

    fn ambient(&self, ka: Color, ambient: Color, value: Color) {
        self.with_surface(|s| s.ambient = (ka, ambient, value));
    }

    fn emission(&self, ke: Color) {
        self.with_surface(|s| s.emission = Some(ke));
    }

    fn direct_begin(&self, kd: Color, ks: Color, shininess: f32) {
        self.with_surface(|s| {
            s.direct = Some(Direct {
                kd,
                ks,
                shininess,
                sources: Vec::new(),
            })
        });
    }

    fn light_begin(&self, source: LightSource, count: u32) {
        let name = source_name(self.scene, source);
        self.with_surface(|s| {
            if let Some(direct) = s.direct.as_mut() {
                direct.sources.push(LightGroup {
                    source,
                    name,
                    count,
                    samples: Vec::new(),
                });
            }
        });
    }

    fn light_sample(&self, record: &LightSampleRecord) {
        let scene = self.scene;
        let mut source = None;
        self.with_surface(|s| {
            source = s
                .direct
                .as_ref()
                .and_then(|d| d.sources.last())
                .map(|g| g.source)
        });
        let blocker = record.shadow.filter(|shadow| shadow.blocked).map(|shadow| {
            let skip = match source {
                Some(LightSource::Light(index)) => Some(index),
                _ => None,
            };
            scene
                .closest_object(&shadow.ray, shadow.limit, skip)
                .map_or_else(
                    || "an unnamed surface".to_string(),
                    |(i, _)| object_name(scene, i),
                )
        });
        self.with_surface(|s| {
            if let Some(group) = s.direct.as_mut().and_then(|d| d.sources.last_mut()) {
                group.samples.push(LightSampleView {
                    record: *record,
                    blocker,
                });
            }
        });
    }

    fn mirror(&self, km: Color) {
        self.with_surface(|s| s.mirror = Some(km));
    }

    fn transmission(&self, kt: Color, fresnel: Fresnel) {
        self.with_surface(|s| s.transmission = Some((kt, fresnel)));
    }

    fn lobe_begin(&self, glossy: bool, count: u32) {
        let mut state = self.state.borrow_mut();
        let Some(frame) = state.stack.last_mut() else {
            return;
        };
        let Outcome::Surface(s) = &frame.node.outcome else {
            return;
        };
        let transmission_lobes = s
            .lobes
            .len()
            .saturating_sub(usize::from(s.mirror.is_some()));
        let role = match s.transmission {
            None => LobeRole::Mirror,
            Some((_, Fresnel::TotalInternalReflection)) => LobeRole::TotalInternalReflection,
            Some((_, Fresnel::Split { .. })) if transmission_lobes == 0 => {
                LobeRole::FresnelReflection
            }
            Some((_, Fresnel::Split { .. })) => LobeRole::FresnelRefraction,
            Some((_, Fresnel::Choice { r, u })) if u < r => LobeRole::ChosenReflection,
            Some((_, Fresnel::Choice { .. })) => LobeRole::ChosenRefraction,
        };
        frame.open_lobe = Some(Lobe {
            role,
            glossy,
            count,
            rays: Vec::new(),
        });
    }

    fn lobe_end(&self) {
        let mut state = self.state.borrow_mut();
        let Some(frame) = state.stack.last_mut() else {
            return;
        };
        let Some(lobe) = frame.open_lobe.take() else {
            return;
        };
        if let Outcome::Surface(s) = &mut frame.node.outcome {
            s.lobes.push(lobe);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn miss(radiance: Color) -> RayNode {
        RayNode {
            kind: TracedKind::Reflection,
            lobe: None,
            origin: Vec3::ZERO,
            direction: Vec3::Z,
            time: 0.0,
            depth: 1,
            outcome: Outcome::Miss(radiance),
            radiance,
            throughput: Color::ZERO,
        }
    }

    fn sample(value: Option<Color>) -> LightSampleView {
        LightSampleView {
            record: LightSampleRecord {
                wi: Vec3::Y,
                distance: 1.0,
                radiance: Color::ONE,
                pdf: 1.0,
                cosine: 1.0,
                shadow: None,
                diffuse: Color::ZERO,
                specular: Color::ZERO,
                value,
            },
            blocker: None,
        }
    }

    /// A glass-like hit: ambient, one light of two samples (one added nothing), a mirror lobe of
    /// two glossy rays and a Fresnel split.
    fn hit() -> RayNode {
        let lobe = |role, glossy, rays: Vec<RayNode>| Lobe {
            role,
            glossy,
            count: rays.len() as u32,
            rays,
        };
        RayNode {
            kind: TracedKind::Camera,
            depth: 0,
            outcome: Outcome::Surface(Box::new(SurfaceRecord {
                object: Some(0),
                object_name: "objects[0] (sphere)".into(),
                material_id: MaterialId(0),
                material: "glass".into(),
                t: 1.0,
                point: Vec3::ZERO,
                geometric_normal: Vec3::Z,
                shading_normal: Vec3::Z,
                uv: Vec2::ZERO,
                entering: true,
                emitter: None,
                ambient: (Color::ONE, Color::splat(0.1), Color::splat(0.1)),
                emission: None,
                direct: Some(Direct {
                    kd: Color::ONE,
                    ks: Color::ZERO,
                    shininess: 1.0,
                    sources: vec![LightGroup {
                        source: LightSource::Light(0),
                        name: "lights[0] (point)".into(),
                        count: 2,
                        samples: vec![sample(Some(Color::splat(0.5))), sample(None)],
                    }],
                }),
                depth_limited: false,
                mirror: Some(Color::splat(0.5)),
                transmission: Some((Color::splat(0.8), Fresnel::Split { r: 0.25 })),
                lobes: vec![
                    lobe(
                        LobeRole::Mirror,
                        true,
                        vec![miss(Color::splat(1.0)), miss(Color::splat(3.0))],
                    ),
                    lobe(LobeRole::FresnelReflection, false, vec![miss(Color::X)]),
                    lobe(LobeRole::FresnelRefraction, false, vec![miss(Color::Y)]),
                ],
            })),
            ..miss(Color::ZERO)
        }
    }

    #[test]
    fn evaluation_follows_the_shading_formula() {
        let node = hit();
        // 0.1 + (0.5 + nothing)/2 + 0.5·(1 + 3)/2 + 0.8·(0.25·X + 0.75·Y)
        let expected = Color::new(
            0.1 + 0.25 + 1.0 + 0.8 * 0.25,
            0.1 + 0.25 + 1.0 + 0.8 * 0.75,
            0.1 + 0.25 + 1.0,
        );
        let got = node.evaluate();
        assert!((got - expected).abs().max_element() < 1e-6, "{got:?}");
        assert_eq!(node.local(), Color::splat(0.1 + 0.25));
    }

    #[test]
    fn weights_multiply_down_the_tree() {
        let mut node = hit();
        node.assign_throughput(Color::ONE);
        let Outcome::Surface(s) = &node.outcome else {
            unreachable!()
        };
        // mirror: km / 2 rays; Fresnel: kt·R and kt·(1 − R)
        assert_eq!(s.lobes[0].rays[1].throughput, Color::splat(0.25));
        assert_eq!(s.lobes[1].rays[0].throughput, Color::splat(0.8 * 0.25));
        assert_eq!(s.lobes[2].rays[0].throughput, Color::splat(0.8 * 0.75));
        // the flat sum of contributions is the nested total (exactly here: the values are dyadic
        // or nearly so; in general to rounding)
        let flat: Color = node.walk().iter().map(|n| n.contribution()).sum();
        assert!((flat - node.evaluate()).abs().max_element() < 1e-6);
        assert_eq!(node.walk().len(), 5);
    }
}
