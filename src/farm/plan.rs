//! Splitting a render into part jobs: `glint plan`'s logic, shared by every engine adapter.
//!
//! - **tiles**: N crop windows of about equal area, aligned to the renderer's 16-pixel tile grid
//!   ([`crate::render::TILE_SIZE`]): bands of whole tile rows, each band cut into column runs when
//!   N exceeds the number of tile rows. Each part holds only its crop, so the parts of a frame
//!   add up to one image's worth of sums.
//! - **samples**: N sample ranges `[⌊i·spp/N⌋, ⌊(i+1)·spp/N⌋)` of the whole image. Every part
//!   does the same work (no load imbalance), but every part is a whole image of sums to write,
//!   ship and merge. Any split is exact: the sampler is stateless, so the progressive pass
//!   boundaries do not matter.
//! - **auto**: the cheaper of the two by [`CostModel`].

use crate::render::{Crop, TILE_SIZE};

use super::coverage::Coverage;

/// How to split a render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SplitBy {
    /// Crop windows over every sample.
    Tiles,
    /// Sample ranges over the whole image.
    Samples,
    /// Whichever [`CostModel`] expects to finish sooner.
    Auto,
}

impl SplitBy {
    /// The name used on the command line and in the plan JSON.
    pub fn name(self) -> &'static str {
        match self {
            SplitBy::Tiles => "tiles",
            SplitBy::Samples => "samples",
            SplitBy::Auto => "auto",
        }
    }
}

/// The most parts a tiles split of a `width × height` image can have (one per tile).
pub fn max_tile_parts(width: u32, height: u32) -> u64 {
    width.div_ceil(TILE_SIZE) as u64 * height.div_ceil(TILE_SIZE) as u64
}

/// `n` crops of about equal area covering the image once, aligned to the tile grid, in
/// row-major order. Errors when `n` is zero or exceeds the number of tiles.
pub fn split_tiles(width: u32, height: u32, n: u32) -> Result<Vec<Crop>, String> {
    let most = max_tile_parts(width, height);
    if n == 0 || n as u64 > most {
        return Err(format!(
            "a {width}x{height} image splits into 1 to {most} parts by tiles ({TILE_SIZE}-pixel \
             tiles), not {n}"
        ));
    }
    let rows = height.div_ceil(TILE_SIZE);
    let columns = width.div_ceil(TILE_SIZE);
    let bands = n.min(rows);
    let edge = |i: u32, count: u32, tiles: u32, limit: u32| {
        ((i as u64 * tiles as u64 / count as u64) as u32 * TILE_SIZE).min(limit)
    };
    let mut crops = Vec::with_capacity(n as usize);
    for band in 0..bands {
        let (y0, y1) = (
            edge(band, bands, rows, height),
            edge(band + 1, bands, rows, height),
        );
        // this band's share of the parts: ⌊(b+1)·n/bands⌋ − ⌊b·n/bands⌋ ≤ ⌈n/rows⌉ ≤ columns
        let share = ((band as u64 + 1) * n as u64 / bands as u64
            - band as u64 * n as u64 / bands as u64) as u32;
        for k in 0..share {
            crops.push(Crop {
                x0: edge(k, share, columns, width),
                y0,
                x1: edge(k + 1, share, columns, width),
                y1,
            });
        }
    }
    Ok(crops)
}

/// `n` sample ranges of `[0, spp)` that differ in length by at most one. Errors when `n` is zero
/// or exceeds `spp`.
pub fn split_samples(spp: u32, n: u32) -> Result<Vec<(u32, u32)>, String> {
    if n == 0 || n > spp {
        return Err(format!(
            "{spp} samples per pixel split into 1 to {spp} parts by samples, not {n}"
        ));
    }
    let at = |i: u32| (i as u64 * spp as u64 / n as u64) as u32;
    Ok((0..n).map(|i| (at(i), at(i + 1))).collect())
}

