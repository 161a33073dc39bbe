//! The `glint` command line: a thin layer over the library (argument parsing, progress bar,
//! Ctrl-C, error reports and exit statuses).

mod advice;
mod args;
mod bench_cmd;
mod check_cmd;
mod check_lights;
mod compare_cmd;
mod explain_cmd;
mod merge_cmd;
mod part_cmd;
mod plan_cmd;
mod render_aov;
mod render_cmd;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// When the command started, for the statistics' `wall_seconds`.
pub static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();

/// Exit status for a runtime failure (e.g. the output cannot be written).
pub const EXIT_RUNTIME: u8 = 1;
/// Exit status for a bad command line or a bad scene.
pub const EXIT_USAGE: u8 = 2;

/// glint — a CPU ray tracer for Whitted and distribution ray tracing.
#[derive(Parser, Debug)]
#[command(name = "glint", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// parsed once per run: the size of the render variant does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene to a PNG or EXR image.
    Render(render_cmd::RenderArgs),
    /// Parse and validate a scene, and print a summary.
    Check {
        /// The scene file (TOML), or a glTF file (.gltf/.glb).
        scene: PathBuf,
        /// Also list the files the scene reads (meshes, glTF buffers and images). The loader's
        /// notes are printed always, as `warning:` lines.
        #[arg(long)]
        verbose: bool,
    },
    /// Build the BVH of a mesh and trace a fixed ray set against it; prints one JSON object.
    Bench(bench_cmd::BenchArgs),
    /// Compare two EXR images: prints their RMS and largest absolute difference as JSON.
    Compare {
        /// First image (.exr).
        a: PathBuf,
        /// Second image (.exr), of the same size.
        b: PathBuf,
    },
    /// Merge the parts of a render (.glpart files) into the image a one-machine render writes.
    Merge(merge_cmd::MergeArgs),
    /// Split a render into part jobs for a farm; prints them as JSON.
    Plan(plan_cmd::PlanArgs),
    /// Print the tree of rays behind one pixel sample (text, JSON or an SVG drawing).
    Explain(explain_cmd::ExplainArgs),
}

/// A failure with the exit status it maps to.
pub struct Failure {
    /// Exit status.
    pub status: u8,
    /// The one message printed on stderr.
    pub message: String,
}

impl Failure {
    /// A bad command line or scene (exit 2).
    pub fn usage(message: impl ToString) -> Self {
        Failure {
            status: EXIT_USAGE,
            message: message.to_string(),
        }
    }

    /// A runtime failure (exit 1).
    pub fn runtime(message: impl ToString) -> Self {
        Failure {
            status: EXIT_RUNTIME,
            message: message.to_string(),
        }
    }
}

fn main() -> ExitCode {
    STARTED.get_or_init(std::time::Instant::now);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            let subcommand = std::env::args()
                .nth(1)
                .filter(|a| ["render", "check", "bench", "compare"].contains(&a.as_str()));
            match args::refusal(error, subcommand.as_deref()) {
                args::Refusal::Show(shown) => shown.exit(),
                args::Refusal::Error(message) => {
                    eprintln!("glint: error: {message}");
                    return ExitCode::from(EXIT_USAGE);
                }
            }
        }
    };
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(args),
        Command::Check { scene, verbose } => check_cmd::run(&scene, verbose),
        Command::Bench(args) => bench_cmd::run(args),
        Command::Compare { a, b } => compare_cmd::run(&a, &b),
        Command::Merge(args) => merge_cmd::run(args),
        Command::Plan(args) => plan_cmd::run(args),
        Command::Explain(args) => explain_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("glint: error: {}", failure.message);
            ExitCode::from(failure.status)
        }
    }
}
