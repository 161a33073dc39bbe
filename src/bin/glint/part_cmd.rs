//! `glint render … -o NAME.glpart` and `--piece`: render parts of a render for a farm (see
//! `docs/farm.md`). The scene is parsed and its BVHs are built once for all the pieces.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use glint::checkpoint::RenderIdentity;
use glint::farm::coverage::Coverage;
use glint::farm::part::{self, is_part_path, PartHeader};
use glint::image_io::temporary_path_for;
use glint::render::{render, Crop, Outcome, RenderOptions, RenderState};

use crate::render_cmd::{RenderArgs, EXIT_INTERRUPTED};
use crate::Failure;

/// The part flags of `glint render`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PartArgs {
    /// Render only the pixel window [X0, X1) x [Y0, Y1); needs -o NAME.glpart.
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub crop: Option<String>,
    /// Render only samples A to B-1 of every pixel; needs -o NAME.glpart.
    #[arg(long, value_name = "A..B")]
    pub sample_range: Option<String>,
    /// Render a part to a file; repeat it to render several parts in one process (the scene is
    /// parsed and built once). `*` stands for the whole image or all samples, e.g. '*:0..16:a.glpart'.
    #[arg(long, value_name = "X0,Y0,X1,Y1:A..B:NAME.glpart")]
    pub piece: Vec<String>,
}

/// True when the command line asks for parts rather than an image.
pub fn wants_parts(args: &RenderArgs) -> bool {
    let p = &args.part;
    !p.piece.is_empty()
        || p.crop.is_some()
        || p.sample_range.is_some()
        || args.output.as_deref().is_some_and(is_part_path)
}

/// One part to render: what it covers (`None`: the whole image or every sample) and its file.
struct Piece {
    crop: Option<Crop>,
    samples: Option<(u32, u32)>,
    output: PathBuf,
}

