//! `glint render SCENE`: render to an image, with progress, statistics, Ctrl-C handling,
//! checkpoints, resumption, a time limit and a memory budget (see `docs/robustness.md`).

mod memory_budget;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glint::aov::Aov;
use glint::checkpoint::{self, checkpoint_path_for, RenderIdentity};
use glint::filter::FilterKind;
use glint::image_io::{
    check_writable, temporary_path_for, write_atomically, write_image, ImageFormat,
};
use glint::render::{render, CheckpointFn, Outcome, Progress, RenderOptions, RenderState};
use glint::sampler::SamplerKind;
use glint::scene::{FresnelMode, Scene};
use glint::scene_file::{parse_scene_builder_at, Limits};

use memory_budget::check_memory;

use crate::render_aov::{aov_ids, aov_outputs, requested_aovs, write_outputs};
use crate::{advice, args, Failure};

/// Arguments of `glint render`.
#[derive(clap::Args, Clone, Debug)]
pub struct RenderArgs {
    /// The scene file: TOML, or a glTF file (.gltf/.glb) rendered on its own.
    pub scene: PathBuf,
    /// Output image; the format follows the extension (.png or .exr). Default: the scene's file
    /// stem + .png in the current folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image width in pixels (overrides [render] width).
    #[arg(long, value_parser = args::resolution, allow_hyphen_values = true)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides [render] height).
    #[arg(long, value_parser = args::resolution, allow_hyphen_values = true)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides [render] spp).
    #[arg(long, value_parser = args::spp, allow_hyphen_values = true)]
    pub spp: Option<u32>,
    /// Recursion limit for reflection and refraction (overrides [render] max_depth).
    #[arg(long, value_parser = args::max_depth, allow_hyphen_values = true)]
    pub max_depth: Option<u32>,
    /// Seed of all sampling (overrides [render] seed).
    #[arg(long, value_parser = args::seed, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Sample generator: sobol (default), stratified or independent (overrides [render] sampler).
    #[arg(long, value_parser = parse_lowercase::<SamplerKind>)]
    pub sampler: Option<SamplerKind>,
    /// What glass does with its reflected and refracted rays: split (default; both, weighted
    /// by Schlick's R) or choose (one, the reflected with probability R: the same mean image,
    /// fewer rays, more noise) (overrides [render] fresnel).
    #[arg(long, value_parser = parse_lowercase::<FresnelMode>)]
    pub fresnel: Option<FresnelMode>,
    /// Reconstruction filter: box (default), tent, gaussian or mitchell (overrides [render]
    /// filter; the radius becomes the filter's default unless [render] filter_radius is set).
    #[arg(long, value_parser = parse_lowercase::<FilterKind>)]
    pub filter: Option<FilterKind>,
    /// Worker threads; 0 or absent: one per core. The image does not depend on it.
    #[arg(long, value_parser = args::threads, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Write render statistics as JSON to this file.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the loader's notes on stderr (e.g. a glTF file's ignored optional extensions,
    /// skipped primitives), one `glint: note:` line each.
    #[arg(long)]
    pub verbose: bool,
    /// Continue the render saved in this checkpoint (written beside the output as OUT.ckpt when a
    /// render is interrupted, stopped by --time-limit, or by --checkpoint-every). The scene and
    /// every setting must be the same; the result is exactly the uninterrupted image.
    #[arg(long, value_name = "CHECKPOINT")]
    pub resume: Option<PathBuf>,
    /// Also write the checkpoint OUT.ckpt every SECONDS while rendering, so that a killed render
    /// loses at most that much work.
    #[arg(long, value_name = "SECONDS", value_parser = args::seconds, allow_hyphen_values = true)]
    pub checkpoint_every: Option<f64>,
    /// Stop after SECONDS (once every pixel has at least one sample) with the image so far and the
    /// checkpoint OUT.ckpt; the exit status is 0.
    #[arg(long, value_name = "SECONDS", value_parser = args::seconds, allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
    /// Memory the film, the output image, geometry and acceleration structures may use, e.g.
    /// 512M, 8G or 1.5GiB (default: half of the physical memory; the environment variable
    /// GLINT_MEMORY_LIMIT sets it too).
    #[arg(long, value_name = "SIZE")]
    pub memory_limit: Option<String>,
    /// Render frame N of the scene's [animation] (default: its first frame). A still scene takes
    /// any N; the frame enters the identity of checkpoints and parts. A run of # in -o (e.g.
    /// shot_####.png) becomes N zero-padded to that many digits.
    #[arg(long, value_name = "N", conflicts_with = "frames")]
    pub frame: Option<u32>,
    /// Render frames A to B-1 (or A..=B) one after the other, each to -o with its run of #
    /// replaced by the zero-padded frame number: --frames 0..48 -o out/shot_####.png.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Render AOVs beside the image: a comma-separated list of albedo, normal, depth, position,
    /// object, material, samples, variance, cost (or all). An EXR output gets them as extra
    /// channels; a PNG output gets OUT.<aov>.png files beside it (see docs/aov.md).
    #[arg(long, value_name = "LIST", value_parser = glint::aov::AovSet::parse)]
    pub aov: Option<glint::aov::AovSet>,
    /// Also write the rays traced per pixel as a colour-mapped PNG heat map with a legend to this
    /// file (adds the cost AOV).
    #[arg(long, value_name = "PNG")]
    pub heatmap: Option<PathBuf>,
    /// Rewrite OUT atomically after each sample pass once SECONDS have passed since the last
    /// write, so that an image viewer that reloads shows the render converging.
    #[arg(long, value_name = "SECONDS", value_parser = args::seconds, allow_hyphen_values = true)]
    pub preview_every: Option<f64>,
    /// Parts for a farm: --crop, --sample-range, --piece (see part_cmd).
    #[command(flatten)]
    pub part: crate::part_cmd::PartArgs,
    /// Test hook: act as if Ctrl-C were pressed once N tile-passes have finished.
    #[arg(long, hide = true, value_name = "N")]
    pub test_cancel_after: Option<u64>,
}

