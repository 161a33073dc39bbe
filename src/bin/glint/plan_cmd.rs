//! `glint plan SCENE --parts N [--by tiles|samples|auto] [--frames A..B]`: prints the part jobs
//! of a render as JSON (the format is in `docs/farm.md`), so that every engine adapter shares one
//! splitting logic.

use std::path::{Path, PathBuf};

use glint::farm::plan::{split, CostModel, SplitBy};
use glint::scene_file::{parse_scene_builder, referenced_files};

use crate::Failure;

/// Arguments of `glint plan`.
#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// The scene file (TOML); jobs name it as given, so give it relative to the folder the jobs
    /// will run in.
    pub scene: PathBuf,
    /// Number of parts per frame.
    #[arg(long, value_name = "N")]
    pub parts: u32,
    /// Split into crop windows (tiles), sample ranges (samples), or let the cost model choose.
    #[arg(long, value_name = "tiles|samples|auto", default_value = "auto", value_parser = parse_by)]
    pub by: SplitBy,
    /// Frames A to B-1 (or A..=B), each split into N parts with `--frame F`.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Image width (overrides [render] width; passed on to every job).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (overrides [render] height; passed on to every job).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides [render] spp; passed on to every job).
    #[arg(long)]
    pub spp: Option<u32>,
}

fn parse_by(text: &str) -> Result<SplitBy, String> {
    match text {
        "tiles" => Ok(SplitBy::Tiles),
        "samples" => Ok(SplitBy::Samples),
        "auto" => Ok(SplitBy::Auto),
        other => Err(format!("expected tiles, samples or auto, got `{other}`")),
    }
}

fn read_scene(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|e| {
        Failure::usage(format!(
            "{}: cannot read the scene file: {e}",
            path.display()
        ))
    })
}

/// The files the scene at `path` reads besides itself, relative to its folder: a TOML scene's
/// meshes and glTF files (with their buffers and images), or a standalone glTF file's buffers
/// and images.
pub fn input_files(path: &Path) -> Result<Vec<PathBuf>, Failure> {
    if glint::scene_file::gltf::is_gltf_path(path) {
        return Ok(glint::scene_file::gltf_dependencies(path));
    }
    referenced_files(&read_scene(path)?, path).map_err(Failure::usage)
}

/// Prints the plan on stdout.
pub fn run(args: PlanArgs) -> Result<(), Failure> {
    // the whole loader, meshes included: a scene that cannot render has no plan
    let mut builder = if glint::scene_file::gltf::is_gltf_path(&args.scene) {
        let (builder, _) =
            glint::scene_file::gltf::load_standalone(&args.scene).map_err(Failure::usage)?;
        glint::scene_file::SceneDraft::from_builder(builder, &args.scene)
    } else {
        let source = read_scene(&args.scene)?;
        parse_scene_builder(&source, &args.scene).map_err(Failure::usage)?
    };
    let limits = glint::scene_file::Limits::default();
    let mut overrides: Vec<String> = Vec::new();
    let settings = &mut builder.settings;
    for (flag, value, slot, max) in [
        (
            "width",
            args.width,
            &mut settings.width,
            limits.max_resolution,
        ),
        (
            "height",
            args.height,
            &mut settings.height,
            limits.max_resolution,
        ),
        ("spp", args.spp, &mut settings.spp, limits.max_spp),
    ] {
        if let Some(v) = value {
            if v == 0 || v > max {
                return Err(Failure::usage(format!(
                    "--{flag} must be between 1 and {max}, got {v}"
                )));
            }
            *slot = v;
            overrides.extend([format!("--{flag}"), v.to_string()]);
        }
    }
    let files = input_files(&args.scene)?;
    let frames = args
        .frames
        .as_deref()
        .map(|text| crate::part_cmd::parse_range("--frames", text))
        .transpose()?;
    let s = &builder.settings;
    let (width, height, spp) = (s.width, s.height, s.spp);
    let model = CostModel::measured(builder.memory_estimate());
    let (by, parts) = split(width, height, spp, args.parts, args.by, &model)
        .map_err(|e| Failure::usage(format!("--parts {}: {e}", args.parts)))?;
    let (part_seconds, merge_seconds) = model.estimate(width, height, spp, args.parts, by);
    let fixed_share = model.fixed_share(width, height, spp, args.parts, by);
    if fixed_share > 0.5 {
        eprintln!(
            "glint: note: each part would spend about {:.0}% of its time on fixed costs (start, \
             parse, BVH build: ~{:.2} s); fewer parts, or several pieces per process \
             (--piece), would waste less",
            fixed_share * 100.0,
            model.fixed_seconds
        );
    }

    let scene_name = args.scene.to_string_lossy().into_owned();
    let mut inputs = vec![args
        .scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| scene_name.clone())];
    inputs.extend(files.iter().map(|f| portable(f)));
    let frame_list: Vec<Option<u32>> = match frames {
        None => vec![None],
        Some((a, b)) => (a..b).map(Some).collect(),
    };
    let mut jobs = Vec::new();
    let mut merges = Vec::new();
    for frame in &frame_list {
        let mut outputs = Vec::new();
        for (j, coverage) in parts.iter().enumerate() {
            let name = format!("part-f{:04}-j{j:04}.glpart", frame.unwrap_or(0));
            let c = coverage.crop;
            let mut job_args = vec![
                "render".to_string(),
                scene_name.clone(),
                "--crop".into(),
                format!("{},{},{},{}", c.x0, c.y0, c.x1, c.y1),
                "--sample-range".into(),
                format!("{}..{}", coverage.samples.0, coverage.samples.1),
            ];
            job_args.extend(overrides.iter().cloned());
            if let Some(f) = frame {
                job_args.extend(["--frame".to_string(), f.to_string()]);
            }
            job_args.extend(["-o".to_string(), name.clone()]);
            jobs.push(serde_json::json!({
                "id": jobs.len(),
                "frame": frame,
                "args": job_args,
                "outputs": [name],
            }));
            outputs.push(name);
        }
        merges.push(serde_json::json!({ "frame": frame, "inputs": outputs }));
    }
    let plan = serde_json::json!({
        "glint_version": env!("CARGO_PKG_VERSION"),
        "scene": scene_name,
        "width": width,
        "height": height,
        "spp": spp,
        "by": by.name(),
        "frames": frames.map(|(a, b)| [a, b]),
        "inputs": inputs,
        "estimate": {
            "fixed_seconds": model.fixed_seconds,
            "part_seconds": part_seconds,
            "merge_seconds": merge_seconds,
        },
        "jobs": jobs,
        "merges": merges,
    });
    let text = serde_json::to_string_pretty(&plan).map_err(Failure::runtime)?;
    println!("{text}");
    Ok(())
}

/// A path with `/` separators, as the plan's consumers expect on every platform.
fn portable(path: &Path) -> String {
    path.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
        .replacen("//", "/", 1)
}
