#!/usr/bin/env bash
# Runs one cargo-fuzz target for a bounded time with the build chosen for its kind of input
# (fuzz/README.md, "Two builds"), growing fuzz/corpus/TARGET from fuzz/seeds/TARGET:
#
#     scripts/fuzz.sh TARGET [SECONDS] [LIBFUZZER-ARGS...]      (SECONDS: default 60)
#
# `schedule` and `safe` run whole simulations of the library's safe Rust: they are built
# without AddressSanitizer and without comparison tracing, which together cost them about
# 13 times their speed, and with which their corpora covered less in the same time. The
# targets that decode untrusted bytes
# (`scenario_parse`, `trace_decode`, `trace_replay`) keep cargo-fuzz's defaults, whose
# comparison tracing is what gets a fuzzer past keywords and checksums. Each build has its
# own target directory, so switching between them rebuilds nothing. Crashes are written to
# fuzz/artifacts/TARGET/; `swarmcheck from-fuzz FILE` turns a `schedule` crash into a trace.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
usage="usage: scripts/fuzz.sh TARGET [SECONDS] [LIBFUZZER-ARGS...]"
if [ $# -eq 0 ]; then
    echo "scripts/fuzz.sh: no target given ($usage)" >&2
    exit 2
fi
t=$1
secs=${2:-60}
shift
[ $# -gt 0 ] && shift
# 0 would mean no limit to libFuzzer.
if ! [[ $secs =~ ^[1-9][0-9]*$ ]]; then
    echo "scripts/fuzz.sh: SECONDS must be a whole number of at least 1, not '$secs' ($usage)" >&2
    exit 2
fi
case $t in
    schedule | safe) build=(--sanitizer none --no-trace-compares --target-dir "$PWD/target/run") ;;
    scenario_parse | trace_decode | trace_replay) build=() ;;
    *)
        echo "scripts/fuzz.sh: no fuzz target '$t' (schedule, safe, scenario_parse, trace_decode, trace_replay)" >&2
        exit 2
        ;;
esac
mkdir -p "corpus/$t"
# `${build[@]+...}`: an empty array under `set -u` on bash before 4.4.
exec cargo +nightly fuzz run ${build[@]+"${build[@]}"} "$t" "corpus/$t" "seeds/$t" -- \
    -max_total_time="$secs" -rss_limit_mb=4096 "$@"
