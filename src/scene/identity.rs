//! The canonical content hash of a scene: everything that determines its image, and nothing else.
//!
//! Checkpoints and the farm's part files carry it so that partial renders are only ever combined
//! with renders of the same scene. The hash is fed a canonical byte stream, never `Debug` text:
//! every number goes in as its IEEE-754 bits in little-endian order, every list with its length,
//! every enum with a tag. It covers geometry data (mesh arrays), shapes, transforms (their 3×4
//! object-to-world matrix), the object graph (groups by their objects, never their BVH),
//! materials and textures, lights, the camera, every render setting, and [`IDENTITY_VERSION`].
//! It does not depend on the CPU's kernels (AVX2 or portable), the thread count, tile scheduling,
//! the BVH builder or its layout, or the machine's endianness. Material names do not enter it:
//! renaming a material does not change the image.
//!
//! The hash is 128-bit FNV-1a: fully specified by its two constants, with no dependency, and wide
//! enough that two different scenes agreeing by accident is out of the question (it is a guard
//! against mistakes, not against an adversary).

use super::graph::{Geometry, Object, ObjectKind};
use super::settings::{FresnelMode, RenderSettings};
use super::Scene;
use crate::camera::CameraDescription;
use crate::filter::FilterKind;
use crate::geometry::Shape;
use crate::light::Light;
use crate::material::{Material, Texture};
use crate::math::Vec3;
use crate::sampler::SamplerKind;

/// Version of the canonical encoding; bumped whenever what is hashed, or how, changes.
pub const IDENTITY_VERSION: u32 = 1;

/// A 128-bit content hash, shown as 32 hex digits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContentHash(pub u128);

impl std::fmt::Display for ContentHash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:032x}", self.0)
    }
}

/// 128-bit FNV-1a over a canonical little-endian byte stream.
#[derive(Clone, Debug)]
pub struct ContentHasher(u128);

impl Default for ContentHasher {
    fn default() -> Self {
        Self::new()
    }
}

impl ContentHasher {
    const OFFSET_BASIS: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;

    /// A hasher that has seen nothing.
    pub fn new() -> Self {
        ContentHasher(Self::OFFSET_BASIS)
    }

    /// The hash of everything fed so far.
    pub fn finish(&self) -> ContentHash {
        ContentHash(self.0)
    }

    /// Feeds raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u128;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// Feeds a tag or small integer.
    pub fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }

    /// Feeds a `u32` (little-endian).
    pub fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    /// Feeds a `u64` (little-endian).
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }

    /// Feeds a length or index (as a `u64`, so that it does not depend on the pointer width).
    pub fn len(&mut self, v: usize) {
        self.u64(v as u64);
    }

    /// Feeds an `f32` by its bits (little-endian).
    pub fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    /// Feeds a vector's three components.
    pub fn vec3(&mut self, v: Vec3) {
        for x in v.to_array() {
            self.f32(x);
        }
    }

    /// Feeds a string with its length.
    pub fn str(&mut self, s: &str) {
        self.len(s.len());
        self.bytes(s.as_bytes());
    }
}

/// The hash of the scene's content (camera, materials, lights, objects and geometry), without
/// the render settings.
pub fn scene_hash(scene: &Scene) -> ContentHash {
    let mut h = ContentHasher::new();
    h.str("glint scene");
    h.u32(IDENTITY_VERSION);
    camera(&mut h, scene.camera_description());
    h.len(scene.materials().len());
    for m in scene.materials() {
        material(&mut h, m);
    }
    h.len(scene.lights().len());
    for l in scene.lights() {
        light(&mut h, l);
    }
    objects(&mut h, scene.objects());
    h.len(scene.geometries().len());
    for g in scene.geometries() {
        geometry(&mut h, g);
    }
    // nothing for no environment, so that the identities of scenes without one stay as they were
    if let Some(environment) = scene.environment() {
        h.str("environment");
        environment.hash_content(&mut |bytes| h.bytes(bytes));
    }
    // likewise nothing for a still: the frame and the keys only for an animated scene
    crate::animation::hash_animation(&mut h, scene);
    h.finish()
}

/// A render setting's value, for hashing and for explaining a mismatch.
#[derive(Clone, Debug, PartialEq)]
pub enum SettingValue {
    /// An integer.
    Integer(u64),
    /// A real number.
    Real(f32),
    /// A colour.
    Color(Vec3),
    /// A named choice.
    Name(&'static str),
    /// An optional real number.
    OptionalReal(Option<f32>),
}

impl std::fmt::Display for SettingValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SettingValue::Integer(v) => write!(f, "{v}"),
            SettingValue::Real(v) => write!(f, "{v:?}"),
            SettingValue::Color(c) => write!(f, "[{:?}, {:?}, {:?}]", c.x, c.y, c.z),
            SettingValue::Name(n) => write!(f, "{n}"),
            SettingValue::OptionalReal(None) => write!(f, "default"),
            SettingValue::OptionalReal(Some(v)) => write!(f, "{v:?}"),
        }
    }
}

