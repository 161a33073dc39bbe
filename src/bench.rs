//! The library side of `glint bench`: a fixed, documented ray set traced against one mesh, timed,
//! and written out in raw formats so another tracer (Embree, through `scripts/embree_bench.py`) can
//! trace exactly the same rays against exactly the same triangles and compare answers.
//!
//! ```text
//! glint bench MESH [--rays N] [--kind coherent|incoherent] [--threads T] [--dump-rays FILE] [--dump-hits FILE]
//! ```
//!
//! What is timed: [`MeshAccel::build`] (median of [`BUILD_REPETITIONS`] builds), then closest-hit
//! ([`MeshAccel::intersect`]) and any-hit ([`MeshAccel::occluded`]) over the whole ray set, each the
//! median of [`TRACE_REPETITIONS`] passes, all inside a rayon pool of the requested size that splits
//! the rays into chunks of [`CHUNK`] consecutive rays. Every ray has `t_max = ∞`. Ray generation and
//! writing files are not timed. The same passes are timed again with each chunk traced as one
//! stream ([`MeshAccel::intersect_stream`], [`MeshAccel::occluded_stream`]: interleaved walks of
//! several rays), reported as the `stream_*` figures; both ways give every ray the same hit (the
//! benchmark checks it).

use crate::accel::{Aabb, MeshAccel, TriangleHit};
use crate::geometry::TriangleMesh;
use crate::math::{Ray, Vec3};
use rayon::prelude::*;
use serde::Serialize;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::Path;
use std::time::Instant;

/// Rays traced when the caller does not say: one per pixel of a 1024 × 1024 image.
pub const DEFAULT_RAYS: usize = 1024 * 1024;
/// Builds timed; the median is reported.
pub const BUILD_REPETITIONS: usize = 3;
/// Passes over the ray set for each query; the median is reported.
pub const TRACE_REPETITIONS: usize = 3;
/// Consecutive rays per parallel work item (a row of the 1024-wide coherent image).
pub const CHUNK: usize = 1024;

/// Which ray set to trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RayKind {
    /// Primary rays of a pinhole camera, in scanline order (see [`generate_rays`]).
    Coherent,
    /// Rays between random points of the bounding sphere and the box (see [`generate_rays`]).
    Incoherent,
}

/// Settings of one benchmark run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchOptions {
    /// Number of rays (default [`DEFAULT_RAYS`]).
    pub rays: Option<usize>,
    /// The ray set.
    pub kind: RayKind,
    /// Worker threads (default: one per core, rayon's default).
    pub threads: Option<usize>,
    /// Seed of the incoherent ray set.
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            rays: None,
            kind: RayKind::Coherent,
            threads: None,
            seed: 1,
        }
    }
}

/// What `glint bench` prints, as one JSON object.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Median wall time of one build, seconds.
    pub build_seconds: f64,
    /// Rays traced per pass.
    pub rays: usize,
    /// Closest-hit throughput, millions of rays per second (median pass).
    pub closest_hit_mrays_per_second: f64,
    /// Any-hit throughput, millions of rays per second (median pass).
    pub any_hit_mrays_per_second: f64,
    /// Worker threads used for building and tracing.
    pub threads: usize,
    /// The ray set.
    pub kind: RayKind,
    /// Fraction of rays that hit the mesh.
    pub hit_fraction: f64,
    /// Bytes of the acceleration structure (nodes and triangle packs).
    pub bvh_bytes: usize,
    /// Node tests per ray the surface-area heuristic expects of the tree
    /// ([`MeshAccel::expected_tests`]): a measure of build quality that does not drift.
    pub expected_node_tests: f64,
    /// Triangle-pack tests per ray it expects.
    pub expected_pack_tests: f64,
    /// Seed of the ray set.
    pub seed: u64,
    /// Which traversal kernels ran: `"avx2"` or `"portable"`.
    pub kernels: &'static str,
    /// Closest-hit throughput per CPU-second of the process times `threads` (Linux only): steadier
    /// than wall time on a machine shared with other work.
    pub closest_hit_cpu_mrays_per_second: Option<f64>,
    /// Any-hit throughput measured the same way.
    pub any_hit_cpu_mrays_per_second: Option<f64>,
    /// Closest-hit throughput with each chunk of rays traced as one stream
    /// ([`MeshAccel::intersect_stream`]), millions of rays per second (median pass).
    pub stream_closest_hit_mrays_per_second: f64,
    /// Any-hit throughput with each chunk traced as one stream ([`MeshAccel::occluded_stream`]).
    pub stream_any_hit_mrays_per_second: f64,
    /// [`BenchReport::stream_closest_hit_mrays_per_second`] per CPU-second, as
    /// [`BenchReport::closest_hit_cpu_mrays_per_second`].
    pub stream_closest_hit_cpu_mrays_per_second: Option<f64>,
    /// [`BenchReport::stream_any_hit_mrays_per_second`] per CPU-second.
    pub stream_any_hit_cpu_mrays_per_second: Option<f64>,
}