/// Exit status of a render stopped by Ctrl-C, SIGTERM or SIGHUP (128 + SIGINT, the shell's
/// convention), whether it saved its work or a second Ctrl-C aborted it.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Longest accepted --time-limit or --checkpoint-every: about 31 years.
const MAX_SECONDS: f64 = 1e9;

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

/// Seconds spent in each part of the run, for `--stats`.
#[derive(Default)]
struct Timings {
    /// Reading and parsing the scene file, loading the meshes it names.
    parse: f64,
    /// Validating the scene and building its acceleration structures.
    build: f64,
    /// Reading the `--resume` checkpoint.
    resume: f64,
    /// Rendering.
    render: f64,
    /// Writing the image and the checkpoint.
    write: f64,
}

/// Loads the scene with the command line's overrides applied, refusing renders over the memory
/// budget before anything large is allocated.
pub(crate) fn load(args: &RenderArgs) -> Result<Scene, Failure> {
    load_timed(args, &mut Timings::default())
}

/// [`load`], recording how long parsing and building took.
fn load_timed(args: &RenderArgs, timings: &mut Timings) -> Result<Scene, Failure> {
    // before any BVH is built: the switch selects their kernels
    glint::accel::Kernels::from_env().map_err(Failure::usage)?;
    let started = std::time::Instant::now();
    let mut builder = if glint::scene_file::gltf::is_gltf_path(&args.scene) {
        let (builder, _) =
            glint::scene_file::gltf::load_standalone(&args.scene).map_err(Failure::usage)?;
        glint::scene_file::SceneDraft::from_builder(builder, &args.scene)
    } else {
        let source = std::fs::read_to_string(&args.scene).map_err(|e| {
            Failure::usage(format!(
                "{}: cannot read the scene file: {e}",
                args.scene.display()
            ))
        })?;
        parse_scene_builder_at(&source, &args.scene, args.frame).map_err(advice::scene_failure)?
    };
    if args.frame.is_some() {
        // a glTF file has no keyframes here; the frame still names the render
        builder.frame = args.frame;
    }
    timings.parse = started.elapsed().as_secs_f64();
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
    if let Some(sampler) = args.sampler {
        s.sampler = sampler;
    }
    if let Some(filter) = args.filter {
        s.filter = filter;
    }
    if let Some(fresnel) = args.fresnel {
        s.fresnel = fresnel;
    }
    let (width, height) = (s.width, s.height);
    check_memory(args, width, height, builder.memory_estimate())?;
    let started = std::time::Instant::now();
    let scene = builder.build().map_err(Failure::usage)?;
    timings.build = started.elapsed().as_secs_f64();
    if args.verbose {
        for note in scene.warnings() {
            eprintln!("glint: note: {note}");
        }
    }
    Ok(scene)
}

