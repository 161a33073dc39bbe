//! Rendering on a farm, without a farm engine: parts, their coverage, merging and plans.
//!
//! A farm splits one render into *parts*, each a crop window `[x0, x1) × [y0, y1)` of the image
//! and a range `[a, b)` of every pixel's samples, rendered anywhere and merged into the exact
//! bytes of a one-machine render. That works because every sample depends only on (seed, pixel,
//! sample index) and the [`crate::film`] sums are exact integers: a merge is integer additions,
//! in any order.
//!
//! - [`part`] owns the `.glpart` file: what a part covers, which render it belongs to, and its
//!   exact sums (little-endian, CRC-checked, written atomically), read as a stream.
//! - [`coverage`] decides whether parts overlap and what a set of parts leaves uncovered.
//! - [`plan`] splits a render into part jobs: by tiles, by samples, or by a cost model.
//!
//! Engines (Dask, Slurm) live outside the renderer: they run `glint render … -o NAME.glpart` and
//! `glint merge`, following the plan `glint plan` prints (see `docs/farm.md`).

pub mod coverage;
pub mod part;
pub mod plan;
