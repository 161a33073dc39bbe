//! Writing AOVs: extra channels of the EXR, PNG files beside a PNG output, and the ray-cost heat
//! map with its legend. Every file is written atomically ([`write_atomically`]).
//!
//! - **EXR**: one image, the beauty `R G B` plus each AOV's channels ([`Aov::channels`]:
//!   `albedo.R/G/B`, `N.X/Y/Z`, `Z`, `P.X/Y/Z`, `object`, `material`, `samples`,
//!   `variance.R/G/B`, `cost`), all 32-bit float; ids are whole numbers, `-1` for the background.
//! - **PNG**: `OUT.png` gets `OUT.<aov>.png` beside it (`render.albedo.png`, …): albedo as sRGB
//!   like the image; normals remapped `(N + 1)/2`; depth and position normalised linearly over
//!   the image's finite range (near dark, far bright; misses black); ids as colours hashed from the
//!   id (background black); samples, variance (luminance) and cost normalised to the image's maximum.
//! - **Heat map** ([`write_heatmap`]): the cost per pixel through a perceptual colour map, with a
//!   legend bar under the image labelled `0` and the maximum.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::aov::{Aov, AovLayer};
use crate::color::{linear_to_srgb8, Color};
use crate::image_io::{write_atomically, ImageError, WriteError};

/// The PNG file of `aov` beside the output `path` (`out.png` → `out.albedo.png`).
pub fn png_path_for(path: &Path, aov: Aov) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.{}.png", aov.name()))
}

fn failed(path: &Path) -> impl FnOnce(WriteError) -> ImageError + '_ {
    move |source| ImageError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the beauty `pixels` and the AOV `layers` as one EXR with named channels.
pub fn write_exr_with_aovs(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[Color],
    layers: &[AovLayer],
) -> Result<(), ImageError> {
    use exr::prelude::*;
    let mut channels: Vec<AnyChannel<FlatSamples>> = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let data = pixels.iter().map(|p| p.to_array()[c]).collect();
            AnyChannel::new(*name, FlatSamples::F32(data))
        })
        .collect();
    for layer in layers {
        let n = layer.channels();
        for (c, name) in layer.aov.channels().iter().enumerate() {
            let data = layer.data.iter().skip(c).step_by(n).copied().collect();
            channels.push(AnyChannel::new(*name, FlatSamples::F32(data)));
        }
    }
    let image = Image::from_layer(Layer::new(
        (width as usize, height as usize),
        LayerAttributes::default(),
        crate::image_io::EXR_ENCODING,
        AnyChannels::sort(channels.into()),
    ));
    write_atomically(path, |temporary| {
        image.write().to_file(temporary)?;
        Ok(std::fs::File::open(temporary).and_then(|file| file.sync_all())?)
    })
    .map_err(failed(path))
}

/// Writes each AOV as a PNG beside `path` ([`png_path_for`]); returns the files written.
pub fn write_aov_pngs(
    path: &Path,
    width: u32,
    height: u32,
    layers: &[AovLayer],
) -> Result<Vec<PathBuf>, ImageError> {
    let mut written = Vec::new();
    for layer in layers {
        let target = png_path_for(path, layer.aov);
        let rgb = aov_to_rgb8(layer);
        write_png(&target, width, height, &rgb)?;
        written.push(target);
    }
    Ok(written)
}

fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageError> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| failed(path)(e.into()))?;
    write_atomically(path, |temporary| {
        let mut file = std::fs::File::create(temporary)?;
        file.write_all(&bytes)?;
        Ok(file.sync_all()?)
    })
    .map_err(failed(path))
}

