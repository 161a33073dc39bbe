//! The render loop: tiles on every core, sample pass after sample pass, with progress,
//! cancellation, time limits and checkpoints.
//!
//! The image is rendered progressively: each pass adds the next few samples to every tile, so a
//! render stopped at any moment is a complete, noisier image. Threads take tile-passes from one
//! queue, least-sampled tile first, without waiting for a pass to finish before the next begins.
//! Each tile remembers how many samples it has finished ([`RenderState::tile_samples`]); a stopped
//! render keeps every finished tile-pass and normalises each pixel by its own weight. Because every
//! sample value depends only on (seed, pixel, sample index) and the film sums are exact integers,
//! the result is bit-identical for any thread count, tile order, interruption and resumption.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::aov::{AovFilm, AovSet};
use crate::aov_trace::AovTracer;
use crate::film::{Film, PixelSum};
use crate::filter::Filter;
use crate::integrator::{Integrator, RayCounters};
use crate::math::{Ray, Vec2};
use crate::sampler::{SampleBatch, SampleStream, Sampler, LANES};
use crate::scene::{Hit, Scene};

// a batch of camera samples is traced as one packet of rays
const _: () = assert!(LANES == crate::accel::PACKET);

/// A batch's camera dimensions, in order: the filter's 2-D values, the lens's and the shutter
/// time's. Unused dimensions are skipped, not drawn: their values would not change the ray.
#[inline(always)]
fn camera_dimensions(
    batch: &mut SampleBatch,
    uses_lens: bool,
    uses_time: bool,
) -> ([Vec2; LANES], [Vec2; LANES], [f32; LANES]) {
    let filter_u = batch.next_2d();
    let lens = if uses_lens {
        batch.next_2d()
    } else {
        batch.skip_dimensions(1);
        [Vec2::ZERO; LANES]
    };
    let time = if uses_time {
        batch.next_1d()
    } else {
        batch.skip_dimensions(1);
        [0.0; LANES]
    };
    (filter_u, lens, time)
}

/// Edge length of a square tile in pixels.
pub const TILE_SIZE: u32 = 16;

/// A rectangle of pixels `[x0, x0 + width) × [y0, y0 + height)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// A pixel window `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    /// Left column (inclusive).
    pub x0: u32,
    /// Top row (inclusive).
    pub y0: u32,
    /// Right column (exclusive).
    pub x1: u32,
    /// Bottom row (exclusive).
    pub y1: u32,
}

/// The tiles covering `crop` (or the whole image), in row-major order.
pub fn tiles(width: u32, height: u32, crop: Option<Crop>) -> Vec<Tile> {
    let c = crop.unwrap_or(Crop {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
    });
    let mut out = Vec::new();
    let mut y = c.y0;
    while y < c.y1 {
        let mut x = c.x0;
        while x < c.x1 {
            out.push(Tile {
                x0: x,
                y0: y,
                width: TILE_SIZE.min(c.x1 - x),
                height: TILE_SIZE.min(c.y1 - y),
            });
            x += TILE_SIZE;
        }
        y += TILE_SIZE;
    }
    out
}

/// Everything a render has computed so far; what a checkpoint stores.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderState {
    /// The accumulated samples.
    pub film: Film,
    /// The tiles being rendered.
    pub tiles: Vec<Tile>,
    /// For each tile, the index of the next sample to render (samples `[start, value)` are done).
    pub tile_samples: Vec<u32>,
    /// Rays traced so far.
    pub counters: RayCounters,
    /// The AOV sums, when AOVs are rendered ([`RenderOptions::aovs`]).
    pub aov: Option<AovFilm>,
}

impl RenderState {
    /// A fresh state for `scene` over `crop`, starting at sample `first_sample`.
    pub fn new(scene: &Scene, crop: Option<Crop>, first_sample: u32) -> Self {
        let s = &scene.settings();
        RenderState::with_film(scene, crop, first_sample, Film::new(s.width, s.height))
    }

    fn with_film(scene: &Scene, crop: Option<Crop>, first_sample: u32, film: Film) -> Self {
        let s = &scene.settings();
        let tiles = tiles(s.width, s.height, crop);
        RenderState {
            film,
            tile_samples: vec![first_sample; tiles.len()],
            tiles,
            counters: RayCounters::default(),
            aov: None,
        }
    }

