//! The documented error lines of `deform` (docs/cli.md): common mistakes, each one line on
//! stderr with its fix or clap's tip (`a similar argument exists`), and its exit code (2 bad
//! input, 1 a runtime condition), as committed in `tests/snapshots/errors/deform.txt`.
//! After an intended change: `BLESS=1 cargo test -p deform-cli --test errors`.
use std::process::Command;

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

/// Mistakes people make, with the exit code each must end with.
const CASES: &[(&[&str], i32)] = &[
    (&["ech", "anchors"], 2),
    (&["echo", "anchors", "--coun", "3"], 2),
    (&["echo", "anchor"], 2),
    (&["record"], 2),
    (&["stats", "anchors", "--duration-s", "0"], 2),
    (&["stats", "anchors", "--seconds", "NaN"], 2),
    (&["scene", "chek", "scenes/ring.toml"], 2),
    (&["scene", "check", "/nonexistent/scene.toml"], 2),
    (
        &[
            "beam",
            "--mid-radius",
            "1",
            "--width",
            "0.1",
            "--span-rad",
            "1",
            "--youngs-pa",
            "-1",
            "--poisson",
            "0.3",
        ],
        2,
    ),
    (&["info", "/nonexistent/session.mcap"], 2),
    (&["echo", "anchors", "--scene-name", "a/b"], 2),
    // nothing serves this namespace: a runtime condition
    (
        &[
            "echo",
            "anchors",
            "--prefix",
            "errors-snapshot-nobody",
            "--timeout-s",
            "0.1",
        ],
        1,
    ),
    (&["-v", "-q", "topics"], 2),
];

#[test]
fn common_mistakes_are_one_line_with_the_fix_and_the_documented_exit_code() {
    let mut text = String::new();
    let mut problems = Vec::new();
    for (args, code) in CASES {
        let out = Command::new(DEFORM)
            .args(*args)
            .env_remove("RUST_LOG")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        let shown = format!("deform {}", args.join(" "));
        if out.status.code() != Some(*code) {
            problems.push(format!(
                "{shown}: exit {:?}, want {code}: {err}",
                out.status.code()
            ));
        }
        if err.trim().lines().count() != 1 || !err.starts_with("deform: ") {
            problems.push(format!("{shown}: not one `deform: ` line: {err}"));
        }
        if !out.stdout.is_empty() {
            problems.push(format!("{shown}: wrote to stdout"));
        }
        text.push_str(&format!(
            "$ {shown}\nexit {}\n{err}\n",
            out.status.code().unwrap_or(-1)
        ));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/errors");
    test_support::snapshot::assert_snapshots(&dir, &[("deform.txt".to_string(), text)]);
}

/// clap's tips survive the one-line folding (they used to be cut at the first blank line).
#[test]
fn a_misspelled_flag_keeps_clap_s_tip_and_names_the_subcommand_s_help() {
    let out = Command::new(DEFORM)
        .args(["stats", "anchors", "--duraton-s", "3"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("tip: a similar argument exists: '--duration-s'"),
        "{err}"
    );
    assert!(err.contains("(see `deform stats --help`)"), "{err}");
}
