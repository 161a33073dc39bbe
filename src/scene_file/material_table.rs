//! `[materials.NAME]` tables: the base keys (`ka`, `kd`, `ke`, `shininess`, `ior`, emission),
//! and the colour-or-texture values and images that material, environment and OBJ keys share
//! (each image decoded once per load). The textured keys `ks`, `km`, `kt`, `gloss`,
//! `normal_map` and `alpha_mask` are read in `materials.rs`.

use std::path::Path;

use super::schema::{self, FilterName, ImageValue, ScaleUv, TextureValue, WrapName};
use super::{Loader, Result};
use crate::color::Color;
use crate::material::{EmitSampling, Material, Texture};
use crate::math::Vec2;
use crate::texture::{ColorSpace, ImageMap, ImageTexture, Sampler, UvTransform, Wrap};

impl Loader<'_> {
    pub(super) fn material(
        &self,
        name: &str,
        m: &schema::MaterialTable,
        span: std::ops::Range<usize>,
    ) -> Result<Material> {
        let key = |k: &str| format!("materials.{name}.{k}");
        let span = Some(span);
        let kd = match &m.kd {
            Some(t) => self.color_or_texture(span.clone(), &key("kd"), t, ColorSpace::Srgb)?,
            None => Texture::Constant(Color::ZERO),
        };
        let ka = match &m.ka {
            Some(t) => self.color_or_texture(span.clone(), &key("ka"), t, ColorSpace::Srgb)?,
            None => kd.clone(),
        };
        let ke = match &m.ke {
            Some(t) => self.color_or_texture(span.clone(), &key("ke"), t, ColorSpace::Srgb)?,
            None => Texture::Constant(Color::ZERO),
        };
        let emit_sampling = match m.emit_sampling.as_deref() {
            None | Some("power") => EmitSampling::Power,
            Some("area") => EmitSampling::Area,
            Some(other) => {
                return Err(self.invalid(
                    span,
                    key("emit_sampling"),
                    format!("must be \"power\" or \"area\", got \"{other}\""),
                ))
            }
        };
        let ior = m.ior.unwrap_or(1.5);
        if !(ior.is_finite() && ior > 0.0) {
            return Err(self.invalid(
                span,
                key("ior"),
                format!("must be a positive index of refraction, got {ior}"),
            ));
        }
        let mut material = Material {
            name: name.to_string(),
            ka,
            kd,
            shininess: self.non_negative(
                span.clone(),
                &key("shininess"),
                m.shininess.unwrap_or(32.0),
            )?,
            ior,
            ke,
            emit_samples: m.emit_samples.unwrap_or(16),
            emit_sampling,
            ..Material::default()
        };
        // ks, km, kt, gloss, normal_map, alpha_mask (src/scene_file/materials.rs)
        self.material_maps(name, m, span, &mut material)?;
        Ok(material)
    }

    /// The value of a key that takes a colour or a texture (`kd`, `ka`; any future colour key
    /// such as `ke` should call this too): `[r, g, b]`, `{ type = "checker", … }` or
    /// `{ type = "image", file = …, scale, offset, wrap, filter }`. `space` is how 8-bit images
    /// are decoded: [`ColorSpace::Srgb`] for colours, [`ColorSpace::Linear`] for data; float
    /// images (EXR, HDR) are linear either way.
    pub(crate) fn color_or_texture(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        t: &TextureValue,
        space: ColorSpace,
    ) -> Result<Texture> {
        Ok(match t {
            &TextureValue::Color(c) => Texture::Constant(self.color(span, key, c)?),
            &TextureValue::Checker { even, odd, size } => {
                if !(size.is_finite() && size > 0.0) {
                    return Err(self.invalid(
                        span,
                        format!("{key}.size"),
                        format!("must be positive, got {size}"),
                    ));
                }
                Texture::Checker {
                    even: self.color(span.clone(), &format!("{key}.even"), even)?,
                    odd: self.color(span, &format!("{key}.odd"), odd)?,
                    size,
                }
            }
            TextureValue::Image(image) => Texture::Image(self.image_map(span, key, image, space)?),
        })
    }

    pub(super) fn image_map(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        v: &ImageValue,
        space: ColorSpace,
    ) -> Result<ImageMap> {
        let scale = match v.scale {
            None => Vec2::ONE,
            Some(ScaleUv::Uniform(s)) => Vec2::splat(s),
            Some(ScaleUv::PerAxis(s)) => Vec2::from_array(s),
        };
        if !(scale.is_finite() && scale.x != 0.0 && scale.y != 0.0) {
            return Err(self.invalid(
                span,
                format!("{key}.scale"),
                format!("must be finite and non-zero, got {scale}"),
            ));
        }
        let offset = Vec2::from_array(v.offset.unwrap_or([0.0, 0.0]));
        if !offset.is_finite() {
            return Err(self.invalid(
                span,
                format!("{key}.offset"),
                format!("must be finite, got {offset}"),
            ));
        }
        let wrap = match v.wrap.unwrap_or(WrapName::Repeat) {
            WrapName::Repeat => Wrap::Repeat,
            WrapName::Mirror => Wrap::MirroredRepeat,
            WrapName::Clamp => Wrap::ClampToEdge,
        };
        let filter = match v.filter.unwrap_or(FilterName::Bilinear) {
            FilterName::Nearest => crate::texture::Filter::Nearest,
            FilterName::Bilinear => crate::texture::Filter::Bilinear,
        };
        let image = self.image(span, &format!("{key}.file"), &v.file, space)?;
        Ok(ImageMap {
            image,
            factor: Color::ONE,
            transform: UvTransform::new(offset, 0.0, scale),
            sampler: Sampler {
                wrap_u: wrap,
                wrap_v: wrap,
                filter,
            },
        })
    }

    /// The image `file` (relative to the scene's folder), decoded once per scene load.
    pub(super) fn image(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        file: &str,
        space: ColorSpace,
    ) -> Result<std::sync::Arc<ImageTexture>> {
        let base = self
            .path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        self.cached_image(&base.join(file), space)
            .map_err(|message| self.invalid(span, key, message))
    }

    /// The image at `path`, decoded once per scene load whoever asks (TOML keys, OBJ materials);
    /// the error says which file and why, for the caller to place.
    pub(super) fn cached_image(
        &self,
        path: &Path,
        space: ColorSpace,
    ) -> std::result::Result<std::sync::Arc<ImageTexture>, String> {
        let canonical = std::fs::canonicalize(path)
            .map_err(|e| format!("cannot read image {}: {e}", path.display()))?;
        let cache_key = (canonical, space == ColorSpace::Srgb);
        if let Some(image) = self.images.borrow().get(&cache_key) {
            return Ok(image.clone());
        }
        let bytes = std::fs::read(&cache_key.0)
            .map_err(|e| format!("cannot read image {}: {e}", path.display()))?;
        let image =
            ImageTexture::decode(&bytes, space, &path.display().to_string()).map_err(|e| e.0)?;
        let image = std::sync::Arc::new(image);
        self.images.borrow_mut().insert(cache_key, image.clone());
        Ok(image)
    }
}
