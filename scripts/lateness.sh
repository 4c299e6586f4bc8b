#!/usr/bin/env bash
# Servo-loop lateness on this machine: the full server (paper's ring, simulated PHANTOM,
# publishing) next to the empty loop (same loop, no physics, no publishing), each with and
# without --rt. Prints one table row per run; each run's JSON summary goes to $OUT/.
#
#   scripts/lateness.sh [duration_s=10] [rate_hz=1000]
#
# Lateness = wake-up time - absolute deadline (clock_nanosleep TIMER_ABSTIME), from the
# server's fixed-bucket histogram (12.5 % bucket resolution; max is exact).
set -euo pipefail
cd "$(dirname "$0")/.."
DUR=${1:-10}
RATE=${2:-1000}
OUT=${OUT:-target/lateness}
mkdir -p "$OUT"
cargo build --release -p haptic-server >&2
BIN=${CARGO_TARGET_DIR:-target}/release/haptic-server
PREFIX="lateness-$$"
printf '%-28s %8s %10s %9s %9s %9s %10s %9s\n' case ticks rate_hz p50_us p99_us p999_us max_us overruns
row() {
    local name=$1 file=$2
    python3 - "$name" "$file" <<'PY'
import json, sys
name, path = sys.argv[1], sys.argv[2]
s = json.loads(open(path).read().strip().splitlines()[-1])
l = s["lateness_us"]
print(f'{name:<28} {s["ticks"]:>8} {s["rate_hz"]:>10.2f} {l["p50"]:>9.1f} {l["p99"]:>9.1f} {l["p999"]:>9.1f} {l["max"]:>10.1f} {s["overruns"]:>9}')
for r in s.get("rt_refusals", []):
    print(f'    refused: {r}')
PY
}
for rt in "" "--rt"; do
    tag=${rt:-cfs}; tag=${tag#--}
    RUST_LOG=warn "$BIN" baseline --duration-s "$DUR" --rate-hz "$RATE" $rt --json > "$OUT/empty-$tag.json"
    row "empty loop ($tag)" "$OUT/empty-$tag.json"
    RUST_LOG=warn "$BIN" run --duration-s "$DUR" --rate-hz "$RATE" --prefix "$PREFIX-$tag" $rt --json > "$OUT/ring-$tag.json"
    row "ring server ($tag)" "$OUT/ring-$tag.json"
done
