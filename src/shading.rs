//! Per-hit material values: a [`Material`]'s textures, its [`crate::material::MaterialMaps`], the
//! hit's vertex colour and normal map resolved into one [`Shading`] struct that the integrator
//! reads, plus the alpha cut-out test that the scene's traversal applies.
//!
//! - `COLOR_0` (linear RGBA, interpolated) multiplies the base colour: `kd` and `ka` of a plain
//!   material, glTF's ρ (and through it every coefficient derived from ρ) of a metallic–roughness
//!   one. Its alpha multiplies the cut-out's alpha.
//! - A normal map replaces the shading normal by `normalize(x·t + y·b + z·n)` with
//!   `(x, y, z) = (2·texel − 1) × (strength, strength, 1)`, `t` the surface tangent
//!   Gram–Schmidt orthogonalised against the interpolated normal `n`, and `b = w·(n × t)`.
//! - The metallic–roughness mapping ([`pbr_coefficients`]) is the one function that both the
//!   glTF importer (for a material's constant values) and the per-hit path use, so textured and
//!   untextured materials follow the same formulas (docs/gltf.md).

use crate::color::Color;
use crate::geometry::mesh::any_perpendicular;
use crate::geometry::SurfaceHit;
use crate::material::{AlphaMask, Material, MaterialMaps, PbrMaps, Texture};
use crate::math::{Vec2, Vec3};
use crate::scene::Hit;
use crate::texture::ImageMap;

/// Highest Blinn–Phong exponent the metallic–roughness mapping gives (roughness → 0 would give
/// infinity).
pub const MAX_SHININESS: f32 = 1.0e4;

/// A material's coefficients at one hit (the lecture's symbols; see [`crate::integrator`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// Ambient reflectance.
    pub ka: Color,
    /// Diffuse reflectance.
    pub kd: Color,
    /// Specular highlight weight.
    pub ks: Color,
    /// Blinn–Phong exponent.
    pub shininess: f32,
    /// Mirror reflection weight.
    pub km: Color,
    /// Transmission weight.
    pub kt: Color,
    /// Index of refraction of the inside.
    pub ior: f32,
    /// Lobe width.
    pub gloss: f32,
    /// Emitted radiance (zero unless the material emits).
    pub ke: Color,
}

impl Material {
    /// The coefficients at `hit`, whose world-space surface is `surface` (computed with texture
    /// coordinates when [`Material::uses_uv`]); a normal map replaces `surface.shading_normal`.
    #[inline]
    pub fn shade(&self, hit: &Hit, surface: &mut SurfaceHit) -> Shading {
        let uv = surface.uv;
        let vertex = hit.vertex_color();
        let mut s = self.textured_at(uv);
        let rgb = vertex.map(|[r, g, b, _]| Color::new(r, g, b));
        let Some(maps) = &self.maps else {
            if let Some(c) = rgb {
                s.kd *= c;
                s.ka *= c;
            }
            return s;
        };
        apply_maps(&mut s, maps, uv, rgb);
        if let Some(normal) = &maps.normal {
            let n = surface.shading_normal;
            let (tangent, sign) = hit.tangent().unwrap_or_else(|| (any_perpendicular(n), 1.0));
            let [r, g, b, _] = normal
                .map
                .image
                .sample(normal.map.transform.apply(uv), &normal.map.sampler);
            surface.shading_normal = perturb_normal(n, tangent, sign, [r, g, b], normal.strength);
        }
        s
    }
}

impl Material {
    /// The textures' coefficients at `uv`, before vertex colours and maps.
    #[inline]
    fn textured_at(&self, uv: Vec2) -> Shading {
        Shading {
            ka: self.ka.evaluate(uv),
            kd: self.kd.evaluate(uv),
            ks: self.ks,
            shininess: self.shininess,
            km: self.km,
            kt: self.kt,
            ior: self.ior,
            gloss: self.gloss,
            ke: if self.emits() {
                self.ke.evaluate(uv)
            } else {
                Color::ZERO
            },
        }
    }

