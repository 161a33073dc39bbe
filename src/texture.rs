//! Image textures: decoded texels in memory, sRGB or linear decoding, wrap modes, nearest or
//! bilinear filtering, and the 2-D texture-coordinate transform (`KHR_texture_transform`'s
//! offset, rotation and scale; the TOML format's `scale`/`offset`).
//!
//! This is the one texture system: importers (glTF today; the TOML `{ type = "image" }` key and
//! OBJ's `map_Kd` later) decode an image once into an [`ImageTexture`], share it through an
//! `Arc`, and reach it from materials through [`ImageMap`] (image + transform + factor), a
//! variant of [`crate::material::Texture`].
//!
//! Conventions, stated once:
//! - texture coordinates `(0, 0)` are the top-left corner of the image's first row and `(1, 1)`
//!   the bottom-right corner (glTF's and the image files' convention; OBJ's `v` points up, so its
//!   reader flips `v` before sampling);
//! - texel `(i, j)` has its centre at `((i + ½)/w, (j + ½)/h)`;
//! - colour textures are stored as 8-bit sRGB and decoded to linear through a 256-entry table at
//!   lookup (4 bytes a texel); data textures (normal, roughness, …) are decoded linearly; float
//!   images (EXR, HDR) keep `f32` texels.

use std::sync::Arc;

use crate::color::Color;
use crate::math::Vec2;

/// What happens to texture coordinates outside `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Tile: the fractional part.
    #[default]
    Repeat,
    /// Tile, every other copy mirrored.
    MirroredRepeat,
    /// Clamp to the edge texels.
    ClampToEdge,
}

/// How a lookup between texel centres is answered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear interpolation of the four nearest texels.
    #[default]
    Bilinear,
}

/// How stored 8-bit values map to linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// Colour data: the sRGB transfer curve is undone (IEC 61966-2-1). Alpha stays linear.
    Srgb,
    /// Data (normals, roughness, …): `value / 255`.
    Linear,
}

#[derive(Clone, Debug, PartialEq)]
enum Texels {
    /// 8-bit RGBA with a per-channel decoding table for RGB.
    Rgba8(Vec<[u8; 4]>),
    /// Linear float RGBA (HDR images).
    RgbaF32(Vec<[f32; 4]>),
}

/// A decoded image with its sampling state.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    name: String,
    width: u32,
    height: u32,
    texels: Texels,
    /// Linear value of each 8-bit RGB code (sRGB or `/255`).
    decode: Box<[f32; 256]>,
    /// Channels in the source file (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA), for keys that need
    /// colour or alpha data to mean anything (normal maps, alpha masks).
    channels: u8,
}

/// How an image is looked up: wrap modes and filter (glTF's sampler). Kept apart from the
/// image so that one decoded image serves textures with different samplers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Sampler {
    /// Wrap mode along `u`.
    pub wrap_u: Wrap,
    /// Wrap mode along `v`.
    pub wrap_v: Wrap,
    /// Filter.
    pub filter: Filter,
}

/// Why an image could not become a texture.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct TextureError(pub String);

