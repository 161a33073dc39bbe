//! `glint bench MESH`: BVH build and traversal throughput on a fixed ray set.

use std::path::PathBuf;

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
    #[arg(long, default_value = "coherent")]
    pub kind: String,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the rays as little-endian f32 (ox, oy, oz, dx, dy, dz) per ray.
    #[arg(long)]
    pub dump_rays: Option<PathBuf>,
    /// Write the closest hit per ray: t as f32, triangle index as i32 (-1 for a miss).
    #[arg(long)]
    pub dump_hits: Option<PathBuf>,
}

/// Runs the benchmark.
pub fn run(_args: BenchArgs) -> Result<(), Failure> {
    Err(Failure::runtime(
        "glint bench is not available in this build yet",
    ))
}