    /// The coefficients of a material that does not vary over its surfaces (constant textures,
    /// no maps): [`Material::shade`] at every hit without a vertex colour.
    pub fn constant_shading(&self) -> Option<Shading> {
        (!self.uses_uv()).then(|| self.textured_at(Vec2::ZERO))
    }
}

#[inline]
fn apply_maps(s: &mut Shading, maps: &MaterialMaps, uv: Vec2, rgb: Option<Color>) {
    if let Some(pbr) = &maps.pbr {
        let ke = s.ke;
        *s = pbr_at(pbr, uv, rgb.unwrap_or(Color::ONE));
        s.ke = ke;
        return;
    }
    if let Some(c) = rgb {
        s.kd *= c;
        s.ka *= c;
    }
    if let Some(t) = &maps.ks {
        s.ks = t.evaluate(uv);
    }
    if let Some(t) = &maps.km {
        s.km = t.evaluate(uv);
    }
    if let Some(t) = &maps.kt {
        s.kt = t.evaluate(uv);
    }
    if let Some(map) = &maps.gloss {
        let texel = map.image.sample(map.transform.apply(uv), &map.sampler);
        s.gloss = (texel[0] * map.factor.x).max(0.0);
    }
}

/// The metallic–roughness inputs at texture coordinates `uv` with vertex colour `vertex`.
#[inline]
fn pbr_at(p: &PbrMaps, uv: Vec2, vertex: Color) -> Shading {
    let rho = match &p.base {
        Some(map) => map.evaluate(uv),
        None => p.base_color,
    } * vertex;
    let (metallic, roughness) = match &p.metal_rough {
        Some(map) => {
            let [_, g, b, _] = map.image.sample(map.transform.apply(uv), &map.sampler);
            (p.metallic * b, p.roughness * g)
        }
        None => (p.metallic, p.roughness),
    };
    pbr_coefficients(rho, metallic, roughness, p.transmission, p.ior, p.coverage)
}

/// glTF's metallic–roughness parameters onto the lecture's coefficients (the table of
/// docs/gltf.md and [`crate::scene_file::gltf`]): ρ base colour, `m` metallic, `r` roughness,
/// `t` transmission, η ior, `coverage` BLEND's alpha (1 otherwise; the rest passes straight on
/// as `kt` with ior 1 when there is no transmission). `ke` is left zero.
#[inline]
pub fn pbr_coefficients(
    rho: Color,
    metallic: f32,
    roughness: f32,
    transmission: f32,
    eta: f32,
    coverage: f32,
) -> Shading {
    let pi = std::f32::consts::PI;
    let m = metallic.clamp(0.0, 1.0);
    let t = transmission.clamp(0.0, 1.0);
    let coverage = coverage.clamp(0.0, 1.0);
    let blend_pass = 1.0 - coverage;
    let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
    let diffuse = (1.0 - m) * (1.0 - t) * (1.0 - f0) * coverage;
    let fresnel = (Color::splat((1.0 - m) * f0) + rho * m) * coverage;
    let alpha = roughness.clamp(0.0, 1.0).powi(2);
    let shininess = if alpha > 0.0 {
        (2.0 / (alpha * alpha) - 2.0).clamp(0.0, MAX_SHININESS)
    } else {
        MAX_SHININESS
    };
    let kt_glass = rho * (t * (1.0 - m) * coverage);
    let (kt, ior) = if blend_pass > 0.0 && t == 0.0 {
        (Color::splat(blend_pass), 1.0)
    } else {
        (kt_glass + Color::splat(blend_pass), eta)
    };
    Shading {
        ka: rho * diffuse,
        kd: rho * (diffuse / pi),
        ks: fresnel * ((shininess + 8.0) / (8.0 * pi)),
        shininess,
        km: fresnel,
        kt,
        ior,
        gloss: (2.0 * alpha).min(1.0),
        ke: Color::ZERO,
    }
}