/// sRGB-encoded value `c ∈ [0, 1]` to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl ImageTexture {
    /// Feeds everything that determines the texture's values, little-endian, to `feed`: the size,
    /// the texels and their decoding (for content identities; the name is left out).
    pub fn hash_content(&self, feed: &mut dyn FnMut(&[u8])) {
        feed(&self.width.to_le_bytes());
        feed(&self.height.to_le_bytes());
        match &self.texels {
            Texels::Rgba8(texels) => {
                feed(&[0]);
                for code in self.decode.iter() {
                    feed(&code.to_bits().to_le_bytes());
                }
                for texel in texels {
                    feed(texel);
                }
            }
            Texels::RgbaF32(texels) => {
                feed(&[1]);
                for value in texels.iter().flatten() {
                    feed(&value.to_bits().to_le_bytes());
                }
            }
        }
    }

    /// Decodes a PNG, JPEG, OpenEXR or Radiance HDR file's bytes (the format is recognised from
    /// the bytes). 8-bit images are decoded with `space`; float images (EXR, HDR) keep their
    /// linear values whatever `space` says. `name` is used in messages.
    pub fn decode(bytes: &[u8], space: ColorSpace, name: &str) -> Result<Self, TextureError> {
        const READ: &str = "PNG, JPEG, OpenEXR or Radiance HDR";
        let format = image::guess_format(bytes).map_err(|_| {
            TextureError(format!("{name}: not an image format glint reads ({READ})"))
        })?;
        use image::ImageFormat as F;
        if !matches!(format, F::Png | F::Jpeg | F::OpenExr | F::Hdr) {
            return Err(TextureError(format!(
                "{name}: {format:?} images are not supported ({READ})"
            )));
        }
        let decoded = image::load_from_memory_with_format(bytes, format)
            .map_err(|e| TextureError(format!("{name}: cannot decode the image: {e}")))?;
        let channels = decoded.color().channel_count();
        let with_channels =
            |t: Result<Self, TextureError>| t.map(|t| ImageTexture { channels, ..t });
        if matches!(format, F::OpenExr | F::Hdr) {
            let rgba = decoded.to_rgba32f();
            let (w, h) = rgba.dimensions();
            let data = rgba
                .into_raw()
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            return with_channels(Self::from_rgba32f(name, w, h, data));
        }
        let rgba = decoded.to_rgba8();
        let (w, h) = rgba.dimensions();
        with_channels(Self::from_rgba8(name, w, h, rgba.into_raw(), space))
    }

    /// Channels of the source image: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA (4 for images made
    /// from RGBA data).
    pub fn channels(&self) -> u8 {
        self.channels
    }

    /// Why the image cannot serve as a normal map (which needs three channels), if it cannot.
    pub fn normal_map_problem(&self) -> Option<String> {
        (self.channels < 3).then(|| {
            format!(
                "{}: a normal map needs RGB data, but the image has {} channel{}",
                self.name,
                self.channels,
                if self.channels == 1 { "" } else { "s" }
            )
        })
    }

    /// Why the image cannot serve as an alpha mask (which needs an alpha channel), if it cannot.
    pub fn alpha_mask_problem(&self) -> Option<String> {
        (self.channels != 2 && self.channels != 4).then(|| {
            format!(
                "{}: an alpha mask needs an alpha channel, but the image has none ({} channel{})",
                self.name,
                self.channels,
                if self.channels == 1 { "" } else { "s" }
            )
        })
    }

    /// True when the texels are stored as floats (EXR, HDR): linear whatever the colour space.
    pub fn is_float(&self) -> bool {
        matches!(self.texels, Texels::RgbaF32(_))
    }

    /// A texture from 8-bit RGBA rows, top row first.
    pub fn from_rgba8(
        name: &str,
        width: u32,
        height: u32,
        data: Vec<u8>,
        space: ColorSpace,
    ) -> Result<Self, TextureError> {
        let n = width as usize * height as usize;
        if n == 0 || data.len() != n * 4 {
            return Err(TextureError(format!(
                "{name}: {width}x{height} image with {} bytes of RGBA data",
                data.len()
            )));
        }
        let texels = data
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        Ok(ImageTexture {
            name: name.to_string(),
            width,
            height,
            texels: Texels::Rgba8(texels),
            decode: decode_table(space),
            channels: 4,
        })
    }

    /// A texture from linear float RGBA rows, top row first (non-finite values are refused).
    pub fn from_rgba32f(
        name: &str,
        width: u32,
        height: u32,
        data: Vec<[f32; 4]>,
    ) -> Result<Self, TextureError> {
        if width as usize * height as usize == 0 || data.len() != width as usize * height as usize {
            return Err(TextureError(format!(
                "{name}: {width}x{height} image with {} texels",
                data.len()
            )));
        }
        if data.iter().flatten().any(|v| !v.is_finite()) {
            return Err(TextureError(format!(
                "{name}: the image has non-finite texels"
            )));
        }
        Ok(ImageTexture {
            name: name.to_string(),
            width,
            height,
            texels: Texels::RgbaF32(data),
            decode: decode_table(ColorSpace::Linear),
            channels: 4,
        })
    }

    /// Name for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Bytes held by the texels (for memory budgets).
    pub fn memory_bytes(&self) -> usize {
        match &self.texels {
            Texels::Rgba8(t) => t.len() * 4,
            Texels::RgbaF32(t) => t.len() * 16,
        }
    }

    /// Linear RGBA of texel `(x, y)` (`x < width`, `y < height`; row 0 is the top row).
    #[inline]
    pub fn texel_linear(&self, x: u32, y: u32) -> [f32; 4] {
        self.texel(x, y)
    }

    #[inline]
    fn texel(&self, x: u32, y: u32) -> [f32; 4] {
        let i = y as usize * self.width as usize + x as usize;
        match &self.texels {
            Texels::Rgba8(t) => {
                let [r, g, b, a] = t[i];
                [
                    self.decode[r as usize],
                    self.decode[g as usize],
                    self.decode[b as usize],
                    a as f32 / 255.0,
                ]
            }
            Texels::RgbaF32(t) => t[i],
        }
    }

    /// The mean linear RGBA over all texels (for terms that cannot vary over a surface).
    pub fn mean(&self) -> [f32; 4] {
        let mut sum = [0.0f64; 4];
        for y in 0..self.height {
            for x in 0..self.width {
                let t = self.texel(x, y);
                for k in 0..4 {
                    sum[k] += t[k] as f64;
                }
            }
        }
        let n = (self.width as f64) * (self.height as f64);
        sum.map(|v| (v / n) as f32)
    }

    /// Linear RGBA at texture coordinates `uv`, filtered and wrapped by `sampler`.
    #[inline]
    pub fn sample(&self, uv: Vec2, sampler: &Sampler) -> [f32; 4] {
        let (w, h) = (self.width as f32, self.height as f32);
        let (x, y) = (uv.x * w - 0.5, uv.y * h - 0.5);
        if !(x.is_finite() && y.is_finite()) {
            return self.texel(0, 0);
        }
        match sampler.filter {
            Filter::Nearest => {
                let i = wrap(x.round() as i64, self.width, sampler.wrap_u);
                let j = wrap(y.round() as i64, self.height, sampler.wrap_v);
                self.texel(i, j)
            }
            Filter::Bilinear => {
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let i0 = wrap(x0, self.width, sampler.wrap_u);
                let i1 = wrap(x0 + 1, self.width, sampler.wrap_u);
                let j0 = wrap(y0, self.height, sampler.wrap_v);
                let j1 = wrap(y0 + 1, self.height, sampler.wrap_v);
                let (a, b) = (self.texel(i0, j0), self.texel(i1, j0));
                let (c, d) = (self.texel(i0, j1), self.texel(i1, j1));
                let mut out = [0.0; 4];
                for k in 0..4 {
                    let top = a[k] + (b[k] - a[k]) * fx;
                    let bottom = c[k] + (d[k] - c[k]) * fx;
                    out[k] = top + (bottom - top) * fy;
                }
                out
            }
        }
    }
}

