//! A measuring driver with the options of `glint bench`, for meshes in the raw format of
//! `glint::bench::write_mesh` (`*.raw`, what `scripts/npm_mesh_to_raw.py` writes) or any file
//! `glint::mesh_io` loads (OBJ, PLY, `.ply.gz`), so the BVH can be measured against Embree
//! independently of the CLI (`--write-mesh F` writes the loaded triangles in raw form for Embree):
//!
//! ```text
//! cargo bench --bench trace -- assets/dragon.raw --kind incoherent --threads 1 \
//!     --dump-rays /tmp/rays.bin --dump-hits /tmp/hits.bin [--rays N] [--seed S] [--write-mesh F]
//! ```
//!
//! Prints the `BenchReport` as one JSON line.

use glint::bench::{run_detailed, write_hits, write_rays, BenchOptions, RayKind};

fn main() {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let mut mesh_path = None;
    let mut options = BenchOptions::default();
    let (mut dump_rays, mut dump_hits, mut write_mesh) = (None, None, None);
    while let Some(arg) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("{arg} needs a value"));
        match arg.as_str() {
            "--rays" => options.rays = Some(value().parse().expect("--rays N")),
            "--threads" => options.threads = Some(value().parse().expect("--threads T")),
            "--seed" => options.seed = value().parse().expect("--seed S"),
            "--kind" => {
                options.kind = match value().as_str() {
                    "coherent" => RayKind::Coherent,
                    "incoherent" => RayKind::Incoherent,
                    other => panic!("unknown ray kind {other}"),
                }
            }
            "--dump-rays" => dump_rays = Some(value()),
            "--dump-hits" => dump_hits = Some(value()),
            "--write-mesh" => write_mesh = Some(value()),
            _ if arg.starts_with("--") => panic!("unknown option {arg}"),
            _ => mesh_path = Some(arg),
        }
    }
    let Some(mesh_path) = mesh_path else {
        eprintln!("usage: cargo bench --bench trace -- MESH.raw [--rays N] [--kind coherent|incoherent] [--threads T] [--seed S] [--dump-rays F] [--dump-hits F]");
        return;
    };
    let mesh = if mesh_path.ends_with(".raw") {
        glint::bench::read_mesh(&mesh_path).expect("readable raw mesh")
    } else {
        let options = glint::mesh_io::LoadOptions::default();
        glint::mesh_io::load_mesh(std::path::Path::new(&mesh_path), &options)
            .expect("loadable mesh")
            .mesh
    };
    if let Some(path) = write_mesh {
        glint::bench::write_mesh(path, &mesh).expect("writable raw mesh file");
    }
    let outcome = run_detailed(&mesh, &options);
    if let Some(path) = dump_rays {
        write_rays(path, &outcome.rays).expect("writable ray file");
    }
    if let Some(path) = dump_hits {
        write_hits(path, &outcome.hits).expect("writable hit file");
    }
    println!(
        "{}",
        serde_json::to_string(&outcome.report).expect("serialisable report")
    );
}
