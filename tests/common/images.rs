//! Images the tests write (small generated textures) and read back (pixels and EXR channels).

use std::path::Path;

use exr::prelude::{AnyChannels, FlatSamples, Image, Layer};
use glint::color::Color;

/// Writes an 8-bit RGBA PNG of `w × h` texels.
pub fn write_png(path: &Path, w: u32, h: u32, rgba: Vec<u8>) {
    image::RgbaImage::from_raw(w, h, rgba)
        .unwrap()
        .save(path)
        .unwrap();
}

/// `dir/checker.png`, a 4×4 checker of alpha: texel (i, j) is opaque when i + j is odd, cut away
/// when even.
pub fn checker_alpha(dir: &Path) {
    let mut rgba = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            let a = if (i + j) % 2 == 1 { 255 } else { 0 };
            rgba.extend_from_slice(&[255, 255, 255, a]);
        }
    }
    write_png(&dir.join("checker.png"), 4, 4, rgba);
}

/// Pixel `(x, y)` of a row-major image `width` pixels wide.
pub fn pixel(pixels: &[Color], width: u32, x: u32, y: u32) -> Color {
    pixels[(y * width + x) as usize]
}

/// An EXR file's first layer with every channel as stored, as the `exr` crate reads it.
pub type ExrLayer = Image<Layer<AnyChannels<FlatSamples>>>;

/// The first layer of the EXR file at `path` (glint's AOVs are channels of it).
pub fn read_exr_layer(path: &Path) -> ExrLayer {
    exr::prelude::read_first_flat_layer_from_file(path).unwrap()
}

/// The channel `name` of an EXR layer, as f32 values (panics naming it when absent).
pub fn channel(image: &ExrLayer, name: &str) -> Vec<f32> {
    image
        .layer_data
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap_or_else(|| panic!("no channel {name}"))
        .sample_data
        .values_as_f32()
        .collect()
}
