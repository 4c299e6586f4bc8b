#!/usr/bin/env bash
# Reproduce the paper's figures from the shipped scenes: pictures of the deformed mesh at
# several moments and the per-anchor force against time (Fig. 8 for the half shell), into
# docs/figures/ (shown in docs/experiments.md). Headless: no device, no GPU, no shared memory.
#
#   bash scripts/figures.sh            # all scenes
#   bash scripts/figures.sh ring       # one scene
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/figures
mkdir -p "$out"
cargo build --release -q -p deform-cli --bin deform
deform=target/release/deform
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(half-ellipse-shell ring holed-cylinder-grasp ellipsoid ring-two-contacts)
for s in "${scenes[@]}"; do
    case "$s" in
        half-ellipse-shell)    args=(--times 0,1.35,2.5 --forces-seconds 4.5 --elevation-deg 30) ;;
        ring)                  args=(--times 0,0.9,1.5 --forces-seconds 3.5 --azimuth-deg -90 --elevation-deg 5) ;;
        holed-cylinder-grasp)  args=(--times 0.8,1.4,2.5 --forces-seconds 5 --elevation-deg 35) ;;
        ellipsoid)             args=(--times 0,0.95,1.5 --forces-seconds 3.5 --elevation-deg 30) ;;
        ring-two-contacts)     args=(--times 0.9,1.5,2.5 --forces-seconds 5 --azimuth-deg -90 --elevation-deg 5) ;;
        *)                     args=() ;;
    esac
    echo "figures: $s" >&2
    "$deform" scene figures "scenes/$s.toml" --out-dir "$out" --magnify 40 "${args[@]}"
done
echo "figures: done, see $out/ and docs/experiments.md" >&2