/// Parses a command-line value by the same lowercase names as the scene format uses.
fn parse_lowercase<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    use serde::de::IntoDeserializer;
    T::deserialize(text.into_deserializer()).map_err(|e: serde::de::value::Error| e.to_string())
}

/// A positive number of seconds from a flag.
fn seconds(flag: &str, value: Option<f64>) -> Result<Option<Duration>, Failure> {
    match value {
        None => Ok(None),
        Some(v) if v.is_finite() && v > 0.0 && v <= MAX_SECONDS => {
            Ok(Some(Duration::from_secs_f64(v)))
        }
        Some(v) => Err(Failure::usage(format!(
            "--{flag} must be a positive number of seconds (at most {MAX_SECONDS}), got {v}"
        ))),
    }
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

/// Refuses, before any work, outputs that could not be written at the end: a missing folder, an
/// unwritable one, or a folder in the way. The checkpoint is checked too, since an interruption
/// or a time limit writes it.
fn check_outputs(output: &Path, checkpoint: &Path, stats: Option<&Path>) -> Result<(), Failure> {
    let outputs = [
        (Some(output), "the output image"),
        (Some(checkpoint), "the checkpoint"),
        (stats, "the statistics (--stats)"),
    ];
    for (path, what) in outputs {
        let Some(path) = path else { continue };
        if let Err(e) = check_writable(path) {
            let folder = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let why = if !folder.is_dir() {
                format!("the folder {} does not exist", folder.display())
            } else {
                e.to_string()
            };
            return Err(Failure::usage(format!(
                "{}: cannot create {what}: {why}; nothing was rendered",
                path.display()
            )));
        }
    }
    Ok(())
}

/// `NAME` with its last run of `#` replaced by `frame`, zero-padded to the run's length (a
/// shorter run still shows every digit); `None` when the file name has no `#`.
pub fn frame_path(path: &Path, frame: u32) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let end = name.rfind('#')? + 1;
    let start = name[..end].trim_end_matches('#').len();
    let width = end - start;
    let numbered = format!("{}{frame:0width$}{}", &name[..start], &name[end..]);
    Some(path.with_file_name(numbered))
}

/// `--frames A..B`: every frame in turn, each exactly as `--frame N` renders it.
fn run_frames(args: RenderArgs, range: &str) -> Result<(), Failure> {
    let (first, end) = crate::part_cmd::parse_range("--frames", range)?;
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "render".into());
        PathBuf::from(format!("{stem}_####.png"))
    });
    if end - first > 1 && frame_path(&output, 0).is_none() {
        return Err(Failure::usage(format!(
            "{}: --frames writes one file per frame: put a run of # in the name for the frame              number (e.g. shot_####.png)",
            output.display()
        )));
    }
    if !args.part.piece.is_empty() {
        return Err(Failure::usage(
            "--piece names its own files: use --frame N once per frame with it".to_string(),
        ));
    }
    for frame in first..end {
        let mut one = args.clone();
        one.frames = None;
        one.frame = Some(frame);
        one.output = Some(output.clone());
        run(one)?;
    }
    Ok(())
}