/// CPU time consumed so far by all threads of this process, from `/proc/self/task/*/schedstat`
/// (nanoseconds on CPU, which the kernel brings up to date at scheduler ticks, so a running thread's
/// figure lags by at most a tick: a few milliseconds against passes of 0.1–1 s); `None` where that
/// file does not exist.
fn process_cpu_seconds() -> Option<f64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

/// A benchmark's report together with the rays traced and their closest hits (for `--dump-*`).
#[derive(Clone, Debug)]
pub struct BenchOutcome {
    /// The timings.
    pub report: BenchReport,
    /// The rays, in the order traced and written.
    pub rays: Vec<Ray>,
    /// The closest hit of each ray.
    pub hits: Vec<Option<TriangleHit>>,
}

/// SplitMix64, so the ray set depends on the seed alone (no platform RNG, no entropy).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 24 random bits.
    fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / 16_777_216.0)
    }
}

/// The benchmark's ray set for a mesh with bounding box `bounds`; directions are unit length.
///
/// Let `c` be the box centre and `r` half its diagonal (the bounding sphere's radius; 1 if the box is
/// a point or empty).
///
/// * [`RayKind::Coherent`]: a pinhole camera at `c + (0, 0, 2.5·r)` looking down −z at `c`, +y up,
///   with a square image of `side × side` pixels whose half-width subtends `tan = 0.5` (a field of view
///   of 2·atan(0.5) ≈ 53.13°, so the bounding sphere spans 80 % of the frame). Pixel `(i, j)`, row `j`
///   counted from the top, gets the ray through its centre: direction
///   `normalize(((2(i + ½)/side − 1)·0.5, (1 − 2(j + ½)/side)·0.5, −1))`. The rays are in scanline
///   order; `side` is 1024 by default, `⌈√count⌉` for a given count, of which the first `count` rays
///   are kept.
/// * [`RayKind::Incoherent`]: ray `k` starts at `c + r·s` for a uniformly random unit vector `s`
///   (`z = 1 − 2ξ₁`, `φ = 2πξ₂`) and aims at `min + (max − min)·(ξ₃, ξ₄, ξ₅)`, a uniformly random point
///   of the box; the ξ come from SplitMix64 seeded with `seed`, five per ray in that order, each the top
///   24 bits of one output scaled to `[0, 1)`.
pub fn generate_rays(bounds: Aabb, kind: RayKind, count: Option<usize>, seed: u64) -> Vec<Ray> {
    let count = count.unwrap_or(DEFAULT_RAYS);
    let (centre, radius) = if bounds.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        let r = 0.5 * bounds.extent().length();
        (bounds.centroid(), if r > 0.0 { r } else { 1.0 })
    };
    match kind {
        RayKind::Coherent => {
            let side = if count == DEFAULT_RAYS {
                1024
            } else {
                (count as f64).sqrt().ceil() as usize
            };
            let eye = centre + Vec3::new(0.0, 0.0, 2.5 * radius);
            (0..count)
                .map(|k| {
                    let (i, j) = ((k % side) as f32, (k / side) as f32);
                    let x = (2.0 * (i + 0.5) / side as f32 - 1.0) * 0.5;
                    let y = (1.0 - 2.0 * (j + 0.5) / side as f32) * 0.5;
                    Ray::new(eye, Vec3::new(x, y, -1.0).normalize())
                })
                .collect()
        }
        RayKind::Incoherent => {
            let mut rng = SplitMix64(seed);
            let extent = if bounds.is_empty() {
                Vec3::ZERO
            } else {
                bounds.extent()
            };
            let lower = if bounds.is_empty() {
                centre
            } else {
                bounds.min
            };
            (0..count)
                .map(|_| {
                    let z = 1.0 - 2.0 * rng.next_f32();
                    let phi = std::f32::consts::TAU * rng.next_f32();
                    let ring = (1.0 - z * z).max(0.0).sqrt();
                    let origin = centre + radius * Vec3::new(ring * phi.cos(), ring * phi.sin(), z);
                    let target =
                        lower + extent * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                    let direction = (target - origin).try_normalize().unwrap_or(Vec3::Z);
                    Ray::new(origin, direction)
                })
                .collect()
        }
    }
}