/// The coverages of an `n`-part split of a `width × height` render at `spp` samples per pixel.
pub fn split(
    width: u32,
    height: u32,
    spp: u32,
    n: u32,
    by: SplitBy,
    model: &CostModel,
) -> Result<(SplitBy, Vec<Coverage>), String> {
    let by = match by {
        SplitBy::Auto => model.choose(width, height, spp, n)?,
        other => other,
    };
    let parts = match by {
        SplitBy::Samples => split_samples(spp, n)?
            .into_iter()
            .map(|samples| Coverage {
                samples,
                ..Coverage::full(width, height, spp)
            })
            .collect(),
        _ => split_tiles(width, height, n)?
            .into_iter()
            .map(|crop| Coverage {
                crop,
                samples: (0, spp),
            })
            .collect(),
    };
    Ok((by, parts))
}

/// What a part costs, in seconds, on one core of the reference machine (BENCHMARKS.md, "Farm:
/// fixed cost of a part"), for a render of `W × H` pixels at `S` samples split `N` ways.
///
/// A part (one `glint render` process) of `P` pixels and `s` samples per pixel takes
///
/// ```text
/// part  = fixed + (film + io)·P + sample·P·s       fixed = start + triangle·T
/// merge = merge·ΣP  (on one machine, over all parts)
/// ```
///
/// where `fixed` is the process start and scene parse (`start`) plus loading the scene's `T` mesh
/// triangles and building their BVHs, `film` allocating the part's film (its crop only), `io`
/// encoding and writing the part. With one machine per part the job takes the slowest part plus
/// the merge. A tiles split has `P = W·H/N`, `s = S`, and its slowest crop is `imbalance` times
/// the mean (pixels differ in cost); a samples split has `P = W·H`, `s = S/N` and no imbalance,
/// but N whole images to allocate, write and merge:
///
/// ```text
/// tiles   = fixed + (film + io)·W·H/N + imbalance·sample·W·H·S/N + merge·W·H
/// samples = fixed + (film + io)·W·H   +           sample·W·H·S/N + merge·W·H·N
/// ```
///
/// `fixed` is the same on both sides: it does not pick the split but decides how many parts are
/// worth having (see [`CostModel::plan`]). Samples win when the samples each part keeps pay for
/// its extra image: `(imbalance − 1)·sample·S/N ≥ (film + io)·(1 − 1/N) + merge·(N − 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// Fixed seconds of a part: process start, parse, mesh load and BVH build.
    pub fixed_seconds: f64,
    /// Seconds per pixel of the part's film (allocating and finally scanning it).
    pub film_seconds_per_pixel: f64,
    /// Seconds per pixel sample traced.
    pub sample_seconds: f64,
    /// Seconds per part pixel to encode and write the part.
    pub io_seconds_per_pixel: f64,
    /// Seconds per part pixel to read and add a part when merging.
    pub merge_seconds_per_pixel: f64,
    /// How much slower the slowest crop of a tiles split is than the mean.
    pub imbalance: f64,
}

/// The most a part's fixed cost may be of its estimated time before `auto` plans fewer
/// processes: beyond it, most of what the farm pays for is starting processes, not samples.
pub const MAX_FIXED_SHARE: f64 = 0.5;

/// What [`CostModel::plan`] decided, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// How the frame is split.
    pub by: SplitBy,
    /// Pieces (part files) per frame.
    pub pieces: u32,
    /// Processes (`glint render` jobs) per frame; each renders `pieces / jobs` pieces (some one
    /// more), so that it pays the fixed cost once.
    pub jobs: u32,
    /// Estimated seconds of the slowest job.
    pub job_seconds: f64,
    /// Estimated seconds of the merge.
    pub merge_seconds: f64,
    /// The share of a job's estimated time that is fixed cost.
    pub fixed_share: f64,
    /// The reasoning, in a sentence or two, for the plan's JSON.
    pub reason: String,
}

