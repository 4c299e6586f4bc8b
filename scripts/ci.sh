#!/usr/bin/env bash
# The static checks of CI, in order (`.ci/run` then runs the tests). Safe to run locally.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n=== %s ===\n' "$*"; }

step "toolchain"
# rustfmt and clippy ship with the machine's toolchain; add them if a bare rustup lacks them.
if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
    rustup component add rustfmt clippy
fi
# plotters renders text through fontconfig/freetype: make sure the build-time libraries exist.
if command -v apt-get >/dev/null 2>&1 && ! pkg-config --exists fontconfig freetype2 2>/dev/null; then
    (apt-get update -qq && apt-get install -y -qq pkg-config libfontconfig1-dev libfreetype-dev fonts-dejavu-core) \
        || echo "warning: could not install fontconfig/freetype dev packages"
fi
cargo --version

step "python for the MCAP reader test (crates/deform-cli/tests/mcap.rs)"
# The test reads a recording with the `mcap` Python package (and mcap-ros1-support) from PyPI,
# in a venv under the target directory; it makes the venv itself when missing, this makes it
# first so the install is reported here. Without python3 the test fails and says why.
MCAP_VENV="${CARGO_TARGET_DIR:-target}/tmp/mcap-venv"
if command -v python3 >/dev/null 2>&1; then
    if ! "$MCAP_VENV/bin/python" -c 'import mcap, mcap_ros1' 2>/dev/null; then
        if ! python3 -m venv "$MCAP_VENV" 2>/dev/null && command -v apt-get >/dev/null 2>&1; then
            (apt-get update -qq && apt-get install -y -qq python3-venv) || true
            python3 -m venv "$MCAP_VENV"
        fi
        "$MCAP_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
            mcap==1.6.0 mcap-ros1-support==0.9.0
    fi
    "$MCAP_VENV/bin/python" -c 'import mcap; print("mcap (Python)", mcap.__version__)'
else
    echo "warning: no python3; crates/deform-cli/tests/mcap.rs will fail and say so"
fi

step "fmt"
cargo fmt --all -- --check

step "clippy (default features)"
cargo clippy --workspace --all-targets -- -D warnings

step "clippy (haptic-server --features openhaptics, no SDK needed)"
cargo clippy -p haptic-server --all-targets --features openhaptics -- -D warnings

step "clippy (haptic-server --features hd-standin: the driver's real FFI against the stand-in libHD)"
cargo clippy -p haptic-server -p hd-standin --all-targets --features hd-standin -- -D warnings

step "doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

step "RT deny-list (servo-thread modules allocate, lock, format and log nothing)"
bash scripts/rt-denylist.sh

step "cargo deny (deny.toml: bincode's RUSTSEC-2025-0141 is ignored with its reason there)"
# cargo-deny from crates.io, when it installs. Its advisory database is a git repository that
# these machines cannot fetch, so `check advisories` cannot run here: the checks that need no
# database (bans, licenses, sources) run instead.
if ! command -v cargo-deny >/dev/null 2>&1; then
    cargo install --locked --quiet cargo-deny || echo "warning: cargo-deny could not be installed; skipping cargo deny"
fi
if command -v cargo-deny >/dev/null 2>&1; then
    cargo deny --log-level error check bans licenses sources
fi