fn median(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

/// Closest hits of `rays` against `accel`, in parallel chunks on the current rayon pool.
pub fn trace_closest(accel: &MeshAccel, rays: &[Ray], hits: &mut [Option<TriangleHit>]) {
    rays.par_chunks(CHUNK)
        .zip(hits.par_chunks_mut(CHUNK))
        .for_each(|(rays, hits)| {
            for (ray, hit) in rays.iter().zip(hits) {
                *hit = accel.intersect(ray, f32::INFINITY);
            }
        });
}

/// [`trace_closest`] with each chunk traced as one stream ([`MeshAccel::intersect_stream`]).
pub fn trace_closest_stream(accel: &MeshAccel, rays: &[Ray], hits: &mut [Option<TriangleHit>]) {
    rays.par_chunks(CHUNK)
        .zip(hits.par_chunks_mut(CHUNK))
        .for_each(|(rays, hits)| accel.intersect_stream(rays, f32::INFINITY, hits));
}

/// [`trace_occluded`] with each chunk traced as one stream ([`MeshAccel::occluded_stream`]).
pub fn trace_occluded_stream(accel: &MeshAccel, rays: &[Ray], occluded: &mut [bool]) {
    rays.par_chunks(CHUNK)
        .zip(occluded.par_chunks_mut(CHUNK))
        .for_each(|(rays, out)| accel.occluded_stream(rays, f32::INFINITY, out));
}

/// Occlusion of `rays` against `accel`, in parallel chunks on the current rayon pool.
pub fn trace_occluded(accel: &MeshAccel, rays: &[Ray], occluded: &mut [bool]) {
    rays.par_chunks(CHUNK)
        .zip(occluded.par_chunks_mut(CHUNK))
        .for_each(|(rays, out)| {
            for (ray, o) in rays.iter().zip(out) {
                *o = accel.occluded(ray, f32::INFINITY);
            }
        });
}

/// Builds and traces as documented at the top of this module; see [`run_detailed`] for the rays and
/// hits as well.
pub fn run(mesh: &TriangleMesh, options: &BenchOptions) -> BenchReport {
    run_detailed(mesh, options).report
}

/// [`run`], also returning the rays and their closest hits.
pub fn run_detailed(mesh: &TriangleMesh, options: &BenchOptions) -> BenchOutcome {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = options.threads {
        builder = builder.num_threads(threads.max(1));
    }
    let pool = builder.build().expect("the benchmark's thread pool");
    pool.install(|| {
        let mut accel = None;
        let build_times: Vec<f64> = (0..BUILD_REPETITIONS)
            .map(|_| {
                drop(accel.take());
                let start = Instant::now();
                accel = Some(MeshAccel::build(mesh));
                start.elapsed().as_secs_f64()
            })
            .collect();
        let accel = accel.expect("built at least once");
        let rays = generate_rays(accel.bounds(), options.kind, options.rays, options.seed);
        let mut hits = vec![None; rays.len()];
        let mut occluded = vec![false; rays.len()];
        // Median wall seconds and median CPU seconds of the passes.
        let time = |f: &mut dyn FnMut()| {
            let (mut wall, mut cpu) = (Vec::new(), Vec::new());
            for _ in 0..TRACE_REPETITIONS {
                let (start, cpu_start) = (Instant::now(), process_cpu_seconds());
                f();
                wall.push(start.elapsed().as_secs_f64());
                if let (Some(a), Some(b)) = (cpu_start, process_cpu_seconds()) {
                    cpu.push(b - a);
                }
            }
            let cpu = (cpu.len() == TRACE_REPETITIONS).then(|| median(cpu));
            (median(wall), cpu)
        };
        let (closest_seconds, closest_cpu) = time(&mut || trace_closest(&accel, &rays, &mut hits));
        let (any_seconds, any_cpu) = time(&mut || trace_occluded(&accel, &rays, &mut occluded));
        let mut stream_hits = vec![None; rays.len()];
        let mut stream_occluded = vec![false; rays.len()];
        let (stream_closest_seconds, stream_closest_cpu) =
            time(&mut || trace_closest_stream(&accel, &rays, &mut stream_hits));
        let (stream_any_seconds, stream_any_cpu) =
            time(&mut || trace_occluded_stream(&accel, &rays, &mut stream_occluded));
        // The streams are a faster way to the same answers, not an approximation: say so loudly
        // if they ever are not.
        assert!(
            stream_hits == hits && stream_occluded == occluded,
            "the stream traversal disagrees with single rays"
        );
        let threads = rayon::current_num_threads();
        let hit_count = hits.iter().filter(|h| h.is_some()).count();
        debug_assert_eq!(hit_count, occluded.iter().filter(|&&o| o).count());
        let mrays = |seconds: f64| rays.len() as f64 / seconds.max(1e-12) * 1e-6;
        let expected = accel.expected_tests();
        let report = BenchReport {
            triangles: mesh.triangles.len(),
            build_seconds: median(build_times),
            rays: rays.len(),
            closest_hit_mrays_per_second: mrays(closest_seconds),
            any_hit_mrays_per_second: mrays(any_seconds),
            threads,
            kind: options.kind,
            hit_fraction: hit_count as f64 / rays.len().max(1) as f64,
            bvh_bytes: accel.memory_bytes(),
            expected_node_tests: expected.node_tests,
            expected_pack_tests: expected.pack_tests,
            seed: options.seed,
            kernels: accel.kernels(),
            closest_hit_cpu_mrays_per_second: closest_cpu.map(|c| mrays(c) * threads as f64),
            any_hit_cpu_mrays_per_second: any_cpu.map(|c| mrays(c) * threads as f64),
            stream_closest_hit_mrays_per_second: mrays(stream_closest_seconds),
            stream_any_hit_mrays_per_second: mrays(stream_any_seconds),
            stream_closest_hit_cpu_mrays_per_second: stream_closest_cpu
                .map(|c| mrays(c) * threads as f64),
            stream_any_hit_cpu_mrays_per_second: stream_any_cpu.map(|c| mrays(c) * threads as f64),
        };
        BenchOutcome { report, rays, hits }
    })
}

/// Writes rays as raw little-endian `f32`: origin x, y, z then direction x, y, z, per ray.
pub fn write_rays(path: impl AsRef<Path>, rays: &[Ray]) -> io::Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    for ray in rays {
        for value in ray
            .origin
            .to_array()
            .into_iter()
            .chain(ray.direction.to_array())
        {
            out.write_all(&value.to_le_bytes())?;
        }
    }
    out.flush()
}

