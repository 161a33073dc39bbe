//! Materials: the lecture's coefficients, each with one meaning for every surface.
//!
//! ```toml
//! [materials.red_plastic]
//! kd = [0.7, 0.1, 0.1]      # diffuse: multiplies the irradiance from each light
//! ks = [0.4, 0.4, 0.4]      # specular highlight: ks·max(0, n·h)^shininess per light
//! shininess = 80
//! km = [0, 0, 0]            # mirror reflection weight
//! kt = [0, 0, 0]            # transmission weight (the Fresnel mix of reflected and refracted)
//! ior = 1.5                 # index of refraction inside the surface; outside is 1
//! gloss = 0                 # lobe width of reflection/refraction: 0 = perfect mirror/clear glass
//! ka = ...                  # ambient reflectance; defaults to kd
//!
//! [materials.floor]
//! kd = { type = "checker", even = [0.9, 0.9, 0.9], odd = [0.1, 0.1, 0.1], size = 1 }
//! ks = { type = "image", file = "spec.png" }          # also km, kt (colour textures)
//! gloss = { type = "image", file = "rough.png" }      # red channel, linear
//! normal_map = { type = "image", file = "n.png", strength = 1.0 }
//! alpha_mask = { type = "image", file = "leaf.png", cutoff = 0.5 }
//! ```
//!
//! The constant fields are what a surface without texture lookups uses; the optional
//! [`MaterialMaps`] vary coefficients per hit, and [`crate::shading`] resolves both into the
//! per-hit values the integrator uses.

use crate::color::Color;
use crate::math::Vec2;
use crate::texture::ImageMap;

/// Index of a material in the scene's material list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId(pub u32);

/// A colour that may vary over a surface.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    /// The same colour everywhere.
    Constant(Color),
    /// A checkerboard in the surface's texture coordinates (world units on planes, `[0, 1]` on
    /// quads, boxes' faces and spheres).
    Checker {
        /// Colour of the checks whose indices sum to an even number.
        even: Color,
        /// Colour of the others.
        odd: Color,
        /// Edge length of one check in texture-coordinate units.
        size: f32,
    },
    /// An image (see [`crate::texture`]): `factor × texel(transform(uv))`.
    Image(ImageMap),
}

impl Texture {
    /// The colour at texture coordinates `uv`.
    #[inline]
    pub fn evaluate(&self, uv: Vec2) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Image(map) => map.evaluate(uv),
            &Texture::Checker { even, odd, size } => {
                let cell = (uv / size).floor();
                if (cell.x as i64 + cell.y as i64).rem_euclid(2) == 0 {
                    even
                } else {
                    odd
                }
            }
        }
    }

    /// True when the colour depends on the texture coordinates.
    pub fn uses_uv(&self) -> bool {
        !matches!(self, Texture::Constant(_))
    }
}

/// What a surface does to light, in the lecture's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name in the scene file (for messages).
    pub name: String,
    /// Ambient reflectance.
    pub ka: Texture,
    /// Diffuse reflectance: the diffuse radiance is `kd·E` for irradiance `E`.
    pub kd: Texture,
    /// Specular highlight weight.
    pub ks: Color,
    /// Blinn–Phong exponent `p` of `(n·h)^p`.
    pub shininess: f32,
    /// Mirror reflection weight.
    pub km: Color,
    /// Transmission weight.
    pub kt: Color,
    /// Index of refraction of the inside.
    pub ior: f32,
    /// Width of the glossy lobe (0: perfect specular).
    pub gloss: f32,
    /// Emitted radiance `ke` (glTF `emissiveFactor × emissiveStrength`): seen by every ray that
    /// hits the surface, and sampled by shadow rays as a light ([`crate::emitters`]).
    pub ke: Texture,
    /// Shadow rays towards this material's emitting surfaces from camera-ray hits.
    pub emit_samples: u32,
    /// How a primitive of the emitting surfaces is picked for a shadow ray.
    pub emit_sampling: EmitSampling,
    /// Per-hit textures beyond `ka`, `kd` and `ke` (`None`: the constant fields hold everywhere,
    /// the fast path).
    pub maps: Option<Box<MaterialMaps>>,
}

/// The textured inputs of a material other than `ka`, `kd` and `ke`. When a map is present it
/// replaces the matching constant field at every hit (the constant field then holds the map's
/// mean, for the few uses that need one value).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialMaps {
    /// Specular highlight weight.
    pub ks: Option<Texture>,
    /// Mirror reflection weight.
    pub km: Option<Texture>,
    /// Transmission weight.
    pub kt: Option<Texture>,
    /// Lobe width: the red channel of a linear image, times the map's factor's red.
    pub gloss: Option<ImageMap>,
    /// Tangent-space normal map.
    pub normal: Option<NormalMap>,
    /// Per-texel cut-out.
    pub alpha: Option<AlphaMask>,
    /// glTF metallic–roughness inputs evaluated per hit (replaces every coefficient but `ke`).
    pub pbr: Option<PbrMaps>,
}

/// A tangent-space normal map (linear data, `n = 2·texel − 1`, +x along the tangent, +y along
/// the bitangent = image up, +z along the normal).
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    /// The image (its factor is ignored).
    pub map: ImageMap,
    /// Multiplies the x and y components before normalising (glTF's `normalTexture.scale`).
    pub strength: f32,
}

/// An alpha cut-out: a hit is kept where `texture alpha × factor × vertex alpha ≥ cutoff`, and
/// camera, secondary and shadow rays pass straight through elsewhere.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaMask {
    /// The image whose alpha channel is read (`None`: 1).
    pub map: Option<ImageMap>,
    /// Multiplies the alpha (glTF's `baseColorFactor` alpha).
    pub factor: f32,
    /// The threshold (glTF's `alphaCutoff`, 0.5 by default).
    pub cutoff: f32,
}