/// The finite range of some values (`None` when there is none).
fn finite_range(values: impl Iterator<Item = f32>) -> Option<(f32, f32)> {
    values.filter(|v| v.is_finite()).fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

fn unit8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// A bright, well-spread colour for an id (an integer hash mapped to RGB).
pub fn id_colour(id: u32) -> [u8; 3] {
    let mut h = id.wrapping_add(1).wrapping_mul(0x9E37_79B9);
    h ^= h >> 16;
    h = h.wrapping_mul(0x85EB_CA6B);
    h ^= h >> 13;
    // keep every channel above 48 so that no id looks like the black background
    let c = |shift: u32| 48 + ((h >> shift) & 0xff) as u8 % 208;
    [c(0), c(8), c(16)]
}

/// One AOV as 8-bit RGB, with the mappings of the module documentation.
pub fn aov_to_rgb8(layer: &AovLayer) -> Vec<u8> {
    let n = layer.channels();
    let pixels = layer.data.chunks_exact(n);
    match layer.aov {
        Aov::Albedo => pixels
            .flat_map(|p| p.iter().map(|&v| linear_to_srgb8(v)).collect::<Vec<_>>())
            .collect(),
        Aov::Normal => pixels
            .flat_map(|p| {
                p.iter()
                    .map(|&v| unit8((v + 1.0) * 0.5))
                    .collect::<Vec<_>>()
            })
            .collect(),
        Aov::Depth | Aov::Position => {
            let ranges: Vec<Option<(f32, f32)>> = (0..n)
                .map(|c| finite_range(layer.data.iter().skip(c).step_by(n).copied()))
                .collect();
            pixels
                .flat_map(|p| {
                    let mut out = [0u8; 3];
                    for (k, slot) in out.iter_mut().enumerate() {
                        let c = k.min(n - 1);
                        *slot = match ranges[c] {
                            Some((lo, hi)) if p[c].is_finite() => {
                                // keep hits off black so that they stand out from misses
                                let t = if hi > lo {
                                    (p[c] - lo) / (hi - lo)
                                } else {
                                    1.0
                                };
                                unit8(0.1 + 0.9 * t)
                            }
                            _ => 0,
                        };
                    }
                    out
                })
                .collect()
        }
        Aov::Object | Aov::Material => pixels
            .flat_map(|p| {
                if p[0] < 0.0 {
                    [0, 0, 0]
                } else {
                    id_colour(p[0] as u32)
                }
            })
            .collect(),
        Aov::Samples | Aov::Cost | Aov::Variance => {
            let scalar = |p: &[f32]| {
                if n == 3 {
                    crate::color::luminance(Color::new(p[0], p[1], p[2]))
                } else {
                    p[0]
                }
            };
            let max = layer
                .data
                .chunks_exact(n)
                .map(scalar)
                .filter(|v| v.is_finite())
                .fold(0.0f32, f32::max);
            pixels
                .flat_map(|p| {
                    let v = if max > 0.0 { scalar(p) / max } else { 0.0 };
                    [unit8(v); 3]
                })
                .collect()
        }
    }
}

/// The heat map's colour for `t ∈ [0, 1]`: a piecewise-linear approximation of the "inferno"
/// map (black → purple → orange → pale yellow), monotonic in lightness.
pub fn heat_colour(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 6] = [
        [0.0, 0.0, 0.015],
        [0.26, 0.04, 0.41],
        [0.58, 0.15, 0.40],
        [0.87, 0.32, 0.23],
        [0.99, 0.65, 0.04],
        [0.99, 1.0, 0.64],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let mut out = [0u8; 3];
    for c in 0..3 {
        out[c] = unit8(STOPS[i][c] + (STOPS[i + 1][c] - STOPS[i][c]) * f);
    }
    out
}

/// 3×5 pixel digits, one row of three bits per entry (most significant bit on the left).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// Draws the decimal digits of `value` into `rgb` (row stride `width`) at `(x0, y0)`, each pixel
/// of the font `scale` × `scale`; returns the text's width. Clipped to the buffer.
fn draw_number(
    rgb: &mut [u8],
    width: u32,
    height: u32,
    x0: u32,
    y0: u32,
    value: u64,
    scale: u32,
) -> u32 {
    let text = value.to_string();
    for (k, ch) in text.bytes().enumerate() {
        let glyph = DIGITS[(ch - b'0') as usize];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let x = x0 + (k as u32 * 4 + col) * scale + dx;
                        let y = y0 + row as u32 * scale + dy;
                        if x < width && y < height {
                            let i = ((y * width + x) * 3) as usize;
                            rgb[i..i + 3].copy_from_slice(&[255, 255, 255]);
                        }
                    }
                }
            }
        }
    }
    (text.len() as u32 * 4).saturating_sub(1) * scale
}

/// Rows the legend adds under the image for an image `width` pixels wide.
pub fn legend_rows(width: u32) -> u32 {
    let scale = (width / 160).clamp(1, 4);
    8 * scale + 5 * scale + 4 * scale
}

