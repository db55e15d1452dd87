#!/bin/sh
# Fetches the three public interiors of docs/real-scenes.md ("Interiors") into a folder, outside
# the repository: Dabrovic's Sponza and the Šibenik cathedral (OBJ, from zips), and McGuire's
# conference room (C arrays, written out as OBJ).
#
#   sh scripts/fetch-interiors.sh DIR [ZIPS]
#
# DIR gets sponza/sponza.obj, sibenik/sibenik.obj and conference/conference.obj. The zips come
# from GitHub at the commits below, or from ZIPS, a folder holding sponza.zip, sibenik.zip and
# conference.zip already fetched. Needs curl (without ZIPS), unzip and python3; checks each
# file's triangle count.
set -eu
DIR=${1:?usage: fetch-interiors.sh DIR [ZIPS]}
ZIPS=${2:-}
mkdir -p "$DIR"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# name, repository, commit, path in it
fetch() {
    if [ -n "$ZIPS" ]; then
        cp "$ZIPS/$1.zip" "$TMP/$1.zip"
    else
        curl -fsSL -o "$TMP/$1.zip" "https://raw.githubusercontent.com/$2/$3/$4"
    fi
    mkdir -p "$TMP/$1"
    unzip -q -o "$TMP/$1.zip" -d "$TMP/$1"
}
fetch sponza YangYuchu/cg ffc15f62f1c8e132146d740f43f50c89f552e43c sponza.zip
fetch sibenik nolmoonen/cuda-lbvh 605802671beb6473b74a43552168f61e63af46db scenes/sibenik.zip
fetch conference taqu/BoundingVolumeHierarchy 62fa08675d851949e653e102995ec8cd8e2b5384 conference.zip

mkdir -p "$DIR/sponza" "$DIR/sibenik" "$DIR/conference"
cp "$(find "$TMP/sponza" -name sponza.obj | head -n 1)" "$DIR/sponza/sponza.obj"
cp "$(find "$TMP/sibenik" -name sibenik.obj | head -n 1)" "$DIR/sibenik/sibenik.obj"
# The conference room is two C arrays, conference_vertices[] (x, y, z floats) and
# conference_indices[] (0-based triangles).
python3 - "$(find "$TMP/conference" -name conference.bin | head -n 1)" "$DIR/conference/conference.obj" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
arrays = {name: body for name, body in re.findall(r'\w+\s+(\w+)\[\]\s*=\s*\{(.*?)\};', text, re.S)}
values = lambda name: [x.strip() for x in arrays[name].split(',') if x.strip()]
v, t = values('conference_vertices'), [int(i) for i in values('conference_indices')]
if len(v) % 3 or len(t) % 3 or min(t) < 0 or max(t) >= len(v) // 3:
    sys.exit('fetch-interiors: conference.bin is not whole')
with open(sys.argv[2], 'w') as out:
    for i in range(0, len(v), 3):
        out.write('v %s %s %s\n' % tuple(v[i:i + 3]))
    for i in range(0, len(t), 3):
        out.write('f %d %d %d\n' % (t[i] + 1, t[i + 1] + 1, t[i + 2] + 1))
PY

# Triangle counts (faces are triangles in all three).
for s in sponza:66454 sibenik:73564 conference:331179; do
    name=${s%%:*}
    want=${s#*:}
    got=$(grep -c '^f ' "$DIR/$name/$name.obj")
    [ "$got" = "$want" ] || { echo "fetch-interiors: $name.obj has $got triangles, not $want" >&2; exit 1; }
    echo "$DIR/$name/$name.obj: $got triangles"
done
