#!/usr/bin/env bash
# What the live view costs the worker and what a client receives (docs/view.md), release builds:
# the ring (or SCENE) served by `haptic-server run`, the worker at FPS for SECONDS
#   1. without --serve,
#   2. with --serve and no client,
#   3. with --serve and one client reading the stream (tests/examples/view_rate.rs),
# printing the worker's achieved fps and latency in each case and the client's frames per second,
# skipped frames and bytes per frame.
#
#   bash scripts/view-rate.sh                     # ring, 60 fps, 10 s
#   FPS=120 SECONDS_RUN=8 bash scripts/view-rate.sh
#   SCENE=scenes/holed-cylinder-grasp.toml bash scripts/view-rate.sh
set -euo pipefail
cd "$(dirname "$0")/.."
T="${CARGO_TARGET_DIR:-target}"
FPS="${FPS:-60}"
S="${SECONDS_RUN:-10}"
SCENE="${SCENE:-}"
echo "view-rate: building haptic-server, mesh-worker and the view_rate client (release) ..." >&2
cargo build --release -q -p haptic-server -p mesh-worker
cargo build --release -q -p system-tests --example view_rate
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scene_args=()
name=ring
if [ -n "$SCENE" ]; then
    scene_args=(--scene "$SCENE")
    name=$(sed -n 's/^name *= *"\(.*\)"/\1/p' "$SCENE" | head -1)
fi

one() { # $1 label, $2 serve (none|idle|client)
    local label=$1 mode=$2 prefix="viewrate-$$-$2"
    "$T/release/haptic-server" run --prefix "$prefix" ${scene_args[@]+"${scene_args[@]}"} \
        --scene-name "$name" --duration-s $((S + 30)) --json >"$tmp/srv.out" 2>"$tmp/srv.err" &
    local srv=$!
    local extra=()
    [ "$mode" = none ] || extra=(--serve 127.0.0.1:0)
    "$T/release/mesh-worker" --prefix "$prefix" --scene "$name" --fps "$FPS" --duration-s "$S" \
        --json ${extra[@]+"${extra[@]}"} >"$tmp/w.out" 2>"$tmp/w.err" &
    local wrk=$! client="-"
    if [ "$mode" = client ]; then
        local addr="" i
        for i in $(seq 1 300); do
            addr=$(sed -n 's|.*live view at http://\([^/]*\)/.*|\1|p' "$tmp/w.err" | head -1)
            [ -n "$addr" ] && break
            sleep 0.1
        done
        [ -n "$addr" ] || { echo "view-rate: the worker named no view address" >&2; kill "$srv" "$wrk"; exit 1; }
        client=$("$T/release/examples/view_rate" "$addr" "$((S - 3))" || echo '{"error":"client failed"}')
    fi
    wait "$wrk" || { echo "view-rate: the worker failed:" >&2; tail -5 "$tmp/w.err" >&2; kill "$srv"; exit 1; }
    kill -INT "$srv" 2>/dev/null || true
    wait "$srv" || true
    python3 - "$label" "$tmp/w.out" "$client" <<'PY'
import json, sys
label, path, client = sys.argv[1], sys.argv[2], sys.argv[3]
w = json.loads(open(path).read().strip().splitlines()[-1])
line = f"{label:<22} worker {w['frames']:>5} frames at {w['fps']:6.1f} fps, {w['skipped']} skipped, latency p50 {w['latency_p50_us']} us p99 {w['latency_p99_us']} us ({w['vertices']} vertices)"
if client != "-":
    c = json.loads(client)
    line += f"\n{'':<22} client {c.get('frames')} frames at {c.get('frames_per_s')} /s, {c.get('skipped')} skipped, {c.get('bytes_per_frame')} bytes/frame"
print(line)
PY
}

echo "view-rate: scene $name, worker --fps $FPS for $S s"
one "no --serve" none
one "--serve, no client" idle
one "--serve, one client" client
