//! `haptic-server ... --help` for every subcommand: exit 0, UTF-8 plain text, no rustdoc
//! escapes (`\[Hz\]`) or link syntax, which clap would print verbatim from the doc comments.
const BIN: &str = env!("CARGO_BIN_EXE_haptic-server");
const BIN_NAME: &str = "haptic-server";
const EXPECTED_COMMANDS: &[&str] = &["", "run", "baseline", "launch"];

#[test]
fn every_help_text_is_plain_text_without_rustdoc_escapes() {
    test_support::help::assert_every_help_is_plain(BIN, BIN_NAME, EXPECTED_COMMANDS);
}