/// The heat map of per-pixel `values` (rays per pixel) as 8-bit RGB of `width × (height +
/// legend_rows(width))`: the image, then a colour bar from 0 to the maximum with both ends labelled.
pub fn heatmap_rgb8(width: u32, height: u32, values: &[f32]) -> (u32, Vec<u8>) {
    let max = values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f32, f32::max);
    let scale = (width / 160).clamp(1, 4);
    let rows = height + legend_rows(width);
    let mut rgb = vec![0u8; (width * rows * 3) as usize];
    for (i, &v) in values.iter().enumerate() {
        let c = heat_colour(if max > 0.0 { v / max } else { 0.0 });
        rgb[i * 3..i * 3 + 3].copy_from_slice(&c);
    }
    // the bar, with a margin of `scale` above and at the sides
    let bar_top = height + 2 * scale;
    let bar_rows = 6 * scale;
    let (left, right) = (2 * scale, width.saturating_sub(2 * scale));
    for y in bar_top..bar_top + bar_rows {
        for x in left..right {
            let t = (x - left) as f32 / (right - left).max(2).saturating_sub(1) as f32;
            let i = ((y * width + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&heat_colour(t));
        }
    }
    let text_top = bar_top + bar_rows + scale;
    draw_number(&mut rgb, width, rows, left, text_top, 0, scale);
    let max_label = max.round() as u64;
    let text_width = (max_label.to_string().len() as u32 * 4).saturating_sub(1) * scale;
    draw_number(
        &mut rgb,
        width,
        rows,
        right.saturating_sub(text_width),
        text_top,
        max_label,
        scale,
    );
    (rows, rgb)
}

/// Writes the heat map of the `cost` AOV (rays per pixel) as a PNG with its legend.
pub fn write_heatmap(
    path: &Path,
    width: u32,
    height: u32,
    cost: &AovLayer,
) -> Result<(), ImageError> {
    let (rows, rgb) = heatmap_rgb8(width, height, &cost.data);
    write_png(path, width, rows, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_names_sit_beside_the_output() {
        assert_eq!(
            png_path_for(Path::new("out/render.png"), Aov::Albedo),
            PathBuf::from("out/render.albedo.png")
        );
    }

    #[test]
    fn mappings_follow_the_documentation() {
        let normal = AovLayer {
            aov: Aov::Normal,
            data: vec![-1.0, 0.0, 1.0],
        };
        assert_eq!(aov_to_rgb8(&normal), vec![0, 128, 255]);
        let depth = AovLayer {
            aov: Aov::Depth,
            data: vec![1.0, 3.0, f32::INFINITY],
        };
        assert_eq!(
            aov_to_rgb8(&depth),
            vec![26, 26, 26, 255, 255, 255, 0, 0, 0]
        );
        let ids = AovLayer {
            aov: Aov::Object,
            data: vec![-1.0, 0.0, 0.0, 1.0],
        };
        let rgb = aov_to_rgb8(&ids);
        assert_eq!(&rgb[..3], &[0, 0, 0]);
        assert_eq!(rgb[3..6], rgb[6..9], "an id always gets the same colour");
        assert_ne!(rgb[6..9], rgb[9..12]);
        assert!(id_colour(7).iter().all(|&c| c >= 48));
    }

    #[test]
    fn the_heat_map_runs_dark_to_bright_and_labels_its_legend() {
        assert_eq!(heat_colour(0.0), [0, 0, 4]);
        assert_eq!(heat_colour(1.0), [252, 255, 163]);
        let lightness = |c: [u8; 3]| c.iter().map(|&v| v as u32).sum::<u32>();
        for k in 0..20 {
            let (a, b) = (k as f32 / 20.0, (k + 1) as f32 / 20.0);
            assert!(
                lightness(heat_colour(a)) <= lightness(heat_colour(b)),
                "{a}"
            );
        }
        let (rows, rgb) = heatmap_rgb8(40, 2, &[0.0; 40 * 2]);
        assert_eq!(rows, 2 + legend_rows(40));
        assert_eq!(rgb.len(), (40 * rows * 3) as usize);
        // the label row holds white digit pixels
        assert!(rgb.chunks(3).any(|p| p == [255, 255, 255]));
    }
}
