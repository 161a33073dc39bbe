//! A stable-toolchain fuzzer for the glint targets: no coverage guidance, but the same target
//! functions as the libFuzzer entry points, fed with mutations of the corpus (bit flips, byte
//! edits, splices and TOML-aware token insertions).
//!
//! ```text
//! cargo run --release --no-default-features --bin stable_fuzz -- TARGET SECONDS [SEED]
//! ```
//!
//! Reads the seeds from `corpus/TARGET/`; every input that panics is written to
//! `artifacts/TARGET/crash-HASH` (replay it with `cargo fuzz run TARGET FILE`, or with this runner:
//! `stable_fuzz TARGET replay FILE`). `stable_fuzz checkpoint_decoder write-seed FILE` writes the
//! valid checkpoint the decoder's corpus starts from. The input being run is kept in
//! `artifacts/TARGET/in-progress` so that a crash the runner cannot catch (a stack overflow, an
//! abort) leaves it behind; it is removed on a clean exit.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Tokens worth inserting into scene files: structure and keys.
const TOML_TOKENS: &[&str] = &[
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\"",
    "\n",
    "[[objects]]\n",
    "[[lights]]\n",
    "[render]\n",
    "[camera]\n",
    "[materials.m]\n",
    "type = \"sphere\"\n",
    "type = \"plane\"\n",
    "type = \"triangle\"\n",
    "type = \"box\"\n",
    "type = \"quad\"\n",
    "type = \"disk\"\n",
    "type = \"rect\"\n",
    "type = \"point\"\n",
    "type = \"directional\"\n",
    "type = \"checker\"",
    "material = \"m\"\n",
    "radius = ",
    "center = [0, 0, 0]\n",
    "normal = [0, 0, 0]\n",
    "fov = ",
    "ior = ",
    "kt = [1, 1, 1]\n",
    "km = [1, 1, 1]\n",
    "gloss = ",
    "samples = ",
    "max_depth = ",
    "velocity = ",
    "shutter = [0, 1]\n",
    "aperture = ",
    "focus_distance = ",
    "filter = \"mitchell\"\n",
    "sampler = \"stratified\"\n",
];

/// Extreme numbers, for TOML and as text anywhere.
const NUMBER_TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "0",
    "1e-45",
    "1e-38",
    "3.4e38",
    "1e39",
    "1e19",
    "-1",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "1e300",
    "0.5",
    "179.9999",
    "1e-30",
];

/// xorshift64*: a small deterministic generator (the run is reproducible from its seed).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(input: &[u8], corpus: &[Vec<u8>], rng: &mut Rng) -> Vec<u8> {
    let mut data = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(data.len() + 1);
        match rng.below(8) {
            0 if !data.is_empty() => {
                let i = rng.below(data.len());
                data[i] ^= 1 << rng.below(8);
            }
            1 if !data.is_empty() => {
                let i = rng.below(data.len());
                data[i] = rng.next() as u8;
            }
            2 if !data.is_empty() => {
                let end = (at + 1 + rng.below(16)).min(data.len());
                data.drain(at.min(end)..end);
            }
            3 => {
                let token = if rng.below(3) == 0 {
                    NUMBER_TOKENS[rng.below(NUMBER_TOKENS.len())]
                } else {
                    TOML_TOKENS[rng.below(TOML_TOKENS.len())]
                };
                data.splice(at..at, token.bytes());
            }
            4 if !corpus.is_empty() => {
                // splice a piece of another input
                let other = &corpus[rng.below(corpus.len())];
                if !other.is_empty() {
                    let from = rng.below(other.len());
                    let to = (from + 1 + rng.below(64)).min(other.len());
                    data.splice(at..at, other[from..to].iter().copied());
                }
            }
            5 if !data.is_empty() => {
                // duplicate a run (repeated tables, deep nesting)
                let end = (at + 1 + rng.below(32)).min(data.len());
                let piece: Vec<u8> = data[at.min(end)..end].to_vec();
                for _ in 0..1 + rng.below(8) {
                    data.splice(at..at, piece.iter().copied());
                }
            }
            6 => {
                // replace a number-looking run with an extreme token
                let token = NUMBER_TOKENS[rng.below(NUMBER_TOKENS.len())];
                let end = data[at..]
                    .iter()
                    .position(|b| !(b.is_ascii_digit() || *b == b'.' || *b == b'-'))
                    .map_or(data.len(), |p| at + p);
                data.splice(at..end, token.bytes());
            }
            _ => {
                let i = rng.below(data.len() + 1);
                data.insert(i, rng.next() as u8);
            }
        }
    }
    data.truncate(1 << 16);
    data
}

