#!/usr/bin/env bash
# The main job: build the server and the worker (release) and launch them as two processes over
# shared memory, with the simulated PHANTOM pressing the paper's rubber ring. Ends by itself after
# 5 s with a summary (server ticks and lateness, worker frames, end-to-end latency device sample ->
# published mesh). Extra arguments go to `haptic-server launch`, e.g.
#   bash scripts/demo.sh --scene scenes/holed-cylinder-grasp.toml --duration-s 8 --json
# With --view [ADDR] the worker also serves the live view (docs/view.md; default
# http://127.0.0.1:8088/), launch prints its URL, and the demo runs until Ctrl-C (unless
# --duration-s is given):
#   bash scripts/demo.sh --view
set -euo pipefail
cd "$(dirname "$0")/.."
echo "demo: building haptic-server and mesh-worker (release) ..." >&2
cargo build --release -q -p haptic-server -p mesh-worker
args=("$@")
view=false
for a in ${args[@]+"${args[@]}"}; do
    case "$a" in --view | --view=*) view=true ;; esac
done
if $view; then
    echo "demo: live view on: open the URL printed below in a browser; Ctrl-C stops the demo" >&2
else
    case " ${args[*]-} " in *" --duration-s "*) ;; *) args+=(--duration-s 5) ;; esac
fi
exec "${CARGO_TARGET_DIR:-target}/release/haptic-server" launch "${args[@]}"
