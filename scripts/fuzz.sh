#!/bin/sh
# Fuzzes the mesh loaders (OBJ, PLY, glTF) with cargo-fuzz and libFuzzer, each for a bounded
# time, from the valid seeds in fuzz/seeds and the bad-input corpus of the CLI tests.
#
#   sh scripts/fuzz.sh [SECONDS_PER_TARGET]      (default 60)
#
# Needs a nightly toolchain and cargo-fuzz:
#   rustup toolchain install nightly && cargo install cargo-fuzz
# A failure leaves its input in fuzz/artifacts/TARGET/; copy it into
# crates/vsao/tests/fuzz-regressions/TARGET/, where the test suite replays it, and fix the loader.
set -eu
cd "$(dirname "$0")/.."
seconds=${1:-60}
bad=crates/vsao-cli/tests/bad-inputs
status=0
for target in obj ply gltf; do
    corpus=fuzz/corpus/$target
    mkdir -p "$corpus"
    cp fuzz/seeds/"$target"/* "$corpus"/
    case $target in
        obj) cp "$bad"/*.obj "$corpus"/ ;;
        ply) cp "$bad"/*.ply "$corpus"/ ;;
        gltf) cp "$bad"/*.gltf "$bad"/*.glb "$corpus"/ ;;
    esac
    # -rss_limit_mb: a loader that allocates what a header claims fails here; -timeout: a hang does.
    if cargo +nightly fuzz run --fuzz-dir fuzz "$target" "$corpus" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1; then
        echo "fuzz: $target ran clean for ${seconds}s" >&2
    else
        echo "fuzz: $target failed; its input is in fuzz/artifacts/$target/" >&2
        status=1
    fi
done
exit $status
