#!/usr/bin/env bash
# cargo-fuzz (libFuzzer) runs of the five input decoders (fuzz/fuzz_targets): the scene TOML
# parser, the scene snapshot decoder, the recording reader (MCAP and bincode v1), the raw wire
# sample validators and the mesh loaders. Each target is one call of its body in
# crates/fuzz-bodies; CI runs the same bodies on stable as bounded proptests
# (`cargo test -p fuzz-bodies`), this script runs them under libFuzzer for a set time
# (docs/reliability.md, Fuzzing).
#
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     default 60 s, every target
#
# Needs a nightly toolchain for libFuzzer's flags (`rustup toolchain install nightly`); without
# one it falls back to RUSTC_BOOTSTRAP=1 on stable. Installs cargo-fuzz from crates.io when it
# is missing. SANITIZER=address for an ASan build (default none: the code under test is safe
# Rust, and a plain build runs several times more inputs per second). Seeds: the shipped scenes
# and meshes and the inputs fuzz-bodies' tests mutate (its `fuzz-seeds` binary writes them to
# fuzz/seeds/<target>); the corpus grows in fuzz/corpus/<target> (not committed), crashes land
# in fuzz/artifacts/<target>; `cargo test -p fuzz-bodies` runs every file of those three.
# Prints per target: runs, execs/s, corpus size, coverage, and whether it found anything.
# FUZZ_TARGET_DIR: where the fuzz build goes (default fuzz/target; the seed test uses the
# usual CARGO_TARGET_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene_toml snapshot_decode recording_reader wire_samples mesh_loaders)
sanitizer=${SANITIZER:-none}

command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
if rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    fuzz=(cargo +nightly fuzz)
else
    export RUSTC_BOOTSTRAP=1
    fuzz=(cargo fuzz)
fi

seeds=fuzz/seeds
rm -rf "$seeds"
cargo run -q -p fuzz-bodies --bin fuzz-seeds -- "$seeds" . >/dev/null

export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-$PWD/fuzz/target}"
(cd fuzz && "${fuzz[@]}" build -s "$sanitizer" >/dev/null 2>&1) || (cd fuzz && "${fuzz[@]}" build -s "$sanitizer")
status=0
for t in "${targets[@]}"; do
    mkdir -p "fuzz/corpus/$t"
    log=$(mktemp)
    set +e
    (cd fuzz && "${fuzz[@]}" run -s "$sanitizer" "$t" "corpus/$t" "seeds/$t" -- \
        -max_total_time="$secs" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 >"$log" 2>&1)
    rc=$?
    set -e
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    eps=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
    cov=$(echo "$last" | grep -o 'cov: [0-9]*' || echo 'cov: ?')
    corp=$(echo "$last" | grep -o 'corp: [0-9/]*[a-zA-Z]*' || echo 'corp: ?')
    if [ $rc -eq 0 ]; then
        found="nothing found"
    else
        found="FOUND (exit $rc): $(grep -E 'panicked|ERROR|SUMMARY|Test unit written' "$log" | head -3 | tr '\n' ' ')"
        status=1
    fi
    echo "$t: ${secs} s, $runs runs, $eps execs/s, $cov, $corp, $found"
    rm -f "$log"
done
exit $status