impl SettingValue {
    fn hash(&self, h: &mut ContentHasher) {
        match *self {
            SettingValue::Integer(v) => {
                h.u8(0);
                h.u64(v);
            }
            SettingValue::Real(v) => {
                h.u8(1);
                h.f32(v);
            }
            SettingValue::Color(c) => {
                h.u8(2);
                h.vec3(c);
            }
            SettingValue::Name(n) => {
                h.u8(3);
                h.str(n);
            }
            SettingValue::OptionalReal(v) => {
                h.u8(4);
                match v {
                    None => h.u8(0),
                    Some(v) => {
                        h.u8(1);
                        h.f32(v);
                    }
                }
            }
        }
    }
}

/// Every render setting by its scene-file name: the one list that both the hash and a
/// checkpoint's explanation of a mismatch are made from.
pub fn setting_fields(s: &RenderSettings) -> Vec<(&'static str, SettingValue)> {
    use SettingValue::*;
    let mut fields = vec![
        ("width", Integer(s.width.into())),
        ("height", Integer(s.height.into())),
        ("spp", Integer(s.spp.into())),
        ("max_depth", Integer(s.max_depth.into())),
        ("seed", Integer(s.seed)),
        ("sampler", Name(sampler_name(s.sampler))),
        ("filter", Name(filter_name(s.filter))),
        ("filter_radius", OptionalReal(s.filter_radius)),
        ("glossy_samples", Integer(s.glossy_samples.into())),
        ("background", Color(s.background)),
        ("ambient", Color(s.ambient)),
        ("fresnel", Name(fresnel_name(s.fresnel))),
    ];
    fields.retain(|(name, value)| {
        !ADDED_LATER
            .iter()
            .any(|(added, default)| added == name && *value == Name(default))
    });
    fields
}

/// Settings added after the list above was first hashed, each with its default: such a setting
/// is listed only when it differs from its default, so that the identities of scenes (and of the
/// checkpoints and farm parts made of them) from before it existed stay what they were.
const ADDED_LATER: [(&str, &str); 1] = [("fresnel", "split")];

/// The value that a setting [`setting_fields`] leaves out stands for, as text: the default of a
/// setting added later, `"none"` for a setting missing altogether.
pub fn unlisted_setting(name: &str) -> &'static str {
    ADDED_LATER
        .iter()
        .find(|(added, _)| *added == name)
        .map_or("none", |(_, default)| default)
}

/// The hash of a list of named settings (as [`setting_fields`] makes, plus whatever a caller adds).
pub fn settings_hash(fields: &[(&str, SettingValue)]) -> ContentHash {
    let mut h = ContentHasher::new();
    h.str("glint settings");
    h.u32(IDENTITY_VERSION);
    h.len(fields.len());
    for (name, value) in fields {
        h.str(name);
        value.hash(&mut h);
    }
    h.finish()
}

impl Scene {
    /// The canonical hash of everything that determines this scene's full image: the scene's
    /// content ([`scene_hash`]) and every render setting. Crop windows and sample ranges are not
    /// part of it (the farm's parts of one image differ only in those).
    pub fn content_hash(&self) -> ContentHash {
        let mut h = ContentHasher::new();
        h.bytes(&scene_hash(self).0.to_le_bytes());
        h.bytes(
            &settings_hash(&setting_fields(self.settings()))
                .0
                .to_le_bytes(),
        );
        h.finish()
    }
}

fn sampler_name(s: SamplerKind) -> &'static str {
    match s {
        SamplerKind::Independent => "independent",
        SamplerKind::Stratified => "stratified",
        SamplerKind::Sobol => "sobol",
    }
}

fn fresnel_name(f: FresnelMode) -> &'static str {
    match f {
        FresnelMode::Split => "split",
        FresnelMode::Choose => "choose",
    }
}

fn filter_name(f: FilterKind) -> &'static str {
    match f {
        FilterKind::Box => "box",
        FilterKind::Tent => "tent",
        FilterKind::Gaussian => "gaussian",
        FilterKind::Mitchell => "mitchell",
    }
}

