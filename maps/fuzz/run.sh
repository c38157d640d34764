#!/usr/bin/env bash
# Runs every maps fuzz target (and the MCAP target of nodes/bag/fuzz) for SECONDS each under
# nice, seeded from ../shared/data and maps/fuzz/seeds. cargo-fuzz (libFuzzer) needs a nightly
# toolchain: `cargo install cargo-fuzz`, `rustup toolchain install nightly`.
# A crash input is copied to maps/fuzz/regressions/<target>/ (or nodes/bag/fuzz/regressions/),
# where `cargo test -p bimscan-maps` (fuzz_regressions_and_seeds_never_panic) replays it.
#   usage: maps/fuzz/run.sh [SECONDS] [TARGET...]     (default 60 s, all targets)
set -u
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
data="$root/../shared/data"
secs="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(ply pcd e57 las xyz lzf nav2 mcap)
work="${FUZZ_WORK:-$root/target/fuzz-work}"

seed() { # target, files...
    local t="$1"; shift
    mkdir -p "$work/corpus/$t"
    for f in "$@"; do [ -f "$f" ] && cp -n "$f" "$work/corpus/$t/" 2>/dev/null; done
    for f in "$here/seeds/$t"/* "$here/regressions/$t"/*; do [ -f "$f" ] && cp -n "$f" "$work/corpus/$t/"; done
    return 0
}
seed ply "$data"/pointclouds/*.ply
seed pcd "$data"/pointclouds/*.pcd "$data"/mcap/real/*.pcd
seed e57 "$data"/pointclouds/*.e57
seed las
seed xyz
seed lzf
seed nav2
seed mcap "$data"/mcap/bad/*.mcap "$data"/mcap/conformance/*.mcap "$data"/mcap/generated/*.mcap

status=0
for t in "${targets[@]}"; do
    if [ "$t" = mcap ]; then dir="$root/nodes/bag"; bin=bag_reader; reg="$root/nodes/bag/fuzz/regressions"
    else dir="$root/maps"; bin="$t"; reg="$here/regressions/$t"; fi
    art="$work/artifacts/$t/"
    mkdir -p "$art"
    # -rss_limit_mb: an allocation the file does not back is a finding, not a slow run.
    log="$work/$t.log"
    (cd "$dir" && nice -n 19 cargo +nightly fuzz run "$bin" "$work/corpus/$t" -- \
        -max_total_time="$secs" -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=1048576 \
        -artifact_prefix="$art" -print_final_stats=1) >"$log" 2>&1
    rc=$?
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    if [ $rc -ne 0 ]; then
        status=1
        mkdir -p "$reg"
        cp "$art"/* "$reg/" 2>/dev/null
        echo "$t: CRASH after ${runs:-?} runs (rc $rc); inputs copied to $reg; see $log"
    else
        echo "$t: ${secs}s, ${runs:-?} runs, no crash"
    fi
done
exit $status
