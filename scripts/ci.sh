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