    /// A fresh state for `scene` over `crop` whose film holds only the crop window (a farm part's
    /// memory is then its crop's, not the whole image's); give it to [`render`] as the state to
    /// continue. Such a state cannot be saved as a checkpoint, which stores whole-image films.
    pub fn for_crop(scene: &Scene, crop: Crop, first_sample: u32) -> Self {
        let (w, h) = (
            crop.x1.saturating_sub(crop.x0),
            crop.y1.saturating_sub(crop.y0),
        );
        RenderState::with_film(
            scene,
            Some(crop),
            first_sample,
            Film::window(crop.x0, crop.y0, w, h),
        )
    }

    /// [`RenderState::for_crop`] with AOV sums for `aovs` over the crop window alone (none for
    /// the empty set).
    pub fn for_crop_with_aovs(scene: &Scene, crop: Crop, first_sample: u32, aovs: AovSet) -> Self {
        let mut state = RenderState::for_crop(scene, crop, first_sample);
        if !aovs.is_empty() {
            let (x0, y0) = state.film.origin();
            let (w, h) = (state.film.width(), state.film.height());
            state.aov = Some(AovFilm::window(aovs, x0, y0, w, h));
        }
        state
    }

    /// [`RenderState::new`] with AOV sums for `aovs` (none for the empty set).
    pub fn with_aovs(scene: &Scene, crop: Option<Crop>, first_sample: u32, aovs: AovSet) -> Self {
        let mut state = RenderState::new(scene, crop, first_sample);
        if !aovs.is_empty() {
            state.aov = Some(AovFilm::new(aovs, state.film.width(), state.film.height()));
        }
        state
    }

    /// The AOVs this state holds (empty without AOV sums).
    pub fn aovs(&self) -> AovSet {
        self.aov.as_ref().map_or(AovSet::EMPTY, AovFilm::set)
    }

    /// Samples finished, summed over pixels.
    pub fn samples_done(&self, first_sample: u32) -> u64 {
        self.tiles
            .iter()
            .zip(&self.tile_samples)
            .map(|(t, &s)| (t.width * t.height) as u64 * (s - first_sample) as u64)
            .sum()
    }
}

/// Bytes a render of `width × height` pixels allocates beyond the scene: the film's exact sums
/// plus, when the image is written, the linear colours (12 bytes per pixel), the 8-bit copy and
/// the encoded file (≈ 3 + 4 bytes per pixel). Checkpoints are streamed and need no copy.
pub fn memory_estimate(width: u32, height: u32) -> u64 {
    let pixels = width as u64 * height as u64;
    Film::bytes_for(width, height).saturating_add(pixels.saturating_mul(12 + 3 + 4))
}

/// Progress report passed to the callback after each finished tile-pass.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Pixel samples finished.
    pub samples_done: u64,
    /// Pixel samples in the whole render.
    pub samples_total: u64,
    /// Time since the render started.
    pub elapsed: Duration,
}

/// How a render ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every sample was rendered.
    Complete,
    /// The cancel flag was raised.
    Cancelled,
    /// The time limit was reached.
    TimeLimit,
}

/// A callback that saves a render state (a checkpoint).
pub type CheckpointFn<'a> = &'a (dyn Fn(&RenderState) + Sync);

