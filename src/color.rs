//! Linear RGB colour, luminance and sRGB encoding.
//!
//! Colours are linear-light RGB triples stored in a `Vec3` (`x` = red, `y` = green, `z` = blue);
//! radiance values are in arbitrary but consistent units (the scene's light units).

use crate::math::Vec3;

/// Linear RGB.
pub type Color = Vec3;

/// Rec. 709 / sRGB luminance of a linear colour.
#[inline]
pub fn luminance(c: Color) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The sRGB transfer function (IEC 61966-2-1) of one linear channel in [0, 1].
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Encodes a linear channel as an 8-bit sRGB value, clamping to [0, 1] first (NaN maps to 0).
#[inline]
pub fn linear_to_srgb8(v: f32) -> u8 {
    let clamped = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (linear_to_srgb(clamped) * 255.0 + 0.5) as u8
}

/// The inverse of [`linear_to_srgb`], for textures and colours given in sRGB.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_known_points() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(7.5), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        // mid grey 0.5 linear encodes to ~0.7354 (188 of 255)
        assert_eq!(linear_to_srgb8(0.5), 188);
        for i in 0..=20 {
            let v = i as f32 / 20.0;
            assert!((srgb_to_linear(linear_to_srgb(v)) - v).abs() < 1e-5);
        }
        assert!((luminance(Vec3::ONE) - 1.0).abs() < 1e-6);
    }
}