/// Renders and writes the image; on interruption or a time limit also the checkpoint.
pub fn run(mut args: RenderArgs) -> Result<(), Failure> {
    if let Some(range) = args.frames.take() {
        return run_frames(args, &range);
    }
    if let (Some(frame), Some(output)) = (args.frame, &args.output) {
        if let Some(numbered) = frame_path(output, frame) {
            args.output = Some(numbered);
        }
    }
    if crate::part_cmd::wants_parts(&args) {
        return crate::part_cmd::run(args);
    }
    let output = output_path(&args)?;
    let time_limit = seconds("time-limit", args.time_limit)?;
    let checkpoint_every = seconds("checkpoint-every", args.checkpoint_every)?;
    let preview_every = seconds("preview-every", args.preview_every)?;
    let checkpoint_path = checkpoint_path_for(&output);
    if let Some(heatmap) = &args.heatmap {
        if ImageFormat::from_path(heatmap) != Some(ImageFormat::Png) {
            return Err(Failure::usage(format!(
                "--heatmap {}: the heat map is a PNG (use a .png name)",
                heatmap.display()
            )));
        }
    }
    let aovs = requested_aovs(&args);
    let extra_outputs = aov_outputs(&args, &output);
    check_outputs(&output, &checkpoint_path, args.stats.as_deref())?;
    for path in &extra_outputs {
        check_outputs(path, &checkpoint_path, None)?;
    }
    let threads = args.threads.filter(|&n| n > 0);
    let mut timings = Timings::default();
    let scene = load_timed(&args, &mut timings)?;
    let settings = scene.settings().clone();
    let identity = RenderIdentity::of(&scene, None, None);
    let resume_state = match &args.resume {
        Some(path) => {
            let started = std::time::Instant::now();
            let state = checkpoint::load(path, &identity).map_err(advice::resume_failure)?;
            timings.resume = started.elapsed().as_secs_f64();
            Some(state)
        }
        None => {
            if !args.quiet && belongs_to(&checkpoint_path, &identity) {
                eprintln!(
                    "glint: note: {} holds an unfinished render of this scene; add --resume {} to \
                     continue it (this render replaces it if interrupted)",
                    checkpoint_path.display(),
                    shell_quote(&checkpoint_path.to_string_lossy())
                );
            }
            None
        }
    };

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let cancel = Arc::new(AtomicBool::new(false));
    install_interrupt_handler(
        cancel.clone(),
        show_progress,
        [Some(&output), Some(&checkpoint_path), args.stats.as_ref()]
            .into_iter()
            .flatten()
            .chain(&extra_outputs)
            .map(|p| temporary_path_for(p))
            .collect(),
    );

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
    let passes_done = AtomicU64::new(0);
    let progress_callback = |p: &Progress| {
        if let Some(bar) = &bar {
            bar.set_length(p.samples_total.max(1));
            bar.set_position(p.samples_done);
        }
        let passes = passes_done.fetch_add(1, Ordering::Relaxed) + 1;
        if args.test_cancel_after.is_some_and(|n| passes >= n) {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    // a failing periodic checkpoint (disk full) is reported once; the render goes on
    let periodic_failure_reported = AtomicBool::new(false);
    let save_periodically = |state: &RenderState| {
        if let Err(e) = checkpoint::save(&checkpoint_path, &identity, state) {
            if !periodic_failure_reported.swap(true, Ordering::Relaxed) {
                let message = format!("glint: warning: {e} (rendering continues)");
                match &bar {
                    Some(bar) => bar.suspend(|| eprintln!("{message}")),
                    None => eprintln!("{message}"),
                }
            }
        }
    };
    // previews: the image only (not its AOVs), at most once per interval, after a whole pass
    let last_preview = std::sync::Mutex::new(std::time::Instant::now());
    let preview_failure_reported = AtomicBool::new(false);
    let write_preview = |state: &RenderState| {
        let Some(every) = preview_every else { return };
        let mut last = last_preview.lock().unwrap_or_else(|e| e.into_inner());
        if last.elapsed() < every {
            return;
        }
        let pixels = state.film.to_rgb();
        if let Err(e) = write_image(&output, settings.width, settings.height, &pixels) {
            if !preview_failure_reported.swap(true, Ordering::Relaxed) {
                let message = format!("glint: warning: preview: {e} (rendering continues)");
                match &bar {
                    Some(bar) => bar.suspend(|| eprintln!("{message}")),
                    None => eprintln!("{message}"),
                }
            }
        }
        *last = std::time::Instant::now();
    };
    let options = RenderOptions {
        threads,
        cancel: Some(&cancel),
        time_limit,
        progress: Some(&progress_callback),
        checkpoint: checkpoint_every.map(|every| (every, &save_periodically as CheckpointFn)),
        aovs,
        pass_done: preview_every.map(|_| &write_preview as CheckpointFn),
        ..RenderOptions::default()
    };
    let result = render(&scene, &options, resume_state);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let result = result.map_err(Failure::runtime)?;
    timings.render = result.wall_seconds;

    let write_started = std::time::Instant::now();
    if result.outcome != Outcome::Complete {
        // the checkpoint first: it is what lets the work continue
        checkpoint::save(&checkpoint_path, &identity, &result.state).map_err(Failure::runtime)?;
    }
    write_outputs(&output, args.heatmap.as_deref(), &result.state)?;
    timings.write = write_started.elapsed().as_secs_f64();
    if let Some(stats) = &args.stats {
        write_stats(stats, &scene, &result, threads, &timings)?;
    }
    match result.outcome {
        Outcome::Complete => {
            // the work is in the image now; a checkpoint of this render has no further use
            for stale in std::iter::once(&checkpoint_path).chain(args.resume.as_ref()) {
                if belongs_to(stale, &identity) {
                    let _ = std::fs::remove_file(stale);
                }
            }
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
            let why = if result.outcome == Outcome::Cancelled {
                "interrupted"
            } else {
                "time limit reached"
            };
            eprintln!(
                "glint: {why} after {:.2} s: wrote {} ({}) and the checkpoint {}",
                result.wall_seconds,
                output.display(),
                samples_summary(&result.state, settings.spp),
                checkpoint_path.display()
            );
            eprintln!(
                "glint: to continue, run: {}",
                resume_command(&checkpoint_path)
            );
            if result.outcome == Outcome::Cancelled {
                Err(Failure {
                    status: EXIT_INTERRUPTED,
                    message: format!("render interrupted (exit status {EXIT_INTERRUPTED})"),
                })
            } else {
                Ok(())
            }
        }
    }
}

/// True when `path` is a readable checkpoint of the render `identity`.
fn belongs_to(path: &Path, identity: &RenderIdentity) -> bool {
    checkpoint::read_identity(path).is_ok_and(|found| found == *identity)
}

/// Ctrl-C, SIGTERM and SIGHUP raise `cancel`, so the render stops after the tiles in progress and
/// saves its work; a second one exits at once, removing the temporaries being written, so that
/// nothing more appears.
///
/// The messages start on a line of their own: after the progress bar when there is one, and with
/// no blank line when stderr is a file or a pipe.
fn install_interrupt_handler(
    cancel: Arc<AtomicBool>,
    progress_bar: bool,
    temporaries: Vec<PathBuf>,
) {
    let presses = AtomicUsize::new(0);
    let newline = if progress_bar { "\n" } else { "" };
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) > 0 {
            for temporary in &temporaries {
                let _ = std::fs::remove_file(temporary);
            }
            eprintln!("{newline}glint: aborted; nothing more was written");
            std::process::exit(EXIT_INTERRUPTED.into());
        }
        cancel.store(true, Ordering::SeqCst);
        eprintln!(
            "{newline}glint: stopping after the tiles in progress to save the image and a \
             checkpoint (press Ctrl-C again to abort without saving)"
        );
    });
}

