#!/usr/bin/env bash
# Regenerates the fault matrix of docs/reliability.md from the tests that prove it: each test
# of haptic-server/tests/{faults,stall,panics,sigstop,hang,openhaptics_standin}.rs prints one `FAULT-MATRIX|...` row (with
# --nocapture); the table between the fault-matrix markers is replaced. The tests must pass.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp)
trap 'rm -f "$out"' EXIT
cargo test -p haptic-server --test faults --test stall --test panics --test sigstop --test hang -- --nocapture --test-threads 2 \
    >"$out" 2>/dev/null
# the OpenHaptics driver's rows: its real FFI path against the stand-in libHD
cargo test -p haptic-server --features hd-standin --test openhaptics_standin -- --nocapture \
    >>"$out" 2>/dev/null
rows=$(grep '^FAULT-MATRIX|' "$out" | sort -t'|' -k5 | \
    awk -F'|' '{ printf "| %s | %s | %s | `%s` |\n", $2, $3, $4, $5 }')
[ -n "$rows" ] || { echo "reliability.sh: no FAULT-MATRIX rows (did the tests run?)"; exit 1; }
table=$(printf '| fault (as injected) | ticks to zero force (1 kHz unless said) | recovered | test |\n|---|---|---|---|\n%s\n' "$rows")
doc=docs/reliability.md
python3 - "$doc" "$table" <<'PY'
import sys
path, table = sys.argv[1], sys.argv[2]
s = open(path).read()
b, e = "<!-- fault-matrix:begin -->", "<!-- fault-matrix:end -->"
i, j = s.index(b) + len(b), s.index(e)
open(path, "w").write(s[:i] + "\n" + table + "\n" + s[j:])
PY
echo "reliability.sh: $(printf '%s\n' "$rows" | wc -l) rows written to $doc"
