//! OBJ load time: glint's one-pass reader (`glint::mesh_io::parse_mesh`, including its shared
//! post-processing: degenerate triangles, normals) against plain `tobj` (triangulated, single
//! index, no validation), on the same bytes already in memory, so that disk speed is not measured.
//!
//! ```text
//! cargo bench --bench obj_load -- assets/dragon.obj [runs]
//! ```
//!
//! Prints the median and the range of `runs` (default 7) interleaved runs of each, and the
//! counts each produced. Not a criterion bench: one load of the dragon takes about a second.

use std::io::Cursor;
use std::path::Path;
use std::time::Instant;

use glint::mesh_io::{parse_mesh, LoadOptions, MeshFormat};

fn main() {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let Some(file) = args.next() else {
        eprintln!("usage: cargo bench --bench obj_load -- FILE.obj [runs]");
        std::process::exit(2);
    };
    let runs: usize = args.next().map_or(7, |r| r.parse().expect("runs is a number"));
    let bytes = std::fs::read(&file).expect("readable OBJ file");
    let path = Path::new(&file);
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut glint_times = Vec::new();
    let mut tobj_times = Vec::new();
    let mut counts = (0, 0, 0, 0);
    for _ in 0..runs {
        let start = Instant::now();
        let loaded = parse_mesh(&bytes, MeshFormat::Obj, path, &LoadOptions { smooth: false })
            .expect("glint loads the file");
        glint_times.push(start.elapsed().as_secs_f64());
        counts.0 = loaded.mesh.positions.len();
        counts.1 = loaded.mesh.triangles.len() + loaded.degenerate_triangles_skipped;
        drop(loaded);

        let start = Instant::now();
        let (models, _) = tobj::load_obj_buf(&mut Cursor::new(&bytes[..]), &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
        .expect("tobj loads the file");
        tobj_times.push(start.elapsed().as_secs_f64());
        counts.2 = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
        counts.3 = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    }
    let report = |name: &str, times: &mut Vec<f64>| {
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!(
            "{name:6} median {:8.1} ms  (min {:.1}, max {:.1}; {} runs)",
            median * 1e3,
            times[0] * 1e3,
            times[times.len() - 1] * 1e3,
            times.len()
        );
        median
    };
    let g = report("glint", &mut glint_times);
    let t = report("tobj", &mut tobj_times);
    println!("glint/tobj time ratio {:.2}", g / t);
    println!(
        "glint: {} vertices, {} triangles; tobj: {} vertices, {} triangles",
        counts.0, counts.1, counts.2, counts.3
    );
}
