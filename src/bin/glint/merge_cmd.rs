//! `glint merge PART... -o OUT.png|OUT.exr [--heatmap H.png] [--allow-incomplete]`: adds the
//! parts of a render into one film (and, for parts rendered with `--aov`, one AOV film) and
//! writes the image and its AOVs, the exact bytes a one-machine render would have written.
//!
//! Every part's header is read and checked first (same render, no overlaps, full coverage), so a
//! refusal costs no sums; then the parts are streamed one at a time into the film. Memory is one
//! film (and its AOV sums) plus one part's read buffer.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glint::aov::{Aov, AovFilm};
use glint::farm::coverage::{first_overlap, missing, Coverage};
use glint::farm::part::{PartHeader, PartReader};
use glint::film::Film;
use glint::image_io::ImageFormat;

use crate::render_aov::write_film_outputs;
use crate::Failure;

/// How many missing regions an error lists before summing up the rest.
const MISSING_LISTED: usize = 8;

/// Arguments of `glint merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The parts (.glpart files written by `glint render`), in any order.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// The image to write: .png (8-bit sRGB) or .exr (linear float).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Write the image even if the parts leave pixels or samples uncovered: every pixel is
    /// normalised by the samples it has, and pixels without any are black.
    #[arg(long)]
    pub allow_incomplete: bool,
    /// Also write the rays traced per pixel as a colour-mapped PNG heat map with a legend (the
    /// parts must have been rendered with `--aov cost`).
    #[arg(long, value_name = "FILE.png")]
    pub heatmap: Option<PathBuf>,
    /// No summary line.
    #[arg(long)]
    pub quiet: bool,
}

/// Checks the parts, merges them and writes the image.
pub fn run(args: MergeArgs) -> Result<(), Failure> {
    let started = Instant::now();
    let output = &args.output;
    if ImageFormat::from_path(output).is_none() {
        return Err(Failure::usage(format!(
            "{}: unsupported output format (use .png or .exr)",
            output.display()
        )));
    }
    if let Some(folder) = output.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !folder.is_dir() {
            return Err(Failure::usage(format!(
                "{}: cannot write: the folder {} does not exist",
                output.display(),
                folder.display()
            )));
        }
    }
    let headers = read_headers(&args.parts)?;
    let first = &headers[0];
    if let Some(heatmap) = &args.heatmap {
        if !first.aovs.contains(Aov::Cost) {
            return Err(Failure::usage(format!(
                "--heatmap {}: needs the ray counts, but the parts were rendered without \
                 `--aov cost` (their AOVs: {})",
                heatmap.display(),
                first.aovs
            )));
        }
        if ImageFormat::from_path(heatmap) != Some(ImageFormat::Png) {
            return Err(Failure::usage(format!(
                "--heatmap {}: the heat map is a PNG (use a .png name)",
                heatmap.display()
            )));
        }
    }
    let full = Coverage::full(first.width, first.height, first.spp);
    let coverages: Vec<Coverage> = headers.iter().map(|h| h.coverage).collect();
    if let Some((i, j)) = first_overlap(&coverages) {
        let common = coverages[i].intersection(&coverages[j]);
        return Err(Failure::usage(format!(
            "{}: overlaps {} (both cover {common}, as X0,Y0,X1,Y1:A..B); each pixel sample may \
             come from one part only",
            args.parts[j].display(),
            args.parts[i].display()
        )));
    }
    let covered: u128 = coverages.iter().map(Coverage::volume).sum();
    let holes = if covered == full.volume() {
        Vec::new()
    } else {
        missing(full, &coverages)
    };
    if !holes.is_empty() {
        let listed: Vec<String> = holes
            .iter()
            .take(MISSING_LISTED)
            .map(Coverage::to_string)
            .collect();
        let more = holes.len().saturating_sub(MISSING_LISTED);
        let percent = 100.0 * (full.volume() - covered) as f64 / full.volume() as f64;
        let description = format!(
            "the parts leave {percent:.3}% of the {}x{} render at {} spp uncovered, missing \
             (X0,Y0,X1,Y1:A..B) {}{}",
            first.width,
            first.height,
            first.spp,
            listed.join(" "),
            if more > 0 {
                format!(" and {more} more regions")
            } else {
                String::new()
            }
        );
        if !args.allow_incomplete {
            return Err(Failure::usage(format!(
                "{}: {description}; render them with `glint render SCENE --piece \
                 X0,Y0,X1,Y1:A..B:NAME.glpart`, or write what there is with --allow-incomplete",
                output.display()
            )));
        }
        if !args.quiet {
            eprintln!("glint: warning: {description}");
        }
    }

    let mut film = Film::new(first.width, first.height);
    let mut aov =
        (!first.aovs.is_empty()).then(|| AovFilm::new(first.aovs, first.width, first.height));
    for path in &args.parts {
        // opened again: only one part is open, and buffered, at a time
        let reader = PartReader::open(path).map_err(Failure::usage)?;
        reader
            .add_to(&mut film, aov.as_mut())
            .map_err(|problem| Failure::usage(format!("{}: {problem}", path.display())))?;
    }
    write_film_outputs(output, args.heatmap.as_deref(), &film, aov.as_ref())?;
    if !args.quiet {
        eprintln!(
            "glint: merged {} parts into {} ({}x{}, {} spp) in {:.2} s",
            args.parts.len(),
            output.display(),
            first.width,
            first.height,
            first.spp,
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// Every part's header, checked to belong to the same render as the first.
fn read_headers(paths: &[PathBuf]) -> Result<Vec<PartHeader>, Failure> {
    let mut headers: Vec<PartHeader> = Vec::with_capacity(paths.len());
    for (i, path) in paths.iter().enumerate() {
        if let Some(j) = paths[..i].iter().position(|p| same_file(p, path)) {
            return Err(Failure::usage(format!(
                "{}: given twice (also as argument {})",
                path.display(),
                j + 1
            )));
        }
        let header = PartReader::open(path)
            .map_err(Failure::usage)?
            .header()
            .clone();
        if let Some(first) = headers.first() {
            if !first.same_render(&header) {
                return Err(Failure::usage(format!(
                    "{}: belongs to a different render than {} ({})",
                    path.display(),
                    paths[0].display(),
                    first.differences(&header).join("; ")
                )));
            }
        }
        headers.push(header);
    }
    Ok(headers)
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b
        || matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(x), Ok(y)) if x == y
        )
}