impl CostModel {
    /// The model with the constants measured on the reference machine, for a scene with
    /// `triangles` mesh triangles (each mesh counted once, however often it is instanced).
    pub fn measured(triangles: u64) -> Self {
        CostModel {
            fixed_seconds: START_SECONDS + SECONDS_PER_TRIANGLE * triangles as f64,
            film_seconds_per_pixel: FILM_SECONDS_PER_PIXEL,
            sample_seconds: SAMPLE_SECONDS,
            io_seconds_per_pixel: IO_SECONDS_PER_PIXEL,
            merge_seconds_per_pixel: MERGE_SECONDS_PER_PIXEL,
            imbalance: TILE_IMBALANCE,
        }
    }

    /// Estimated seconds of the slowest part and of the merge, for a split `by` tiles or samples.
    pub fn estimate(&self, width: u32, height: u32, spp: u32, n: u32, by: SplitBy) -> (f64, f64) {
        let image = width as f64 * height as f64;
        let n = n.max(1) as f64;
        let work = self.sample_seconds * image * spp as f64 / n;
        let per_pixel = self.film_seconds_per_pixel + self.io_seconds_per_pixel;
        match by {
            SplitBy::Samples => (
                self.fixed_seconds + per_pixel * image + work,
                self.merge_seconds_per_pixel * image * n,
            ),
            _ => (
                self.fixed_seconds + per_pixel * image / n + self.imbalance * work,
                self.merge_seconds_per_pixel * image,
            ),
        }
    }

    /// Tiles or samples for an `n`-part split: the one with the smaller estimated job time among
    /// those possible (samples need `n ≤ spp`, tiles `n ≤` the number of tiles); ties go to
    /// samples, whose parts are all alike.
    pub fn choose(&self, width: u32, height: u32, spp: u32, n: u32) -> Result<SplitBy, String> {
        let tiles_possible = n >= 1 && n as u64 <= max_tile_parts(width, height);
        let samples_possible = n >= 1 && n <= spp;
        match (tiles_possible, samples_possible) {
            (false, false) => Err(format!(
                "{n} parts is more than a {width}x{height} image has tiles ({}) and more than its \
                 {spp} samples per pixel",
                max_tile_parts(width, height)
            )),
            (true, false) => Ok(SplitBy::Tiles),
            (false, true) => Ok(SplitBy::Samples),
            (true, true) => Ok(
                if self.total(width, height, spp, n, SplitBy::Samples)
                    <= self.total(width, height, spp, n, SplitBy::Tiles)
                {
                    SplitBy::Samples
                } else {
                    SplitBy::Tiles
                },
            ),
        }
    }

    /// Estimated seconds of the job: its slowest part plus the merge.
    fn total(&self, width: u32, height: u32, spp: u32, n: u32, by: SplitBy) -> f64 {
        let (part, merge) = self.estimate(width, height, spp, n, by);
        part + merge
    }

    /// The share of a part's estimated time that goes to its fixed cost.
    pub fn fixed_share(&self, width: u32, height: u32, spp: u32, n: u32, by: SplitBy) -> f64 {
        let (part, _) = self.estimate(width, height, spp, n, by);
        self.fixed_seconds / part.max(1e-12)
    }