pub(crate) fn camera(h: &mut ContentHasher, c: &CameraDescription) {
    h.vec3(c.position);
    h.vec3(c.look_at);
    h.vec3(c.up);
    h.f32(c.fov_degrees);
    h.f32(c.aperture);
    match c.focus_distance {
        None => h.u8(0),
        Some(f) => {
            h.u8(1);
            h.f32(f);
        }
    }
    h.f32(c.shutter[0]);
    h.f32(c.shutter[1]);
}

fn texture(h: &mut ContentHasher, t: &Texture) {
    match *t {
        Texture::Constant(c) => {
            h.u8(0);
            h.vec3(c);
        }
        Texture::Checker { even, odd, size } => {
            h.u8(1);
            h.vec3(even);
            h.vec3(odd);
            h.f32(size);
        }
        Texture::Image(ref map) => {
            h.u8(2);
            map.image.hash_content(&mut |bytes| h.bytes(bytes));
            h.vec3(map.factor);
            map.transform.hash_content(&mut |bytes| h.bytes(bytes));
            h.u8(map.sampler.wrap_u as u8);
            h.u8(map.sampler.wrap_v as u8);
            h.u8(map.sampler.filter as u8);
        }
    }
}

fn material(h: &mut ContentHasher, m: &Material) {
    texture(h, &m.ka);
    texture(h, &m.kd);
    h.vec3(m.ks);
    h.f32(m.shininess);
    h.vec3(m.km);
    h.vec3(m.kt);
    h.f32(m.ior);
    h.f32(m.gloss);
    texture(h, &m.ke);
    h.u32(m.emit_samples);
    h.u8(m.emit_sampling as u8);
    // hashed only when present, so that materials without maps keep the identities they had
    // before maps existed (checkpoints and farm parts of such scenes stay valid)
    if let Some(maps) = &m.maps {
        h.str("maps");
        material_maps(h, maps);
    }
}

fn image_map(h: &mut ContentHasher, map: &crate::texture::ImageMap) {
    texture(h, &Texture::Image(map.clone()));
}

fn optional<T>(h: &mut ContentHasher, v: &Option<T>, f: impl FnOnce(&mut ContentHasher, &T)) {
    match v {
        None => h.u8(0),
        Some(v) => {
            h.u8(1);
            f(h, v);
        }
    }
}

fn material_maps(h: &mut ContentHasher, maps: &crate::material::MaterialMaps) {
    for t in [&maps.ks, &maps.km, &maps.kt] {
        optional(h, t, texture);
    }
    optional(h, &maps.gloss, image_map);
    optional(h, &maps.normal, |h, n| {
        image_map(h, &n.map);
        h.f32(n.strength);
    });
    optional(h, &maps.alpha, |h, a| {
        optional(h, &a.map, image_map);
        h.f32(a.factor);
        h.f32(a.cutoff);
    });
    optional(h, &maps.pbr, |h, p| {
        optional(h, &p.base, image_map);
        h.vec3(p.base_color);
        optional(h, &p.metal_rough, image_map);
        for v in [p.metallic, p.roughness, p.transmission, p.ior, p.coverage] {
            h.f32(v);
        }
    });
}

fn light(h: &mut ContentHasher, l: &Light) {
    match *l {
        Light::Spot(ref spot) => {
            h.u8(5);
            h.vec3(spot.position);
            h.vec3(spot.direction);
            h.f32(spot.cos_inner);
            h.f32(spot.cos_outer);
            h.vec3(spot.intensity);
            match spot.range {
                None => h.u8(0),
                Some(r) => {
                    h.u8(1);
                    h.f32(r);
                }
            }
        }
        Light::Point {
            position,
            intensity,
        } => {
            h.u8(0);
            h.vec3(position);
            h.vec3(intensity);
        }
        Light::Directional {
            direction,
            irradiance,
        } => {
            h.u8(1);
            h.vec3(direction);
            h.vec3(irradiance);
        }
        Light::Rect {
            corner,
            edge1,
            edge2,
            radiance,
            samples,
        } => {
            h.u8(2);
            h.vec3(corner);
            h.vec3(edge1);
            h.vec3(edge2);
            h.vec3(radiance);
            h.u32(samples);
        }
        Light::Disk {
            center,
            normal,
            radius,
            radiance,
            samples,
        } => {
            h.u8(3);
            h.vec3(center);
            h.vec3(normal);
            h.f32(radius);
            h.vec3(radiance);
            h.u32(samples);
        }
        Light::Sphere {
            center,
            radius,
            radiance,
            samples,
        } => {
            h.u8(4);
            h.vec3(center);
            h.f32(radius);
            h.vec3(radiance);
            h.u32(samples);
        }
    }
}

