#!/usr/bin/env bash
# The figures of docs/experiments.md from the shipped scenes, into docs/figures/. Headless: no
# device, no GPU, no shared memory. Each scene twice:
#   NAME-*.png        the scene as shipped (the default `skeleton` tier), true shapes (x1), and
#                     each anchor's displacement against time (NAME-anchor-motion.png/.csv);
#   NAME-paper-*.png  the paper's model (`--tier paper`) at the paper's shallow press (0.2-0.4 mm,
#                     where its local law reaches 6-8 N), shapes x40, and each anchor's force
#                     against time (NAME-paper-anchor-forces.png/.csv: the paper's Fig. 8).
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
    # view and moments; the paper tier's press travel [m]
    case "$s" in
        half-ellipse-shell)    args=(--times 0,1.35,2.5 --forces-seconds 4.5 --elevation-deg 30); paper=0.0024 ;;
        ring)                  args=(--times 0,0.9,1.5 --forces-seconds 3.5 --azimuth-deg -90 --elevation-deg 5); paper=0.0024 ;;
        holed-cylinder-grasp)  args=(--times 0.8,1.4,2.5 --forces-seconds 5 --elevation-deg 35); paper=0.00235 ;;
        ellipsoid)             args=(--times 0,0.95,1.5 --forces-seconds 3.5 --elevation-deg 30); paper=0.0022 ;;
        ring-two-contacts)     args=(--times 0.9,1.5,2.5 --forces-seconds 5 --azimuth-deg -90 --elevation-deg 5); paper=0.0024 ;;
        *)                     args=(); paper="" ;;
    esac
    echo "figures: $s" >&2
    "$deform" scene figures "scenes/$s.toml" --out-dir "$out" --magnify 1 "${args[@]}"
    if [ -n "$paper" ]; then
        "$deform" scene figures "scenes/$s.toml" --out-dir "$out" --magnify 40 --tier paper \
            --travel-m "$paper" "${args[@]}"
    fi
done
echo "figures: done, see $out/ and docs/experiments.md" >&2
