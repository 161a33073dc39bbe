//! Wavefront MTL material libraries (`mtllib` of an OBJ file) and their mapping onto glint's
//! [`Material`].
//!
//! [`parse_mtl`] reads a library into [`MtlMaterial`]s, checking every value with its line;
//! [`MtlMaterial::to_material`] maps one onto the lecture's coefficients. MTL is the lecture's own
//! Phong model (`Ka`, `Kd`, `Ks`, `Ns` are the coefficients of `I = Ka·Ia + Σ Kd·(n·l)·I +
//! Ks·(n·h)^Ns·I`), so colours map one to one; `illum` picks the ray-traced terms:
//!
//! | `illum` | `kd`, `ka` | `ks`, `shininess` | `km` (mirror) | `kt`, `ior` (glass) |
//! |---|---|---|---|---|
//! | 0 (colour only) | 0 (`Kd` shown as unlit colour: `ke` with `emit_samples = 0`) | 0 | 0 | 0 |
//! | 1 (diffuse) | d·Kd, d·Ka | 0 | 0 | 1 − d, ior 1 |
//! | 2 (highlight; the default) | d·Kd, d·Ka | d·Ks, Ns | 0 | 1 − d, ior 1 |
//! | 3, 5, 8 (reflection) | d·Kd, d·Ka | d·Ks, Ns | d·Ks | 1 − d, ior 1 |
//! | 4, 6, 7 (glass) | d·Kd, d·Ka | Ks, Ns | Ks | Tf (or 1 − d), Ni |
//! | 9 (glass, no reflection) | d·Kd, d·Ka | Ks, Ns | 0 | Tf (or 1 − d), Ni |
//! | 10 | as 2 | | | |
//!
//! `d` is the dissolve (opacity; `Tr` = 1 − d): for the non-glass models the see-through part
//! passes straight on (`kt` with ior 1, as glTF's BLEND). `Ke` is `ke` (emission: the surface
//! becomes a light). `map_Kd`, `map_Ka` and `map_Ke` multiply `Kd`, `Ka` and `Ke` (a missing
//! colour counts as 1 beside its map); `-s` scales and `-o` offsets the coordinates, `-clamp on`
//! clamps instead of repeating. OBJ's `v` runs up the image, so maps flip it.
//!
//! Defaults: `Kd` 0.8 (1 with `map_Kd`), `Ka` = `Kd` (as in TOML), `Ks` 0, `Ns` 32, `Ni` 1.5,
//! `d` 1. Statements glint does not use (`Pr`, `map_Bump`, `refl`, …) are ignored; each kind is
//! named once in a warning.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::obj::{malformed, parse_numbers, shown, statement_text};
use super::MeshError;
use crate::color::Color;
use crate::material::{Material, Texture};
use crate::math::Vec2;
use crate::texture::{Filter, ImageMap, ImageTexture, Sampler, UvTransform, Wrap};

/// A texture map statement (`map_Kd` and friends): the file and its options.
#[derive(Clone, Debug, PartialEq)]
pub struct MapRef {
    /// The image file as written, relative to the library's folder.
    pub file: String,
    /// Line of the statement in the library.
    pub line: usize,
    /// `-s u v`: multiplies the texture coordinates.
    pub scale: Vec2,
    /// `-o u v`: added to the scaled coordinates.
    pub offset: Vec2,
    /// `-clamp on`.
    pub clamp: bool,
}

/// One `newmtl` block, as written (values checked, not yet mapped).
#[derive(Clone, Debug, PartialEq)]
pub struct MtlMaterial {
    /// The material's name.
    pub name: String,
    /// The library it comes from.
    pub library: PathBuf,
    /// Line of its `newmtl`.
    pub line: usize,
    /// `Ka`.
    pub ka: Option<Color>,
    /// `Kd`.
    pub kd: Option<Color>,
    /// `Ks`.
    pub ks: Option<Color>,
    /// `Ke`.
    pub ke: Option<Color>,
    /// `Tf` (transmission filter).
    pub tf: Option<Color>,
    /// `Ns`.
    pub ns: Option<f32>,
    /// `Ni`.
    pub ni: Option<f32>,
    /// `d` (or 1 − `Tr`).
    pub dissolve: Option<f32>,
    /// `illum`.
    pub illum: Option<u32>,
    /// `map_Kd`.
    pub map_kd: Option<MapRef>,
    /// `map_Ka`.
    pub map_ka: Option<MapRef>,
    /// `map_Ke`.
    pub map_ke: Option<MapRef>,
}