fn shape(h: &mut ContentHasher, s: &Shape) {
    match s {
        Shape::Sphere(s) => {
            h.u8(0);
            h.vec3(s.center);
            h.f32(s.radius);
        }
        Shape::Plane(p) => {
            h.u8(1);
            h.vec3(p.point);
            h.vec3(p.normal);
        }
        Shape::Triangle(t) => {
            h.u8(2);
            for v in t.vertices {
                h.vec3(v);
            }
        }
        Shape::Box(b) => {
            h.u8(3);
            h.vec3(b.min);
            h.vec3(b.max);
        }
        Shape::Quad(q) => {
            h.u8(4);
            h.vec3(q.corner);
            h.vec3(q.edge1);
            h.vec3(q.edge2);
        }
        Shape::Disk(d) => {
            h.u8(5);
            h.vec3(d.center);
            h.vec3(d.normal);
            h.f32(d.radius);
        }
    }
}

fn material_id(h: &mut ContentHasher, m: Option<crate::material::MaterialId>) {
    match m {
        None => h.u8(0),
        Some(id) => {
            h.u8(1);
            h.u32(id.0);
        }
    }
}

fn objects(h: &mut ContentHasher, objects: &[Object]) {
    h.len(objects.len());
    for o in objects {
        match &o.kind {
            ObjectKind::Shape(s) => {
                h.u8(0);
                shape(h, s);
            }
            ObjectKind::Mesh(g) => {
                h.u8(1);
                h.u32(g.0);
            }
            ObjectKind::Instance {
                geometry,
                transform,
            } => {
                h.u8(2);
                h.u32(geometry.0);
                // the object-to-world map; its inverse and normal matrix follow from it
                let m = transform.matrix();
                for row in 0..3 {
                    for x in m.row(row).to_array() {
                        h.f32(x);
                    }
                }
            }
        }
        material_id(h, o.material);
        h.vec3(o.velocity);
        h.vec3(o.emission);
    }
}

fn geometry(h: &mut ContentHasher, g: &Geometry) {
    match g {
        Geometry::Shape(s, m) => {
            h.u8(0);
            shape(h, s);
            material_id(h, *m);
        }
        Geometry::Mesh(mesh, m) => {
            h.u8(1);
            material_id(h, *m);
            let data = &mesh.data;
            h.len(data.positions.len());
            for &p in &data.positions {
                h.vec3(p);
            }
            match &data.normals {
                None => h.u8(0),
                Some(normals) => {
                    h.u8(1);
                    h.len(normals.len());
                    for &n in normals {
                        h.vec3(n);
                    }
                }
            }
            match &data.uvs {
                None => h.u8(0),
                Some(uvs) => {
                    h.u8(1);
                    h.len(uvs.len());
                    for uv in uvs {
                        h.f32(uv.x);
                        h.f32(uv.y);
                    }
                }
            }
            h.len(data.triangles.len());
            for t in &data.triangles {
                for &i in t {
                    h.u32(i);
                }
            }
            // like material maps: only when present, so older meshes hash as before
            for (tag, attribute) in [("colors", &data.colors), ("tangents", &data.tangents)] {
                if let Some(values) = attribute {
                    h.str(tag);
                    h.len(values.len());
                    for v in values.iter().flatten() {
                        h.f32(*v);
                    }
                }
            }
        }
        Geometry::Group(set) => {
            h.u8(2);
            objects(h, set.objects());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A setting added later is listed only away from its default, which is what its absence
    /// stands for: a scene from before it has the same identity as before.
    #[test]
    fn a_later_setting_at_its_default_is_not_listed() {
        let mut settings = RenderSettings::default();
        let names = |s: &RenderSettings| -> Vec<&str> {
            setting_fields(s).iter().map(|(name, _)| *name).collect()
        };
        assert!(!names(&settings).contains(&"fresnel"));
        assert_eq!(unlisted_setting("fresnel"), fresnel_name(settings.fresnel));
        settings.fresnel = FresnelMode::Choose;
        assert!(setting_fields(&settings).contains(&("fresnel", SettingValue::Name("choose"))));
        assert_eq!(unlisted_setting("spp"), "none");
    }

    #[test]
    fn fnv1a_128_matches_its_published_test_vectors() {
        // FNV-1a 128 of "" is the offset basis; of "a" per the reference implementation
        assert_eq!(
            ContentHasher::new().finish().0,
            0x6c62272e07bb014262b821756295c58d
        );
        let mut h = ContentHasher::new();
        h.bytes(b"a");
        assert_eq!(h.finish().0, 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn numbers_are_hashed_little_endian_whatever_the_machine() {
        let mut a = ContentHasher::new();
        a.u32(0x0102_0304);
        let mut b = ContentHasher::new();
        b.bytes(&[4, 3, 2, 1]);
        assert_eq!(a.finish(), b.finish());
    }
}
