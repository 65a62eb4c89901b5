#!/usr/bin/env bash
# Configures and builds klimt into build/ (Ninja, ccache). Extra arguments go to CMake.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
# Paths inside the checkout count as relative for ccache, and the build folder is left out of the
# hash (-g would put it in): a fresh clone anywhere reuses the cache.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
. scripts/shared-robots.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${ROBOTS_ARG[@]}" "$@" >/dev/null
ninja -C build -j"$(nproc)"
