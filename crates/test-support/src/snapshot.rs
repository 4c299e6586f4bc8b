//! Committed-text snapshots: a test renders texts (help texts, error lines) and compares each
//! with its file in the repository. With `BLESS=1` in the environment it writes the files
//! instead (and removes the ones no longer produced); review `git diff` and commit them.
//!
//! ```sh
//! BLESS=1 cargo test -p deform-cli --test help    # then: git diff crates/deform-cli/tests/snapshots
//! ```
use std::path::Path;

/// The environment variable that makes [`assert_snapshots`] write instead of compare.
pub const BLESS_ENV: &str = "BLESS";

/// Whether `BLESS` is set to something other than empty or `0`.
#[must_use]
pub fn blessing() -> bool {
    std::env::var_os(BLESS_ENV).is_some_and(|v| !v.is_empty() && v != "0")
}

/// The first line where `want` and `got` differ, as a short report.
#[must_use]
pub fn first_difference(want: &str, got: &str) -> Option<String> {
    if want == got {
        return None;
    }
    let (w, g): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    let n = w.len().max(g.len());
    for i in 0..n {
        let (a, b) = (w.get(i).copied(), g.get(i).copied());
        if a != b {
            return Some(format!(
                "line {}:\n  committed: {}\n  now:       {}",
                i + 1,
                a.unwrap_or("<end of file>"),
                b.unwrap_or("<end of file>")
            ));
        }
    }
    Some("the texts differ in their line endings or final newline".into())
}

/// Compares every `(name, text)` with `dir/name`, and that `dir` holds no other file; with
/// `BLESS=1` writes them (creating `dir`) and removes the others instead.
///
/// # Panics
///
/// When a text differs from its file, a file is missing or a file in `dir` is not one of
/// `snapshots` (the message names each and says how to bless), or a file cannot be written.
pub fn assert_snapshots(dir: &Path, snapshots: &[(String, String)]) {
    let bless = blessing();
    if bless {
        std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    }
    let mut problems = Vec::new();
    for (name, text) in snapshots {
        let path = dir.join(name);
        if bless {
            std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            continue;
        }
        match std::fs::read_to_string(&path) {
            Ok(want) => {
                if let Some(d) = first_difference(&want, text) {
                    problems.push(format!("{}: differs at {d}", path.display()));
                }
            }
            Err(e) => problems.push(format!("{}: {e}", path.display())),
        }
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !snapshots.iter().any(|(n, _)| *n == name) {
                if bless {
                    let _ = std::fs::remove_file(e.path());
                } else {
                    problems.push(format!(
                        "{}: no test produces it any more",
                        e.path().display()
                    ));
                }
            }
        }
    }
    assert!(
        problems.is_empty(),
        "{}\n(if the change is intended: {BLESS_ENV}=1 cargo test ... then review and commit the files)",
        problems.join("\n")
    );
}

#[cfg(test)]
mod tests {
    use super::first_difference;

    #[test]
    fn the_first_difference_names_its_line() {
        assert_eq!(first_difference("a\nb\n", "a\nb\n"), None);
        let d = first_difference("a\nb\n", "a\nc\n").unwrap();
        assert!(
            d.starts_with("line 2:") && d.contains("b") && d.contains("c"),
            "{d}"
        );
        let d = first_difference("a\n", "a\nb\n").unwrap();
        assert!(d.contains("<end of file>"), "{d}");
        assert!(first_difference("a\n", "a").is_some());
    }
}
