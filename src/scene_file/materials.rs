//! The textured material keys beyond `ka`, `kd` and `ke`: `ks`, `km`, `kt` (colour or texture),
//! `gloss` (number or image), `normal_map` and `alpha_mask`, read into
//! [`crate::material::MaterialMaps`].

use super::schema::{GlossValue, MapTable, MaterialTable, TextureValue};
use super::{Loader, Result};
use crate::color::Color;
use crate::material::{AlphaMask, Material, MaterialMaps, NormalMap, Texture};
use crate::texture::{ColorSpace, ImageMap};

type Span = Option<std::ops::Range<usize>>;

/// A texture's mean colour (what a single value of the coefficient stands for).
pub(super) fn mean(t: &Texture) -> Color {
    match t {
        Texture::Constant(c) => *c,
        Texture::Checker { even, odd, .. } => (*even + *odd) * 0.5,
        Texture::Image(map) => {
            let [r, g, b, _] = map.image.mean();
            map.factor * Color::new(r, g, b)
        }
    }
}

impl Loader<'_> {
    /// Reads `ks`, `km`, `kt`, `gloss`, `normal_map` and `alpha_mask` of material `name` into
    /// `material` (constants in its fields, textures in its maps).
    pub(super) fn material_maps(
        &self,
        name: &str,
        m: &MaterialTable,
        span: Span,
        material: &mut Material,
    ) -> Result<()> {
        let key = |k: &str| format!("materials.{name}.{k}");
        let mut maps = MaterialMaps::default();
        let colour = |k: &str, v: &Option<TextureValue>| -> Result<(Color, Option<Texture>)> {
            let Some(v) = v else {
                return Ok((Color::ZERO, None));
            };
            let t = self.color_or_texture(span.clone(), &key(k), v, ColorSpace::Srgb)?;
            Ok(match t {
                Texture::Constant(c) => (c, None),
                t => (mean(&t), Some(t)),
            })
        };
        (material.ks, maps.ks) = colour("ks", &m.ks)?;
        (material.km, maps.km) = colour("km", &m.km)?;
        (material.kt, maps.kt) = colour("kt", &m.kt)?;
        match &m.gloss {
            None => material.gloss = 0.0,
            Some(GlossValue::Number(g)) => {
                material.gloss = self.non_negative(span.clone(), &key("gloss"), *g)?;
            }
            Some(GlossValue::Image(t)) => {
                let map = self.data_map(span.clone(), &key("gloss"), t, &[])?;
                material.gloss = map.image.mean()[0];
                maps.gloss = Some(map);
            }
        }
        if let Some(t) = &m.normal_map {
            let k = key("normal_map");
            let map = self.data_map(span.clone(), &k, t, &["strength"])?;
            let strength = t.strength.unwrap_or(1.0);
            if !strength.is_finite() {
                return Err(self.invalid(
                    span.clone(),
                    format!("{k}.strength"),
                    format!("must be finite, got {strength}"),
                ));
            }
            maps.normal = Some(NormalMap { map, strength });
        }
        if let Some(t) = &m.alpha_mask {
            let k = key("alpha_mask");
            let map = self.data_map(span.clone(), &k, t, &["cutoff"])?;
            let cutoff = t.cutoff.unwrap_or(0.5);
            if !(cutoff.is_finite() && (0.0..=1.0).contains(&cutoff)) {
                return Err(self.invalid(
                    span.clone(),
                    format!("{k}.cutoff"),
                    format!("must be between 0 and 1, got {cutoff}"),
                ));
            }
            maps.alpha = Some(AlphaMask {
                map: Some(map),
                factor: 1.0,
                cutoff,
            });
        }
        if maps != MaterialMaps::default() {
            material.maps = Some(Box::new(maps));
        }
        Ok(())
    }

    /// A linear image of a data key; `allowed` are the extra keys (`strength`, `cutoff`) the
    /// key takes.
    fn data_map(&self, span: Span, key: &str, t: &MapTable, allowed: &[&str]) -> Result<ImageMap> {
        if t.kind != "image" {
            return Err(self.invalid(
                span,
                format!("{key}.type"),
                format!("must be \"image\", got \"{}\"", t.kind),
            ));
        }
        for (extra, present) in [
            ("strength", t.strength.is_some()),
            ("cutoff", t.cutoff.is_some()),
        ] {
            if present && !allowed.contains(&extra) {
                return Err(self.invalid(
                    span,
                    format!("{key}.{extra}"),
                    format!("is not a key of {key}"),
                ));
            }
        }
        let map = self.image_map(span.clone(), key, &t.image(), ColorSpace::Linear)?;
        let problem = if allowed.contains(&"strength") {
            map.image.normal_map_problem()
        } else if allowed.contains(&"cutoff") {
            map.image.alpha_mask_problem()
        } else {
            None
        };
        if let Some(problem) = problem {
            return Err(self.invalid(span, format!("{key}.file"), problem));
        }
        Ok(map)
    }
}
