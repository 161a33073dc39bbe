//! `glint render SCENE`: render to an image, with progress, statistics and Ctrl-C handling.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glint::image_io::{write_atomically, write_image, ImageFormat};
use glint::render::{render, Outcome, Progress, RenderOptions};
use glint::scene::Scene;
use glint::scene_file::{parse_scene_builder, Limits};

use crate::Failure;

/// Arguments of `glint render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output image; the format follows the extension (.png or .exr). Default: the scene's file
    /// stem + .png in the current folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image width in pixels (overrides [render] width).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides [render] height).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides [render] spp).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Recursion limit for reflection and refraction (overrides [render] max_depth).
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Seed of all sampling (overrides [render] seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: one per core). The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write render statistics as JSON to this file.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn override_u32(
    slot: &mut u32,
    value: Option<u32>,
    flag: &str,
    min: u32,
    max: u32,
) -> Result<(), Failure> {
    if let Some(v) = value {
        if v < min || v > max {
            return Err(Failure::usage(format!(
                "--{flag} must be between {min} and {max}, got {v}"
            )));
        }
        *slot = v;
    }
    Ok(())
}

/// Loads the scene with the command line's overrides applied.
fn load(args: &RenderArgs) -> Result<Scene, Failure> {
    let source = std::fs::read_to_string(&args.scene).map_err(|e| {
        Failure::usage(format!(
            "{}: cannot read the scene file: {e}",
            args.scene.display()
        ))
    })?;
    let mut builder = parse_scene_builder(&source, &args.scene).map_err(Failure::usage)?;
    let limits = Limits::default();
    let s = &mut builder.settings;
    override_u32(&mut s.width, args.width, "width", 1, limits.max_resolution)?;
    override_u32(
        &mut s.height,
        args.height,
        "height",
        1,
        limits.max_resolution,
    )?;
    override_u32(&mut s.spp, args.spp, "spp", 1, limits.max_spp)?;
    override_u32(
        &mut s.max_depth,
        args.max_depth,
        "max-depth",
        0,
        limits.max_depth,
    )?;
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    if args.threads == Some(0) {
        return Err(Failure::usage("--threads must be at least 1"));
    }
    Ok(builder.build())
}

fn output_path(args: &RenderArgs) -> Result<PathBuf, Failure> {
    let path = match &args.output {
        Some(p) => p.clone(),
        None => {
            let stem = args
                .scene
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "render".into());
            PathBuf::from(format!("{stem}.png"))
        }
    };
    if ImageFormat::from_path(&path).is_none() {
        return Err(Failure::usage(format!(
            "{}: unsupported output format (use .png or .exr)",
            path.display()
        )));
    }
    Ok(path)
}

/// Renders and writes the image.
pub fn run(args: RenderArgs) -> Result<(), Failure> {
    let output = output_path(&args)?;
    let scene = load(&args)?;
    let settings = scene.settings.clone();

    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        let presses = AtomicUsize::new(0);
        // a second Ctrl-C aborts at once, writing nothing
        let _ = ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) > 0 {
                eprintln!("\nglint: aborted");
                std::process::exit(130);
            }
            cancel.store(true, Ordering::SeqCst);
        });
    }

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let bar = show_progress.then(|| {
        let bar = indicatif::ProgressBar::new(1000);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] [{wide_bar}] {percent:>3}% ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        bar
    });
    let progress_callback = |p: &Progress| {
        if let Some(bar) = &bar {
            bar.set_length(p.samples_total.max(1));
            bar.set_position(p.samples_done);
        }
    };
    let options = RenderOptions {
        threads: args.threads,
        cancel: Some(&cancel),
        progress: Some(&progress_callback),
        ..RenderOptions::default()
    };
    let result = render(&scene, &options, None);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }

    let pixels = result.state.film.to_rgb();
    write_image(&output, settings.width, settings.height, &pixels).map_err(Failure::runtime)?;
    if let Some(stats) = &args.stats {
        write_stats(stats, &scene, &result, args.threads)?;
    }
    match result.outcome {
        Outcome::Complete => {
            if !args.quiet {
                eprintln!(
                    "glint: wrote {} ({}x{}, {} spp) in {:.2} s",
                    output.display(),
                    settings.width,
                    settings.height,
                    settings.spp,
                    result.wall_seconds
                );
            }
            Ok(())
        }
        Outcome::Cancelled | Outcome::TimeLimit => {
            let done = result.state.samples_done(0);
            let total = settings.width as u64 * settings.height as u64 * settings.spp as u64;
            eprintln!(
                "glint: interrupted: wrote {} with {done} of {total} pixel samples",
                output.display()
            );
            Err(Failure {
                status: 130,
                message: "render interrupted".into(),
            })
        }
    }
}

fn write_stats(
    path: &Path,
    scene: &Scene,
    result: &glint::render::RenderOutput,
    threads: Option<usize>,
) -> Result<(), Failure> {
    let c = &result.state.counters;
    let s = &scene.settings;
    let samples = result.state.samples_done(0);
    let json = serde_json::json!({
        "wall_seconds": result.wall_seconds,
        "build_seconds": scene.build_seconds(),
        "render_seconds": result.wall_seconds,
        "width": s.width,
        "height": s.height,
        "pixels": s.width as u64 * s.height as u64,
        "spp": s.spp,
        "samples": samples,
        "threads": threads.unwrap_or_else(rayon::current_num_threads),
        "outcome": result.outcome,
        "rays": {
            "camera": c.camera,
            "shadow": c.shadow,
            "reflection": c.reflection,
            "refraction": c.refraction,
            "total": c.total(),
        },
        "rays_per_second": c.total() as f64 / result.wall_seconds.max(1e-9),
        "acceleration_bytes": scene.acceleration_bytes(),
        "geometry_bytes": scene.geometry_bytes(),
    });
    let text = serde_json::to_string_pretty(&json).map_err(Failure::runtime)?;
    write_atomically(path, |tmp| {
        std::fs::write(tmp, text.as_bytes()).map_err(|e| e.to_string())
    })
    .map_err(Failure::runtime)
}
