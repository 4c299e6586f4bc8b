#!/usr/bin/env bash
# The README's test command: every test of the workspace (unit, integration, doc and the
# multi-process system tests, which build and start the real binaries).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --no-fail-fast "$@"
