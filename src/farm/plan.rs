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
/// A part of `P` pixels and `s` samples per pixel takes
///
/// ```text
/// part  = fixed + film·W·H + sample·P·s + io·P        fixed: process start, parse, mesh load, BVH
/// merge = merge·ΣP  (on one machine, over all parts)  film: the whole-image film every render allocates
/// ```
///
/// With one machine per part the job takes the slowest part plus the merge. A tiles split has
/// `P = W·H/N`, `s = S`, and its slowest crop is `imbalance` times the mean (pixels differ in
/// cost); a samples split has `P = W·H`, `s = S/N` and no imbalance, but N whole images to write
/// and merge:
///
/// ```text
/// tiles   = fixed + film·W·H + imbalance·sample·W·H·S/N + io·W·H/N + merge·W·H
/// samples = fixed + film·W·H +           sample·W·H·S/N + io·W·H   + merge·W·H·N
/// ```
///
/// `fixed` and `film` are the same on both sides: they decide how many parts are worth having
/// (see [`CostModel::fixed_share`]), not how to split. Samples win when the samples each part
/// keeps pay for its extra image: `(imbalance − 1)·sample·S/N ≥ io·(1 − 1/N) + merge·(N − 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// Fixed seconds of a part: process start, parse, mesh load and BVH build.
    pub fixed_seconds: f64,
    /// Seconds per pixel of the whole image that every part pays (allocating its film).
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

impl CostModel {
    /// The model with the constants measured on the reference machine, and `fixed_seconds` for a
    /// scene whose geometry and acceleration structures take `geometry_bytes` (as
    /// [`crate::scene::SceneBuilder::memory_estimate`] estimates them before building): process
    /// start and parse, plus mesh load and BVH build in proportion to those bytes.
    pub fn measured(geometry_bytes: u64) -> Self {
        CostModel {
            fixed_seconds: FIXED_SECONDS + FIXED_SECONDS_PER_GEOMETRY_BYTE * geometry_bytes as f64,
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
        let common = self.fixed_seconds + self.film_seconds_per_pixel * image;
        match by {
            SplitBy::Samples => (
                common + work + self.io_seconds_per_pixel * image,
                self.merge_seconds_per_pixel * image * n,
            ),
            _ => (
                common + self.imbalance * work + self.io_seconds_per_pixel * image / n,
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
            (true, true) => {
                let total = |by| {
                    let (part, merge) = self.estimate(width, height, spp, n, by);
                    part + merge
                };
                Ok(if total(SplitBy::Samples) <= total(SplitBy::Tiles) {
                    SplitBy::Samples
                } else {
                    SplitBy::Tiles
                })
            }
        }
    }

    /// The share of a part's estimated time that goes to its fixed cost.
    pub fn fixed_share(&self, width: u32, height: u32, spp: u32, n: u32, by: SplitBy) -> f64 {
        let (part, _) = self.estimate(width, height, spp, n, by);
        self.fixed_seconds / part.max(1e-12)
    }
}

// Constants of `CostModel::measured`, from BENCHMARKS.md "Farm: fixed cost of a part" (medians on
// the 2-core Xeon, one thread, with other work on the machine).

/// Process start and scene parse of a small scene (`glint check` of the Cornell box), seconds.
const FIXED_SECONDS: f64 = 0.002;
/// Mesh load and BVH build per byte of estimated geometry: `glint check` of the 871k-triangle
/// dragon (1.47 s, 71.5 MB estimated), seconds.
const FIXED_SECONDS_PER_GEOMETRY_BYTE: f64 = 2.0e-8;
/// Allocating the whole image's film and starting the render, per pixel: a 1-pixel part of the
/// 512² Cornell box (26 ms) less its `glint check` (2 ms), seconds.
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
                >= m.io_seconds_per_pixel * (1.0 - 1.0 / n as f64)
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
    fn the_fixed_cost_share_grows_with_the_number_of_parts() {
        let model = CostModel::measured(71_500_000); // the dragon
        let few = model.fixed_share(512, 512, 64, 2, SplitBy::Tiles);
        let many = model.fixed_share(512, 512, 64, 256, SplitBy::Tiles);
        assert!(few < 0.2 && many > 0.5, "{few} {many}");
    }
}
