//! Help texts of a binary: every subcommand's `--help` exits 0 and is plain UTF-8 text without
//! the rustdoc escapes (`\[Hz\]`) or link syntax that clap would print verbatim from doc
//! comments. One copy of the check, used by each binary's `tests/help.rs`.
use std::process::Command;

/// `bin args... --help` (`name` the binary's name in messages): exit 0, nothing on stderr, and its stdout, which must be UTF-8.
pub fn help(bin: &str, name: &str, args: &[&str]) -> String {
    let mut full: Vec<&str> = args.to_vec();
    full.push("--help");
    // clap wraps the help at the terminal's width (its `wrap_help` feature is on in the
    // workspace): with stdout a pipe it takes COLUMNS, else 100; fix it so snapshots agree
    let out = Command::new(bin)
        .args(&full)
        .env("COLUMNS", "100")
        .env_remove("LINES")
        .output()
        .unwrap();
    let shown = format!("{name} {}", full.join(" "));
    assert!(
        out.status.success(),
        "{shown}: {:?}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{shown} wrote to stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap_or_else(|e| panic!("{shown}: not UTF-8: {e}"))
}

/// What is wrong with one help text: rustdoc's escapes and link syntax, which clap prints
/// verbatim (`\[Hz\]`, `[`Type`]`), an empty text, or one without its usage line.
pub fn problems(shown: &str, text: &str) -> Vec<String> {
    let mut v = Vec::new();
    if text.trim().is_empty() {
        v.push(format!("{shown}: empty help"));
    }
    if text.lines().next().is_none_or(|l| l.trim().is_empty()) {
        v.push(format!("{shown}: the first line (the about text) is empty"));
    }
    if !text.contains("Usage: ") {
        v.push(format!("{shown}: no `Usage:` line"));
    }
    for (i, line) in text.lines().enumerate() {
        for bad in ["\\[", "\\]", "[`", "\\_", "\\*"] {
            if line.contains(bad) {
                v.push(format!(
                    "{shown}: line {} has rustdoc markup `{bad}`: {line}",
                    i + 1
                ));
            }
        }
    }
    v
}

/// The subcommands a help text lists under `Commands:` (without `help`).
pub fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// Every command path of the binary, from its own help texts, with their help texts.
pub fn every_help(bin: &str, name: &str) -> Vec<(Vec<String>, String)> {
    let mut todo = vec![Vec::<String>::new()];
    let mut done = Vec::new();
    while let Some(path) = todo.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(bin, name, &args);
        for sub in subcommands(&text) {
            let mut p = path.clone();
            p.push(sub);
            todo.push(p);
        }
        done.push((path, text));
    }
    done.sort();
    done
}

/// Walks every command path of `bin` from its own help texts and asserts that each path in
/// `expected` is reached and that no help text has a [`problems`] entry.
///
/// # Panics
///
/// On a failed `--help`, a missing expected command or any problem.
pub fn assert_every_help_is_plain(bin: &str, name: &str, expected: &[&str]) {
    let all = every_help(bin, name);
    let paths: Vec<String> = all.iter().map(|(p, _)| p.join(" ")).collect();
    for want in expected {
        assert!(
            paths.iter().any(|p| p == want),
            "`{name} {want} --help` not reached: {paths:?}"
        );
    }
    let mut all_problems = Vec::new();
    for (path, text) in &all {
        all_problems.extend(problems(&format!("{name} {} --help", path.join(" ")), text));
    }
    assert!(all_problems.is_empty(), "{}", all_problems.join("\n"));
}

/// Every help text of `bin` as `(file name, text)` for [`crate::snapshot::assert_snapshots`]:
/// `deform.txt`, `deform-echo.txt`, `deform-scene-check.txt`. Each text is what
/// `name ... --help` prints, wrapped at 100 columns ([`help`] fixes COLUMNS; the workspace
/// enables clap's `wrap_help` for every binary, so that a build of one package and of the
/// whole workspace print the same help - divan, a dev-dependency, enables it too).
pub fn help_snapshots(bin: &str, name: &str) -> Vec<(String, String)> {
    every_help(bin, name)
        .into_iter()
        .map(|(path, text)| {
            let mut file = vec![name.to_string()];
            file.extend(path);
            (format!("{}.txt", file.join("-")), text)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_help_check_fails_on_rustdoc_escapes() {
        // What the help texts printed before the escapes were removed.
        let p = problems("x", "About\n\nUsage: x\n  --rate-hz  Servo rate \\[Hz\\]\n");
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(problems("x", "").len() >= 2);
        assert!(problems("x", "About\n\nUsage: x\n").is_empty());
        assert_eq!(
            subcommands(
                "A\n\nCommands:\n  run   Run it\n        more\n  help  Print\n\nOptions:\n  -h\n"
            ),
            vec!["run".to_string()]
        );
    }
}
