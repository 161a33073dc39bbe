//! `glint bench MESH`: BVH build and traversal throughput on a fixed ray set.

use std::path::PathBuf;

use glint::bench::{run_detailed, write_hits, write_mesh, write_rays, BenchOptions, RayKind};
use glint::mesh_io::{load_mesh, LoadOptions};

use crate::Failure;

/// Arguments of `glint bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// The mesh file (OBJ, PLY, optionally gzipped).
    pub mesh: PathBuf,
    /// Number of rays (default: 1,048,576; coherent rays are one per pixel of a square image).
    #[arg(long)]
    pub rays: Option<usize>,
    /// Ray set: coherent (a camera looking at the mesh) or incoherent (random chords).
    #[arg(long, value_enum, default_value = "coherent")]
    pub kind: KindArg,
    /// Worker threads; 0 or absent: one per core.
    #[arg(long, value_parser = crate::args::threads, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Seed of the incoherent ray set.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the rays as little-endian f32 (ox, oy, oz, dx, dy, dz) per ray.
    #[arg(long)]
    pub dump_rays: Option<PathBuf>,
    /// Write the closest hit per ray: t as f32, triangle index as i32 (-1 and +inf for a miss).
    #[arg(long)]
    pub dump_hits: Option<PathBuf>,
    /// Write the triangles traced: u32 vertex count, u32 triangle count, f32 xyz per vertex,
    /// u32 × 3 per triangle (little-endian), for scripts/embree_bench.py.
    #[arg(long)]
    pub dump_mesh: Option<PathBuf>,
}

/// The ray sets.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum KindArg {
    /// Primary rays of a pinhole camera looking at the mesh's bounding box.
    Coherent,
    /// Rays from random points on the bounding sphere towards random points in the box.
    Incoherent,
}

/// Runs the benchmark and prints one JSON object.
pub fn run(args: BenchArgs) -> Result<(), Failure> {
    if args.rays == Some(0) {
        return Err(Failure::usage("--rays must be at least 1"));
    }
    let loaded = load_mesh(&args.mesh, &LoadOptions::default()).map_err(Failure::usage)?;
    for warning in &loaded.warnings {
        eprintln!("glint: warning: {warning}");
    }
    let options = BenchOptions {
        rays: args.rays,
        kind: match args.kind {
            KindArg::Coherent => RayKind::Coherent,
            KindArg::Incoherent => RayKind::Incoherent,
        },
        threads: args.threads.filter(|&n| n > 0),
        seed: args.seed,
    };
    let outcome = run_detailed(&loaded.mesh, &options);
    let io = |what: &str, path: &PathBuf, e: std::io::Error| {
        Failure::runtime(format!("{}: cannot write {what}: {e}", path.display()))
    };
    if let Some(path) = &args.dump_rays {
        write_rays(path, &outcome.rays).map_err(|e| io("rays", path, e))?;
    }
    if let Some(path) = &args.dump_hits {
        write_hits(path, &outcome.hits).map_err(|e| io("hits", path, e))?;
    }
    if let Some(path) = &args.dump_mesh {
        write_mesh(path, &loaded.mesh).map_err(|e| io("the mesh", path, e))?;
    }
    let json = serde_json::to_string_pretty(&outcome.report).map_err(Failure::runtime)?;
    println!("{json}");
    Ok(())
}
