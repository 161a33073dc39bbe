//! Rendering through the library, as the tests that compare films (crops, sample ranges, threads)
//! do it.

use glint::film::Film;
use glint::render::{render, Crop, RenderOptions};
use glint::scene::Scene;

/// The film of a render of `scene` with `options` (from scratch, not resumed).
pub fn film(scene: &Scene, options: &RenderOptions) -> Film {
    render(scene, options, None).unwrap().state.film
}

/// The crop window of columns `x0..x1` and rows `y0..y1`.
pub fn crop(x0: u32, y0: u32, x1: u32, y1: u32) -> Crop {
    Crop { x0, y0, x1, y1 }
}