/// The normal-mapped shading normal: `n` (unit) tilted by the tangent-space `texel` (RGB in
/// `[0, 1]`) in the frame of `tangent` (orthogonalised against `n`) and `sign·(n × t)`. A
/// degenerate tangent or texel leaves `n` as it is.
#[inline]
pub fn perturb_normal(n: Vec3, tangent: Vec3, sign: f32, texel: [f32; 3], strength: f32) -> Vec3 {
    let t = (tangent - n * n.dot(tangent)).normalize_or_zero();
    if t == Vec3::ZERO {
        return n;
    }
    let b = n.cross(t) * sign;
    let x = (2.0 * texel[0] - 1.0) * strength;
    let y = (2.0 * texel[1] - 1.0) * strength;
    let z = 2.0 * texel[2] - 1.0;
    let p = (t * x + b * y + n * z).normalize_or_zero();
    if p == Vec3::ZERO {
        n
    } else {
        p
    }
}

impl AlphaMask {
    /// True when the surface is present at `uv` with vertex colour `vertex`.
    #[inline]
    pub fn covers(&self, uv: Vec2, vertex: Option<[f32; 4]>) -> bool {
        let texel = self.map.as_ref().map_or(1.0, |map| map.alpha(uv));
        let vertex = vertex.map_or(1.0, |c| c[3]);
        texel * self.factor * vertex >= self.cutoff
    }
}

