#!/bin/sh
# An independent check of vsao's ray-traced reference: Blender Cycles' AO pass of the same scene,
# camera and radius (../shared/tools/cycles_ao.py), and the two compared.
#
#   sh scripts/cycles-reference.sh SCENE [SIZE] [SPP] [FRACTION] [OUT] [-- SCENE FLAGS...]
#
# SCENE is anything vsao loads (a built-in name or a file); SIZE is WxH (default 256x256); SPP the
# samples a pixel of both renderers (default 256); FRACTION the radius as a fraction of the scene's
# diagonal (default 0.25); OUT a folder for the images (default a temporary one). Flags after `--`
# (`--floor`, `--eye x,y,z`, ...) go to vsao as they would to `vsao render`. Needs Blender (the
# Debian package `blender`) and python3; prints `vsao compare`'s metrics of vsao's reference
# against Cycles', and writes them to OUT/metrics.json.
set -eu
cd "$(dirname "$0")/.."
SCENE=$1; SIZE=${2:-256x256}; SPP=${3:-256}; FRACTION=${4:-0.25}; OUT=${5:-}
shift $(( $# < 5 ? $# : 5 ))
[ "${1:-}" = "--" ] && shift
command -v blender >/dev/null || { echo "cycles-reference: blender is missing (apt-get install blender)" >&2; exit 1; }
if [ -z "$OUT" ]; then OUT=$(mktemp -d); trap 'rm -rf "$OUT"' EXIT; else mkdir -p "$OUT"; fi
cargo build -q --release -p vsao-cli
V=target/release/vsao
W=${SIZE%x*}; H=${SIZE#*x}
"$V" export "$SCENE" --size "$SIZE" -o "$OUT/scene.obj" --camera "$OUT/camera.json" "$@" 2>/dev/null
# The camera and the radius, as vsao frames the scene (word-split on purpose: six numbers).
# shellcheck disable=SC2046
set -- $(python3 -c '
import json, sys
c = json.load(open(sys.argv[1]))
j = lambda v: ",".join(repr(x) for x in v)
print(c["diagonal"] * float(sys.argv[2]), j(c["eye"]), j(c["target"]), j(c["up"]), c["fov_y_deg"], c["near"])
' "$OUT/camera.json" "$FRACTION") "$@"
R=$1; EYE=$2; TARGET=$3; UP=$4; FOV=$5; NEAR=$6; shift 6
# Cycles lifts a ray that leaves a smooth-shaded triangle near its tangent plane onto a surface it
# fits to the vertex normals (its shadow-terminator offset, 0.1 by default): that is the AO of a
# surface the file does not have. vsao's reference traces the triangles as they are, so the
# comparison turns the offset off, before the render syncs the scene.
TERMINATOR_OFF='import bpy
def terminator_off(*_):
    for o in bpy.data.objects:
        o.cycles.shadow_terminator_geometry_offset = 0.0
bpy.app.handlers.render_pre.append(terminator_off)'
CYCLES_CLIP_START=$NEAR blender -b --factory-startup --python-expr "$TERMINATOR_OFF" --python ../shared/tools/cycles_ao.py -- \
  "$OUT/scene.obj" "$OUT/cycles.png" "$W" "$H" "$R" "$SPP" "$EYE" "$TARGET" "$UP" "$FOV" >"$OUT/blender.log" 2>&1 \
  || { echo "cycles-reference: blender failed (see $OUT/blender.log)" >&2; exit 1; }
"$V" reference "$SCENE" --size "$SIZE" --radius "$R" --spp "$SPP" -o "$OUT/vsao-reference.png" "$@" 2>/dev/null
echo "$SCENE at $FRACTION of the diagonal (radius $R), $SIZE, $SPP spp: vsao's reference against Cycles"
"$V" compare "$OUT/vsao-reference.png" "$OUT/cycles.png" --heatmap "$OUT/difference.png" --json "$OUT/metrics.json"