/// Writes closest hits as raw little-endian records: `t` as `f32` then the triangle index as `i32`,
/// per ray; a miss is `t = +∞`, index −1.
pub fn write_hits(path: impl AsRef<Path>, hits: &[Option<TriangleHit>]) -> io::Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    for hit in hits {
        let (t, triangle) = hit.map_or((f32::INFINITY, -1), |h| (h.t, h.triangle as i32));
        out.write_all(&t.to_le_bytes())?;
        out.write_all(&triangle.to_le_bytes())?;
    }
    out.flush()
}

/// Writes a mesh's positions and triangles as raw little endian: `u32` vertex count, `u32` triangle
/// count, `f32` x y z per vertex, `u32` × 3 per triangle (`scripts/embree_bench.py` reads it).
pub fn write_mesh(path: impl AsRef<Path>, mesh: &TriangleMesh) -> io::Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    out.write_all(&(mesh.positions.len() as u32).to_le_bytes())?;
    out.write_all(&(mesh.triangles.len() as u32).to_le_bytes())?;
    for p in &mesh.positions {
        for value in p.to_array() {
            out.write_all(&value.to_le_bytes())?;
        }
    }
    for triangle in &mesh.triangles {
        for index in triangle {
            out.write_all(&index.to_le_bytes())?;
        }
    }
    out.flush()
}