    /// How to render a `width × height` frame at `spp` asked to be split into `requested` parts
    /// `by` tiles, samples or auto.
    ///
    /// Tiles and samples are taken as asked: `requested` parts, one process each. `auto` chooses
    /// the split kind with [`CostModel::choose`], then checks the fixed cost: when it would be
    /// more than [`MAX_FIXED_SHARE`] of a part, the parts are too small to amortise it, and the
    /// plan uses the most processes that keep it below that share (at least one). A tiles split
    /// keeps the requested number of pieces and gives each process several, taken across the
    /// image (piece j goes to process j mod jobs), so that cheap and expensive regions even out;
    /// a samples split has fewer parts instead, since every samples piece is a whole image to
    /// write and merge.
    pub fn plan(
        &self,
        width: u32,
        height: u32,
        spp: u32,
        requested: u32,
        by: SplitBy,
    ) -> Result<Decision, String> {
        let decided = |by: SplitBy, pieces: u32, jobs: u32, reason: String| {
            let (job_seconds, merge_seconds) = match by {
                // a job's pieces are rendered one after another: like one part of `jobs`
                SplitBy::Tiles => self.estimate(width, height, spp, jobs, by),
                _ => self.estimate(width, height, spp, pieces, by),
            };
            Decision {
                by,
                pieces,
                jobs,
                job_seconds,
                merge_seconds,
                fixed_share: self.fixed_seconds / job_seconds.max(1e-12),
                reason,
            }
        };
        let share = |n: u32, by: SplitBy| self.fixed_share(width, height, spp, n, by);
        let percent = |f: f64| format!("{:.0}%", 100.0 * f);
        if by != SplitBy::Auto {
            // checked by the split itself; the estimate needs only a positive count
            return Ok(decided(
                by,
                requested,
                requested,
                format!("{} as asked, one process per part", by.name()),
            ));
        }
        let kind = self.choose(width, height, spp, requested)?;
        let (tiles, samples) = (
            self.total(width, height, spp, requested, SplitBy::Tiles),
            self.total(width, height, spp, requested, SplitBy::Samples),
        );
        let why_kind = match kind {
            SplitBy::Samples if requested as u64 > max_tile_parts(width, height) => {
                format!("samples: the image has fewer tiles than {requested} parts")
            }
            SplitBy::Tiles if requested > spp => {
                format!("tiles: {spp} samples per pixel cannot make {requested} parts")
            }
            SplitBy::Samples => format!(
                "samples: each part keeps {} samples per pixel, enough to pay for its whole image \
                 (estimated {samples:.3} s by samples against {tiles:.3} s by tiles)",
                spp / requested
            ),
            _ => format!(
                "tiles: a whole image per part would cost more than the tiles' imbalance \
                 (estimated {tiles:.3} s by tiles against {samples:.3} s by samples)"
            ),
        };
        let at_requested = share(requested, kind);
        if at_requested <= MAX_FIXED_SHARE {
            return Ok(decided(
                kind,
                requested,
                requested,
                format!(
                    "{why_kind}; the fixed cost ({:.3} s) is {} of a part",
                    self.fixed_seconds,
                    percent(at_requested)
                ),
            ));
        }
        // the most processes whose parts still amortise the fixed cost
        let jobs = (1..requested)
            .rev()
            .find(|&n| {
                self.choose(width, height, spp, n)
                    .is_ok_and(|by| share(n, by) <= MAX_FIXED_SHARE)
            })
            .unwrap_or(1);
        let too_small = format!(
            "{requested} parts would spend {} of their time on the fixed cost ({:.3} s: start, \
             parse, mesh load and BVH build)",
            percent(at_requested),
            self.fixed_seconds
        );
        let kind = self.choose(width, height, spp, jobs)?;
        let plan =
            if kind == SplitBy::Tiles && kind == self.choose(width, height, spp, requested)? {
                decided(kind, requested, jobs, String::new())
            } else {
                decided(kind, jobs, jobs, String::new())
            };
        let how = if plan.pieces > plan.jobs {
            let (fewest, most) = (plan.pieces / plan.jobs, plan.pieces.div_ceil(plan.jobs));
            let each = if fewest == most {
                fewest.to_string()
            } else {
                format!("{fewest} or {most}")
            };
            format!(
                "{} processes, each with {each} tile pieces taken across the image,",
                plan.jobs
            )
        } else {
            format!("{} parts by {}", plan.jobs, kind.name())
        };
        let reason = format!(
            "{too_small}; {how} keep it at {} (at most {})",
            percent(plan.fixed_share),
            percent(MAX_FIXED_SHARE)
        );
        Ok(Decision { reason, ..plan })
    }
}

/// Which of `pieces` pieces process `job` of `jobs` renders: every `jobs`-th, from `job`.
pub fn pieces_of_job(job: u32, jobs: u32, pieces: u32) -> impl Iterator<Item = u32> {
    (job..pieces).step_by(jobs.max(1) as usize)
}

// Constants of `CostModel::measured`, from BENCHMARKS.md "Farm: fixed cost of a part" (medians on
// the 2-core Xeon, one thread, with other work on the machine).

