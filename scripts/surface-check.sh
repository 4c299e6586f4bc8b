#!/usr/bin/env bash
# The skeleton tier's surface field against the finite-element model, per shipped object at its
# study press point, a 10 mm sphere 1 mm deep (crates/fem/examples/field_check.rs):
#   - per newton: against the FEM under a 4 mm patch load of the tier's own force;
#   - same depth: against the FEM's surface under the same sphere at the same depth.
# Area-weighted relative L2 over the vertices off the support.
#
#   bash scripts/surface-check.sh [LEVEL]     # FEM level (default 3: seconds to minutes each)
#   FIELD_PROFILE=1 bash scripts/surface-check.sh 2   # also a meridian profile per object
set -euo pipefail
cd "$(dirname "$0")/.."
level=${1:-3}
cargo build --release -q -p fem --example field_check
bin=${CARGO_TARGET_DIR:-target}/release/examples/field_check
while read -r scene point; do
    "$bin" "$scene" "$point" "$level" 1.0
done <<'LIST'
scenes/ring.toml 0,0,0.14
scenes/study/thick-ring.toml 0,0,0.13
scenes/half-ellipse-shell.toml 0,0,0.1
scenes/holed-cylinder-grasp.toml 0.04,0,0.05
scenes/ellipsoid.toml 0,0,0.08
LIST
