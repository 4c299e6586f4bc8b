//! What the command lines of `haptic-server`, `mesh-worker` and `deform` share (docs/cli.md):
//!
//! - [`fold_clap_error`]: clap's rendered error as the one line a binary prints, with clap's
//!   tips kept;
//! - [`log_filter`]: the `tracing` filter that `-v` / `-q` ask for (`RUST_LOG`, when set, is
//!   used instead by the binaries).
#![forbid(unsafe_code)]

/// The blocks of a text, separated by blank lines, each as its trimmed lines.
fn blocks(text: &str) -> Vec<Vec<&str>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for line in text.lines() {
        if line.trim().is_empty() {
            if !current.is_empty() {
                out.push(std::mem::take(&mut current));
            }
        } else {
            current.push(line.trim());
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// clap's rendered error as one line: its message (the first block: a list of missing
/// arguments or the possible values continue on indented lines, folded in), then each of its
/// tips (`tip: a similar argument exists: '--count'`), separated by `; `. The usage and the
/// "For more information" blocks are left out (the caller names the help to read).
#[must_use]
pub fn fold_clap_error(rendered: &str) -> String {
    let blocks = blocks(rendered);
    let mut parts: Vec<String> = Vec::new();
    if let Some(first) = blocks.first() {
        let message = first.join(" ");
        parts.push(
            message
                .strip_prefix("error: ")
                .unwrap_or(&message)
                .to_string(),
        );
    }
    for block in blocks.iter().skip(1) {
        if !block[0].starts_with("tip:") {
            continue;
        }
        for line in block {
            let continues = !line.starts_with("tip:") && parts.len() > 1;
            match parts.last_mut() {
                Some(last) if continues => {
                    last.push(' ');
                    last.push_str(line);
                }
                _ => parts.push((*line).to_string()),
            }
        }
    }
    parts.join("; ")
}

/// The `tracing` filter of `verbose` (`-v` count) and `quiet` (`-q` count; the binaries make
/// the two flags conflict): `info` by default, `debug` / `trace` with -v / -vv, `warn` /
/// `error` with -q / -qq.
#[must_use]
pub fn log_filter(verbose: u8, quiet: u8) -> &'static str {
    match (verbose, quiet) {
        (0, 0) => "info",
        (1, _) => "debug",
        (v, _) if v >= 2 => "trace",
        (_, 1) => "warn",
        _ => "error",
    }
}

#[cfg(test)]
mod tests {
    use super::{fold_clap_error, log_filter};

    #[test]
    fn clap_errors_fold_into_one_line_with_their_tips() {
        let similar = "error: unexpected argument '--coun' found\n\n  tip: a similar argument exists: '--count'\n\nUsage: deform echo --count <COUNT> <TOPIC>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            fold_clap_error(similar),
            "unexpected argument '--coun' found; tip: a similar argument exists: '--count'"
        );
        let missing = "error: the following required arguments were not provided:\n  --output <FILE>\n  --x <X>\n\nUsage: deform record --output <FILE>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            fold_clap_error(missing),
            "the following required arguments were not provided: --output <FILE> --x <X>"
        );
        let two = "error: unexpected argument '-x' found\n\n  tip: to pass '-x' as a value, use '-- -x'\n  tip: a similar argument exists: '--xy'\n\nUsage: a\n";
        assert_eq!(
            fold_clap_error(two),
            "unexpected argument '-x' found; tip: to pass '-x' as a value, use '-- -x'; tip: a similar argument exists: '--xy'"
        );
        let value = "error: invalid value 'ply2' for '--export-format <EXPORT_FORMAT>'\n  [possible values: obj, ply]\n\n  tip: a similar value exists: 'ply'\n\nFor more information, try '--help'.\n";
        assert_eq!(
            fold_clap_error(value),
            "invalid value 'ply2' for '--export-format <EXPORT_FORMAT>' [possible values: obj, ply]; tip: a similar value exists: 'ply'"
        );
        assert_eq!(fold_clap_error("error: plain\n"), "plain");
        assert_eq!(fold_clap_error(""), "");
    }

    #[test]
    fn verbosity_maps_onto_the_tracing_levels() {
        let got: Vec<_> = [(0, 0), (1, 0), (2, 0), (9, 0), (0, 1), (0, 2), (0, 9)]
            .iter()
            .map(|&(v, q)| log_filter(v, q))
            .collect();
        assert_eq!(
            got,
            ["info", "debug", "trace", "trace", "warn", "error", "error"]
        );
    }
}
