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
//! | `ke` | emissiveFactor × emissiveStrength | emission (unlit: baseColor, with `emit_samples = 0`) |
//!
//! Check of the 1/π: a white (ρ = 1) dielectric under a uniform white environment of radiance L
//! receives E = πL, so its diffuse term is (1 − F0)·ρ/π·πL = (1 − F0)L, and its mirror term
//! reflects F0·L: the sum is L, as it should be.
//!
//! A texture can only vary `kd` and `ka` (glint's other coefficients are constant colours), so
//! `km`, `ks` and `kt` use the factor times the texture's mean colour.

use crate::color::Color;
use crate::material::{Material, Texture};
use crate::texture::{Filter, ImageMap, Sampler, UvTransform, Wrap};

use super::document::Document;
use super::GltfError;

/// The glTF side of the mapping, with textures already decoded.
#[derive(Clone, Debug)]
pub struct PbrParameters {
    /// Name for messages and summaries.
    pub name: String,
    /// baseColorFactor's RGB × the mean vertex colour (linear).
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
    /// `KHR_materials_unlit`.
    pub unlit: bool,
    /// alphaMode BLEND.
    pub blend: bool,
}

/// Highest Blinn–Phong exponent the mapping gives (roughness → 0 would give infinity).
pub const MAX_SHININESS: f32 = 1.0e4;

/// The mapping of the module doc's table.
pub fn map_material(p: &PbrParameters) -> Material {
    let pi = std::f32::consts::PI;
    let m = p.metallic.clamp(0.0, 1.0);
    let t = p.transmission.clamp(0.0, 1.0);
    let eta = p.ior;
    // glTF's ior 0 means "no refraction, treat as 1.5 for reflection" is not in the spec; the
    // reader refuses it, so eta ≥ 1 here except by construction in tests
    let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
    let rho_mean = match &p.base_texture {
        Some(map) => {
            let [r, g, b, _] = map.image.mean();
            p.base_color * Color::new(r, g, b)
        }
        None => p.base_color,
    };
    // BLEND: the see-through part 1 − alpha passes straight on (kt with ior 1)
    let (coverage, blend_pass) = if p.blend {
        (p.alpha.clamp(0.0, 1.0), 1.0 - p.alpha.clamp(0.0, 1.0))
    } else {
        (1.0, 0.0)
    };
    if p.unlit {
        return Material {
            name: p.name.clone(),
            kd: scaled(p, coverage / pi),
            ka: scaled(p, coverage),
            kt: Color::splat(blend_pass),
            ior: if blend_pass > 0.0 { 1.0 } else { 1.5 },
            // shown by the rays that hit it, but not a light: unlit is a look, not a lamp
            ke: Texture::Constant(rho_mean),
            emit_samples: 0,
            ..Material::default()
        };
    }
    let diffuse = (1.0 - m) * (1.0 - t) * (1.0 - f0) * coverage;
    let fresnel = (Color::splat((1.0 - m) * f0) + rho_mean * m) * coverage;
    let alpha = p.roughness.clamp(0.0, 1.0).powi(2);
    let shininess = if alpha > 0.0 {
        (2.0 / (alpha * alpha) - 2.0).clamp(0.0, MAX_SHININESS)
    } else {
        MAX_SHININESS
    };
    let kt_glass = rho_mean * (t * (1.0 - m) * coverage);
    let (kt, ior) = if blend_pass > 0.0 && t == 0.0 {
        (Color::splat(blend_pass), 1.0)
    } else {
        (kt_glass + Color::splat(blend_pass), eta)
    };
    Material {
        name: p.name.clone(),
        kd: scaled(p, diffuse / pi),
        ka: scaled(p, diffuse),
        ks: fresnel * ((shininess + 8.0) / (8.0 * pi)),
        shininess,
        km: fresnel,
        kt,
        ior,
        gloss: (2.0 * alpha).min(1.0),
        ke: Texture::Constant(p.emissive),
        ..Material::default()
    }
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

/// Reads material `index` (`None`: glTF's default material) with the vertex-colour mean
/// `vertex_color` folded into the base colour.
pub fn read_material(
    doc: &mut Document,
    index: Option<usize>,
    vertex_color: Color,
) -> Result<(PbrParameters, AlphaCut), GltfError> {
    let Some(index) = index else {
        let p = PbrParameters {
            name: "<gltf default>".into(),
            base_color: vertex_color,
            alpha: 1.0,
            base_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            transmission: 0.0,
            ior: 1.5,
            emissive: Color::ZERO,
            unlit: false,
            blend: false,
        };
        return Ok((p, AlphaCut::Opaque));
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
    ) * vertex_color;
    let alpha = finite(a, "pbrMetallicRoughness.baseColorFactor")?;
    let mut metallic = finite(pbr.metallic_factor(), "pbrMetallicRoughness.metallicFactor")?;
    let mut roughness = finite(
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
    // `ke` is one colour in glint: the emissive texture's mean (sRGB-decoded) scales the factor
    let emissive = match material.emissive_texture() {
        Some(info) => {
            let tkey = format!("{key}.emissiveTexture");
            let image = doc.image(info.texture().source().index(), true, &tkey)?;
            let [r, g, b, _] = image.mean();
            emissive * Color::new(r, g, b)
        }
        None => emissive,
    };
    // glint's gloss and km are one value per material: the texture's mean (B = metal,
    // G = roughness, linear data) scales the factors, as docs/gltf.md says
    if let Some(info) = pbr.metallic_roughness_texture() {
        let tkey = format!("{key}.pbrMetallicRoughness.metallicRoughnessTexture");
        let image = doc.image(info.texture().source().index(), false, &tkey)?;
        let [_, g, b, _] = image.mean();
        metallic *= b;
        roughness *= g;
    }
    let base_texture = match pbr.base_color_texture() {
        Some(info) => {
            let tkey = format!("{key}.pbrMetallicRoughness.baseColorTexture");
            Some(texture_map(
                doc,
                &info.texture(),
                info.texture_transform(),
                &tkey,
            )?)
        }
        None => None,
    };
    let cut = match material.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaCut::Opaque,
        gltf::material::AlphaMode::Blend => AlphaCut::Blend,
        gltf::material::AlphaMode::Mask => {
            let cutoff = material.alpha_cutoff().unwrap_or(0.5);
            if alpha < cutoff {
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
        unlit: material.unlit(),
        blend: cut == AlphaCut::Blend,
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

/// A texture reference as an [`ImageMap`] (factor 1; the mapping sets it).
fn texture_map(
    doc: &mut Document,
    texture: &gltf::Texture,
    transform: Option<gltf::texture::TextureTransform>,
    key: &str,
) -> Result<ImageMap, GltfError> {
    let image = doc.image(texture.source().index(), true, key)?;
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

    fn white() -> PbrParameters {
        PbrParameters {
            name: "w".into(),
            base_color: Color::ONE,
            alpha: 1.0,
            base_texture: None,
            metallic: 0.0,
            roughness: 0.0,
            transmission: 0.0,
            ior: 1.5,
            emissive: Color::ZERO,
            unlit: false,
            blend: false,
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