/// Reads the format of [`write_mesh`] (also what `scripts/npm_mesh_to_raw.py` writes).
pub fn read_mesh(path: impl AsRef<Path>) -> io::Result<TriangleMesh> {
    let mut bytes = Vec::new();
    BufReader::new(std::fs::File::open(path)?).read_to_end(&mut bytes)?;
    let word = |k: usize| -> io::Result<[u8; 4]> {
        bytes
            .get(4 * k..4 * k + 4)
            .map(|b| [b[0], b[1], b[2], b[3]])
            .ok_or_else(|| {
                io::Error::new(io::ErrorKind::UnexpectedEof, "raw mesh file is truncated")
            })
    };
    let vertices = u32::from_le_bytes(word(0)?) as usize;
    let triangles = u32::from_le_bytes(word(1)?) as usize;
    if bytes.len() != 4 * (2 + 3 * vertices + 3 * triangles) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            "raw mesh file size does not match its counts",
        ));
    }
    let positions = (0..vertices)
        .map(|v| {
            let f = |a: usize| word(2 + 3 * v + a).map(f32::from_le_bytes);
            Ok(Vec3::new(f(0)?, f(1)?, f(2)?))
        })
        .collect::<io::Result<Vec<_>>>()?;
    let base = 2 + 3 * vertices;
    let triangles = (0..triangles)
        .map(|t| {
            let index = |a: usize| -> io::Result<u32> {
                let i = u32::from_le_bytes(word(base + 3 * t + a)?);
                if (i as usize) < vertices {
                    Ok(i)
                } else {
                    Err(io::Error::new(
                        io::ErrorKind::InvalidData,
                        format!("triangle {t} has vertex index {i} out of range"),
                    ))
                }
            };
            Ok([index(0)?, index(1)?, index(2)?])
        })
        .collect::<io::Result<Vec<_>>>()?;
    Ok(TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb::new(Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0))
    }

    #[test]
    fn coherent_rays_follow_the_documented_camera() {
        let b = unit_box();
        let r = 0.5 * b.extent().length();
        let rays = generate_rays(b, RayKind::Coherent, None, 0);
        assert_eq!(rays.len(), DEFAULT_RAYS);
        let eye = Vec3::new(0.0, 0.0, 2.5 * r);
        assert!(rays.iter().all(|ray| ray.origin == eye));
        // top-left pixel centre: x = (1/1024 − 1)·0.5, y = (1 − 1/1024)·0.5
        let corner =
            Vec3::new((1.0 / 1024.0 - 1.0) * 0.5, (1.0 - 1.0 / 1024.0) * 0.5, -1.0).normalize();
        assert!((rays[0].direction - corner).length() < 1e-6);
        // scanline order: the next ray is one pixel to the right
        let slope = |d: Vec3| d.y / d.z;
        assert!(rays[1].direction.x > rays[0].direction.x);
        assert!((slope(rays[1].direction) - slope(rays[0].direction)).abs() < 1e-6);
        // a requested count uses a ⌈√n⌉-wide image
        let few = generate_rays(b, RayKind::Coherent, Some(10), 0);
        assert_eq!(few.len(), 10);
        assert!(
            (slope(few[4].direction) - slope(few[5].direction)).abs() < 1e-6,
            "side 4: pixels 4 and 5 share row 1"
        );
        assert!((slope(few[3].direction) - slope(few[4].direction)).abs() > 0.1);
    }

    #[test]
    fn incoherent_rays_start_on_the_bounding_sphere_and_aim_into_the_box() {
        let b = unit_box();
        let r = 0.5 * b.extent().length();
        let rays = generate_rays(b, RayKind::Incoherent, Some(2000), 42);
        assert_eq!(
            rays,
            generate_rays(b, RayKind::Incoherent, Some(2000), 42),
            "deterministic"
        );
        assert_ne!(
            rays,
            generate_rays(b, RayKind::Incoherent, Some(2000), 43),
            "seeded"
        );
        for ray in &rays {
            assert!((ray.origin.length() - r).abs() < 1e-4 * r);
            assert!((ray.direction.length() - 1.0).abs() < 1e-5);
            let inv = ray.direction.recip();
            assert!(
                b.hit_distance(ray.origin, inv, f32::INFINITY).is_some(),
                "every ray enters the box"
            );
        }
    }

    #[test]
    fn raw_files_round_trip_and_have_the_documented_layout() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = TriangleMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, 1.0, 0.5)],
            triangles: vec![[0, 1, 2]],
            ..Default::default()
        };
        let mesh_path = dir.path().join("m.raw");
        write_mesh(&mesh_path, &mesh).unwrap();
        let bytes = std::fs::read(&mesh_path).unwrap();
        assert_eq!(bytes.len(), 8 + 36 + 12);
        assert_eq!(&bytes[..8], &[3, 0, 0, 0, 1, 0, 0, 0]);
        assert_eq!(read_mesh(&mesh_path).unwrap(), mesh);

        let rays = [Ray::new(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-1.0, 0.0, 0.0),
        )];
        write_rays(dir.path().join("r.raw"), &rays).unwrap();
        let bytes = std::fs::read(dir.path().join("r.raw")).unwrap();
        let floats: Vec<f32> = bytes
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(floats, [1.0, 2.0, 3.0, -1.0, 0.0, 0.0]);

        let hits = [
            Some(TriangleHit {
                t: 2.5,
                triangle: 7,
                u: 0.1,
                v: 0.2,
            }),
            None,
        ];
        write_hits(dir.path().join("h.raw"), &hits).unwrap();
        let bytes = std::fs::read(dir.path().join("h.raw")).unwrap();
        assert_eq!(f32::from_le_bytes(bytes[0..4].try_into().unwrap()), 2.5);
        assert_eq!(i32::from_le_bytes(bytes[4..8].try_into().unwrap()), 7);
        assert_eq!(
            f32::from_le_bytes(bytes[8..12].try_into().unwrap()),
            f32::INFINITY
        );
        assert_eq!(i32::from_le_bytes(bytes[12..16].try_into().unwrap()), -1);

        std::fs::write(&mesh_path, [3, 0, 0, 0, 1, 0, 0]).unwrap();
        assert!(read_mesh(&mesh_path).is_err(), "truncated file");
    }

    #[test]
    fn run_reports_consistent_numbers() {
        let mesh = crate::accel::test_util::grid_mesh(32, -16.0, |i, j| ((i * j) % 3) as f32 * 0.2);
        let options = BenchOptions {
            rays: Some(4096),
            kind: RayKind::Coherent,
            threads: Some(2),
            seed: 1,
        };
        let outcome = run_detailed(&mesh, &options);
        let report = &outcome.report;
        assert_eq!(
            (report.triangles, report.rays, report.threads),
            (2048, 4096, 2)
        );
        assert!(
            report.build_seconds > 0.0
                && report.closest_hit_mrays_per_second > 0.0
                && report.any_hit_mrays_per_second > 0.0
                && report.stream_closest_hit_mrays_per_second > 0.0
                && report.stream_any_hit_mrays_per_second > 0.0
        );
        // The grid seen from above fills the centre of the frame: some rays hit, the corners miss.
        assert!(
            report.hit_fraction > 0.2 && report.hit_fraction < 1.0,
            "{}",
            report.hit_fraction
        );
        assert_eq!(outcome.hits.len(), 4096);
        let json = serde_json::to_value(report).unwrap();
        for key in [
            "triangles",
            "build_seconds",
            "rays",
            "closest_hit_mrays_per_second",
            "any_hit_mrays_per_second",
            "stream_closest_hit_mrays_per_second",
            "stream_any_hit_mrays_per_second",
            "expected_node_tests",
            "expected_pack_tests",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
        // 2,048 triangles need nodes below the root (one node names at most 8 leaves of 8)
        assert!(report.expected_node_tests > 1.0 && report.expected_pack_tests > 0.0);
        assert_eq!(json["kind"], "coherent");
    }
}