/// Renders every requested part and writes each as soon as it is complete.
pub fn run(args: RenderArgs) -> Result<(), Failure> {
    let pieces = pieces(&args)?;
    for (flag, given) in [
        ("--resume", args.resume.is_some()),
        ("--checkpoint-every", args.checkpoint_every.is_some()),
        ("--time-limit", args.time_limit.is_some()),
        ("--stats", args.stats.is_some()),
    ] {
        if given {
            return Err(Failure::usage(format!(
                "{flag} is not available when rendering parts (a farm re-runs a part that did \
                 not finish)"
            )));
        }
    }
    // a part is no image: it has nothing to preview, and its heat map is drawn by the merge
    for (flag, given, instead) in [
        (
            "--heatmap",
            args.heatmap.is_some(),
            "give --aov cost to the parts and --heatmap to `glint merge`",
        ),
        (
            "--preview-every",
            args.preview_every.is_some(),
            "render the image with --preview-every instead",
        ),
    ] {
        if given {
            return Err(Failure::usage(format!(
                "{flag} is not available when rendering parts (a part is not an image); {instead}"
            )));
        }
    }
    let aovs = args.aov.unwrap_or_default();
    for piece in &pieces {
        check_output_folder(&piece.output)?;
    }
    let scene = crate::render_cmd::load(&args)?;
    let s = scene.settings();
    let (width, height, spp) = (s.width, s.height, s.spp);
    // validated against the scene after the command line's overrides
    let coverages = pieces
        .iter()
        .map(|piece| coverage_of(piece, width, height, spp))
        .collect::<Result<Vec<_>, _>>()?;
    let identity = RenderIdentity::of(&scene, None, None);

    let cancel = Arc::new(AtomicBool::new(false));
    install_interrupt_handler(
        cancel.clone(),
        pieces
            .iter()
            .map(|p| temporary_path_for(&p.output))
            .collect(),
    );
    // the test hook of `glint render`: act as if Ctrl-C were pressed after N tile-passes
    let passes = std::sync::atomic::AtomicU64::new(0);
    let count_passes = |_: &glint::render::Progress| {
        let done = passes.fetch_add(1, Ordering::Relaxed) + 1;
        if args.test_cancel_after.is_some_and(|n| done >= n) {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    for (piece, coverage) in pieces.iter().zip(coverages) {
        let started = Instant::now();
        let options = RenderOptions {
            threads: args.threads,
            crop: Some(coverage.crop),
            sample_range: Some(coverage.samples),
            cancel: Some(&cancel),
            progress: Some(&count_passes),
            aovs,
            ..RenderOptions::default()
        };
        // the film of the crop alone: a 4K part of a few tiles need not hold 4K of sums
        let state =
            RenderState::for_crop_with_aovs(&scene, coverage.crop, coverage.samples.0, aovs);
        let result = render(&scene, &options, Some(state)).map_err(Failure::usage)?;
        if result.outcome != Outcome::Complete || cancel.load(Ordering::SeqCst) {
            return Err(Failure {
                status: EXIT_INTERRUPTED,
                message: format!(
                    "render interrupted; {} was not written (exit status {EXIT_INTERRUPTED})",
                    piece.output.display()
                ),
            });
        }
        let header = PartHeader::new(&identity, coverage).with_aovs(aovs);
        let state = &result.state;
        part::write(&piece.output, &header, &state.film, state.aov.as_ref())
            .map_err(Failure::runtime)?;
        if !args.quiet {
            eprintln!(
                "glint: wrote {} ({coverage} of {width}x{height}, {spp} spp) in {:.2} s",
                piece.output.display(),
                started.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}

/// The pieces of the command line: the `--piece` list, or one from --crop, --sample-range, -o.
fn pieces(args: &RenderArgs) -> Result<Vec<Piece>, Failure> {
    let p = &args.part;
    if p.piece.is_empty() {
        let output =
            match &args.output {
                Some(path) if is_part_path(path) => path.clone(),
                _ => return Err(Failure::usage(
                    "--crop and --sample-range render a part: give its file with -o NAME.glpart",
                )),
            };
        return Ok(vec![Piece {
            crop: p
                .crop
                .as_deref()
                .map(|t| parse_crop("--crop", t))
                .transpose()?,
            samples: p
                .sample_range
                .as_deref()
                .map(|t| parse_range("--sample-range", t))
                .transpose()?,
            output,
        }]);
    }
    let mut out: Vec<Piece> = Vec::new();
    for text in &p.piece {
        let piece = parse_piece(text)?;
        if out.iter().any(|other| other.output == piece.output) {
            return Err(Failure::usage(format!(
                "--piece {text}: {} is the file of another piece too",
                piece.output.display()
            )));
        }
        out.push(piece);
    }
    if args.output.is_some() || p.crop.is_some() || p.sample_range.is_some() {
        return Err(Failure::usage(
            "--piece names its own crop, samples and file: leave out -o, --crop and --sample-range",
        ));
    }
    Ok(out)
}

/// `X0,Y0,X1,Y1:A..B:NAME.glpart`, either of the first two may be `*`.
fn parse_piece(text: &str) -> Result<Piece, Failure> {
    let flag = format!("--piece {text}");
    let mut fields = text.splitn(3, ':');
    let (Some(crop), Some(samples), Some(file)) = (fields.next(), fields.next(), fields.next())
    else {
        return Err(Failure::usage(format!(
            "{flag}: expected X0,Y0,X1,Y1:A..B:NAME.glpart (`*` for the whole image or all samples)"
        )));
    };
    let output = PathBuf::from(file);
    if !is_part_path(&output) {
        return Err(Failure::usage(format!(
            "{flag}: the file must end in .glpart, got `{file}`"
        )));
    }
    Ok(Piece {
        crop: (crop != "*").then(|| parse_crop(&flag, crop)).transpose()?,
        samples: (samples != "*")
            .then(|| parse_range(&flag, samples))
            .transpose()?,
        output,
    })
}

/// `X0,Y0,X1,Y1` as four integers (checked against the image later).
fn parse_crop(flag: &str, text: &str) -> Result<Crop, Failure> {
    let numbers: Vec<Option<u32>> = text.split(',').map(|v| v.trim().parse().ok()).collect();
    match numbers.as_slice() {
        [Some(x0), Some(y0), Some(x1), Some(y1)] => Ok(Crop {
            x0: *x0,
            y0: *y0,
            x1: *x1,
            y1: *y1,
        }),
        _ => Err(Failure::usage(format!(
            "{flag}: expected a crop X0,Y0,X1,Y1 of four whole numbers, got `{text}`"
        ))),
    }
}

/// `A..B` (half-open) or `A..=B` (inclusive), as the half-open `(A, B)`.
pub fn parse_range(flag: &str, text: &str) -> Result<(u32, u32), Failure> {
    let syntax = || {
        Failure::usage(format!(
            "{flag}: expected a range A..B (A to B-1) or A..=B, got `{text}`"
        ))
    };
    let (a, b) = text.split_once("..").ok_or_else(syntax)?;
    let a: u32 = a.trim().parse().map_err(|_| syntax())?;
    let (b, inclusive) = match b.strip_prefix('=') {
        Some(b) => (b, true),
        None => (b, false),
    };
    let b: u32 = b.trim().parse().map_err(|_| syntax())?;
    let b = if inclusive {
        b.checked_add(1).ok_or_else(syntax)?
    } else {
        b
    };
    if a >= b {
        return Err(Failure::usage(format!(
            "{flag}: the range `{text}` is empty (A must be less than B)"
        )));
    }
    Ok((a, b))
}

/// The piece's coverage, checked to lie inside the render.
fn coverage_of(piece: &Piece, width: u32, height: u32, spp: u32) -> Result<Coverage, Failure> {
    let name = piece.output.display();
    let full = Coverage::full(width, height, spp);
    let crop = piece.crop.unwrap_or(full.crop);
    if !(crop.x0 < crop.x1 && crop.y0 < crop.y1) {
        return Err(Failure::usage(format!(
            "{name}: the crop {},{},{},{} is empty (X0 < X1 and Y0 < Y1 are needed)",
            crop.x0, crop.y0, crop.x1, crop.y1
        )));
    }
    if crop.x1 > width || crop.y1 > height {
        return Err(Failure::usage(format!(
            "{name}: the crop {},{},{},{} reaches outside the {width}x{height} image",
            crop.x0, crop.y0, crop.x1, crop.y1
        )));
    }
    let samples = piece.samples.unwrap_or(full.samples);
    if samples.1 > spp {
        return Err(Failure::usage(format!(
            "{name}: the sample range {}..{} goes beyond the render's {spp} samples per pixel",
            samples.0, samples.1
        )));
    }
    Ok(Coverage { crop, samples })
}

/// Refuses an output whose folder does not exist, before any rendering.
fn check_output_folder(output: &Path) -> Result<(), Failure> {
    let folder = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => return Ok(()),
    };
    if !folder.is_dir() {
        return Err(Failure::usage(format!(
            "{}: cannot write the part: the folder {} does not exist",
            output.display(),
            folder.display()
        )));
    }
    Ok(())
}

/// Ctrl-C, SIGTERM and SIGHUP stop the render after the tiles in progress; the unfinished part is
/// not written (a farm re-runs it). A second one exits at once.
fn install_interrupt_handler(cancel: Arc<AtomicBool>, temporaries: Vec<PathBuf>) {
    let presses = std::sync::atomic::AtomicUsize::new(0);
    let _ = ctrlc::set_handler(move || {
        if presses.fetch_add(1, Ordering::SeqCst) > 0 {
            for temporary in &temporaries {
                let _ = std::fs::remove_file(temporary);
            }
            std::process::exit(EXIT_INTERRUPTED.into());
        }
        cancel.store(true, Ordering::SeqCst);
    });
}
