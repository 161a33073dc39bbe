//! glTF metallic–roughness materials onto the lecture's coefficients: one documented function,
//! [`map_material`], from glTF's parameters ([`PbrParameters`]) to a glint [`Material`], and
//! the reading of those parameters (factors, textures, samplers, `KHR_texture_transform` and the
//! `KHR_materials_*` extensions) from the file.
//!
//! The formulas (ρ = baseColor = factor × texture × vertex colour, m = metallic, r = roughness,
//! t = transmission, η = ior, F0 = ((η − 1)/(η + 1))², α = r²):
//!
//! | glint | from glTF | why |
//! |---|---|---|
//! | `kd` | (1 − m)(1 − t)(1 − F0) · ρ/π | glint's diffuse radiance is `kd·E`; a Lambertian albedo ρ gives `ρ/π·E` |
//! | `ka` | (1 − m)(1 − t)(1 − F0) · ρ | so that `ambient` acts as a uniform environment radiance |
//! | `km` | F = (1 − m)·F0 + m·ρ | mirror/glossy reflection: Fresnel at normal incidence, metals tinted |
//! | `gloss` | min(2α, 1) | the reflected lobe turns by twice the microfacet normal's tilt (≈ α) |
//! | `ks`, `shininess` | F·(p + 8)/(8π), p = 2/α² − 2 (≤ 10⁴) | the highlight of delta lights: normalised Blinn–Phong |
//! | `kt`, `ior` | t(1 − m)·ρ, η | `KHR_materials_transmission`, `KHR_materials_ior` |
//! | `ke` | emissiveFactor × emissiveStrength × emissiveTexture (per hit) | emission (unlit: baseColor, with `emit_samples = 0`) |
//!
//! Check of the 1/π: a white (ρ = 1) dielectric under a uniform white environment of radiance L
//! receives E = πL, so its diffuse term is (1 − F0)·ρ/π·πL = (1 − F0)L, and its mirror term
//! reflects F0·L: the sum is L, as it should be.
//!
//! The same formulas run per hit ([`crate::shading::pbr_coefficients`]) when the material has a
//! baseColor or metallicRoughness texture or the primitive has `COLOR_0`: ρ, m and r are then
//! read at the hit's texture coordinates and vertex colour. The material's constant fields hold
//! the values at the textures' means (for summaries and the few uses that need one value).
//! `normalTexture` (with its `scale`) becomes a normal map; alphaMode MASK with a textured or
//! vertex-coloured alpha becomes a per-texel cut-out ([`crate::material::AlphaMask`]).

use crate::color::Color;
use crate::material::{AlphaMask, Material, MaterialMaps, NormalMap, PbrMaps, Texture};
use crate::shading::pbr_coefficients;
use crate::texture::{Filter, ImageMap, Sampler, UvTransform, Wrap};

use super::document::Document;
use super::GltfError;

/// The glTF side of the mapping, with textures already decoded.
#[derive(Clone, Debug)]
pub struct PbrParameters {
    /// Name for messages and summaries.
    pub name: String,
    /// baseColorFactor's RGB (linear).
    pub base_color: Color,
    /// baseColorFactor's alpha.
    pub alpha: f32,
    /// baseColorTexture, with its transform and sampler (its factor is set by the mapping).
    pub base_texture: Option<ImageMap>,
    /// metallicFactor.
    pub metallic: f32,
    /// roughnessFactor.
    pub roughness: f32,
    /// `KHR_materials_transmission` factor (0 without it).
    pub transmission: f32,
    /// `KHR_materials_ior` (1.5 without it).
    pub ior: f32,
    /// emissiveFactor × `KHR_materials_emissive_strength`.
    pub emissive: Color,
    /// emissiveTexture (sRGB), with its transform and sampler (its factor is set by the
    /// mapping to [`PbrParameters::emissive`]), if any.
    pub emissive_texture: Option<ImageMap>,
    /// `KHR_materials_unlit`.
    pub unlit: bool,
    /// alphaMode BLEND.
    pub blend: bool,
    /// metallicRoughnessTexture (linear; B = metal, G = roughness), if any.
    pub metal_rough: Option<ImageMap>,
    /// normalTexture with its `scale`, if any.
    pub normal: Option<NormalMap>,
    /// alphaMode MASK's alphaCutoff (`None`: not MASK).
    pub mask_cutoff: Option<f32>,
    /// Whether the primitives using this material have `COLOR_0`.
    pub vertex_colors: bool,
}