fn decode_table(space: ColorSpace) -> Box<[f32; 256]> {
    let mut table = Box::new([0.0; 256]);
    for (i, v) in table.iter_mut().enumerate() {
        let c = i as f32 / 255.0;
        *v = match space {
            ColorSpace::Srgb => srgb_to_linear(c),
            ColorSpace::Linear => c,
        };
    }
    table
}

/// Texel index `i` (any integer) wrapped into `0..n`.
#[inline]
fn wrap(i: i64, n: u32, mode: Wrap) -> u32 {
    let n = n as i64;
    let i = match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
    };
    i as u32
}

/// An affine map of texture coordinates: `uv' = T(offset) · R(rotation) · S(scale) · uv`, as
/// `KHR_texture_transform` defines it, with the rotation (radians) as the row matrix
/// `[cos, sin; −sin, cos]`: the direction Khronos' TextureTransformTest asset marks as correct
/// (and three.js uses), checked in tests/gltf.rs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    offset: Vec2,
    rotation: f32,
    scale: Vec2,
    /// `(cos, sin)` of the rotation, computed once (lookups happen per shading point).
    cos_sin: Vec2,
}

impl UvTransform {
    /// Feeds the transform's defining values, little-endian, to `feed` (for content identities).
    pub fn hash_content(&self, feed: &mut dyn FnMut(&[u8])) {
        for v in [
            self.offset.x,
            self.offset.y,
            self.rotation,
            self.scale.x,
            self.scale.y,
        ] {
            feed(&v.to_bits().to_le_bytes());
        }
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform::new(Vec2::ZERO, 0.0, Vec2::ONE)
    }
}