/// Options of one render call.
#[derive(Default)]
pub struct RenderOptions<'a> {
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Render only this window (the film keeps the full size, other pixels staying empty, unless
    /// the state to continue is a [`RenderState::for_crop`]).
    pub crop: Option<Crop>,
    /// Render only samples `[start, end)` of each pixel (`None`: `[0, spp)`).
    pub sample_range: Option<(u32, u32)>,
    /// Stop as soon as this becomes true (checked between tiles).
    pub cancel: Option<&'a AtomicBool>,
    /// Stop when this much time has passed.
    pub time_limit: Option<Duration>,
    /// Called after each finished tile-pass.
    pub progress: Option<&'a (dyn Fn(&Progress) + Sync)>,
    /// Called with the state every `interval` (from a worker thread, between tiles).
    pub checkpoint: Option<(Duration, CheckpointFn<'a>)>,
    /// The AOVs to render beside the image (empty: none, and no AOV work at all).
    pub aovs: AovSet,
    /// Called with the state after each sample pass over all tiles (e.g. to write a preview).
    pub pass_done: Option<CheckpointFn<'a>>,
}

/// The result of [`render`].
pub struct RenderOutput {
    /// The state reached (complete or not).
    pub state: RenderState,
    /// Why the render stopped.
    pub outcome: Outcome,
    /// Wall-clock seconds of this call.
    pub wall_seconds: f64,
}

/// Where the pass that starts at sample `done` ends: passes of 1, 7, 8, 16, 16, … samples, so the
/// first complete image arrives quickly and later passes amortise their overhead. After the first
/// sample the passes line up with [`crate::sampler`]'s batches of eight: passes of 1, 2 and 4
/// samples (the schedule's first form) went through the short-batch path, whose samples cost
/// about 8% more, and carried half of a 16-spp render.
fn pass_end(done: u32, end: u32) -> u32 {
    let step = match done {
        0 => 1,
        1..=7 => 8 - done,
        _ => done.min(16),
    };
    done.saturating_add(step).min(end)
}

/// Why [`render`] refused to start.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RenderError {
    /// The crop window is empty or reaches outside the image.
    #[error("the crop window {crop:?} is empty or outside the {width}x{height} image")]
    Crop {
        /// The window asked for.
        crop: Crop,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The sample range runs backwards.
    #[error("the sample range [{first}, {end}) runs backwards")]
    SampleRange {
        /// First sample.
        first: u32,
        /// End of the range.
        end: u32,
    },
    /// The resumed state's film has another size than the image.
    #[error(
        "the state to resume has a {film_width}x{film_height} film, the image is {width}x{height}"
    )]
    ResumeFilm {
        /// The state's film width.
        film_width: u32,
        /// The state's film height.
        film_height: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The resumed state covers other tiles than the options' crop window gives.
    #[error(
        "the state to resume has {state} tiles in another layout than this render's {expected}"
    )]
    ResumeTiles {
        /// Tiles (or per-tile sample counts) in the state.
        state: usize,
        /// Tiles of this render.
        expected: usize,
    },
    /// The resumed state holds other AOVs than the options ask for.
    #[error("the state to resume holds the AOVs {state}, this render asks for {requested}")]
    ResumeAovs {
        /// The state's AOVs.
        state: AovSet,
        /// The options' AOVs.
        requested: AovSet,
    },
    /// A tile of the resumed state is at a sample outside the options' sample range.
    #[error("tile {tile} of the state to resume is at sample {next}, outside the sample range [{first}, {end}]")]
    ResumeSamples {
        /// The tile's index.
        tile: usize,
        /// Its next sample.
        next: u32,
        /// First sample of the range.
        first: u32,
        /// End of the range.
        end: u32,
    },
}

/// Checks the options against the scene, and a state to resume against both.
fn check_render(
    scene: &Scene,
    options: &RenderOptions,
    resume: Option<&RenderState>,
) -> Result<(), RenderError> {
    let (width, height) = (scene.settings().width, scene.settings().height);
    let (first, end) = options.sample_range.unwrap_or((0, scene.settings().spp));
    if first > end {
        return Err(RenderError::SampleRange { first, end });
    }
    if let Some(crop) = options.crop {
        if !(crop.x0 < crop.x1 && crop.y0 < crop.y1 && crop.x1 <= width && crop.y1 <= height) {
            return Err(RenderError::Crop {
                crop,
                width,
                height,
            });
        }
    }
    let Some(state) = resume else { return Ok(()) };
    // the whole image's film, or (for a crop) a film of exactly the crop window
    let whole = state.film.origin() == (0, 0)
        && (state.film.width(), state.film.height()) == (width, height);
    let window = options.crop.is_some_and(|c| {
        state.film.origin() == (c.x0, c.y0)
            && (state.film.width(), state.film.height()) == (c.x1 - c.x0, c.y1 - c.y0)
    });
    if !(whole || window) {
        return Err(RenderError::ResumeFilm {
            film_width: state.film.width(),
            film_height: state.film.height(),
            width,
            height,
        });
    }
    if state.aovs() != options.aovs
        || state.aov.as_ref().is_some_and(|a| {
            (a.origin(), a.width(), a.height())
                != (state.film.origin(), state.film.width(), state.film.height())
        })
    {
        return Err(RenderError::ResumeAovs {
            state: state.aovs(),
            requested: options.aovs,
        });
    }
    let expected = tiles(width, height, options.crop);
    if state.tiles != expected || state.tile_samples.len() != expected.len() {
        return Err(RenderError::ResumeTiles {
            state: state.tiles.len().max(state.tile_samples.len()),
            expected: expected.len(),
        });
    }
    if let Some((tile, &next)) = state
        .tile_samples
        .iter()
        .enumerate()
        .find(|(_, &next)| !(first..=end).contains(&next))
    {
        return Err(RenderError::ResumeSamples {
            tile,
            next,
            first,
            end,
        });
    }
    Ok(())
}