/// Process start and scene parse of a small scene (`glint check` of the Cornell box), seconds.
const START_SECONDS: f64 = 0.002;
/// Mesh load and BVH build per triangle: `glint check` of the 871,306-triangle dragon (1.47 s)
/// less a small scene's, seconds.
const SECONDS_PER_TRIANGLE: f64 = 1.7e-6;
/// Allocating and scanning a part's film, per pixel: a 1-pixel part of the 512² Cornell box
/// (26 ms, when every part allocated the whole image's film) less its `glint check` (2 ms).
const FILM_SECONDS_PER_PIXEL: f64 = 90e-9;
/// One pixel sample of the Cornell box, seconds (four 512 × 128 bands at 4 spp, 1.27 s).
const SAMPLE_SECONDS: f64 = 1.2e-6;
/// Encoding and writing one pixel of a part, seconds (taken equal to reading it).
const IO_SECONDS_PER_PIXEL: f64 = 150e-9;
/// Reading and adding one pixel of a part: each extra 512² part adds 40 ms to a merge, seconds.
const MERGE_SECONDS_PER_PIXEL: f64 = 150e-9;
/// The slowest of the Cornell box's four tile bands against their mean (0.45 s / 0.34 s).
const TILE_IMBALANCE: f64 = 1.3;

#[cfg(test)]
mod tests {
    use super::*;

    fn area(c: &Crop) -> u64 {
        (c.x1 - c.x0) as u64 * (c.y1 - c.y0) as u64
    }

