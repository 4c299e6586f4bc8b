#!/usr/bin/env bash
# Builds never delay a tick (issue 13): the servo loop serving scenes/study/scale-slide.toml
# (the ring with 64 anchors, a sphere sliding along its top with a 0.1 mm rebuild tolerance: a
# region build asked for about every millisecond) at 1, 4 and 10 kHz, next to the empty loop
# (`haptic-server baseline`) in the same run, with the builds on the builder thread (the
# default) and, for comparison, on the servo thread (`--inline-builds`). Prints one Markdown
# table: overruns and lateness p99 of each, the ratios to the empty loop (goal <= 1.2), and
# the builds each thread ran. Each run's JSON summary goes to $OUT/.
#
#   scripts/scale.sh [duration_s=5] [rates="1000 4000 10000"]
#
# The runs alternate per rate (empty, threaded, inline) so that the machine's load changes
# affect all three alike. Ratios of small counts are noisy: read them with the counts.
set -euo pipefail
cd "$(dirname "$0")/.."
DUR=${1:-5}
RATES=${2:-"1000 4000 10000"}
OUT=${OUT:-${CARGO_TARGET_DIR:-target}/scale}
mkdir -p "$OUT"
cargo build --release -p haptic-server >&2
BIN=${CARGO_TARGET_DIR:-target}/release/haptic-server
SCENE=scenes/study/scale-slide.toml
PREFIX="scale-$$"
for rate in $RATES; do
    RUST_LOG=error "$BIN" baseline --duration-s "$DUR" --rate-hz "$rate" --json \
        | tail -n 1 > "$OUT/empty-$rate.json"
    RUST_LOG=error "$BIN" run --scene "$SCENE" --duration-s "$DUR" --rate-hz "$rate" \
        --prefix "$PREFIX-t$rate" --json | tail -n 1 > "$OUT/threaded-$rate.json"
    RUST_LOG=error "$BIN" run --scene "$SCENE" --duration-s "$DUR" --rate-hz "$rate" \
        --prefix "$PREFIX-i$rate" --inline-builds --json | tail -n 1 > "$OUT/inline-$rate.json"
done
python3 - "$OUT" $RATES <<'PY'
import json, sys
out, rates = sys.argv[1], sys.argv[2:]
def load(kind, rate):
    return json.loads(open(f"{out}/{kind}-{rate}.json").read())
def ratio(a, b):
    return "-" if b == 0 else f"{a / b:.2f}"
print("| rate | loop | ticks | overruns | lateness p99 [us] | max [us] | overruns / empty | p99 / empty | builds: servo / builder |")
print("|---|---|---|---|---|---|---|---|---|")
for rate in rates:
    e = load("empty", rate)
    for kind, label in (("empty", "empty (baseline)"), ("threaded", "slide, builder thread"), ("inline", "slide, builds in the tick")):
        s = load(kind, rate)
        o, p = s["overruns"], s["lateness_us"]["p99"]
        ro = "-" if kind == "empty" else (f"{o / e['overruns']:.2f}" if e["overruns"] else ("1.00" if o == 0 else f"{o} vs 0"))
        rp = "-" if kind == "empty" else ratio(p, e["lateness_us"]["p99"])
        b = "-" if kind == "empty" else f'{s.get("servo_builds", 0)} / {s.get("builder_builds", 0)}'
        print(f'| {int(float(rate))} Hz | {label} | {s["ticks"]} | {o} | {p:.1f} | {s["lateness_us"]["max"]:.1f} | {ro} | {rp} | {b} |')
PY
