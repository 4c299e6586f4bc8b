//! `haptic-server ... --help` for every subcommand: exit 0, UTF-8 plain text, no rustdoc
//! escapes (`\[Hz\]`) or link syntax, which clap would print verbatim from the doc comments.
const BIN: &str = env!("CARGO_BIN_EXE_haptic-server");
const BIN_NAME: &str = "haptic-server";
const EXPECTED_COMMANDS: &[&str] = &["", "run", "baseline", "launch"];

#[test]
fn every_help_text_is_plain_text_without_rustdoc_escapes() {
    test_support::help::assert_every_help_is_plain(BIN, BIN_NAME, EXPECTED_COMMANDS);
}

/// Every `--help` text, as committed under `tests/snapshots/help/` (one file per command
/// path). A changed help text fails here with the first differing line; after an intended
/// change, `BLESS=1 cargo test -p haptic-server --test help` rewrites the files (review the diff).
#[test]
fn every_help_text_matches_its_committed_snapshot() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/help");
    let snapshots = test_support::help::help_snapshots(BIN, BIN_NAME);
    test_support::snapshot::assert_snapshots(&dir, &snapshots);
}
