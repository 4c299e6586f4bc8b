//! The documented error lines of `mesh-worker` (docs/cli.md): common mistakes, each one line
//! on stderr with its fix or clap's tip, exit code 2, as committed in
//! `tests/snapshots/errors/mesh-worker.txt`. After an intended change:
//! `BLESS=1 cargo test -p mesh-worker --test errors`.
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_mesh-worker");

const CASES: &[&[&str]] = &[
    &["--fp", "30"],
    &["--graphics-hz", "0"],
    &["--fps", "nan"],
    &["--scene-name", "my ring", "--duration-s", "0"],
    &["--export-format", "ply2"],
    &["--duration-s", "-1"],
    &["--serve", "0.0.0.0:0", "--duration-s", "0"],
    &["-v", "-q"],
];

#[test]
fn common_mistakes_are_one_line_with_the_fix_and_exit_code_2() {
    let mut text = String::new();
    let mut problems = Vec::new();
    for args in CASES {
        let out = Command::new(BIN)
            .args(["--prefix", "mw-errors-snapshot"])
            .args(*args)
            .env_remove("RUST_LOG")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        let shown = format!("mesh-worker {}", args.join(" "));
        if out.status.code() != Some(2) {
            problems.push(format!("{shown}: exit {:?}: {err}", out.status.code()));
        }
        if err.trim().lines().count() != 1 || !err.starts_with("mesh-worker: ") {
            problems.push(format!("{shown}: not one `mesh-worker: ` line: {err}"));
        }
        text.push_str(&format!(
            "$ {shown}\nexit {}\n{err}\n",
            out.status.code().unwrap_or(-1)
        ));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/errors");
    test_support::snapshot::assert_snapshots(&dir, &[("mesh-worker.txt".to_string(), text)]);
}

#[test]
fn a_misspelled_flag_keeps_clap_s_tip() {
    let out = Command::new(BIN).args(["--stale", "300"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("tip: a similar argument exists: '--stale-ms'"),
        "{err}"
    );
}
