//! The render's first, short passes (fewer than eight samples per pixel) with camera-ray packets
//! across neighbouring pixels: the samples of a tile's pixels, taken in order, fill packets of
//! eight camera rays (a pass of 7 samples fills one with a pixel's 7 and the next pixel's first),
//! whose closest hits are found together ([`Scene::intersect_packet`]); each sample is then shaded
//! as alone, or together with the packet's other samples where their light samples or secondary
//! rays are shared ([`Integrator::camera_radiance_packet`]: the same radiance). Every sample's
//! ray, stream and weight are its pixel's own, and each pixel adds its samples in index order, so
//! the image is the same, bit for bit, as pixel by pixel.

use super::Tile;
use crate::color::Color;
use crate::film::PixelSum;
use crate::filter::Filter;
use crate::integrator::{Integrator, RayCounters};
use crate::math::Vec2;
use crate::sampler::{SampleStream, Sampler, LANES};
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
    let pixels = (tile.width * tile.height) as usize;
    let mut packet: Option<ShortPacket> = None;
    for pixel in 0..pixels {
        let (px, py) = (
            tile.x0 + pixel as u32 % tile.width,
            tile.y0 + pixel as u32 / tile.width,
        );
        // the camera dimensions as the full-batch path draws them
        let mut batch = sampler.pixel_batch(px, py, from, to - from);
        let (filter_u, lens, time) = super::camera_dimensions(&mut batch, uses_lens, uses_time);
        // the first sample's stream stands in for the packet's unfilled slots, never drawn from
        let packet = packet.get_or_insert_with(|| ShortPacket::new(batch.stream(0)));
        for lane in 0..batch.len() {
            let f = filter.sample(filter_u[lane]);
            let slot = packet.filled;
            packet.film[slot] = Vec2::new(
                (px as f32 + 0.5 + f.offset.x) / width,
                (py as f32 + 0.5 + f.offset.y) / height,
            );
            (packet.lenses[slot], packet.times[slot]) = (lens[lane], time[lane]);
            packet.weights[slot] = f.weight;
            packet.streams[slot] = batch.stream(lane);
            packet.pixels[slot] = pixel as u32;
            packet.filled += 1;
            if packet.filled == LANES {
                packet.trace(scene, integrator, grouped, counters, block);
            }
        }
    }
    if let Some(packet) = packet.as_mut().filter(|p| p.filled > 0) {
        packet.trace(scene, integrator, grouped, counters, block);
    }
}

/// The camera samples gathered for one packet: a pixel's samples may end one packet and begin
/// the next, so that every packet but a tile's last is full.
struct ShortPacket {
    film: [Vec2; LANES],
    lenses: [Vec2; LANES],
    times: [f32; LANES],
    weights: [f32; LANES],
    streams: [SampleStream; LANES],
    /// Each sample's pixel, in the tile's block.
    pixels: [u32; LANES],
    /// Samples gathered.
    filled: usize,
}

impl ShortPacket {
    /// An empty packet, its streams all `placeholder`.
    fn new(placeholder: SampleStream) -> Self {
        ShortPacket {
            film: [Vec2::ZERO; LANES],
            lenses: [Vec2::ZERO; LANES],
            times: [0.0; LANES],
            weights: [0.0; LANES],
            streams: [placeholder; LANES],
            pixels: [0; LANES],
            filled: 0,
        }
    }

    /// Traces and shades the gathered samples, adds each to its pixel in `block` (in the order
    /// gathered, which is each pixel's sample order), and empties the packet.
    fn trace(
        &mut self,
        scene: &Scene,
        integrator: &Integrator,
        grouped: bool,
        counters: &mut RayCounters,
        block: &mut [PixelSum],
    ) {
        let filled = self.filled;
        // all the packet's rays at once, which vectorises (and builds each ray in place)
        let rays = scene
            .camera()
            .generate_rays(&self.film, &self.lenses, &self.times, filled);
        let mut hits = [None; LANES];
        scene.intersect_packet_into(&rays, (1 << filled) - 1, &mut hits);
        let streams = &mut self.streams;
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
        for slot in 0..filled {
            block[self.pixels[slot] as usize].add_tile_sample(radiance[slot], self.weights[slot]);
        }
        // the slots' old values are overwritten before they are read again
        self.filled = 0;
    }
}