/// Renders `scene` (continuing `resume` if given) and returns the state reached. Refuses a crop
/// window outside the image, a backwards sample range, and a state to resume whose film, tiles or
/// samples do not fit the scene and the options.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    resume: Option<RenderState>,
) -> Result<RenderOutput, RenderError> {
    check_render(scene, options, resume.as_ref())?;
    let start = Instant::now();
    let settings = scene.settings();
    let (first_sample, end_sample) = options.sample_range.unwrap_or((0, settings.spp));
    let state = resume
        .unwrap_or_else(|| RenderState::with_aovs(scene, options.crop, first_sample, options.aovs));
    let samples_total = state
        .tiles
        .iter()
        .map(|t| (t.width * t.height) as u64)
        .sum::<u64>()
        * (end_sample - first_sample) as u64;
    let sampler = Sampler::new(settings.sampler, settings.seed, settings.spp);
    let filter = Filter::new(settings.filter, settings.filter_radius);
    let integrator = Integrator::new(scene);
    let aovs = (!options.aovs.is_empty()).then(|| AovPass {
        set: options.aovs,
        tracer: AovTracer::new(scene),
        first_sample,
    });
    let shared = Mutex::new(state);
    let last_checkpoint = Mutex::new(Instant::now());
    let stop_reason = Mutex::new(None::<Outcome>);
    // The time limit applies only once every pixel has at least one sample, so that a render
    // stopped by it is always a complete (if noisy) image; cancellation stops at once.
    let time_limit_armed = AtomicBool::new(false);

    let should_stop = || -> bool {
        if stop_reason.lock().unwrap().is_some() {
            return true;
        }
        let reason = if options.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            Some(Outcome::Cancelled)
        } else if time_limit_armed.load(Ordering::Relaxed)
            && options
                .time_limit
                .is_some_and(|limit| start.elapsed() >= limit)
        {
            Some(Outcome::TimeLimit)
        } else {
            None
        };
        if reason.is_some() {
            *stop_reason.lock().unwrap() = reason;
        }
        reason.is_some()
    };

    // Work units are tile-passes, handed out least-sampled tile first from one queue with no
    // barrier between passes: a thread that finishes early takes the next pass of any tile instead
    // of waiting for the slowest tile of the pass (what kept small renders from using the second
    // core). The order of the units changes nothing in the image: the film sums are exact.
    let queue = Mutex::new({
        let s = shared.lock().unwrap();
        TileQueue::new(&s.tile_samples, first_sample, end_sample)
    });
    // The least sample count over all tiles when `pass_done` was last told: a pass is done for
    // the preview once every tile has passed its boundary.
    let reported_pass = Mutex::new({
        let s = shared.lock().unwrap();
        s.tile_samples.iter().copied().min().unwrap_or(end_sample)
    });
    let worker = || loop {
        if should_stop() {
            return;
        }
        let Some((tile_index, from)) = ({
            let mut q = queue.lock().unwrap();
            time_limit_armed.store(q.every_pixel_sampled(), Ordering::Relaxed);
            q.pop()
        }) else {
            return;
        };
        let to = pass_end(from, end_sample);
        let tile = shared.lock().unwrap().tiles[tile_index];
        let mut aov_block = aovs
            .as_ref()
            .map(|a| AovFilm::new(a.set, tile.width, tile.height));
        let mut counters = RayCounters::default();
        let render_tile = if aov_block.is_some() {
            render_tile::<true>
        } else {
            render_tile::<false>
        };
        let block = render_tile(
            scene,
            &integrator,
            &sampler,
            &filter,
            tile,
            from,
            to,
            &mut counters,
            aovs.as_ref().zip(aov_block.as_mut()),
        );
        let mut s = shared.lock().unwrap();
        s.film
            .merge_block(tile.x0, tile.y0, tile.width, tile.height, &block);
        if let (Some(film), Some(block)) = (s.aov.as_mut(), &aov_block) {
            film.merge_block(tile.x0, tile.y0, block);
        }
        s.tile_samples[tile_index] = to;
        s.counters.add(&counters);
        queue.lock().unwrap().finished(tile_index, from, to);
        if let Some(progress) = options.progress {
            progress(&Progress {
                samples_done: s.samples_done(first_sample),
                samples_total,
                elapsed: start.elapsed(),
            });
        }
        if let Some((interval, save)) = options.checkpoint {
            let mut last = last_checkpoint.lock().unwrap();
            if last.elapsed() >= interval {
                save(&s);
                *last = Instant::now();
            }
        }
        if let Some(pass_done) = options.pass_done {
            let least = s.tile_samples.iter().copied().min().unwrap_or(end_sample);
            let mut reported = reported_pass.lock().unwrap();
            if least > *reported && !should_stop() {
                *reported = least;
                pass_done(&s);
            }
        }
    };
    let run = || {
        rayon::scope(|scope| {
            for _ in 0..rayon::current_num_threads() {
                scope.spawn(|_| worker());
            }
        })
    };

    match options.threads {
        Some(n) => match rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
        {
            Ok(pool) => pool.install(run),
            Err(_) => run(),
        },
        None => run(),
    }
    let state = shared.into_inner().unwrap();
    let outcome = if state.tile_samples.iter().all(|&s| s >= end_sample) {
        Outcome::Complete
    } else {
        stop_reason
            .into_inner()
            .unwrap()
            .unwrap_or(Outcome::Cancelled)
    };
    Ok(RenderOutput {
        state,
        outcome,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// The tile-passes still to render, least-sampled tile first (ties: lower tile index), so the
/// image fills in pass by pass as before: every tile gets its first samples before any tile gets
/// more, though no pass waits for the previous one to finish.
struct TileQueue {
    /// `(next sample, tile index)` of every unfinished tile that no thread is rendering.
    ready: std::collections::BinaryHeap<std::cmp::Reverse<(u32, usize)>>,
    end: u32,
    first: u32,
    /// Tiles that have no sample yet (waiting or being rendered).
    unsampled: usize,
}

impl TileQueue {
    fn new(tile_samples: &[u32], first: u32, end: u32) -> Self {
        TileQueue {
            ready: tile_samples
                .iter()
                .enumerate()
                .filter(|(_, &done)| done < end)
                .map(|(i, &done)| std::cmp::Reverse((done, i)))
                .collect(),
            end,
            first,
            unsampled: tile_samples.iter().filter(|&&done| done <= first).count(),
        }
    }

    /// The next tile-pass to render: the tile and its first sample.
    fn pop(&mut self) -> Option<(usize, u32)> {
        self.ready
            .pop()
            .map(|std::cmp::Reverse((done, tile))| (tile, done))
    }

    /// Tile `tile` has finished samples `[from, to)`.
    fn finished(&mut self, tile: usize, from: u32, to: u32) {
        if from <= self.first && to > self.first {
            self.unsampled -= 1;
        }
        if to < self.end {
            self.ready.push(std::cmp::Reverse((to, tile)));
        }
    }

    /// True once every pixel has at least one sample (what arms the time limit).
    fn every_pixel_sampled(&self) -> bool {
        self.unsampled == 0
    }
}

/// What the tiles of a render with AOVs share.
struct AovPass<'a> {
    set: AovSet,
    tracer: AovTracer<'a>,
    /// The first sample of the render's range: the pass that starts there also records the
    /// pixel-centre ids.
    first_sample: u32,
}

/// Samples `[from, to)` of every pixel of `tile`, and their AOVs into `aov` (a block of the
/// tile's size) when `AOV` is true. The flag is a constant so that a render without AOVs runs
/// the plain sample loop, without even a per-sample branch.
#[allow(clippy::too_many_arguments)]
fn render_tile<const AOV: bool>(
    scene: &Scene,
    integrator: &Integrator,
    sampler: &Sampler,
    filter: &Filter,
    tile: Tile,
    from: u32,
    to: u32,
    counters: &mut RayCounters,
    mut aov: Option<(&AovPass, &mut AovFilm)>,
) -> Vec<PixelSum> {
    let (width, height) = (
        scene.settings().width as f32,
        scene.settings().height as f32,
    );
    let (uses_lens, uses_time) = (scene.camera().uses_lens(), scene.camera().uses_time());
    let mut block = vec![PixelSum::default(); (tile.width * tile.height) as usize];
    // the camera hits of a packet shaded together, where some light's samples or the secondary
    // rays are shared (a render with AOVs counts each sample's rays, so it shades them one by one)
    let grouped = !AOV && integrator.shares_packet_work();
    if !AOV && to > from && to - from < LANES as u32 {
        // fewer samples than a packet: several pixels' camera rays share one
        short_passes::render_short_pass(
            scene, integrator, sampler, filter, tile, from, to, grouped, counters, &mut block,
        );
        return block;
    }
    for y in 0..tile.height {
        for x in 0..tile.width {
            let (px, py) = (tile.x0 + x, tile.y0 + y);
            let pixel = (y * tile.width + x) as usize;
            let sum = &mut block[pixel];
            if let (true, Some((pass, film))) = (AOV, aov.as_mut()) {
                if from == pass.first_sample && pass.set.needs_ids() {
                    // the pixel centre, through the lens centre at the shutter's opening
                    let centre = Vec2::new((px as f32 + 0.5) / width, (py as f32 + 0.5) / height);
                    let ray = scene.camera().generate_ray(centre, Vec2::splat(0.5), 0.0);
                    film.set_ids(pixel, pass.tracer.ids(&ray));
                }
            }
            // the camera dimensions of up to eight samples at once (the same values as each
            // sample's own stream), then each sample through the integrator in index order
            let mut first = from;
            while first < to {
                let mut batch = sampler.pixel_batch(px, py, first, to - first);
                first += batch.len() as u32;
                let (filter_u, lens, time) = camera_dimensions(&mut batch, uses_lens, uses_time);
                let mut shade = |lane: usize, ray: &Ray, hit: Option<Hit>, weight: f32| {
                    let mut stream = batch.stream(lane);
                    let rays_before = if AOV { counters.total() } else { 0 };
                    let radiance = integrator.camera_radiance_from(ray, hit, &mut stream, counters);
                    sum.add_tile_sample(radiance, weight);
                    if let (true, Some((pass, film))) = (AOV, aov.as_mut()) {
                        let traced = pass.set.needs_trace().then(|| pass.tracer.trace(ray));
                        film.add_sample(
                            pixel,
                            traced.as_ref(),
                            radiance,
                            weight,
                            counters.total() - rays_before,
                        );
                    }
                };
                let film_position = |offset: Vec2| {
                    Vec2::new(
                        (px as f32 + 0.5 + offset.x) / width,
                        (py as f32 + 0.5 + offset.y) / height,
                    )
                };
                if batch.len() == LANES {
                    // a full batch: filter offsets and rays lane by lane, which vectorises
                    let filter_samples = filter.sample_lanes(&filter_u);
                    let film = filter_samples.map(|f| film_position(f.offset));
                    let rays = scene.camera().generate_rays(&film, &lens, &time, LANES);
                    // the closest hits of the pixel's camera rays as one packet (the same hits)
                    let mut hits = [None; LANES];
                    scene.intersect_packet_into(&rays, (1 << LANES) - 1, &mut hits);
                    if !grouped {
                        for (lane, (ray, f)) in rays.iter().zip(&filter_samples).enumerate() {
                            shade(lane, ray, hits[lane], f.weight);
                        }
                    } else {
                        // shaded together: the lanes' shadow rays share packets
                        let mut streams: [SampleStream; LANES] =
                            std::array::from_fn(|lane| batch.stream(lane));
                        let radiance =
                            integrator.camera_radiance_packet(&rays, &hits, &mut streams, counters);
                        for (radiance, f) in radiance.iter().zip(&filter_samples) {
                            sum.add_tile_sample(*radiance, f.weight);
                        }
                    }
                } else {
                    // the short batches of a render's first passes: one sample at a time
                    for lane in 0..batch.len() {
                        let f = filter.sample(filter_u[lane]);
                        let ray = scene.camera().generate_ray(
                            film_position(f.offset),
                            lens[lane],
                            time[lane],
                        );
                        let hit = scene.intersect(&ray, f32::INFINITY);
                        shade(lane, &ray, hit, f.weight);
                    }
                }
            }
        }
    }
    block
}

mod short_passes;
#[cfg(test)]
mod tests;