impl PbrParameters {
    /// glTF's default material, for primitives without one: white, fully metallic and rough,
    /// opaque, with no texture.
    pub(crate) fn gltf_default(vertex_colors: bool) -> Self {
        PbrParameters {
            name: "<gltf default>".into(),
            base_color: Color::ONE,
            alpha: 1.0,
            base_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            transmission: 0.0,
            ior: 1.5,
            emissive: Color::ZERO,
            emissive_texture: None,
            unlit: false,
            blend: false,
            metal_rough: None,
            normal: None,
            mask_cutoff: None,
            vertex_colors,
        }
    }
}

/// Highest Blinn–Phong exponent the mapping gives (roughness → 0 would give infinity).
pub const MAX_SHININESS: f32 = crate::shading::MAX_SHININESS;

/// The mapping of the module doc's table.
pub fn map_material(p: &PbrParameters) -> Material {
    let pi = std::f32::consts::PI;
    let rho_mean = match &p.base_texture {
        Some(map) => {
            let [r, g, b, _] = map.image.mean();
            p.base_color * Color::new(r, g, b)
        }
        None => p.base_color,
    };
    let (m_mean, r_mean) = match &p.metal_rough {
        Some(map) => {
            let [_, g, b, _] = map.image.mean();
            (p.metallic * b, p.roughness * g)
        }
        None => (p.metallic, p.roughness),
    };
    // BLEND: the see-through part 1 − alpha passes straight on (kt with ior 1)
    let coverage = if p.blend {
        p.alpha.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mut maps = MaterialMaps {
        normal: p.normal.clone(),
        alpha: cut_out(p),
        ..MaterialMaps::default()
    };
    if p.unlit {
        let blend_pass = 1.0 - coverage;
        return Material {
            name: p.name.clone(),
            kd: scaled(p, coverage / pi),
            ka: scaled(p, coverage),
            kt: Color::splat(blend_pass),
            ior: if blend_pass > 0.0 { 1.0 } else { 1.5 },
            // shown by the rays that hit it, but not a light: unlit is a look, not a lamp; the
            // base texture is read per hit, like kd
            ke: scaled(p, coverage),
            emit_samples: 0,
            maps: boxed(maps),
            ..Material::default()
        };
    }
    let c = pbr_coefficients(rho_mean, m_mean, r_mean, p.transmission, p.ior, coverage);
    // kd and ka keep the base texture (an image map) with this scalar factor
    let f0 = ((p.ior - 1.0) / (p.ior + 1.0)).powi(2);
    let diffuse = (1.0 - m_mean.clamp(0.0, 1.0))
        * (1.0 - p.transmission.clamp(0.0, 1.0))
        * (1.0 - f0)
        * coverage;
    if p.base_texture.is_some() || p.metal_rough.is_some() || p.vertex_colors {
        maps.pbr = Some(PbrMaps {
            base: p.base_texture.as_ref().map(|map| ImageMap {
                factor: p.base_color,
                ..map.clone()
            }),
            base_color: p.base_color,
            metal_rough: p.metal_rough.clone(),
            metallic: p.metallic,
            roughness: p.roughness,
            transmission: p.transmission,
            ior: p.ior,
            coverage,
        });
    }
    Material {
        name: p.name.clone(),
        kd: scaled(p, diffuse / pi),
        ka: scaled(p, diffuse),
        ks: c.ks,
        shininess: c.shininess,
        km: c.km,
        kt: c.kt,
        ior: c.ior,
        gloss: c.gloss,
        ke: emission(p),
        maps: boxed(maps),
        ..Material::default()
    }
}

/// `ke`: emissiveFactor × strength, times the emissive texture evaluated per hit when there is
/// one (a zero factor keeps the material dark whatever the texture, as glTF says).
fn emission(p: &PbrParameters) -> Texture {
    match &p.emissive_texture {
        Some(map) if p.emissive != Color::ZERO => Texture::Image(ImageMap {
            factor: p.emissive,
            ..map.clone()
        }),
        _ => Texture::Constant(p.emissive),
    }
}

fn boxed(maps: MaterialMaps) -> Option<Box<MaterialMaps>> {
    (maps != MaterialMaps::default()).then(|| Box::new(maps))
}

/// The per-texel cut-out: MASK, or BLEND's texel × vertex alpha at 0.5, when the alpha can vary
/// (a base-colour texture or vertex colours); a constant MASK is decided by the importer.
fn cut_out(p: &PbrParameters) -> Option<AlphaMask> {
    if p.base_texture.is_none() && !p.vertex_colors {
        return None;
    }
    let (factor, cutoff) = match (p.mask_cutoff, p.blend) {
        (Some(cutoff), _) => (p.alpha, cutoff),
        // BLEND: the factor's alpha is the coverage already (kt); the varying part cuts at ½
        (None, true) => (1.0, 0.5),
        (None, false) => return None,
    };
    Some(AlphaMask {
        map: p.base_texture.clone(),
        factor,
        cutoff,
    })
}

/// `s × ρ` as a texture: the image times the factor, or a constant.
fn scaled(p: &PbrParameters, s: f32) -> Texture {
    match &p.base_texture {
        Some(map) => Texture::Image(ImageMap {
            factor: p.base_color * s,
            ..map.clone()
        }),
        None => Texture::Constant(p.base_color * s),
    }
}

/// Reads material `index` (`None`: glTF's default material) for primitives with
/// (`vertex_colors`) or without `COLOR_0`.
pub fn read_material(
    doc: &mut Document,
    index: Option<usize>,
    vertex_colors: bool,
) -> Result<(PbrParameters, AlphaCut), GltfError> {
    let Some(index) = index else {
        return Ok((PbrParameters::gltf_default(vertex_colors), AlphaCut::Opaque));
    };
    let key = format!("materials[{index}]");
    let gltf = doc.gltf.clone();
    let material = gltf.materials().nth(index).expect("validated index");
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor();
    let finite = |v: f32, k: &str| -> Result<f32, GltfError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(doc.error(format!("{key}.{k}"), format!("must be finite, got {v}")))
        }
    };
    let base_color = Color::new(
        finite(r, "pbrMetallicRoughness.baseColorFactor")?,
        finite(g, "pbrMetallicRoughness.baseColorFactor")?,
        finite(b, "pbrMetallicRoughness.baseColorFactor")?,
    );
    let alpha = finite(a, "pbrMetallicRoughness.baseColorFactor")?;
    let metallic = finite(pbr.metallic_factor(), "pbrMetallicRoughness.metallicFactor")?;
    let roughness = finite(
        pbr.roughness_factor(),
        "pbrMetallicRoughness.roughnessFactor",
    )?;
    let transmission = match material.transmission() {
        Some(t) => finite(
            t.transmission_factor(),
            "extensions.KHR_materials_transmission",
        )?,
        None => 0.0,
    };
    let ior = material.ior().unwrap_or(1.5);
    if !(ior.is_finite() && ior >= 1.0) {
        return Err(doc.error(
            format!("{key}.extensions.KHR_materials_ior.ior"),
            format!("must be at least 1, got {ior}"),
        ));
    }
    let [er, eg, eb] = material.emissive_factor();
    let strength = material.emissive_strength().unwrap_or(1.0);
    let emissive = Color::new(
        finite(er, "emissiveFactor")?,
        finite(eg, "emissiveFactor")?,
        finite(eb, "emissiveFactor")?,
    ) * finite(strength, "extensions.KHR_materials_emissive_strength")?;
    // evaluated per hit and per emitter sample point (crate::emitters), like kd
    let emissive_texture = info_map(
        doc,
        material.emissive_texture(),
        &format!("{key}.emissiveTexture"),
        true,
    )?;
    let metal_rough = info_map(
        doc,
        pbr.metallic_roughness_texture(),
        &format!("{key}.pbrMetallicRoughness.metallicRoughnessTexture"),
        false,
    )?;
    let normal = match material.normal_texture() {
        Some(info) => {
            let tkey = format!("{key}.normalTexture");
            let strength = info.scale();
            if !strength.is_finite() {
                return Err(doc.error(
                    format!("{tkey}.scale"),
                    format!("must be finite, got {strength}"),
                ));
            }
            let map = texture_map(doc, &info.texture(), None, &tkey, false)?;
            if let Some(problem) = map.image.normal_map_problem() {
                return Err(doc.error(tkey, problem));
            }
            Some(NormalMap { map, strength })
        }
        None => None,
    };
    let base_texture = info_map(
        doc,
        pbr.base_color_texture(),
        &format!("{key}.pbrMetallicRoughness.baseColorTexture"),
        true,
    )?;
    let varying_alpha = base_texture.is_some() || vertex_colors;
    let cut = match material.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaCut::Opaque,
        gltf::material::AlphaMode::Blend => AlphaCut::Blend,
        gltf::material::AlphaMode::Mask => {
            let cutoff = material.alpha_cutoff().unwrap_or(0.5);
            if varying_alpha {
                // decided per texel (crate::material::AlphaMask)
                AlphaCut::Opaque
            } else if alpha < cutoff {
                AlphaCut::Invisible
            } else {
                AlphaCut::Opaque
            }
        }
    };
    let name = material
        .name()
        .map(str::to_string)
        .unwrap_or_else(|| format!("gltf material {index}"));
    let p = PbrParameters {
        name,
        base_color,
        alpha,
        base_texture,
        metallic,
        roughness,
        transmission,
        ior,
        emissive,
        emissive_texture,
        unlit: material.unlit(),
        blend: cut == AlphaCut::Blend,
        metal_rough,
        normal,
        mask_cutoff: (material.alpha_mode() == gltf::material::AlphaMode::Mask)
            .then(|| material.alpha_cutoff().unwrap_or(0.5)),
        vertex_colors,
    };
    Ok((p, cut))
}

