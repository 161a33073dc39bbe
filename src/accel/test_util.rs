//! Seeded randomness and geometry generators shared by the acceleration tests.

use super::Aabb;
use crate::geometry::TriangleMesh;
use crate::math::{Ray, Vec3};

/// SplitMix64: tiny, fast, good enough to make reproducible test geometry.
pub(crate) struct TestRng(u64);

impl TestRng {
    pub fn new(seed: u64) -> Self {
        TestRng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    pub fn point_in(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(
            self.range(lo.x, hi.x),
            self.range(lo.y, hi.y),
            self.range(lo.z, hi.z),
        )
    }
}

/// `count` random triangles with vertices near random centres inside `[-1, 1]³`, sizes up to `size`.
pub(crate) fn triangle_soup(rng: &mut TestRng, count: usize, size: f32) -> TriangleMesh {
    let mut positions = Vec::with_capacity(3 * count);
    for _ in 0..count {
        let centre = rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0));
        for _ in 0..3 {
            positions.push(centre + rng.point_in(Vec3::splat(-size), Vec3::splat(size)));
        }
    }
    let triangles = (0..count as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    }
}

/// A grid of `n × n` quads (two triangles each) over `[offset, offset + n]²` with heights from
/// `height(i, j)`; neighbouring triangles share vertices by index.
pub(crate) fn grid_mesh(n: u32, offset: f32, height: impl Fn(u32, u32) -> f32) -> TriangleMesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Vec3::new(
                offset + i as f32,
                offset + j as f32,
                height(i, j),
            ));
        }
    }
    let mut triangles = Vec::new();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            // alternate the diagonal so both orientations of shared edges occur
            if (i + j) % 2 == 0 {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            } else {
                triangles.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
                triangles.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    }
}

/// A random ray from a point in `[-2, 2]³` in a random direction, scaled by a random length so
/// directions are not unit.
pub(crate) fn random_ray(rng: &mut TestRng) -> Ray {
    let origin = rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0));
    let target = rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0));
    Ray::new(origin, (target - origin) * rng.range(0.25, 4.0))
}

/// Random boxes in [-4, 4]³, some flat (like quads) and some tiny.
pub(crate) fn random_boxes(rng: &mut TestRng, count: usize) -> Vec<Aabb> {
    (0..count)
        .map(|i| {
            let c = rng.point_in(Vec3::splat(-4.0), Vec3::splat(4.0));
            let mut h = rng.point_in(Vec3::splat(0.01), Vec3::splat(0.8));
            if i % 5 == 0 {
                h[i % 3] = 0.0;
            }
            Aabb::new(c - h, c + h)
        })
        .collect()
}
