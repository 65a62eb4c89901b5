#!/usr/bin/env bash
# Configures and builds klimt into build/ (Ninja, ccache). Extra arguments go to CMake.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
# The shared robots (test data) beside the checkout, or KLIMT_SHARED_ROBOTS when set.
robots=()
[ -n "${KLIMT_SHARED_ROBOTS:-}" ] && robots=(-DKLIMT_SHARED_ROBOTS="$KLIMT_SHARED_ROBOTS")
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${robots[@]}" "$@" >/dev/null
ninja -C build -j"$(nproc)"
