#!/bin/bash -eu
# Builds every cargo-fuzz target of fuzz/ and installs it, with its committed seeds as the
# starting corpus, where ClusterFuzzLite looks for fuzzers.
cd "$SRC/swarmcheck"
cargo fuzz build -O --fuzz-dir fuzz
for target in schedule scenario_parse trace_decode trace_replay safe; do
    cp "fuzz/target/x86_64-unknown-linux-gnu/release/$target" "$OUT/"
    if [ -d "fuzz/seeds/$target" ]; then
        (cd "fuzz/seeds/$target" && zip -q -r "$OUT/${target}_seed_corpus.zip" .)
    fi
done