/// "every pixel has 4 of 16 samples" or "pixels have 4 to 8 of 16 samples (…)".
fn samples_summary(state: &RenderState, spp: u32) -> String {
    let fewest = state.tile_samples.iter().copied().min().unwrap_or(0);
    let most = state.tile_samples.iter().copied().max().unwrap_or(0);
    let mut text = if fewest == most {
        format!("every pixel has {fewest} of {spp} samples")
    } else {
        format!("pixels have {fewest} to {most} of {spp} samples, by tile")
    };
    let empty = state.tile_samples.iter().filter(|&&s| s == 0).count();
    if empty > 0 {
        text.push_str(&format!(
            "; {empty} of {} tiles had no sample yet and are black",
            state.tiles.len()
        ));
    }
    text
}

/// The command line of this run with `--resume CHECKPOINT` in place of any earlier one (and
/// without the test hook), quoted for a POSIX shell.
fn resume_command(checkpoint: &Path) -> String {
    let mut words: Vec<String> = Vec::new();
    let mut arguments = std::env::args_os().map(|a| a.to_string_lossy().into_owned());
    while let Some(argument) = arguments.next() {
        let flag = argument.split('=').next().unwrap_or_default();
        if flag == "--resume" || flag == "--test-cancel-after" {
            if !argument.contains('=') {
                arguments.next(); // its value
            }
            continue;
        }
        words.push(argument);
    }
    words.push("--resume".into());
    words.push(checkpoint.to_string_lossy().into_owned());
    words
        .iter()
        .map(|w| shell_quote(w))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `word` as one POSIX shell word.
fn shell_quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

fn write_stats(
    path: &Path,
    scene: &Scene,
    result: &glint::render::RenderOutput,
    threads: Option<usize>,
    timings: &Timings,
) -> Result<(), Failure> {
    let c = &result.state.counters;
    let s = &scene.settings();
    let samples = result.state.samples_done(0);
    let json = serde_json::json!({
        // the whole command up to now: everything but writing this file
        "wall_seconds": crate::STARTED.get().map_or(0.0, |t| t.elapsed().as_secs_f64()),
        "parse_seconds": timings.parse,
        "build_seconds": timings.build,
        "acceleration_build_seconds": scene.build_seconds(),
        "resume_seconds": timings.resume,
        "render_seconds": timings.render,
        "write_seconds": timings.write,
        "kernels": glint::accel::active_kernels(),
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
            "emitter": c.emitter,

            "environment": c.environment,
            "total": c.total(),
        },
        "rays_per_second": c.total() as f64 / result.wall_seconds.max(1e-9),
        "acceleration_bytes": scene.acceleration_bytes(),
        "geometry_bytes": scene.geometry_bytes(),
    });
    let mut json = json;
    let aovs = result.state.aovs();
    if !aovs.is_empty() {
        json["aovs"] = serde_json::json!(aovs.iter().map(Aov::name).collect::<Vec<_>>());
        if aovs.contains(Aov::Object) || aovs.contains(Aov::Material) {
            json["ids"] = aov_ids(scene);
        }
    }
    let text = serde_json::to_string_pretty(&json).map_err(Failure::runtime)?;
    write_atomically(path, |tmp| {
        use std::io::Write;
        let mut file = std::fs::File::create(tmp)?;
        file.write_all(text.as_bytes())?;
        Ok(file.sync_all()?)
    })
    .map_err(|e| {
        Failure::runtime(format!(
            "{}: cannot write the statistics: {e}",
            path.display()
        ))
    })
}