impl UvTransform {
    /// Offset (added last), rotation in radians, scale (applied first).
    pub fn new(offset: Vec2, rotation: f32, scale: Vec2) -> Self {
        let (sin, cos) = rotation.sin_cos();
        UvTransform {
            offset,
            rotation,
            scale,
            cos_sin: Vec2::new(cos, sin),
        }
    }

    /// The offset.
    pub fn offset(&self) -> Vec2 {
        self.offset
    }

    /// The rotation in radians.
    pub fn rotation(&self) -> f32 {
        self.rotation
    }

    /// The scale.
    pub fn scale(&self) -> Vec2 {
        self.scale
    }

    /// The transformed coordinates.
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let s = uv * self.scale;
        let (cos, sin) = (self.cos_sin.x, self.cos_sin.y);
        let r = Vec2::new(cos * s.x + sin * s.y, -sin * s.x + cos * s.y);
        r + self.offset
    }
}

/// An image as a material colour: `factor × image(transform(uv))` (RGB; alpha is read by
/// [`ImageMap::alpha`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ImageMap {
    /// The shared image.
    pub image: Arc<ImageTexture>,
    /// Multiplies the texel colour (glTF's `baseColorFactor`, × kd's 1/π).
    pub factor: Color,
    /// Texture-coordinate transform.
    pub transform: UvTransform,
    /// Wrap modes and filter.
    pub sampler: Sampler,
}

impl ImageMap {
    /// The colour at surface coordinates `uv`.
    #[inline]
    pub fn evaluate(&self, uv: Vec2) -> Color {
        let [r, g, b, _] = self.image.sample(self.transform.apply(uv), &self.sampler);
        self.factor * Color::new(r, g, b)
    }

