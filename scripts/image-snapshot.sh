#!/bin/sh
# Renders every method, preset and debug image of five scenes into DIR, for a bit-for-bit check of a
# change that should not move a pixel:
#   sh scripts/image-snapshot.sh /tmp/before   (on the old tree)
#   sh scripts/image-snapshot.sh /tmp/after    (on the new tree)
#   diff -r /tmp/before /tmp/after && echo identical
# MODELS (default ../shared/models) holds the bunny and the flight helmet; SIZE defaults to 96x96.
set -eu
OUT=${1:?usage: image-snapshot.sh DIR}
SIZE=${SIZE:-96x96}
M=${MODELS:-$(cd "$(dirname "$0")/../.." && pwd)/shared/models}
cargo build -q -p vsao-cli
V=${CARGO_TARGET_DIR:-target}/debug/vsao
mkdir -p "$OUT"
while IFS='|' read -r name args; do
  for method in vsao vsao-full ssao gtao vbao vbao-2layer; do
    # shellcheck disable=SC2086
    "$V" render $args --size "$SIZE" --method "$method" -o "$OUT/$name-$method.png" >/dev/null 2>&1 || echo "$name $method: failed"
  done
  for preset in low medium high ultra paper; do
    # shellcheck disable=SC2086
    "$V" render $args --size "$SIZE" --preset "$preset" -o "$OUT/$name-preset-$preset.png" >/dev/null 2>&1 || echo "$name $preset: failed"
  done
  mkdir -p "$OUT/$name-debug" "$OUT/$name-debug-default"
  # shellcheck disable=SC2086
  "$V" render $args --size "$SIZE" --traversal steps --world-grid off -o "$OUT/$name-steps.png" --debug "$OUT/$name-debug" >/dev/null 2>&1 || echo "$name debug: failed"
  # shellcheck disable=SC2086
  "$V" render $args --size "$SIZE" --shaded "$OUT/$name-shaded.png" --exr "$OUT/$name.exr" --depth-out "$OUT/$name-depth.exr" -o "$OUT/$name-default.png" --debug "$OUT/$name-debug-default" >/dev/null 2>&1 || echo "$name outputs: failed"
done <<LIST
default|default
room|room
fins|fins --floor
bunny|$M/stanford-bunny.obj --floor
helmet|$M/flight-helmet/FlightHelmet.gltf
LIST
echo "$(find "$OUT" -type f | wc -l) files in $OUT"
