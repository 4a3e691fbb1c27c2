#!/usr/bin/env bash
# `verify`'s cost on the worlds docs/VERIFY.md measures, counted by callgrind (repeatable on
# a noisy machine; the whole process: parsing, the search, the report and any trace), with
# the distinct states and transitions of each search, the instructions per state, and the
# states per second of one run outside valgrind (wall-clock, so only a rough figure on a
# shared machine). One thread, release build. Takes a few minutes: valgrind runs the code
# about 50 times slower.
#
#     scripts/verify_instructions.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin swarmcheck
bin=target/release/swarmcheck
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

worlds=(
    "ring3|specs/verify/ring3.toml"
    "ring3, one fault|specs/verify/ring3.toml --faults 1"
    "sq4, subsets, one fault|specs/verify/sq4.toml --schedule subsets --faults 1"
    "line5, safe, bot symmetry, POR|specs/verify/line5.toml --controller safe --symmetry on --por on --fail-incomplete"
)
field() { grep -o "\"$1\": [0-9.]*" "$2" | head -n 1 | awk '{ print $2 }'; }
for w in "${worlds[@]}"; do
    name=${w%%|*}
    read -r -a args <<<"${w#*|}"
    # A counterexample exits 1 (ring3's is the issue's no-enclosure): still a measurement.
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
        "$bin" verify "${args[@]}" --trace-out "$tmp/cx.trace" --json >"$tmp/v.json" 2>/dev/null || true
    ir=$(callgrind_annotate "$tmp/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1 }')
    states=$(field states "$tmp/v.json")
    trans=$(field transitions "$tmp/v.json")
    "$bin" verify "${args[@]}" --trace-out "$tmp/cx.trace" --json >"$tmp/w.json" 2>/dev/null || true
    rate=$(field states_per_second "$tmp/w.json")
    echo "$name: $ir instructions, $states states, $trans transitions, $((ir / states)) per state; ${rate%.*} states/s"
done
