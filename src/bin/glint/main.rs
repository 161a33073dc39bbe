//! The `glint` command line: a thin layer over the library (argument parsing, progress bar,
//! Ctrl-C, error reports and exit statuses).

mod bench_cmd;
mod check_cmd;
mod compare_cmd;
mod render_cmd;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene to a PNG or EXR image.
    Render(render_cmd::RenderArgs),
    /// Parse and validate a scene, and print a summary.
    Check {
        /// The scene file (TOML), or a glTF file (.gltf/.glb).
        scene: PathBuf,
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
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(args),
        Command::Check { scene } => check_cmd::run(&scene),
        Command::Bench(args) => bench_cmd::run(args),
        Command::Compare { a, b } => compare_cmd::run(&a, &b),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("glint: error: {}", failure.message);
            ExitCode::from(failure.status)
        }
    }
}