/// What alphaMode does to a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlphaCut {
    /// Drawn.
    Opaque,
    /// MASK with a factor alpha below the cutoff: not drawn at all.
    Invisible,
    /// BLEND: drawn partly see-through.
    Blend,
}

/// A material's optional texture reference at `key`, with its `KHR_texture_transform`, through
/// [`texture_map`].
fn info_map(
    doc: &mut Document,
    info: Option<gltf::texture::Info>,
    key: &str,
    srgb: bool,
) -> Result<Option<ImageMap>, GltfError> {
    info.map(|info| texture_map(doc, &info.texture(), info.texture_transform(), key, srgb))
        .transpose()
}

/// A texture reference as an [`ImageMap`] (factor 1; the mapping sets it).
fn texture_map(
    doc: &mut Document,
    texture: &gltf::Texture,
    transform: Option<gltf::texture::TextureTransform>,
    key: &str,
    srgb: bool,
) -> Result<ImageMap, GltfError> {
    let image = doc.image(texture.source().index(), srgb, key)?;
    let s = texture.sampler();
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let sampler = Sampler {
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
        // glint has no mipmaps: the magnification filter decides (linear by default)
        filter: match s.mag_filter() {
            Some(gltf::texture::MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Bilinear,
        },
    };
    let transform = match transform {
        Some(t) => {
            let [ox, oy] = t.offset();
            let [sx, sy] = t.scale();
            let r = t.rotation();
            if ![ox, oy, sx, sy, r].iter().all(|v| v.is_finite()) {
                return Err(doc.error(
                    format!("{key}.extensions.KHR_texture_transform"),
                    "offset, rotation and scale must be finite",
                ));
            }
            UvTransform::new(
                crate::math::Vec2::new(ox, oy),
                r,
                crate::math::Vec2::new(sx, sy),
            )
        }
        None => UvTransform::default(),
    };
    Ok(ImageMap {
        image,
        factor: Color::ONE,
        transform,
        sampler,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A white dielectric: the default material made smooth and non-metallic.
    fn white() -> PbrParameters {
        PbrParameters {
            name: "w".into(),
            metallic: 0.0,
            roughness: 0.0,
            ..PbrParameters::gltf_default(false)
        }
    }

    fn constant(t: &Texture) -> Color {
        match t {
            Texture::Constant(c) => *c,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn white_dielectric_in_a_uniform_environment_returns_its_radiance() {
        let m = map_material(&white());
        let radiance = 2.5;
        let e = std::f32::consts::PI * radiance; // irradiance of a uniform environment
        let out = constant(&m.kd) * e + m.km * radiance;
        assert!((out.x - radiance).abs() < 1e-5, "{out:?}");
        // ambient acts as that environment too
        assert!((constant(&m.ka).x + m.km.x - 1.0).abs() < 1e-6);
        assert!((m.km - Color::splat(0.04)).abs().max_element() < 1e-7);
    }

    #[test]
    fn metals_reflect_their_base_colour_and_have_no_diffuse() {
        let mut p = white();
        p.metallic = 1.0;
        p.base_color = Color::new(1.0, 0.5, 0.25);
        p.roughness = 0.5;
        let m = map_material(&p);
        assert_eq!(constant(&m.kd), Color::ZERO);
        assert_eq!(m.km, Color::new(1.0, 0.5, 0.25));
        // α = 0.25: gloss 0.5, p = 2/α² − 2 = 30
        assert!((m.gloss - 0.5).abs() < 1e-6);
        assert!((m.shininess - 30.0).abs() < 1e-3);
        assert!((m.ks.x - 38.0 / (8.0 * std::f32::consts::PI)).abs() < 1e-4);
    }

    #[test]
    fn transmission_ior_blend_and_emission() {
        let mut p = white();
        p.transmission = 1.0;
        p.ior = 1.33;
        p.emissive = Color::splat(3.0);
        let m = map_material(&p);
        assert_eq!(constant(&m.kd), Color::ZERO);
        assert_eq!(m.kt, Color::ONE);
        assert_eq!(m.ior, 1.33);
        assert_eq!(m.ke, Texture::Constant(Color::splat(3.0)));
        let mut p = white();
        p.blend = true;
        p.alpha = 0.25;
        let m = map_material(&p);
        assert_eq!(m.kt, Color::splat(0.75));
        assert_eq!(m.ior, 1.0, "blended surfaces let light straight through");
        assert!((constant(&m.ka).x - 0.25 * 0.96).abs() < 1e-6);
    }

    #[test]
    fn unlit_shows_its_base_texture_per_hit_and_is_not_a_light() {
        use crate::texture::{ColorSpace, ImageTexture, Sampler, UvTransform};
        // a 2×1 texture: left texel white, right texel black (sRGB 255 and 0 decode exactly)
        let image = ImageTexture::from_rgba8(
            "t",
            2,
            1,
            vec![255, 255, 255, 255, 0, 0, 0, 255],
            ColorSpace::Srgb,
        )
        .unwrap();
        let p = PbrParameters {
            unlit: true,
            base_color: Color::new(0.5, 0.25, 1.0),
            base_texture: Some(ImageMap {
                image: std::sync::Arc::new(image),
                factor: Color::ONE,
                transform: UvTransform::default(),
                sampler: Sampler::default(),
            }),
            ..white()
        };
        let m = map_material(&p);
        assert_eq!(m.emit_samples, 0);
        assert_eq!(m.ks, Color::ZERO);
        let left = m.ke.evaluate(crate::math::Vec2::new(0.25, 0.5));
        let right = m.ke.evaluate(crate::math::Vec2::new(0.75, 0.5));
        assert_eq!(left, Color::new(0.5, 0.25, 1.0));
        assert_eq!(right, Color::ZERO);
    }

    #[test]
    fn rough_surfaces_get_a_uniform_lobe_and_no_infinite_exponent() {
        let mut p = white();
        p.roughness = 1.0;
        assert_eq!(map_material(&p).gloss, 1.0);
        assert_eq!(map_material(&p).shininess, 0.0);
        p.roughness = 0.0;
        assert_eq!(map_material(&p).shininess, MAX_SHININESS);
        assert_eq!(map_material(&p).gloss, 0.0);
    }
}
