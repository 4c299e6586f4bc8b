//! The README's two commands are the ones the project runs: the main job's script exists and
//! parses, and `.ci/run` runs exactly the README's test command and the main job itself (it
//! cannot run from here: a test that started `cargo` would wait on the build directory's lock
//! its own `cargo test` holds).
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The contents of the fenced `sh` blocks of `text`, one string per block.
fn sh_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_end()) {
            (None, "```sh") => current = Some(String::new()),
            (Some(_), "```") => blocks.push(current.take().unwrap_or_default()),
            (Some(block), l) => {
                block.push_str(l);
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

#[test]
fn the_readme_names_two_commands_and_ci_runs_them() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = readme
        .split("## Getting started: the two commands")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("README has a 'Getting started: the two commands' section");
    let blocks = sh_blocks(section);
    assert_eq!(
        blocks,
        vec![
            "bash scripts/demo.sh\n".to_owned(),
            "cargo test --workspace --no-fail-fast\n".to_owned()
        ],
        "the section's two command blocks"
    );
    let ci = std::fs::read_to_string(root().join(".ci/run")).unwrap();
    let lines: Vec<&str> = ci.lines().map(str::trim).collect();
    for command in [
        "cargo test --workspace --no-fail-fast",
        "bash scripts/demo.sh",
    ] {
        assert!(
            lines.contains(&command),
            ".ci/run does not run `{command}` as a line of its own"
        );
    }
    // the main job's script is there and is valid bash
    let demo = root().join("scripts/demo.sh");
    let status = std::process::Command::new("bash")
        .arg("-n")
        .arg(&demo)
        .status()
        .expect("bash runs");
    assert!(status.success(), "{} does not parse", demo.display());
}

#[test]
fn the_fence_reader_finds_blocks() {
    let text = "x\n```sh\na\nb\n```\ny\n```sh\nc\n```\n```text\nd\n```\n";
    assert_eq!(sh_blocks(text), vec!["a\nb\n".to_owned(), "c\n".to_owned()]);
}