impl MtlMaterial {
    fn new(name: String, library: &Path, line: usize) -> Self {
        MtlMaterial {
            name,
            library: library.to_path_buf(),
            line,
            ka: None,
            kd: None,
            ks: None,
            ke: None,
            tf: None,
            ns: None,
            ni: None,
            dissolve: None,
            illum: None,
            map_kd: None,
            map_ka: None,
            map_ke: None,
        }
    }
}

/// Statements that are valid MTL (or common extensions) but that glint does not use.
const IGNORED: &[&[u8]] = &[
    b"map_Ks",
    b"map_Ns",
    b"map_d",
    b"map_Tr",
    b"map_bump",
    b"map_Bump",
    b"bump",
    b"disp",
    b"decal",
    b"refl",
    b"sharpness",
    b"Pr",
    b"Pm",
    b"Ps",
    b"Pc",
    b"Pcr",
    b"aniso",
    b"anisor",
    b"map_Pr",
    b"map_Pm",
    b"map_Ps",
    b"norm",
    b"map_refl",
    b"Km",
    b"map_Ni",
];

/// Reads the library `bytes` (from `path`, used in messages and to find maps).
pub fn parse_mtl(
    bytes: &[u8],
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Vec<MtlMaterial>, MeshError> {
    let mut materials: Vec<MtlMaterial> = Vec::new();
    let mut ignored: Vec<String> = Vec::new();
    for (index, physical) in bytes.split(|&byte| byte == b'\n').enumerate() {
        let line = index + 1;
        let content = match physical.iter().position(|&byte| byte == b'#') {
            Some(hash) => &physical[..hash],
            None => physical,
        };
        let tokens: Vec<&[u8]> = content
            .split(|byte| byte.is_ascii_whitespace())
            .filter(|token| !token.is_empty())
            .collect();
        let Some((&keyword, arguments)) = tokens.split_first() else {
            continue;
        };
        if keyword == b"newmtl" {
            let name = statement_text(path, line, "newmtl", "a material name", arguments)?;
            materials.push(MtlMaterial::new(name, path, line));
            continue;
        }
        if IGNORED.contains(&keyword) {
            let name = String::from_utf8_lossy(keyword).into_owned();
            if !ignored.contains(&name) {
                ignored.push(name);
            }
            continue;
        }
        let Some(material) = materials.last_mut() else {
            return Err(malformed(
                path,
                line,
                format!("'{}' before the first 'newmtl'", shown(keyword)),
            ));
        };
        let colour = |name: &str| read_colour(path, line, name, arguments);
        let number = |name: &str| -> Result<f32, MeshError> {
            let ([value], _) = parse_numbers::<1>(path, line, name, arguments, 1)?;
            Ok(value)
        };
        match keyword {
            b"Ka" => material.ka = Some(colour("Ka")?),
            b"Kd" => material.kd = Some(colour("Kd")?),
            b"Ks" => material.ks = Some(colour("Ks")?),
            b"Ke" => material.ke = Some(colour("Ke")?),
            b"Tf" => material.tf = Some(colour("Tf")?),
            b"Ns" => {
                let ns = number("Ns")?;
                check(path, line, "Ns", ns, ns.is_finite() && ns >= 0.0, "≥ 0")?;
                material.ns = Some(ns);
            }
            b"Ni" => {
                let ni = number("Ni")?;
                check(path, line, "Ni", ni, ni.is_finite() && ni > 0.0, "> 0")?;
                material.ni = Some(ni);
            }
            b"d" | b"Tr" => {
                let (value, _) = parse_numbers::<1>(
                    path,
                    line,
                    if keyword == b"d" { "d" } else { "Tr" },
                    // `d -halo 0.5`: the halo variant is read as a plain dissolve
                    arguments
                        .strip_prefix(&[b"-halo".as_slice()][..])
                        .unwrap_or(arguments),
                    1,
                )?;
                let name = if keyword == b"d" { "d" } else { "Tr" };
                let v = value[0];
                check(path, line, name, v, (0.0..=1.0).contains(&v), "in [0, 1]")?;
                material.dissolve = Some(if keyword == b"d" { v } else { 1.0 - v });
            }
            b"illum" => {
                let text = arguments
                    .first()
                    .filter(|_| arguments.len() == 1)
                    .and_then(|t| std::str::from_utf8(t).ok());
                match text.and_then(|t| t.parse::<u32>().ok()) {
                    Some(model) if model <= 10 => material.illum = Some(model),
                    _ => {
                        return Err(malformed(
                            path,
                            line,
                            format!(
                                "'illum' needs one illumination model 0 to 10, found '{}'",
                                shown(&arguments.join(&b' '))
                            ),
                        ))
                    }
                }
            }
            b"map_Kd" => material.map_kd = Some(read_map(path, line, "map_Kd", arguments)?),
            b"map_Ka" => material.map_ka = Some(read_map(path, line, "map_Ka", arguments)?),
            b"map_Ke" => material.map_ke = Some(read_map(path, line, "map_Ke", arguments)?),
            other => {
                return Err(malformed(
                    path,
                    line,
                    format!("unknown statement '{}'", shown(other)),
                ))
            }
        }
    }
    if !ignored.is_empty() {
        warnings.push(format!(
            "{}: ignored the statements {} (glint does not use them)",
            path.display(),
            ignored.join(", ")
        ));
    }
    Ok(materials)
}

fn check(
    path: &Path,
    line: usize,
    name: &str,
    value: f32,
    ok: bool,
    range: &str,
) -> Result<(), MeshError> {
    if ok {
        Ok(())
    } else {
        Err(malformed(
            path,
            line,
            format!("'{name}' must be {range}, got {value}"),
        ))
    }
}

/// `r g b`, or one number for grey; finite and not negative.
fn read_colour(
    path: &Path,
    line: usize,
    name: &str,
    arguments: &[&[u8]],
) -> Result<Color, MeshError> {
    if matches!(arguments.first(), Some(&b"spectral") | Some(&b"xyz")) {
        return Err(malformed(
            path,
            line,
            format!(
                "'{name} {}' colours are not supported (give r g b)",
                shown(arguments[0])
            ),
        ));
    }
    let (values, count) = parse_numbers::<3>(path, line, name, arguments, 1)?;
    let colour = if count == 1 {
        Color::splat(values[0])
    } else if count == 3 {
        Color::from_array(values)
    } else {
        return Err(malformed(
            path,
            line,
            format!("'{name}' needs 1 or 3 numbers, found 2"),
        ));
    };
    if !(colour.is_finite() && colour.min_element() >= 0.0) {
        return Err(malformed(
            path,
            line,
            format!(
                "'{name}' must be finite and not negative, got {} {} {}",
                colour.x, colour.y, colour.z
            ),
        ));
    }
    Ok(colour)
}

/// `map_Xx [options] file`: `-s`, `-o` and `-clamp` are used, the other options skipped.
fn read_map(
    path: &Path,
    line: usize,
    name: &str,
    arguments: &[&[u8]],
) -> Result<MapRef, MeshError> {
    let mut map = MapRef {
        file: String::new(),
        line,
        scale: Vec2::ONE,
        offset: Vec2::ZERO,
        clamp: false,
    };
    let number =
        |token: &[u8]| -> Option<f32> { std::str::from_utf8(token).ok()?.parse::<f32>().ok() };
    let mut rest = arguments;
    while let Some((&option, after)) = rest.split_first() {
        if !option.starts_with(b"-") || option.len() < 2 {
            break;
        }
        // how many values the option takes: at least `min`, at most `max` numbers or one word
        let (min, max) = match option {
            b"-s" | b"-o" | b"-t" => (1, 3),
            b"-mm" => (2, 2),
            b"-bm" | b"-boost" | b"-texres" => (1, 1),
            b"-clamp" | b"-blendu" | b"-blendv" | b"-cc" | b"-imfchan" | b"-type" => (0, 0),
            other => {
                return Err(malformed(
                    path,
                    line,
                    format!("unknown '{name}' option '{}'", shown(other)),
                ))
            }
        };
        if max == 0 {
            let Some((&word, after)) = after.split_first() else {
                return Err(malformed(
                    path,
                    line,
                    format!("'{name}' option '{}' needs a value", shown(option)),
                ));
            };
            if option == b"-clamp" {
                map.clamp = match word {
                    b"on" => true,
                    b"off" => false,
                    _ => {
                        return Err(malformed(
                            path,
                            line,
                            format!("'-clamp' must be on or off, got '{}'", shown(word)),
                        ))
                    }
                };
            }
            rest = after;
            continue;
        }
        let mut values = Vec::new();
        let mut after = after;
        while values.len() < max {
            match after.split_first().and_then(|(t, a)| Some((number(t)?, a))) {
                Some((v, a)) => {
                    values.push(v);
                    after = a;
                }
                None => break,
            }
        }
        if values.len() < min || !values.iter().all(|v| v.is_finite()) {
            return Err(malformed(
                path,
                line,
                format!(
                    "'{name}' option '{}' needs {min} to {max} finite numbers",
                    shown(option)
                ),
            ));
        }
        let uv = Vec2::new(values[0], values.get(1).copied().unwrap_or(values[0]));
        match option {
            b"-s" => {
                if uv.x == 0.0 || uv.y == 0.0 {
                    return Err(malformed(path, line, "'-s' scales must not be 0".into()));
                }
                map.scale = uv;
            }
            // -o's missing v is 0, not u
            b"-o" => map.offset = Vec2::new(values[0], values.get(1).copied().unwrap_or(0.0)),
            _ => {}
        }
        rest = after;
    }
    if rest.is_empty() {
        return Err(malformed(path, line, format!("'{name}' needs a file name")));
    }
    map.file = rest
        .iter()
        .map(|t| String::from_utf8_lossy(t))
        .collect::<Vec<_>>()
        .join(" ");
    Ok(map)
}

/// Glass and reflection flags of an `illum` model (see the module table).
fn illum_terms(illum: u32) -> (bool, bool, bool) {
    // (highlight, mirror, glass)
    match illum {
        1 => (false, false, false),
        3 | 5 | 8 => (true, true, false),
        4 | 6 | 7 => (true, true, true),
        9 => (true, false, true),
        _ => (true, false, false),
    }
}

/// Decodes the image at a path (sRGB colour data) for the map statement at a line of a library.
pub type ImageLoader<'a> = dyn FnMut(&Path, usize) -> Result<Arc<ImageTexture>, MeshError> + 'a;

impl MtlMaterial {
    /// The glint material of the module table. `image(path, line)` decodes the image at `path`
    /// (sRGB colour data), so that the caller can share images between materials and scenes.
    pub fn to_material(&self, image: &mut ImageLoader) -> Result<Material, MeshError> {
        let folder = self.library.parent().unwrap_or(Path::new(""));
        let mut map = |m: &Option<MapRef>, factor: Color| -> Result<Texture, MeshError> {
            Ok(match m {
                None => Texture::Constant(factor),
                Some(m) => {
                    let image = image(&folder.join(&m.file), m.line)?;
                    let wrap = if m.clamp {
                        Wrap::ClampToEdge
                    } else {
                        Wrap::Repeat
                    };
                    // v' = 1 − (s·v + o): OBJ's v runs up the image, glint's rows run down
                    let transform = UvTransform::new(
                        Vec2::new(m.offset.x, 1.0 - m.offset.y),
                        0.0,
                        Vec2::new(m.scale.x, -m.scale.y),
                    );
                    Texture::Image(ImageMap {
                        image,
                        factor,
                        transform,
                        sampler: Sampler {
                            wrap_u: wrap,
                            wrap_v: wrap,
                            filter: Filter::Bilinear,
                        },
                    })
                }
            })
        };
        let d = self.dissolve.unwrap_or(1.0);
        let illum = self.illum.unwrap_or(2);
        let kd = self.kd.unwrap_or(if self.map_kd.is_some() {
            Color::ONE
        } else {
            Color::splat(0.8)
        });
        let ke = map(&self.map_ke, self.ke.unwrap_or(Color::ONE))?;
        let ke = match (&self.map_ke, self.ke) {
            (None, None) => Texture::Constant(Color::ZERO),
            _ => ke,
        };
        if illum == 0 {
            return Ok(Material {
                name: self.name.clone(),
                // shown by the rays that hit it, but not a light: a flat colour, not a lamp
                ke: map(&self.map_kd, kd)?,
                emit_samples: 0,
                ..Material::default()
            });
        }
        let (highlight, mirror, glass) = illum_terms(illum);
        let ks = self.ks.unwrap_or(Color::ZERO);
        let opaque = if glass { 1.0 } else { d };
        let kd_texture = map(&self.map_kd, kd * d)?;
        let ka_texture = match (&self.ka, &self.map_ka) {
            (None, None) => kd_texture.clone(),
            (ka, _) => map(&self.map_ka, ka.unwrap_or(Color::ONE) * d)?,
        };
        let (kt, ior) = if glass {
            (
                self.tf.unwrap_or(Color::splat(1.0 - d)),
                self.ni.unwrap_or(1.5),
            )
        } else {
            (Color::splat(1.0 - d), 1.0)
        };
        Ok(Material {
            name: self.name.clone(),
            ka: ka_texture,
            kd: kd_texture,
            ks: if highlight { ks * opaque } else { Color::ZERO },
            shininess: self.ns.unwrap_or(32.0),
            km: if mirror { ks * opaque } else { Color::ZERO },
            kt,
            ior,
            ke,
            ..Material::default()
        })
    }
}

/// The material libraries an OBJ file names and the images they map, relative to the OBJ file's
/// folder, each once, for tools that ship a scene with its inputs (`glint plan`). Only files that
/// exist are listed; an unreadable OBJ or library lists what could be read (the loader, which
/// runs first, reports the errors).
pub fn obj_dependencies(obj: &Path) -> Vec<PathBuf> {
    let Ok(bytes) = std::fs::read(obj) else {
        return Vec::new();
    };
    let mut decompressed = Vec::new();
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        use std::io::Read;
        let limit = super::MAX_FILE_BYTES;
        if flate2::read::MultiGzDecoder::new(&bytes[..])
            .take(limit)
            .read_to_end(&mut decompressed)
            .is_err()
        {
            return Vec::new();
        }
        &decompressed[..]
    } else {
        &bytes[..]
    };
    let folder = obj.parent().unwrap_or(Path::new(""));
    let mut out: Vec<PathBuf> = Vec::new();
    let mut push = |path: PathBuf| {
        if folder.join(&path).is_file() && !out.contains(&path) {
            out.push(path);
        }
    };
    for line in bytes.split(|&b| b == b'\n') {
        let Some(rest) = line.trim_ascii_start().strip_prefix(b"mtllib") else {
            continue;
        };
        let rest = rest.split(|&b| b == b'#').next().unwrap_or_default();
        for library in rest
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty())
        {
            let library = PathBuf::from(String::from_utf8_lossy(library).into_owned());
            push(library.clone());
            let Ok(text) = std::fs::read(folder.join(&library)) else {
                continue;
            };
            let Ok(materials) = parse_mtl(&text, &folder.join(&library), &mut Vec::new()) else {
                continue;
            };
            let library_folder = library.parent().unwrap_or(Path::new("")).to_path_buf();
            for material in &materials {
                for map in [&material.map_kd, &material.map_ka, &material.map_ke]
                    .into_iter()
                    .flatten()
                {
                    push(library_folder.join(&map.file));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<MtlMaterial>, String> {
        let mut warnings = Vec::new();
        parse_mtl(text.as_bytes(), Path::new("lib.mtl"), &mut warnings).map_err(|e| e.to_string())
    }

    fn material(text: &str) -> Material {
        let materials = parse(text).unwrap();
        materials[0]
            .to_material(&mut |path, _| panic!("no image expected, asked for {}", path.display()))
            .unwrap()
    }

    #[test]
    fn plastic_maps_one_to_one() {
        let m =
            material("newmtl red\nKa 0.1 0 0\nKd 0.7 0.1 0.1\nKs 0.4 0.4 0.4\nNs 80\nillum 2\n");
        assert_eq!(m.name, "red");
        assert_eq!(m.kd, Texture::Constant(Color::new(0.7, 0.1, 0.1)));
        assert_eq!(m.ka, Texture::Constant(Color::new(0.1, 0.0, 0.0)));
        assert_eq!(m.ks, Color::splat(0.4));
        assert_eq!(m.shininess, 80.0);
        assert_eq!((m.km, m.kt), (Color::ZERO, Color::ZERO));
        assert!(!m.emits());
    }

    #[test]
    fn defaults_and_grey_shorthand() {
        let m = material("newmtl plain\n");
        assert_eq!(m.kd, Texture::Constant(Color::splat(0.8)));
        assert_eq!(m.ka, m.kd, "ka defaults to kd as in TOML");
        assert_eq!(m.shininess, 32.0);
        let m = material("newmtl grey\nKd 0.5\n");
        assert_eq!(m.kd, Texture::Constant(Color::splat(0.5)));
    }

    #[test]
    fn illum_models_pick_mirror_and_glass() {
        let mirror = material("newmtl m\nKd 0 0 0\nKs 0.9 0.9 0.9\nillum 3\n");
        assert_eq!(mirror.km, Color::splat(0.9));
        assert_eq!(mirror.kt, Color::ZERO);
        let glass = material("newmtl g\nKd 0 0 0\nKs 1 1 1\nNi 1.33\nd 0.1\nillum 7\n");
        assert_eq!(glass.km, Color::ONE);
        assert_eq!(glass.ior, 1.33);
        assert!((glass.kt - Color::splat(0.9)).abs().max_element() < 1e-6);
        let filtered = material("newmtl g\nTf 0.2 0.9 0.3\nillum 9\n");
        assert_eq!(filtered.kt, Color::new(0.2, 0.9, 0.3));
        assert_eq!(filtered.km, Color::ZERO, "illum 9 has no reflection");
        assert_eq!(filtered.ior, 1.5);
    }

    #[test]
    fn dissolve_passes_light_straight_on() {
        // Tr 0.25 is d 0.75: a quarter passes with ior 1, the rest is scaled
        let m = material("newmtl veil\nKd 0.8 0.8 0.8\nKs 0.4 0.4 0.4\nTr 0.25\n");
        assert_eq!(m.kt, Color::splat(0.25));
        assert_eq!(m.ior, 1.0);
        assert_eq!(m.kd, Texture::Constant(Color::splat(0.6)));
        assert_eq!(m.ks, Color::splat(0.3));
    }

    #[test]
    fn emission_and_unlit() {
        let lamp = material("newmtl lamp\nKe 4 4 2\n");
        assert_eq!(lamp.ke, Texture::Constant(Color::new(4.0, 4.0, 2.0)));
        assert!(lamp.emits());
        assert_eq!(lamp.emit_samples, Material::default().emit_samples);
        let flat = material("newmtl flat\nKd 0.2 0.4 0.6\nillum 0\n");
        assert_eq!(flat.ke, Texture::Constant(Color::new(0.2, 0.4, 0.6)));
        assert_eq!(flat.emit_samples, 0);
        assert_eq!(flat.kd, Texture::Constant(Color::ZERO));
    }

    #[test]
    fn maps_flip_v_and_read_options() {
        let materials = parse(
            "newmtl wood\nKd 0.5 0.5 0.5\nmap_Kd -s 2 3 1 -clamp on -bm 0.5 tex/my wood.png\n",
        )
        .unwrap();
        let map = materials[0].map_kd.clone().unwrap();
        assert_eq!(map.file, "tex/my wood.png");
        assert_eq!(map.scale, Vec2::new(2.0, 3.0));
        assert!(map.clamp);
        // a 1 × 2 image: top row red, bottom row blue
        let image = Arc::new(
            ImageTexture::from_rgba32f("t", 1, 2, vec![[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]])
                .unwrap(),
        );
        let mut asked = Vec::new();
        let m = materials[0]
            .to_material(&mut |path, line| {
                asked.push((path.to_path_buf(), line));
                Ok(image.clone())
            })
            .unwrap();
        assert_eq!(asked, [(PathBuf::from("tex/my wood.png"), 3)]);
        let Texture::Image(kd) = &m.kd else {
            panic!("kd is an image")
        };
        assert_eq!(kd.factor, Color::splat(0.5));
        // OBJ v = 0.3 scaled by 3 is 0.9: near the top of the image (red); clamped
        assert_eq!(kd.evaluate(Vec2::new(0.1, 0.3)), Color::new(0.5, 0.0, 0.0));
        assert_eq!(kd.evaluate(Vec2::new(0.1, 0.01)), Color::new(0.0, 0.0, 0.5));
        assert_eq!(m.ka, m.kd);
    }

    #[test]
    fn bad_values_name_the_line() {
        let cases = [
            (
                "newmtl a\nKd 0.5 -1 0\n",
                "lib.mtl: line 2: 'Kd' must be finite and not negative",
            ),
            (
                "newmtl a\nKd 1 2\n",
                "line 2: 'Kd' needs 1 or 3 numbers, found 2",
            ),
            (
                "newmtl a\n\nNs x\n",
                "line 3: malformed number 'x' in 'Ns' statement",
            ),
            ("newmtl a\nNi 0\n", "line 2: 'Ni' must be > 0, got 0"),
            (
                "newmtl a\nd 1.5\n",
                "line 2: 'd' must be in [0, 1], got 1.5",
            ),
            (
                "newmtl a\nillum 11\n",
                "line 2: 'illum' needs one illumination model 0 to 10",
            ),
            ("Kd 1 1 1\n", "line 1: 'Kd' before the first 'newmtl'"),
            ("newmtl\n", "line 1: 'newmtl' needs a material name"),
            (
                "newmtl a\nmap_Kd -s 2\n",
                "line 2: 'map_Kd' needs a file name",
            ),
            (
                "newmtl a\nmap_Kd -q x.png\n",
                "unknown 'map_Kd' option '-q'",
            ),
            (
                "newmtl a\nKe spectral x.rfl\n",
                "'Ke spectral' colours are not supported",
            ),
            ("newmtl a\nfoo 1\n", "line 2: unknown statement 'foo'"),
        ];
        for (text, expected) in cases {
            let message = parse(text).unwrap_err();
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
    }

    #[test]
    fn ignored_statements_are_named_once() {
        let mut warnings = Vec::new();
        let text = "newmtl a\nmap_Bump n.png\nPr 0.5\nnewmtl b\nPr 0.2\n";
        let materials = parse_mtl(text.as_bytes(), Path::new("x.mtl"), &mut warnings).unwrap();
        assert_eq!(materials.len(), 2);
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("map_Bump, Pr"), "{}", warnings[0]);
    }
}
