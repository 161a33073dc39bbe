//! The render's first, short passes (fewer than eight samples per pixel) with camera-ray packets
//! across neighbouring pixels: the samples of several pixels of a tile fill one packet of eight
//! camera rays, whose closest hits are found together ([`Scene::intersect_packet`]); each sample
//! is then shaded as alone, or together with the packet's other samples where their light samples
//! or secondary rays are shared ([`Integrator::camera_radiance_packet`]: the same radiance). Every sample's ray,
//! stream and weight are its pixel's own, and each pixel adds its samples in index order, so the
//! image is the same, bit for bit, as pixel by pixel.

use super::Tile;
use crate::color::Color;
use crate::film::PixelSum;
use crate::filter::Filter;
use crate::integrator::{Integrator, RayCounters};
use crate::math::Vec2;
use crate::sampler::{SampleBatch, Sampler, LANES};
use crate::scene::Scene;

/// Samples `[from, to)` (fewer than [`LANES`]) of every pixel of `tile` into `block`; with
/// `grouped`, the camera hits of a packet are shaded together
/// ([`Integrator::camera_radiance_packet`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn render_short_pass(
    scene: &Scene,
    integrator: &Integrator,
    sampler: &Sampler,
    filter: &Filter,
    tile: Tile,
    from: u32,
    to: u32,
    grouped: bool,
    counters: &mut RayCounters,
    block: &mut [PixelSum],
) {
    let count = (to - from) as usize;
    debug_assert!((1..LANES).contains(&count));
    let (width, height) = (
        scene.settings().width as f32,
        scene.settings().height as f32,
    );
    let camera = scene.camera();
    let (uses_lens, uses_time) = (camera.uses_lens(), camera.uses_time());
    let pixels_per_packet = LANES / count;
    let pixels = (tile.width * tile.height) as usize;
    let mut first_pixel = 0;
    while first_pixel < pixels {
        let group = first_pixel..(first_pixel + pixels_per_packet).min(pixels);
        let (mut film, mut lenses, mut times) =
            ([Vec2::ZERO; LANES], [Vec2::ZERO; LANES], [0.0; LANES]);
        let mut weights = [0.0f32; LANES];
        let mut batches: [Option<SampleBatch>; LANES] = [None; LANES];
        let mut filled = 0;
        for (member, pixel) in group.clone().enumerate() {
            let (px, py) = (
                tile.x0 + pixel as u32 % tile.width,
                tile.y0 + pixel as u32 / tile.width,
            );
            // the camera dimensions as the full-batch path draws them
            let mut batch = sampler.pixel_batch(px, py, from, to - from);
            let (filter_u, lens, time) = super::camera_dimensions(&mut batch, uses_lens, uses_time);
            for lane in 0..batch.len() {
                let f = filter.sample(filter_u[lane]);
                film[filled] = Vec2::new(
                    (px as f32 + 0.5 + f.offset.x) / width,
                    (py as f32 + 0.5 + f.offset.y) / height,
                );
                (lenses[filled], times[filled]) = (lens[lane], time[lane]);
                weights[filled] = f.weight;
                filled += 1;
            }
            batches[member] = Some(batch);
        }
        // all the packet's rays at once, which vectorises (and builds each ray in place)
        let rays = camera.generate_rays(&film, &lenses, &times, filled);
        let hits = scene.intersect_packet(&rays, (1 << filled) - 1);
        // each filled slot gets its sample's stream; the first one stands in for the rest
        let mut streams = [batches[0].expect("a group has a pixel").stream(0); LANES];
        let mut slot = 0;
        for batch in batches.iter().flatten() {
            for lane in 0..batch.len() {
                streams[slot] = batch.stream(lane);
                slot += 1;
            }
        }
        let radiance = if grouped {
            integrator.camera_radiance_packet(&rays, &hits, &mut streams[..filled], counters)
        } else {
            std::array::from_fn(|slot| {
                if slot >= filled {
                    return Color::ZERO;
                }
                integrator.camera_radiance_from(
                    &rays[slot],
                    hits[slot],
                    &mut streams[slot],
                    counters,
                )
            })
        };
        let mut slot = 0;
        for (member, pixel) in group.clone().enumerate() {
            let Some(batch) = batches[member] else {
                continue;
            };
            for _ in 0..batch.len() {
                block[pixel].add_tile_sample(radiance[slot], weights[slot]);
                slot += 1;
            }
        }
        first_pixel = group.end;
    }
}
