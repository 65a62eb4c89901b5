#!/bin/sh
# Key frames and replay.glb of a `klimt run`: 4-6 key frames of 320x240 that are not blank,
# replay.glb under 5 MB that Khronos' glTF-Validator (web/node_modules) passes without errors or
# warnings, and trajectory.csv byte-identical to a run that writes neither.
# Usage: replay_test.sh KLIMT SOURCE_DIR
set -eu
KLIMT=$1
SRC=$2
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
command -v node >/dev/null || { echo "error: node is not installed (scripts/install-deps.sh installs nodejs and npm)"; exit 1; }
OUT=$(mktemp -d "${TMPDIR:-/tmp}/klimt_replay_XXXXXX")
trap 'rm -rf "$OUT"' EXIT
"$KLIMT" run "$SRC/tests/data/sweep/lift.yaml" -o "$OUT/with" --no-video --no-plots --quiet
"$KLIMT" run "$SRC/tests/data/sweep/lift.yaml" -o "$OUT/without" --no-video --no-plots --no-keyframes --no-replay --quiet
cmp "$OUT/with/trajectory.csv" "$OUT/without/trajectory.csv"
test ! -e "$OUT/without/replay.glb" && test ! -e "$OUT/without/keyframes"
node "$SRC/tests/replay/validate_glb.js" "$SRC/web" "$OUT/with/replay.glb"
"$PY" - "$OUT/with" <<'PYEOF'
import json, os, struct, sys, zlib
d = sys.argv[1]
size = os.path.getsize(os.path.join(d, "replay.glb"))
assert size < 5 << 20, "replay.glb is %d bytes" % size
glb = open(os.path.join(d, "replay.glb"), "rb").read()
magic, version, length = struct.unpack("<4sII", glb[:12])
assert magic == b"glTF" and version == 2 and length == len(glb) and length % 4 == 0
n = struct.unpack("<I", glb[12:16])[0]
doc = json.loads(glb[20:20 + n])
names = [x.get("name") for x in doc["nodes"]]
assert "box" in names and len(doc["animations"]) == 1, names
files = json.load(open(os.path.join(d, "report.json")))["files"]
keys = sorted(f for f in files if f.startswith("keyframes/"))
assert 4 <= len(keys) <= 6 and "replay.glb" in files, files
for k in keys:
    png = open(os.path.join(d, k), "rb").read()
    w, h = struct.unpack(">II", png[16:24])
    assert (w, h) == (320, 240), (k, w, h)
    assert len(png) > 5000, (k, len(png))  # a flat picture compresses to far less
html = open(os.path.join(d, "report.html")).read()
assert all(k in html for k in keys)
print("replay_test: replay.glb %d bytes, %d key frames" % (size, len(keys)))
PYEOF
echo "1 passed, 0 failed"
