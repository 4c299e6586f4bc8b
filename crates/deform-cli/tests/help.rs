//! `deform ... --help` for every subcommand and sub-subcommand: exit 0, UTF-8 plain text, no
//! rustdoc escapes (`\[m\]`) or link syntax, which clap would print verbatim from the doc comments.
const BIN: &str = env!("CARGO_BIN_EXE_deform");
const BIN_NAME: &str = "deform";
const EXPECTED_COMMANDS: &[&str] = &[
    "",
    "beam",
    "scene",
    "scene check",
    "scene run",
    "scene figures",
    "topics",
    "echo",
    "stats",
    "record",
    "replay",
    "export-forces",
    "accuracy",
    "fem",
];

#[test]
fn every_help_text_is_plain_text_without_rustdoc_escapes() {
    test_support::help::assert_every_help_is_plain(BIN, BIN_NAME, EXPECTED_COMMANDS);
}
