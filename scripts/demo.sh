#!/usr/bin/env bash
# The main job: build the server and the worker (release) and launch them as two processes over
# shared memory, with the simulated PHANTOM pressing the paper's rubber ring. Ends by itself after
# 5 s with a summary (server ticks and lateness, worker frames, end-to-end latency device sample ->
# published mesh). Extra arguments go to `haptic-server launch`, e.g.
#   bash scripts/demo.sh --scene scenes/holed-cylinder-grasp.toml --duration-s 8 --json
set -euo pipefail
cd "$(dirname "$0")/.."
echo "demo: building haptic-server and mesh-worker (release) ..." >&2
cargo build --release -q -p haptic-server -p mesh-worker
args=("$@")
case " ${args[*]-} " in *" --duration-s "*) ;; *) args+=(--duration-s 5) ;; esac
exec target/release/haptic-server launch "${args[@]}"
