//! OBJ load time: glint's one-pass reader (`glint::mesh_io::parse_mesh`, including its shared
//! post-processing: degenerate triangles, normals) against plain `tobj` (triangulated, single
//! index, no validation), on the same bytes already in memory, so that disk speed is not measured.
//!
//! ```text
//! cargo bench --bench obj_load -- assets/dragon.obj [runs]
//! ```
//!
//! Prints the median and the range of `runs` (default 7) interleaved runs of each, as wall time
//! and as the thread's CPU time (`/proc/thread-self/schedstat`, nanoseconds; both loaders are
//! single-threaded), which a machine shared with other jobs disturbs far less; and the counts
//! each produced. Not a criterion bench: one load of the dragon takes about a second.

use std::io::Cursor;
use std::path::Path;
use std::time::Instant;

/// This thread's CPU time in seconds (Linux), or `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanoseconds: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(nanoseconds * 1e-9)
}

/// Runs `f`, returning its result with (wall, CPU) seconds.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let cpu = thread_cpu_seconds();
    let start = Instant::now();
    let value = f();
    let wall = start.elapsed().as_secs_f64();
    let cpu = match (cpu, thread_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    (value, wall, cpu)
}

use glint::mesh_io::{parse_mesh, LoadOptions, MeshFormat};

fn main() {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let Some(file) = args.next() else {
        eprintln!("usage: cargo bench --bench obj_load -- FILE.obj [runs]");
        std::process::exit(2);
    };
    let runs: usize = args
        .next()
        .map_or(7, |r| r.parse().expect("runs is a number"));
    let bytes = std::fs::read(&file).expect("readable OBJ file");
    let path = Path::new(&file);
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut times: [Vec<f64>; 4] = Default::default();
    let mut counts = (0, 0, 0, 0);
    for _ in 0..runs {
        let (loaded, wall, cpu) = timed(|| {
            parse_mesh(
                &bytes,
                MeshFormat::Obj,
                path,
                &LoadOptions { smooth: false },
            )
            .expect("glint loads the file")
        });
        times[0].push(wall);
        times[1].push(cpu);
        counts.0 = loaded.mesh.positions.len();
        counts.1 = loaded.mesh.triangles.len() + loaded.degenerate_triangles_skipped;
        drop(loaded);

        let ((models, _), wall, cpu) = timed(|| {
            tobj::load_obj_buf(&mut Cursor::new(&bytes[..]), &options, |_| {
                Err(tobj::LoadError::OpenFileFailed)
            })
            .expect("tobj loads the file")
        });
        times[2].push(wall);
        times[3].push(cpu);
        counts.2 = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
        counts.3 = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    }
    let report = |name: &str, times: &mut Vec<f64>| {
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!(
            "{name:11} median {:8.1} ms  (min {:.1}, max {:.1}; {} runs)",
            median * 1e3,
            times[0] * 1e3,
            times[times.len() - 1] * 1e3,
            times.len()
        );
        median
    };
    let [glint_wall, glint_cpu, tobj_wall, tobj_cpu] = &mut times;
    let gw = report("glint wall", glint_wall);
    let gc = report("glint cpu", glint_cpu);
    let tw = report("tobj wall", tobj_wall);
    let tc = report("tobj cpu", tobj_cpu);
    println!("glint/tobj ratio: wall {:.2}, cpu {:.2}", gw / tw, gc / tc);
    println!(
        "glint: {} vertices, {} triangles; tobj: {} vertices, {} triangles",
        counts.0, counts.1, counts.2, counts.3
    );
}
