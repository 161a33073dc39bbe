//! `glint plan SCENE --parts N [--by tiles|samples|auto] [--frames A..B]`: prints the part jobs
//! of a render as JSON (the format is in `docs/farm.md`), so that every engine adapter shares one
//! splitting logic.

use std::path::{Path, PathBuf};

use glint::farm::plan::{pieces_of_job, split, CostModel, SplitBy, MAX_FIXED_SHARE};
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
    #[arg(long, value_parser = crate::args::resolution, allow_hyphen_values = true)]
    pub width: Option<u32>,
    /// Image height (overrides [render] height; passed on to every job).
    #[arg(long, value_parser = crate::args::resolution, allow_hyphen_values = true)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides [render] spp; passed on to every job).
    #[arg(long, value_parser = crate::args::spp, allow_hyphen_values = true)]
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
    // the values were range-checked by the command line's parsers (`crate::args`)
    let mut overrides: Vec<String> = Vec::new();
    let settings = &mut builder.settings;
    for (flag, value, slot) in [
        ("width", args.width, &mut settings.width),
        ("height", args.height, &mut settings.height),
        ("spp", args.spp, &mut settings.spp),
    ] {
        if let Some(v) = value {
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
    let triangles = triangle_count(&builder);
    let model = CostModel::measured(triangles);
    let parts_error = |e: String| Failure::usage(format!("--parts {}: {e}", args.parts));
    let decision = model
        .plan(width, height, spp, args.parts, args.by)
        .map_err(parts_error)?;
    let (by, parts) =
        split(width, height, spp, decision.pieces, decision.by, &model).map_err(parts_error)?;
    if decision.fixed_share > MAX_FIXED_SHARE {
        let advice = if args.by == SplitBy::Auto {
            "the whole render costs less than that, so one process renders it"
        } else {
            "fewer parts, or several pieces per process (--piece), would waste less; `--by auto` \
             plans that"
        };
        eprintln!(
            "glint: note: each part would spend about {:.0}% of its time on fixed costs (start, \
             parse, mesh load, BVH build: ~{:.2} s); {advice}",
            decision.fixed_share * 100.0,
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
        let name = |j: usize| format!("part-f{:04}-j{j:04}.glpart", frame.unwrap_or(0));
        for job in 0..decision.jobs {
            let pieces: Vec<usize> = pieces_of_job(job, decision.jobs, decision.pieces)
                .map(|j| j as usize)
                .collect();
            let mut job_args = vec!["render".to_string(), scene_name.clone()];
            if let [j] = pieces[..] {
                let c = parts[j].crop;
                job_args.extend([
                    "--crop".into(),
                    format!("{},{},{},{}", c.x0, c.y0, c.x1, c.y1),
                    "--sample-range".into(),
                    format!("{}..{}", parts[j].samples.0, parts[j].samples.1),
                ]);
            } else {
                // one process, several pieces: the fixed cost is paid once
                for &j in &pieces {
                    job_args.extend(["--piece".to_string(), format!("{}:{}", parts[j], name(j))]);
                }
            }
            job_args.extend(overrides.iter().cloned());
            if let Some(f) = frame {
                job_args.extend(["--frame".to_string(), f.to_string()]);
            }
            if let [j] = pieces[..] {
                job_args.extend(["-o".to_string(), name(j)]);
            }
            let outputs: Vec<String> = pieces.iter().map(|&j| name(j)).collect();
            jobs.push(serde_json::json!({
                "id": jobs.len(),
                "frame": frame,
                "args": job_args,
                "outputs": outputs,
            }));
        }
        let inputs: Vec<String> = (0..parts.len()).map(name).collect();
        merges.push(serde_json::json!({ "frame": frame, "inputs": inputs }));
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
        "parts": decision.pieces,
        "requested_parts": args.parts,
        "reason": decision.reason,
        "estimated_fixed_seconds": model.fixed_seconds,
        "estimate": {
            "fixed_seconds": model.fixed_seconds,
            "part_seconds": decision.job_seconds,
            "merge_seconds": decision.merge_seconds,
            "fixed_share": decision.fixed_share,
            "triangles": triangles,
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

/// Mesh triangles the scene loads and builds BVHs for: each mesh once, however often instanced.
fn triangle_count(builder: &glint::scene_file::SceneDraft) -> u64 {
    builder
        .geometries()
        .iter()
        .map(|g| match g {
            glint::scene::GeometryDraft::Mesh(mesh, _) => mesh.triangles.len() as u64,
            _ => 0,
        })
        .sum()
}
