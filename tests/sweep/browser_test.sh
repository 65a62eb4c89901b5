#!/bin/sh
# report.html of a sweep and of one of its runs, loaded in headless Chromium (check_page.py).
# Usage: browser_test.sh KLIMT SOURCE_DIR
set -eu
KLIMT=$1
SRC=$2
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
command -v chromium >/dev/null || { echo "error: chromium is not installed (scripts/install-deps.sh installs it)"; exit 1; }
OUT=$(mktemp -d "${TMPDIR:-/tmp}/klimt_browser_XXXXXX")
trap 'rm -rf "$OUT"' EXIT
"$KLIMT" sweep "$SRC/tests/data/sweep/browser.yaml" -o "$OUT/sweep" --quiet
# The best and the worst variant's replay.glb in model-viewer (WebGL on SwiftShader); the
# viewer's script is copied there by the sweep from the build (web/node_modules, install-deps).
test -f "$OUT/sweep/model-viewer.min.js" || { echo "error: the sweep copied no model-viewer.min.js (scripts/install-deps.sh, then cmake again)"; exit 1; }
"$PY" "$SRC/tests/sweep/check_page.py" "$OUT/sweep/report.html" --rows '#results=2' --viewers 2 --screenshot "${KLIMT_SCREENSHOT:-$OUT/sweep.png}"
# Without the viewer's script (not installed) the page still works: its table, no errors.
KLIMT_VIEWER_JS=/nonexistent "$KLIMT" sweep "$SRC/tests/data/sweep/browser.yaml" -o "$OUT/bare" --quiet
test ! -e "$OUT/bare/model-viewer.min.js"
"$PY" "$SRC/tests/sweep/check_page.py" "$OUT/bare/report.html" --rows '#results=2'

"$PY" "$SRC/tests/sweep/check_page.py" "$OUT/sweep/variants/000/report.html" --rows '#motions=4' --rows '#joints=14'
echo "1 passed, 0 failed"