    /// The texel alpha at surface coordinates `uv`.
    pub fn alpha(&self, uv: Vec2) -> f32 {
        self.image.sample(self.transform.apply(uv), &self.sampler)[3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_one(space: ColorSpace) -> ImageTexture {
        // left texel black, right texel white (fully opaque)
        ImageTexture::from_rgba8("t", 2, 1, vec![0, 0, 0, 255, 255, 255, 255, 255], space).unwrap()
    }

    #[test]
    fn srgb_curve_endpoints_and_midpoint() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // sRGB 0.5 is about 21.4% linear: ((0.5 + 0.055)/1.055)^2.4
        assert!((srgb_to_linear(0.5) - 0.21404).abs() < 1e-4);
        let t = ImageTexture::from_rgba8("t", 1, 1, vec![128, 128, 128, 128], ColorSpace::Srgb)
            .unwrap();
        let s = t.sample(Vec2::splat(0.5), &Sampler::default());
        assert!((s[0] - srgb_to_linear(128.0 / 255.0)).abs() < 1e-6);
        assert!((s[3] - 128.0 / 255.0).abs() < 1e-6, "alpha stays linear");
    }

    #[test]
    fn bilinear_interpolates_between_texel_centres() {
        let t = two_by_one(ColorSpace::Linear);
        let mut s = Sampler {
            wrap_u: Wrap::ClampToEdge,
            ..Sampler::default()
        };
        // texel centres at u = 0.25 and 0.75; halfway between is 0.5
        assert!((t.sample(Vec2::new(0.5, 0.5), &s)[0] - 0.5).abs() < 1e-6);
        assert!((t.sample(Vec2::new(0.375, 0.5), &s)[0] - 0.25).abs() < 1e-6);
        assert_eq!(t.sample(Vec2::new(0.25, 0.5), &s)[0], 0.0);
        assert_eq!(
            t.sample(Vec2::new(0.0, 0.5), &s)[0],
            0.0,
            "clamped at the edge"
        );
        s.filter = Filter::Nearest;
        assert_eq!(t.sample(Vec2::new(0.45, 0.5), &s)[0], 0.0);
        assert_eq!(t.sample(Vec2::new(0.55, 0.5), &s)[0], 1.0);
        assert!((t.mean()[0] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn wrap_modes() {
        assert_eq!(wrap(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap(5, 4, Wrap::Repeat), 1);
        assert_eq!(wrap(-1, 4, Wrap::ClampToEdge), 0);
        assert_eq!(wrap(9, 4, Wrap::ClampToEdge), 3);
        assert_eq!(wrap(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(wrap(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(wrap(8, 4, Wrap::MirroredRepeat), 0);
        // repeat: u = 0 lies halfway between the last and the first texel
        let t = two_by_one(ColorSpace::Linear);
        let s = Sampler::default();
        assert!((t.sample(Vec2::new(0.0, 0.5), &s)[0] - 0.5).abs() < 1e-6);
        assert!((t.sample(Vec2::new(1.25, 0.5), &s)[0]).abs() < 1e-6);
    }

    #[test]
    fn uv_transform_matches_the_khr_definition() {
        // scale, then rotate by 90° ([cos sin; −sin cos] · (x, y) = (y, −x)), then offset
        let t = UvTransform::new(
            Vec2::new(0.5, 1.0),
            std::f32::consts::FRAC_PI_2,
            Vec2::new(2.0, 3.0),
        );
        let p = t.apply(Vec2::new(1.0, 1.0));
        assert!((p - Vec2::new(3.0 + 0.5, -2.0 + 1.0)).length() < 1e-5);
        assert_eq!(
            UvTransform::default().apply(Vec2::new(0.3, 0.7)),
            Vec2::new(0.3, 0.7)
        );
    }

    #[test]
    fn bad_images_are_refused() {
        assert!(ImageTexture::from_rgba8("t", 2, 2, vec![0; 3], ColorSpace::Srgb).is_err());
        assert!(ImageTexture::decode(b"not an image", ColorSpace::Srgb, "x.png").is_err());
        assert!(ImageTexture::from_rgba32f("t", 1, 1, vec![[f32::NAN, 0.0, 0.0, 1.0]]).is_err());
    }

    #[test]
    fn decodes_a_png() {
        let mut png = Vec::new();
        let img = image::RgbaImage::from_raw(1, 2, vec![255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let t = ImageTexture::decode(&png, ColorSpace::Srgb, "m.png").unwrap();
        let s = Sampler {
            filter: Filter::Nearest,
            ..Sampler::default()
        };
        assert_eq!(
            t.sample(Vec2::new(0.5, 0.25), &s),
            [1.0, 0.0, 0.0, 1.0],
            "top row first"
        );
        assert_eq!(t.sample(Vec2::new(0.5, 0.75), &s), [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(t.memory_bytes(), 8);
        assert_eq!(t.channels(), 4);
        assert!(t.normal_map_problem().is_none() && t.alpha_mask_problem().is_none());
        let mut grey = Vec::new();
        image::GrayImage::from_raw(1, 1, vec![7])
            .unwrap()
            .write_to(
                &mut std::io::Cursor::new(&mut grey),
                image::ImageFormat::Png,
            )
            .unwrap();
        let t = ImageTexture::decode(&grey, ColorSpace::Linear, "g.png").unwrap();
        assert_eq!(t.channels(), 1);
        assert!(t.normal_map_problem().unwrap().contains("1 channel"));
        assert!(t.alpha_mask_problem().unwrap().contains("no"));
    }

    #[test]
    fn decodes_hdr_and_exr_as_linear_floats() {
        let pixels = [0.25f32, 2.0, 8.0, 1.0, 0.5, 1.0, 16.0, 1.0];
        for format in [image::ImageFormat::Hdr, image::ImageFormat::OpenExr] {
            let img = image::Rgb32FImage::from_raw(
                2,
                1,
                pixels
                    .chunks(4)
                    .flat_map(|c| [c[0], c[1], c[2]])
                    .collect::<Vec<f32>>(),
            )
            .unwrap();
            let mut bytes = Vec::new();
            image::DynamicImage::ImageRgb32F(img)
                .write_to(&mut std::io::Cursor::new(&mut bytes), format)
                .unwrap();
            let t = ImageTexture::decode(&bytes, ColorSpace::Srgb, "sky").unwrap();
            assert!(t.is_float());
            let texel = t.texel_linear(0, 0);
            // Radiance HDR keeps 8-bit mantissas with a shared exponent: 1% relative
            for (got, want) in texel[..3].iter().zip([0.25, 2.0, 8.0]) {
                assert!((got - want).abs() <= 0.01 * want, "{format:?}: {texel:?}");
            }
            assert_eq!(t.memory_bytes(), 2 * 16);
        }
    }
}
