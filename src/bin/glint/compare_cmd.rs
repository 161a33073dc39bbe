//! `glint compare A.exr B.exr`: how far apart two linear images are.

use std::path::Path;

use glint::image_io::read_exr;

use crate::Failure;

/// Prints the RMS and largest absolute difference over all pixels and channels as JSON.
pub fn run(a: &Path, b: &Path) -> Result<(), Failure> {
    let (wa, ha, pa) = read_exr(a).map_err(|e| Failure::usage(format!("{}: {e}", a.display())))?;
    let (wb, hb, pb) = read_exr(b).map_err(|e| Failure::usage(format!("{}: {e}", b.display())))?;
    if (wa, ha) != (wb, hb) {
        return Err(Failure::usage(format!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}",
            a.display(),
            b.display()
        )));
    }
    let mut sum_squared = 0.0f64;
    let mut max_abs = 0.0f64;
    for (x, y) in pa.iter().zip(&pb) {
        for d in (*x - *y).to_array() {
            let d = d as f64;
            sum_squared += d * d;
            max_abs = max_abs.max(d.abs());
        }
    }
    let rms = (sum_squared / (pa.len() * 3).max(1) as f64).sqrt();
    println!(
        "{}",
        serde_json::json!({ "width": wa, "height": ha, "rms": rms, "max_abs": max_abs })
    );
    Ok(())
}
