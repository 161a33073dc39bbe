//! `glint explain SCENE --pixel X,Y`: the tree of rays behind pixel samples, as text, JSON or
//! an SVG drawing (see docs/explain.md).

use std::path::{Path, PathBuf};

use glint::explain::{json, svg, text, ExplainError, Explainer, SampleTree};
use glint::image_io::{write_atomically, WriteError};
use glint::scene::Scene;
use glint::scene_file::load_scene;

use crate::Failure;

/// Most pixel samples one `glint explain` traces (a crop times the samples), to keep the output
/// readable and the SVG small.
pub const MAX_EXPLAINED: u64 = 4096;

/// Arguments of `glint explain`.
#[derive(clap::Args, Debug)]
pub struct ExplainArgs {
    /// The scene file (TOML), or a glTF file (.gltf/.glb).
    pub scene: PathBuf,
    /// The pixel, as column,row from the top left.
    #[arg(long, value_name = "X,Y", conflicts_with = "crop")]
    pub pixel: Option<String>,
    /// Every pixel of the window [X0, X1) × [Y0, Y1); the SVG then shows their first bounces.
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub crop: Option<String>,
    /// The sample index within the pixel (default 0).
    #[arg(long, value_name = "K", conflicts_with = "samples")]
    pub sample: Option<String>,
    /// Samples 0 to N-1 of the pixel, one tree each.
    #[arg(long, value_name = "N")]
    pub samples: Option<String>,
    /// Print the trees as JSON (schema in docs/explain.md) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also draw the trees over a projection of the scene into this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// Whole numbers separated by commas, exactly `count` of them.
fn numbers(flag: &str, text: &str, what: &str, count: usize) -> Result<Vec<u32>, Failure> {
    let parsed: Vec<Option<u32>> = text.split(',').map(|v| v.trim().parse().ok()).collect();
    if parsed.len() != count || parsed.iter().any(Option::is_none) {
        return Err(Failure::usage(format!(
            "--{flag}: expected {what} ({count} whole numbers separated by commas), got `{text}`"
        )));
    }
    Ok(parsed.into_iter().flatten().collect())
}

fn load(path: &Path) -> Result<Scene, Failure> {
    if glint::scene_file::gltf::is_gltf_path(path) {
        let (builder, _) =
            glint::scene_file::gltf::load_standalone(path).map_err(Failure::usage)?;
        glint::scene_file::SceneDraft::from_builder(builder, path)
            .build()
            .map_err(Failure::usage)
    } else {
        load_scene(path).map_err(crate::advice::scene_failure)
    }
}

/// Runs `glint explain`.
pub fn run(args: ExplainArgs) -> Result<(), Failure> {
    let pixels: Vec<(u32, u32)> =
        match (&args.pixel, &args.crop) {
            (Some(p), None) => {
                let v = numbers("pixel", p, "a pixel X,Y", 2)?;
                vec![(v[0], v[1])]
            }
            (None, Some(c)) => {
                let v = numbers("crop", c, "a window X0,Y0,X1,Y1", 4)?;
                if v[0] >= v[2] || v[1] >= v[3] {
                    return Err(Failure::usage(format!(
                        "--crop: the window {c} is empty (X0 must be below X1 and Y0 below Y1)"
                    )));
                }
                (v[1]..v[3])
                    .flat_map(|y| (v[0]..v[2]).map(move |x| (x, y)))
                    .collect()
            }
            _ => return Err(Failure::usage(
                "give the pixel to explain with --pixel X,Y, or a window with --crop X0,Y0,X1,Y1",
            )),
        };
    let samples: Vec<u32> = match (&args.sample, &args.samples) {
        (Some(k), _) => numbers("sample", k, "a sample index", 1)?,
        (None, Some(n)) => {
            let n = numbers("samples", n, "a sample count", 1)?[0];
            if n == 0 {
                return Err(Failure::usage("--samples: must be at least 1, got 0"));
            }
            (0..n).collect()
        }
        (None, None) => vec![0],
    };
    let total = pixels.len() as u64 * samples.len() as u64;
    if total > MAX_EXPLAINED {
        return Err(Failure::usage(format!(
            "{total} pixel samples asked for; glint explain traces at most {MAX_EXPLAINED} \
             (use a smaller --crop or fewer --samples)"
        )));
    }
    let scene = load(&args.scene)?;
    let explainer = Explainer::new(&scene);
    let mut trees: Vec<SampleTree> = Vec::with_capacity(total as usize);
    for &(x, y) in &pixels {
        for &k in &samples {
            let tree = explainer.sample(x, y, k).map_err(|e| {
                let flag = match e {
                    ExplainError::Pixel { .. } if args.crop.is_some() => "--crop",
                    ExplainError::Pixel { .. } => "--pixel",
                    ExplainError::Sample { .. } if args.samples.is_some() => "--samples",
                    ExplainError::Sample { .. } => "--sample",
                };
                Failure::usage(format!("{flag}: {e} of {}", args.scene.display()))
            })?;
            trees.push(tree);
        }
    }
    if let Some(path) = &args.svg {
        let detail = if args.crop.is_some() {
            svg::Detail::FirstBounce
        } else {
            svg::Detail::Full
        };
        let drawing = svg::draw(&scene, &trees, detail);
        write_atomically(path, |temporary| {
            std::fs::write(temporary, drawing.as_bytes()).map_err(WriteError::Io)
        })
        .map_err(|e| Failure::runtime(format!("cannot write {}: {e}", path.display())))?;
    }
    if args.json {
        let document = json::document(&trees);
        println!(
            "{}",
            serde_json::to_string_pretty(&document).unwrap_or_default()
        );
    } else {
        print!("{}", text::render_all(&trees));
    }
    Ok(())
}