/// Every image a material reads (for memory estimates and content identities), in a fixed
/// order: `ka`, `kd`, `ke`, then the maps.
pub fn image_maps(m: &Material) -> Vec<&ImageMap> {
    fn texture(t: &Texture) -> Option<&ImageMap> {
        match t {
            Texture::Image(map) => Some(map),
            _ => None,
        }
    }
    let mut out = Vec::new();
    for t in [&m.ka, &m.kd, &m.ke] {
        out.extend(texture(t));
    }
    if let Some(maps) = &m.maps {
        for t in [&maps.ks, &maps.km, &maps.kt].into_iter().flatten() {
            out.extend(texture(t));
        }
        out.extend(maps.gloss.as_ref());
        out.extend(maps.normal.as_ref().map(|n| &n.map));
        out.extend(maps.alpha.as_ref().and_then(|a| a.map.as_ref()));
        if let Some(pbr) = &maps.pbr {
            out.extend(pbr.base.as_ref());
            out.extend(pbr.metal_rough.as_ref());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{ColorSpace, ImageTexture, Sampler, UvTransform};
    use std::sync::Arc;

    /// At the camera-ray hits of every example scene, the per-material record the integrator
    /// reads gives what `Material::shade` gives, bit for bit: the constant coefficients where the
    /// material has them and the hit no vertex colours (and texture coordinates only where a
    /// texture reads them); textured materials fall back to `shade`.
    #[test]
    fn constant_shading_is_shade_at_every_hit_without_vertex_colours() {
        let (mut constant, mut textured) = (0, 0);
        for (path, scene) in crate::test_support::example_scenes() {
            let camera = scene.camera();
            for k in 0..900 {
                let film = Vec2::new(
                    ((k % 30) as f32 + 0.5) / 30.0,
                    ((k / 30) as f32 + 0.5) / 30.0,
                );
                let ray = camera.generate_ray(film, Vec2::splat(0.5), 0.0);
                let Some(hit) = scene.intersect(&ray, f32::INFINITY) else {
                    continue;
                };
                let material = scene.material(hit.material);
                let known = scene.hit_material(hit.material);
                assert_eq!(known.uses_uv, material.uses_uv(), "{}", path.display());
                let mut surface = hit.surface_with(material.uses_uv());
                let shaded = material.shade(&hit, &mut surface);
                match known.constant {
                    Some(c) if !hit.has_vertex_colors() => {
                        // Debug tells -0.0 from 0.0, as bits do
                        assert_eq!(
                            format!("{c:?}"),
                            format!("{shaded:?}"),
                            "{}",
                            path.display()
                        );
                        constant += 1;
                    }
                    _ => textured += 1,
                }
            }
        }
        assert!(
            constant > 5000 && textured > 500,
            "{constant} constant, {textured} textured"
        );
    }

    #[test]
    fn a_flat_normal_map_leaves_the_normal_unchanged() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let p = perturb_normal(n, Vec3::X, 1.0, [0.5, 0.5, 1.0], 1.0);
        assert!((p - n).length() < 1e-6, "{p}");
        // a tangent not orthogonal to n is orthogonalised first: still unchanged
        let p = perturb_normal(n, Vec3::new(1.0, 1.0, 0.0), -1.0, [0.5, 0.5, 1.0], 3.0);
        assert!((p - n).length() < 1e-6, "{p}");
    }

    #[test]
    fn a_tilted_texel_tilts_the_normal_by_the_analytic_angle() {
        let n = Vec3::Z;
        let theta = 30f32.to_radians();
        // texel encoding (sin θ, 0, cos θ) in the tangent frame
        let texel = [0.5 + 0.5 * theta.sin(), 0.5, 0.5 + 0.5 * theta.cos()];
        let p = perturb_normal(n, Vec3::X, 1.0, texel, 1.0);
        assert!((p.dot(n).acos() - theta).abs() < 1e-5, "{p}");
        assert!((p - Vec3::new(theta.sin(), 0.0, theta.cos())).length() < 1e-5);
        // strength s scales the slope: the angle becomes atan(s·tan θ)
        let p = perturb_normal(n, Vec3::X, 1.0, texel, 2.0);
        let want = (2.0 * theta.tan()).atan();
        assert!((p.dot(n).acos() - want).abs() < 1e-5);
        // +y of the map follows the bitangent w·(n × t): n × x = +y, flipped by w = −1
        let up = [0.5, 0.5 + 0.5 * theta.sin(), 0.5 + 0.5 * theta.cos()];
        assert!(perturb_normal(n, Vec3::X, 1.0, up, 1.0).y > 0.49);
        assert!(perturb_normal(n, Vec3::X, -1.0, up, 1.0).y < -0.49);
    }

    #[test]
    fn pbr_mapping_of_a_white_dielectric_conserves_a_uniform_environment() {
        let s = pbr_coefficients(Color::ONE, 0.0, 0.0, 0.0, 1.5, 1.0);
        let radiance = 2.0;
        let out = s.kd * (std::f32::consts::PI * radiance) + s.km * radiance;
        assert!((out.x - radiance).abs() < 1e-5, "{out:?}");
        let metal = pbr_coefficients(Color::new(1.0, 0.5, 0.25), 1.0, 0.5, 0.0, 1.5, 1.0);
        assert_eq!(metal.kd, Color::ZERO);
        assert_eq!(metal.km, Color::new(1.0, 0.5, 0.25));
        assert!((metal.shininess - 30.0).abs() < 1e-3);
    }

    #[test]
    fn alpha_masks_multiply_texel_factor_and_vertex_alpha() {
        let image = ImageTexture::from_rgba8("a", 1, 1, vec![255, 255, 255, 153], ColorSpace::Srgb)
            .unwrap();
        let mask = AlphaMask {
            map: Some(ImageMap {
                image: Arc::new(image),
                factor: Color::ONE,
                transform: UvTransform::default(),
                sampler: Sampler::default(),
            }),
            factor: 1.0,
            cutoff: 0.5,
        };
        // texel alpha 0.6
        assert!(mask.covers(Vec2::splat(0.5), None));
        assert!(mask.covers(Vec2::splat(0.5), Some([1.0, 1.0, 1.0, 0.85])));
        assert!(!mask.covers(Vec2::splat(0.5), Some([1.0, 1.0, 1.0, 0.8])));
        let half = AlphaMask {
            factor: 0.8,
            ..mask.clone()
        };
        assert!(!half.covers(Vec2::splat(0.5), None), "0.6 × 0.8 < 0.5");
    }
}
