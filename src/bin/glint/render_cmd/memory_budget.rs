//! The memory budget of `glint render`: from `--memory-limit`, the environment or the physical
//! memory, and the refusal of a render whose film, output and geometry would not fit it.

use glint::aov::AovFilm;
use glint::render::memory_estimate;

use super::RenderArgs;
use crate::render_aov::requested_aovs;
use crate::Failure;

/// Environment variable that sets the memory budget when --memory-limit is not given.
pub const MEMORY_LIMIT_VARIABLE: &str = "GLINT_MEMORY_LIMIT";

/// Refuses a render whose film, output, geometry and acceleration structures would not fit the
/// memory budget (checked before the film is allocated and the BVHs are built).
pub(crate) fn check_memory(
    args: &RenderArgs,
    width: u32,
    height: u32,
    geometry: u64,
) -> Result<(), Failure> {
    let (budget, origin) = memory_budget(args.memory_limit.as_deref())?;
    let film = memory_estimate(width, height).saturating_add(AovFilm::bytes_for(
        requested_aovs(args),
        width,
        height,
    ));
    let needed = film.saturating_add(geometry);
    if needed > budget {
        let what = if geometry.saturating_mul(20) < film {
            format!(
                "a {width}x{height} image needs about {} for its film and output",
                format_bytes(film)
            )
        } else {
            format!(
                "the render needs about {}: {} for the film and output of its {width}x{height} \
                 image and {} for geometry and acceleration structures",
                format_bytes(needed),
                format_bytes(film),
                format_bytes(geometry)
            )
        };
        let remedy = if film >= geometry {
            "render a smaller image"
        } else {
            "use fewer or smaller meshes"
        };
        return Err(Failure::usage(format!(
            "{what}, more than the memory budget of {} ({origin}); {remedy}, or raise the budget \
             with --memory-limit SIZE or {MEMORY_LIMIT_VARIABLE}=SIZE",
            format_bytes(budget)
        )));
    }
    Ok(())
}

/// The memory budget and where it came from: the flag, the environment, or half of the physical
/// memory (8 GiB when that cannot be read).
fn memory_budget(flag: Option<&str>) -> Result<(u64, String), Failure> {
    if let Some(text) = flag {
        let bytes = parse_size(text)
            .ok_or_else(|| Failure::usage(format!("--memory-limit: {}", size_syntax(text))))?;
        return Ok((bytes, "--memory-limit".into()));
    }
    if let Ok(text) = std::env::var(MEMORY_LIMIT_VARIABLE) {
        let bytes = parse_size(&text).ok_or_else(|| {
            Failure::usage(format!("{MEMORY_LIMIT_VARIABLE}: {}", size_syntax(&text)))
        })?;
        return Ok((bytes, MEMORY_LIMIT_VARIABLE.into()));
    }
    Ok(match physical_memory() {
        Some(total) => (total / 2, "half of the physical memory".into()),
        None => (
            8 << 30,
            "the default when physical memory is unknown".into(),
        ),
    })
}

fn size_syntax(text: &str) -> String {
    format!("expected a size such as 512M, 8G or 1.5GiB (or a number of bytes), got `{text}`")
}

/// Parses `1234`, `512K`, `512M`, `8G`, `1.5GiB`, `2T` (binary multiples; `B`, `iB` optional).
fn parse_size(text: &str) -> Option<u64> {
    let text = text.trim();
    let split = text
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(text.len());
    let (number, unit) = text.split_at(split);
    let value: f64 = number.parse().ok()?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return None,
    };
    let bytes = value * scale;
    (bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// Total physical memory from /proc/meminfo (Linux).
fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}
