#!/usr/bin/env bash
# Instructions per bot activation, counted by callgrind (repeatable on a noisy machine):
# the pentagram with 1 and 16 bots, then filled squares of side 12..192 with 16 bots, each
# cut at --max-ticks 5000, with the log-log exponent of instructions per activation against
# the side (fit with faer). Counts the whole process (parsing, the run with the oracle's
# checks; the recording only where the run is asked for a trace). Takes a few minutes:
# valgrind runs the code about 50 times slower.
#
#     scripts/instructions.sh [SIDES...]        (default: 12 24 48 96 192)
set -euo pipefail
cd "$(dirname "$0")/.."
# The profiling profile: release code with line tables, so callgrind_annotate can name
# the hot lines.
cargo build --profile profiling --quiet --bin swarmcheck --example power_fit
bin=target/profiling/swarmcheck
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Prints "instructions activations" for one run.
count() {
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
        "$bin" run "$@" --corpus "$tmp/corpus" --json 2>/dev/null >"$tmp/run.json" || true
    local ir acts
    ir=$(callgrind_annotate "$tmp/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1 }')
    acts=$(grep -o '"activations":[0-9]*' "$tmp/run.json" | head -n 1 | cut -d: -f2)
    echo "$ir $acts"
}

for bots in 1 16; do
    read -r ir acts < <(count specs/pentagram.toml --bots "$bots" --seed 1)
    echo "pentagram, $bots bots: $ir instructions / $acts activations = $((ir / acts)) per activation"
done
# A passing run records nothing unless a trace is asked for (a failing one is run again
# with the recorder): what recording every tick costs, for those who ask for it.
for bots in 1 16; do
    read -r ir acts < <(count specs/pentagram.toml --bots "$bots" --seed 1 --trace "$tmp/run.trace")
    echo "pentagram, $bots bots, recorded (--trace): $((ir / acts)) per activation"
done

sides=("$@")
[ ${#sides[@]} -gt 0 ] || sides=(12 24 48 96 192)
pairs=()
for n in "${sides[@]}"; do
    m=$((n - 1))
    printf 'name = "square-%d"\nbots = 16\n[shape]\npolygon = [[0,0],[%d,0],[%d,%d],[0,%d]]\n' \
        "$n" "$m" "$m" "$m" "$m" >"$tmp/sq$n.toml"
    read -r ir acts < <(count "$tmp/sq$n.toml" --seed 1 --max-ticks 5000)
    per=$((ir / acts))
    echo "square side $n, 16 bots, 5000 ticks at most: $per per activation ($acts activations)"
    pairs+=("$n" "$per")
done
read -r c e < <(target/profiling/examples/power_fit "${pairs[@]}")
echo "fit: instructions per activation = $c * side^$e"
