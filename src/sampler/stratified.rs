//! Jittered stratification: one jittered point per stratum, strata shuffled per dimension.

use super::hash::{combine, permute, unit_float, ONE_MINUS_EPSILON};
use glam::Vec2;

/// A grid of `columns × rows` strata over the unit square, with at least as many cells as points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct StrataGrid {
    /// Cells along x.
    pub columns: u32,
    /// Cells along y.
    pub rows: u32,
}

impl StrataGrid {
    /// The grid for `count` points: the exact factorisation `a × b = count` closest to square if
    /// its sides differ by at most a factor 2 (64 → 8 × 8, 32 → 4 × 8, 12 → 3 × 4), otherwise
    /// `⌊√count⌋ × ⌈count/⌊√count⌋⌉` cells with a few left empty (7 → 2 × 4, 11 → 3 × 4). Which
    /// cells stay empty is random per pixel and dimension, so every point is still uniform.
    pub(crate) fn for_count(count: u32) -> Self {
        let count = count.max(1);
        let root = count.isqrt();
        let mut columns = root;
        while columns > 1 && count % columns != 0 {
            columns -= 1;
        }
        if count / columns <= 2 * columns {
            return StrataGrid {
                columns,
                rows: count / columns,
            };
        }
        StrataGrid {
            columns: root,
            rows: count.div_ceil(root),
        }
    }

    /// Number of cells.
    #[inline]
    pub(crate) fn cells(&self) -> u32 {
        self.columns * self.rows
    }
}

/// A jittered value in stratum `stratum` of `strata`, jitter from `bits`.
#[inline]
fn jittered(stratum: u32, strata: u32, bits: u32) -> f32 {
    ((stratum as f32 + unit_float(bits)) / strata as f32).min(ONE_MINUS_EPSILON)
}

/// Point `index` of a stratified 1-D set of `strata` points keyed by `key` (pixel and dimension).
/// Indices beyond `strata` start a new, independently shuffled pass.
#[inline]
pub(crate) fn stratified_1d(index: u32, strata: u32, key: u64) -> f32 {
    let strata = strata.max(1);
    let pass_key = combine(key, (index / strata) as u64);
    let slot = index % strata;
    let stratum = permute(slot, strata, pass_key as u32);
    let jitter_bits = (combine(pass_key, slot as u64) >> 32) as u32;
    jittered(stratum, strata, jitter_bits)
}

/// Point `index` of a jittered 2-D grid keyed by `key`: each index of one pass gets its own cell,
/// in an order shuffled per key and pass.
#[inline]
pub(crate) fn stratified_2d(index: u32, grid: StrataGrid, key: u64) -> Vec2 {
    let cells = grid.cells();
    let pass_key = combine(key, (index / cells) as u64);
    let slot = index % cells;
    let cell = permute(slot, cells, pass_key as u32);
    let jitter = combine(pass_key, slot as u64);
    Vec2::new(
        jittered(cell % grid.columns, grid.columns, jitter as u32),
        jittered(cell / grid.columns, grid.rows, (jitter >> 32) as u32),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_near_square_and_large_enough() {
        let cases = [
            (1, 1, 1),
            (2, 1, 2),
            (3, 1, 3),
            (4, 2, 2),
            (7, 2, 4),
            (8, 2, 4),
            (11, 3, 4),
            (12, 3, 4),
            (16, 4, 4),
            (32, 4, 8),
            (64, 8, 8),
            (100, 10, 10),
        ];
        for (count, columns, rows) in cases {
            assert_eq!(
                StrataGrid::for_count(count),
                StrataGrid { columns, rows },
                "{count}"
            );
        }
        for count in 1..300 {
            let grid = StrataGrid::for_count(count);
            assert!(grid.cells() >= count);
            assert!(grid.rows <= 3 * grid.columns, "{count}: {grid:?}");
        }
    }

    #[test]
    fn each_cell_of_a_full_grid_gets_one_point() {
        for count in [4u32, 8, 12, 64] {
            let grid = StrataGrid::for_count(count);
            let mut hits = vec![0u32; grid.cells() as usize];
            for i in 0..count {
                let p = stratified_2d(i, grid, 42);
                let cell = (p.y * grid.rows as f32) as u32 * grid.columns
                    + (p.x * grid.columns as f32) as u32;
                hits[cell as usize] += 1;
            }
            assert!(hits.iter().all(|&h| h == 1), "{count}: {hits:?}");
        }
    }

    #[test]
    fn each_1d_stratum_gets_one_point_per_pass() {
        let strata = 10u32;
        for pass in 0..3 {
            let mut hits = [0u32; 10];
            for i in pass * strata..(pass + 1) * strata {
                let v = stratified_1d(i, strata, 7);
                assert!((0.0..1.0).contains(&v));
                hits[(v * strata as f32) as usize] += 1;
            }
            assert_eq!(hits, [1; 10]);
        }
    }
}