/// glTF's metallic–roughness parameters with their textures, mapped per hit by
/// [`crate::shading::pbr_coefficients`] (the formulas of docs/gltf.md).
#[derive(Clone, Debug, PartialEq)]
pub struct PbrMaps {
    /// baseColorTexture with `factor` = baseColorFactor's RGB (`None`: `base_color`).
    pub base: Option<ImageMap>,
    /// baseColorFactor's RGB when there is no texture.
    pub base_color: Color,
    /// metallicRoughnessTexture (linear; B = metal, G = roughness), if any.
    pub metal_rough: Option<ImageMap>,
    /// metallicFactor.
    pub metallic: f32,
    /// roughnessFactor.
    pub roughness: f32,
    /// `KHR_materials_transmission` factor.
    pub transmission: f32,
    /// `KHR_materials_ior`.
    pub ior: f32,
    /// BLEND's constant alpha (1 otherwise): the covered fraction.
    pub coverage: f32,
}

/// How shadow rays choose among the primitives of an emissive material.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EmitSampling {
    /// In proportion to area.
    Area,
    /// In proportion to area × luminance of `ke` at the primitive's centre.
    #[default]
    Power,
}

impl Material {
    /// True when a texture of the material reads texture coordinates (so hits must compute them).
    pub fn uses_uv(&self) -> bool {
        self.ka.uses_uv() || self.kd.uses_uv() || self.ke.uses_uv() || self.maps.is_some()
    }

    /// The alpha cut-out, if the material has one.
    #[inline]
    pub fn alpha_mask(&self) -> Option<&AlphaMask> {
        self.maps.as_ref()?.alpha.as_ref()
    }

    /// The normal map, if the material has one.
    #[inline]
    pub fn normal_map(&self) -> Option<&NormalMap> {
        self.maps.as_ref()?.normal.as_ref()
    }

    /// True when the material emits light (`ke` is not constant black).
    #[inline]
    pub fn emits(&self) -> bool {
        !matches!(self.ke, Texture::Constant(c) if c == Color::ZERO)
    }
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            ka: Texture::Constant(Color::ZERO),
            kd: Texture::Constant(Color::ZERO),
            ks: Color::ZERO,
            shininess: 32.0,
            km: Color::ZERO,
            kt: Color::ZERO,
            ior: 1.5,
            gloss: 0.0,
            ke: Texture::Constant(Color::ZERO),
            emit_samples: 16,
            emit_sampling: EmitSampling::Power,
            maps: None,
        }
    }
}

/// Schlick's approximation `R = R0 + (1 − R0)(1 − cos θ)^5`, `R0 = ((η − 1)/(η + 1))²`, for the
/// relative index `eta` of the two media. `cos_theta` is the cosine on the side of the less dense
/// medium (the incident angle when entering, the transmitted angle when leaving), which keeps the
/// approximation symmetric and makes it reach 1 at total internal reflection.
#[inline]
pub fn schlick_reflectance(cos_theta: f32, eta: f32) -> f32 {
    let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
    let m = (1.0 - cos_theta.clamp(0.0, 1.0)).powi(5);
    r0 + (1.0 - r0) * m
}

/// The exact unpolarised Fresnel reflectance of a dielectric interface, for comparison with
/// [`schlick_reflectance`]; `cos_i` is the incident cosine, `eta = η_t / η_i`. Returns 1 under total
/// internal reflection.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parallel * r_parallel + r_perpendicular * r_perpendicular)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schlick_at_normal_and_grazing_incidence() {
        assert!(
            (schlick_reflectance(1.0, 1.5) - 0.04).abs() < 1e-6,
            "R0 of glass is 0.04"
        );
        assert!((schlick_reflectance(0.0, 1.5) - 1.0).abs() < 1e-6);
        assert_eq!(
            schlick_reflectance(1.0, 1.0),
            0.0,
            "no interface, no reflection"
        );
        // symmetric in eta
        assert!((schlick_reflectance(0.7, 1.5) - schlick_reflectance(0.7, 1.0 / 1.5)).abs() < 1e-6);
    }

    #[test]
    fn exact_fresnel_matches_known_values() {
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        // Brewster's angle: the parallel term vanishes, R = r_perp² / 2
        let brewster = 1.5f32.atan();
        let r = fresnel_dielectric(brewster.cos(), 1.5);
        assert!((r - 0.0740).abs() < 1e-3, "{r}");
        // total internal reflection leaving glass beyond the critical angle asin(1/1.5) ≈ 41.81°
        let beyond = 42f32.to_radians().cos();
        assert_eq!(fresnel_dielectric(beyond, 1.0 / 1.5), 1.0);
        assert!(fresnel_dielectric(41.5f32.to_radians().cos(), 1.0 / 1.5) < 1.0);
    }

    #[test]
    fn checker_alternates() {
        let t = Texture::Checker {
            even: Color::ONE,
            odd: Color::ZERO,
            size: 1.0,
        };
        assert_eq!(t.evaluate(Vec2::new(0.5, 0.5)), Color::ONE);
        assert_eq!(t.evaluate(Vec2::new(1.5, 0.5)), Color::ZERO);
        assert_eq!(t.evaluate(Vec2::new(-0.5, 0.5)), Color::ZERO);
        assert_eq!(t.evaluate(Vec2::new(-0.5, -0.5)), Color::ONE);
    }
}
