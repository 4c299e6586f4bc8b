#!/usr/bin/env bash
# The load run of docs/reliability.md (issue 12, item 7): the server at 4 kHz with the mesh
# worker at 120 Hz and two inspectors (`deform stats anchors`, `deform stats device`) while
# CPU hogs (busy shell loops, one per core) run, for SECONDS (default 10). Prints the
# server's summary (ticks, overruns, lateness percentiles, fault ticks and bits), the
# worker's and the inspectors' (rates, sequence gaps) as a markdown table and, with --write,
# replaces the table between the load-run markers of docs/reliability.md. Measurements, not
# assertions: the numbers depend on the build (PROFILE=debug|release, default debug) and on
# whatever else the machine runs.
set -euo pipefail
cd "$(dirname "$0")/.."
write=0
secs=10
for a in "$@"; do
    case "$a" in
        --write) write=1 ;;
        *) secs="$a" ;;
    esac
done
profile=${PROFILE:-debug}
flag=""
[ "$profile" = release ] && flag="--release"
cargo build -q $flag -p haptic-server -p mesh-worker -p deform-cli
bin="${CARGO_TARGET_DIR:-target}/$profile"
tmp=$(mktemp -d)
prefix="load-$$"
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$tmp"
}
trap cleanup EXIT
cores=$(nproc)
for _ in $(seq "$cores"); do
    bash -c 'while :; do :; done' &
    pids+=($!)
done
"$bin/haptic-server" run --prefix "$prefix" --rate-hz 4000 --duration-s "$((secs + 4))" --json \
    >"$tmp/server.json" 2>"$tmp/server.log" &
server=$!
"$bin/mesh-worker" --prefix "$prefix" --fps 120 --duration-s "$((secs + 2))" --json \
    >"$tmp/worker.json" 2>"$tmp/worker.log" &
worker=$!
# the inspectors open existing topics: wait (60 s at most) for the server's anchors topic
for _ in $(seq 600); do
    "$bin/deform" topics --prefix "$prefix" 2>/dev/null | grep -q anchors && break
    sleep 0.1
done
"$bin/deform" stats anchors --prefix "$prefix" --seconds "$secs" --json \
    >"$tmp/anchors.json" 2>"$tmp/anchors.log" &
a=$!
"$bin/deform" stats device --prefix "$prefix" --seconds "$secs" --json \
    >"$tmp/device.json" 2>"$tmp/device.log" &
d=$!
wait "$a" "$d" "$worker" "$server" || true
python3 - "$tmp" "$secs" "$profile" "$cores" >"$tmp/table.md" <<'PY'
import json, sys, os
tmp, secs, profile, cores = sys.argv[1:5]
def last_json(name):
    try:
        lines = [l for l in open(os.path.join(tmp, name)).read().splitlines() if l.strip().startswith("{")]
        return json.loads(lines[-1]) if lines else {}
    except OSError:
        return {}
s, w = last_json("server.json"), last_json("worker.json")
an, dv = last_json("anchors.json"), last_json("device.json")
def g(d, *ks):
    for k in ks:
        if not isinstance(d, dict) or k not in d:
            return "-"
        d = d[k]
    return f"{d:.1f}" if isinstance(d, float) else str(d)
print(f"{secs} s, {profile} build, {cores} CPU hogs on {cores} cores:\n")
print("| process | measured |")
print("|---|---|")
print(f"| haptic-server 4 kHz | {g(s,'ticks')} ticks, {g(s,'rate_hz')} Hz achieved, {g(s,'overruns')} overruns, lateness p50 {g(s,'lateness_us','p50')} / p99 {g(s,'lateness_us','p99')} / p99.9 {g(s,'lateness_us','p999')} / max {g(s,'lateness_us','max')} us, {g(s,'stalls')} stalls, {g(s,'faults')} fault ticks (bits {g(s,'fault_bits')}), max force step {g(s,'max_force_step_n')} N |")
print(f"| mesh-worker 120 Hz | {g(w,'frames')} frames at {g(w,'fps')} fps, {g(w,'skipped')} skipped, latency p50 {g(w,'latency_p50_us')} / p99 {g(w,'latency_p99_us')} us, {g(w,'stale_events')} stale events |")
for name, d in (("deform stats anchors", an), ("deform stats device", dv)):
    keys = [k for k in ("samples", "rate_hz", "sequence_gaps", "missing", "restarts", "rejected_samples") if k in d]
    print(f"| {name} | " + ", ".join(f"{k} {g(d,k)}" for k in keys) + " |")
PY
cat "$tmp/table.md"
if [ "$write" = 1 ]; then
    python3 - docs/reliability.md "$tmp/table.md" <<'PY'
import sys
path, table = sys.argv[1], open(sys.argv[2]).read().strip()
s = open(path).read()
b, e = "<!-- load-run:begin -->", "<!-- load-run:end -->"
i, j = s.index(b) + len(b), s.index(e)
open(path, "w").write(s[:i] + "\n" + table + "\n" + s[j:])
PY
    echo "load-run.sh: table written to docs/reliability.md"
fi
