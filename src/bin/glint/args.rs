//! Parsers of command-line values and the one-line report of a bad command line.
//!
//! Numbers are parsed here rather than by clap's integer parsers so that a value out of range gets
//! glint's own range (e.g. `1 to 16384` for `--width`), never the integer type's, and a negative
//! number is a value (`--width -5`), not an unknown flag.

use clap::error::ErrorKind;

use glint::scene_file::Limits;

/// Parses a whole number in `min..=max`, naming the range when it is not.
fn whole_number(text: &str, min: u64, max: u64) -> Result<u64, String> {
    let out_of_range = || format!("must be a whole number from {min} to {max}, got `{text}`");
    let trimmed = text.trim();
    if let Ok(v) = trimmed.parse::<u64>() {
        return if (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(out_of_range())
        };
    }
    // a negative or huge integer is out of range; anything else is not a number
    if trimmed.parse::<i128>().is_ok() {
        Err(out_of_range())
    } else {
        Err(format!(
            "expected a whole number from {min} to {max}, got `{text}`"
        ))
    }
}

/// `--width`, `--height`: 1 to the largest resolution a scene may ask for.
pub fn resolution(text: &str) -> Result<u32, String> {
    whole_number(text, 1, Limits::default().max_resolution.into()).map(|v| v as u32)
}

/// `--spp`: 1 to the largest sample count.
pub fn spp(text: &str) -> Result<u32, String> {
    whole_number(text, 1, Limits::default().max_spp.into()).map(|v| v as u32)
}

/// `--max-depth`: 0 to the deepest recursion.
pub fn max_depth(text: &str) -> Result<u32, String> {
    whole_number(text, 0, Limits::default().max_depth.into()).map(|v| v as u32)
}

/// `--seed`: any 64-bit unsigned number.
pub fn seed(text: &str) -> Result<u64, String> {
    whole_number(text, 0, u64::MAX)
}

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: u64 = 4096;

/// `--threads`: 0 (one per core, as when the flag is absent) to [`MAX_THREADS`].
pub fn threads(text: &str) -> Result<usize, String> {
    whole_number(text, 0, MAX_THREADS).map(|v| v as usize)
}

/// A number of seconds (`--time-limit`, `--checkpoint-every`); the range is checked later with
/// the flag's name.
pub fn seconds(text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .map_err(|_| format!("expected a number of seconds, got `{text}`"))
}

/// What to do with a command line clap refused: help and version print as clap prints them and
/// exit 0; everything else is one line for `glint: error:` (exit 2).
pub enum Refusal {
    /// `--help`, `--version`, or help shown for a missing subcommand: print and exit.
    Show(clap::Error),
    /// A bad command line, as one message.
    Error(String),
}

/// Sorts a clap error into help output or a one-line message.
pub fn refusal(error: clap::Error, subcommand: Option<&str>) -> Refusal {
    match error.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => Refusal::Show(error),
        _ => Refusal::Error(one_line(&error.render().to_string(), subcommand)),
    }
}

/// clap's first paragraph on one line without its `error: ` prefix (the tips after it suggest
/// `-- VALUE`, which glint does not take), followed by where to read the usage.
fn one_line(rendered: &str, subcommand: Option<&str>) -> String {
    let paragraph: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .skip_while(|l| l.is_empty())
        .take_while(|l| !l.is_empty())
        .collect();
    let joined = paragraph.join(" ");
    let first = if joined.is_empty() {
        "bad command line"
    } else {
        joined.as_str()
    };
    let first = first.strip_prefix("error:").unwrap_or(first).trim();
    let help = match subcommand {
        Some(name) => format!("glint {name} --help"),
        None => "glint --help".to_string(),
    };
    format!("{first} (see `{help}`)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_checked_against_glints_own_range() {
        assert_eq!(resolution("640"), Ok(640));
        let max = Limits::default().max_resolution;
        assert_eq!(resolution(&max.to_string()), Ok(max));
        for bad in ["0", "-5", &(max + 1).to_string(), "99999999999999999999999"] {
            let e = resolution(bad).unwrap_err();
            assert!(e.contains(&format!("from 1 to {max}")), "{bad}: {e}");
            assert!(!e.contains("4294967295"), "{e}");
        }
        assert!(resolution("wide")
            .unwrap_err()
            .starts_with("expected a whole number"));
        assert_eq!(max_depth("0"), Ok(0));
        assert_eq!(threads("0"), Ok(0));
        assert!(threads("-1").is_err());
        assert_eq!(seed("18446744073709551615"), Ok(u64::MAX));
    }

    #[test]
    fn a_clap_error_becomes_one_line_without_the_dash_dash_tip() {
        let rendered = "error: unexpected argument '-5' found\n\n  tip: to pass '-5' as a value, \
                        use '-- -5'\n\nUsage: glint render [OPTIONS] <SCENE>\n\nFor more \
                        information, try '--help'.\n";
        assert_eq!(
            one_line(rendered, Some("render")),
            "unexpected argument '-5' found (see `glint render --help`)"
        );
        let missing = "error: the following required arguments were not provided:\n  <SCENE>\n\n\
                       Usage: glint render <SCENE>\n";
        assert_eq!(
            one_line(missing, None),
            "the following required arguments were not provided: <SCENE> (see `glint --help`)"
        );
    }
}
