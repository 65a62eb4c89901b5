#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test: all ctest suites on the normal build, then
# the unit, simulation and rendering tests again on a build with AddressSanitizer and
# UndefinedBehaviorSanitizer, then a short run of every fuzz target (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)" --timeout 300)

echo "== sanitizer stage (address, undefined): unit, simulation and rendering tests =="
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
# Paths inside the checkout count as relative for ccache, and the build folder is left out of the
# hash (-g would put it in): a fresh clone anywhere reuses the cache.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
. scripts/shared-robots.sh
# No Python module there (the sanitizers would have to be preloaded into the interpreter).
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DKLIMT_SANITIZE=ON -DKLIMT_BUILD_BENCH=OFF \
  -DKLIMT_BUILD_PYTHON=OFF "${ROBOTS_ARG[@]}" >/dev/null
# Only the test programs: none of them runs the CLI, so the sanitized build skips it (and the
# scene runner it links), which saves minutes on two cores.
ninja -C build-asan -j"$(nproc)" unit_tests sim_tests render_tests
# Coin3D's (the CAD reader's) own leaks are suppressed (tests/lsan.supp).
LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp" ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 build-asan/tests/unit_tests --gtest_brief=1
LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp" ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 build-asan/tests/sim_tests --gtest_brief=1
# The renderer (about 3 minutes under the sanitizers): OSMesa's own leaks are suppressed.
LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp" ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 build-asan/tests/render_tests --gtest_brief=1

echo "== fuzz smoke stage: every libFuzzer target of tests/fuzz for ${KLIMT_FUZZ_SECONDS:-30} s =="
# clang, -fsanitize=fuzzer,address,undefined into build-fuzz/; the regression inputs run first.
FUZZ_NICE=0 ./scripts/fuzz.sh "${KLIMT_FUZZ_SECONDS:-30}"
echo "all tests passed"
