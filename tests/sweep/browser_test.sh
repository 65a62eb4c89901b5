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
"$PY" "$SRC/tests/sweep/check_page.py" "$OUT/sweep/report.html" --rows '#results=2' --screenshot "$OUT/sweep.png"
"$PY" "$SRC/tests/sweep/check_page.py" "$OUT/sweep/variants/000/report.html" --rows '#motions=4' --rows '#joints=14'
echo "1 passed, 0 failed"