fn hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn read_corpus(folder: &Path) -> Vec<Vec<u8>> {
    let mut inputs: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(folder)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .filter(|e| e.path().is_file())
                .filter_map(|e| Some((e.path(), std::fs::read(e.path()).ok()?)))
                .collect()
        })
        .unwrap_or_default();
    inputs.sort();
    inputs.into_iter().map(|(_, bytes)| bytes).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: stable_fuzz TARGET SECONDS [SEED] | stable_fuzz TARGET replay FILE... | \
                 stable_fuzz checkpoint_decoder write-seed FILE";
    let Some(target) = args.first() else {
        eprintln!("{usage}\ntargets: {}", glint_fuzz::TARGETS.join(", "));
        std::process::exit(2);
    };
    if !glint_fuzz::TARGETS.contains(&target.as_str()) {
        eprintln!(
            "unknown target `{target}`; targets: {}",
            glint_fuzz::TARGETS.join(", ")
        );
        std::process::exit(2);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if args.get(1).map(String::as_str) == Some("write-seed") && target == "checkpoint_decoder" {
        let file = args.get(2).expect("write-seed needs a file");
        std::fs::write(file, glint_fuzz::checkpoint_seed()).expect("cannot write the seed");
        return;
    }
    if args.get(1).map(String::as_str) == Some("replay") {
        for file in &args[2..] {
            let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{file}: {e}"));
            glint_fuzz::run_target(target, &bytes);
            println!("{file}: ok");
        }
        return;
    }
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seed: u64 = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x9e37_79b9_7f4a_7c15);
    let mut corpus = read_corpus(&root.join("corpus").join(target));
    if corpus.is_empty() {
        corpus.push(Vec::new());
    }
    let artifacts = root.join("artifacts").join(target);
    std::fs::create_dir_all(&artifacts).expect("cannot create the artifacts folder");
    let in_progress = artifacts.join("in-progress");

    // report each panic location once, not every input
    let last_panic = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    {
        let last_panic = last_panic.clone();
        std::panic::set_hook(Box::new(move |info| {
            *last_panic.lock().unwrap() = info.to_string();
        }));
    }
    let mut rng = Rng(seed | 1);
    let mut crashes = BTreeMap::<String, PathBuf>::new();
    let start = Instant::now();
    let mut runs = 0u64;
    let deadline = Duration::from_secs_f64(seconds);
    while start.elapsed() < deadline {
        let base = &corpus[rng.below(corpus.len())];
        let input = if runs < corpus.len() as u64 {
            corpus[runs as usize].clone()
        } else {
            mutate(base, &corpus, &mut rng)
        };
        let _ = std::fs::write(&in_progress, &input);
        let result = catch_unwind(AssertUnwindSafe(|| glint_fuzz::run_target(target, &input)));
        runs += 1;
        if result.is_err() {
            let message = last_panic.lock().unwrap().clone();
            let location = message.lines().next().unwrap_or_default().to_string();
            if let std::collections::btree_map::Entry::Vacant(entry) = crashes.entry(location) {
                let path = artifacts.join(format!("crash-{:016x}", hash(&input)));
                std::fs::write(&path, &input).expect("cannot save the crash");
                eprintln!("CRASH {}: {message}", path.display());
                entry.insert(path);
            }
        } else if rng.below(64) == 0 && input.len() < 4096 && corpus.len() < 4096 {
            // keep some survivors as new bases, so that mutations compound
            corpus.push(input);
        }
    }
    let _ = std::fs::remove_file(&in_progress);
    println!(
        "{target}: {runs} inputs in {:.1} s (seed {seed}), {} distinct crashes",
        start.elapsed().as_secs_f64(),
        crashes.len()
    );
    if !crashes.is_empty() {
        std::process::exit(1);
    }
}
