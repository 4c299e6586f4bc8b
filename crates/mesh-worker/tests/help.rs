//! `mesh-worker --help`: exit 0, UTF-8 plain text, no rustdoc escapes (`\[Hz\]`) or link
//! syntax, which clap would print verbatim from the doc comments.
const BIN: &str = env!("CARGO_BIN_EXE_mesh-worker");
const BIN_NAME: &str = "mesh-worker";
const EXPECTED_COMMANDS: &[&str] = &[""];

#[test]
fn every_help_text_is_plain_text_without_rustdoc_escapes() {
    test_support::help::assert_every_help_is_plain(BIN, BIN_NAME, EXPECTED_COMMANDS);
}