    #[test]
    fn tile_splits_cover_the_image_once_on_the_tile_grid_with_even_areas() {
        for (width, height, n) in [
            (512, 512, 4),
            (512, 512, 7),
            (100, 37, 3),
            (100, 37, 21),
            (37, 100, 5),
            (16, 16, 1),
            (1920, 1080, 50),
        ] {
            let crops = split_tiles(width, height, n).unwrap();
            assert_eq!(crops.len(), n as usize);
            let mut covered = vec![0u8; (width * height) as usize];
            for c in &crops {
                for v in [c.x0, c.y0] {
                    assert_eq!(v % TILE_SIZE, 0, "{c:?}");
                }
                assert!(c.x1 == width || c.x1 % TILE_SIZE == 0);
                assert!(c.y1 == height || c.y1 % TILE_SIZE == 0);
                for y in c.y0..c.y1 {
                    for x in c.x0..c.x1 {
                        covered[(y * width + x) as usize] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|&c| c == 1), "{width}x{height}/{n}");
            // no crop is more than one tile row and column off the mean
            let mean = (width * height) as f64 / n as f64;
            let largest = crops.iter().map(area).max().unwrap() as f64;
            let slack = (TILE_SIZE * (width + height)) as f64 + (TILE_SIZE * TILE_SIZE) as f64;
            assert!(
                largest <= mean + slack,
                "{width}x{height}/{n}: {largest} vs {mean}"
            );
        }
        assert!(split_tiles(32, 32, 5).unwrap_err().contains("1 to 4 parts"));
        assert!(split_tiles(32, 32, 0).is_err());
    }

    #[test]
    fn sample_splits_are_contiguous_and_differ_by_at_most_one() {
        let ranges = split_samples(10, 4).unwrap();
        assert_eq!(ranges, vec![(0, 2), (2, 5), (5, 7), (7, 10)]);
        assert_eq!(split_samples(3, 3).unwrap(), vec![(0, 1), (1, 2), (2, 3)]);
        assert!(split_samples(3, 4).unwrap_err().contains("1 to 3 parts"));
    }

    #[test]
    fn auto_prefers_samples_while_parts_keep_many_samples_and_tiles_otherwise() {
        let model = CostModel::measured(0);
        // 4K at 1,024 spp over 8 machines: 128 samples a part, samples win
        assert_eq!(model.choose(3840, 2160, 1024, 8), Ok(SplitBy::Samples));
        // 64 parts of 16 spp: each part would ship a whole image for 1 sample per pixel
        assert_eq!(model.choose(512, 512, 16, 16), Ok(SplitBy::Tiles));
        // only one kind is possible
        assert_eq!(model.choose(16, 16, 64, 8), Ok(SplitBy::Samples));
        assert_eq!(model.choose(512, 512, 4, 8), Ok(SplitBy::Tiles));
        assert!(model.choose(16, 16, 4, 8).is_err());
        // the rule of the documentation, checked against the estimates it came from
        for (spp, n) in [(64, 2), (64, 8), (1024, 64), (16, 4), (256, 16)] {
            let m = &model;
            let samples_win = (m.imbalance - 1.0) * m.sample_seconds * spp as f64 / n as f64
                >= (m.film_seconds_per_pixel + m.io_seconds_per_pixel) * (1.0 - 1.0 / n as f64)
                    + m.merge_seconds_per_pixel * (n as f64 - 1.0);
            let expected = if samples_win {
                SplitBy::Samples
            } else {
                SplitBy::Tiles
            };
            assert_eq!(model.choose(1024, 1024, spp, n), Ok(expected), "{spp}/{n}");
        }
    }

    #[test]
    fn the_fixed_cost_counts_triangles_and_a_crop_pays_only_its_own_film() {
        let dragon = CostModel::measured(871_306);
        // 2 ms to start and parse, 1.7 µs a triangle to load and build: 1.483 s
        assert!((dragon.fixed_seconds - (0.002 + 1.7e-6 * 871_306.0)).abs() < 1e-9);
        assert!((dragon.fixed_seconds - 1.483).abs() < 1e-3);
        let few = dragon.fixed_share(512, 512, 64, 2, SplitBy::Tiles);
        let many = dragon.fixed_share(512, 512, 64, 256, SplitBy::Tiles);
        assert!(few < 0.2 && many > 0.5, "{few} {many}");
        // by hand: film and io 240 ns a part pixel, 10,000 pixels a tile part of a 1000² image
        let cornell = CostModel::measured(0);
        let (tiles, _) = cornell.estimate(1000, 1000, 1, 100, SplitBy::Tiles);
        let (samples, _) = cornell.estimate(1000, 1000, 100, 100, SplitBy::Samples);
        let by_hand_tiles = 0.002 + 240e-9 * 10_000.0 + 1.3 * 1.2e-6 * 10_000.0;
        let by_hand_samples = 0.002 + 240e-9 * 1e6 + 1.2e-6 * 1e6;
        assert!((tiles - by_hand_tiles).abs() < 1e-9, "{tiles}");
        assert!((samples - by_hand_samples).abs() < 1e-9, "{samples}");
    }

    /// A model with round numbers: 1 s fixed, 1 µs a sample, no film, io or imbalance, and
    /// `merge` seconds a merged pixel.
    fn round(merge: f64) -> CostModel {
        CostModel {
            fixed_seconds: 1.0,
            film_seconds_per_pixel: 0.0,
            sample_seconds: 1e-6,
            io_seconds_per_pixel: 0.0,
            merge_seconds_per_pixel: merge,
            imbalance: 1.0,
        }
    }

    #[test]
    fn auto_keeps_the_parts_asked_for_while_they_amortise_the_fixed_cost() {
        // 1000² at 100 spp is 100 s of samples; 10 parts by samples take 1 + 10 s each
        let d = round(0.0).plan(1000, 1000, 100, 10, SplitBy::Auto).unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Samples, 10, 10));
        assert!((d.job_seconds - 11.0).abs() < 1e-9 && (d.fixed_share - 1.0 / 11.0).abs() < 1e-9);
        assert!(
            d.reason.starts_with("samples: each part keeps 10 samples"),
            "{}",
            d.reason
        );
        assert!(
            d.reason
                .ends_with("the fixed cost (1.000 s) is 9% of a part"),
            "{}",
            d.reason
        );
        // 100 parts: 1 + 1 s, exactly the largest share allowed
        let d = round(0.0)
            .plan(1000, 1000, 100, 100, SplitBy::Auto)
            .unwrap();
        assert_eq!((d.pieces, d.jobs), (100, 100));
        assert!((d.fixed_share - 0.5).abs() < 1e-9);
    }

    #[test]
    fn auto_plans_fewer_sample_parts_when_parts_are_too_small() {
        // 1000² at 16 spp is 16 s of samples; 64 parts must be tiles (64 > spp) of 1 + 0.25 s,
        // 80% fixed. Below 64, the fixed share 1 / (1 + 16/n) is at most 50% from n = 16 down,
        // where samples tie with tiles (no imbalance, no merge cost) and win.
        let d = round(0.0).plan(1000, 1000, 16, 64, SplitBy::Auto).unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Samples, 16, 16));
        assert!((d.job_seconds - 2.0).abs() < 1e-9);
        assert_eq!(
            d.reason,
            "64 parts would spend 80% of their time on the fixed cost (1.000 s: start, parse, \
             mesh load and BVH build); 16 parts by samples keep it at 50% (at most 50%)"
        );
    }

    #[test]
    fn auto_groups_tile_pieces_into_fewer_processes_when_parts_are_too_small() {
        // merging costs 1 µs a pixel: a samples split of n parts merges n seconds, tiles 1 s, so
        // tiles win from n = 2; at most 50% fixed from n = 16 down as above
        let d = round(1e-6).plan(1000, 1000, 16, 64, SplitBy::Auto).unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Tiles, 64, 16));
        assert!((d.job_seconds - 2.0).abs() < 1e-9 && (d.merge_seconds - 1.0).abs() < 1e-9);
        assert!(
            d.reason
                .contains("16 processes, each with 4 tile pieces taken across the image, keep"),
            "{}",
            d.reason
        );
        let d = round(1e-6).plan(1000, 1000, 16, 66, SplitBy::Auto).unwrap();
        assert!(
            d.reason.contains("each with 4 or 5 tile pieces"),
            "{}",
            d.reason
        );
        // process 1 of 16 renders pieces 1, 17, 33, 49: one from each quarter of the frame
        assert_eq!(
            pieces_of_job(1, 16, 64).collect::<Vec<_>>(),
            [1, 17, 33, 49]
        );
        let all: u32 = (0..16)
            .map(|j| pieces_of_job(j, 16, 66).count() as u32)
            .sum();
        assert_eq!(all, 66);
        // a render cheaper than one fixed cost is one process
        let d = round(0.0).plan(16, 16, 1, 1, SplitBy::Auto).unwrap();
        assert_eq!((d.pieces, d.jobs), (1, 1));
        let d = round(0.0).plan(32, 32, 1, 4, SplitBy::Auto).unwrap();
        assert_eq!((d.pieces, d.jobs), (1, 1), "{}", d.reason);
    }

    #[test]
    fn explicit_splits_are_kept_and_the_measured_model_reduces_the_dragon_only() {
        let dragon = CostModel::measured(871_306);
        let d = dragon.plan(512, 512, 16, 64, SplitBy::Tiles).unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Tiles, 64, 64));
        assert_eq!(d.reason, "tiles as asked, one process per part");
        assert!(d.fixed_share > MAX_FIXED_SHARE);
        // auto: 64 dragon parts at 512² × 16 spp are mostly fixed cost. By hand, with F = 1.483 s
        // and 5.03 s of samples (1.2 µs × 512² × 16): a samples part of n is F + 0.063 s of film
        // and io + 5.03/n s, at most half fixed only from n = 3 (1.483 / 3.223 = 46%; n = 4 gives
        // 53%); tiles would be 1.3× slower per sample, and lose at n = 3 (3.72 s against 3.34 s)
        let d = dragon.plan(512, 512, 16, 64, SplitBy::Auto).unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Samples, 3, 3), "{d:?}");
        assert!((d.job_seconds - 3.223).abs() < 2e-3, "{}", d.job_seconds);
        // while the Cornell box in 4K at 1,024 spp over 8 machines stays as asked
        let d = CostModel::measured(0)
            .plan(3840, 2160, 1024, 8, SplitBy::Auto)
            .unwrap();
        assert_eq!((d.by, d.pieces, d.jobs), (SplitBy::Samples, 8, 8));
    }
}
