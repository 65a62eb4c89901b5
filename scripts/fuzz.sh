#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, -fsanitize=fuzzer,address,undefined) into
# build-fuzz/ and runs each for SECONDS (default 30). Seed corpora are made at run time from the
# project's robots, scenes and test data and from the real robots in ../shared (never copied into
# the repository); tests/fuzz/regressions/TARGET/ are replayed as part of each corpus.
# Corpora grow in build-fuzz/corpus/TARGET (kept between runs); a finding lands in
# build-fuzz/findings/TARGET/ and makes the script exit 1.
#   scripts/fuzz.sh [SECONDS] [TARGET...]     e.g. scripts/fuzz.sh 600 urdf mesh
# FUZZ_NICE (default 19) is the niceness the fuzzers (and, where autogroup scheduling is on, their
# whole session, build included) run at; FUZZ_SEED the libFuzzer seed (see below).
set -euo pipefail
cd "$(dirname "$0")/.."
# Under autogroup scheduling (on in this kernel: /proc/sys/kernel/sched_autogroup_enabled) nice
# orders processes of one session only: fuzzers at nice 19 still took half the machine from a build
# in another session. So a niced run moves to a session of its own and nices that whole group.
if [ "${FUZZ_NICE:-19}" != 0 ] && [ -z "${KLIMT_FUZZ_SESSION:-}" ] && [ -w /proc/self/autogroup ] && command -v setsid >/dev/null; then
  KLIMT_FUZZ_SESSION=1 exec setsid -w "$0" "$@"
fi
[ -n "${KLIMT_FUZZ_SESSION:-}" ] && { echo "${FUZZ_NICE:-19}" > /proc/self/autogroup; } 2>/dev/null || true
ROOT=$PWD
SECONDS_EACH=${1:-30}
shift || true
ALL=(urdf yaml_robot scene program expression mesh sweep cad)
TARGETS=("${@:-${ALL[@]}}")
[ $# -eq 0 ] && TARGETS=("${ALL[@]}")
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (scripts/install-deps.sh installs clang)"; exit 1; }
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKLIMT_FUZZ=ON \
  -DKLIMT_BUILD_TESTS=OFF -DKLIMT_BUILD_BENCH=OFF -DKLIMT_BUILD_PYTHON=OFF >/dev/null
ninja -C build-fuzz -j"$(nproc)" $(printf 'fuzz_%s ' "${TARGETS[@]}")

. scripts/shared-robots.sh
SHARED=${robots_dir:-$(cd .. && pwd)/shared/robots}
SHARED_ROOT=$(dirname "$SHARED")

# Seeds: copies of small real files (under max_len), named by their content's hash.
seed() {  # seed TARGET FILE [PREFIX_BYTE]
  local dir=build-fuzz/seeds/$1 f=$2
  [ -f "$f" ] || return 0
  [ "$(stat -c %s "$f")" -le 65536 ] || return 0
  mkdir -p "$dir"
  if [ $# -ge 3 ]; then
    { printf "\\x$(printf %02x "$3")"; cat "$f"; } > "$dir/tmp"
  else
    cp "$f" "$dir/tmp"
  fi
  mv "$dir/tmp" "$dir/$(sha1sum "$dir/tmp" | cut -c1-16)"
}
make_seeds() {
  rm -rf build-fuzz/seeds
  local f
  for f in $(find "$SHARED" tests/data -name '*.urdf' 2>/dev/null); do seed urdf "$f"; done
  for f in assets/*/*.yaml tests/data/bad/*.yaml; do seed yaml_robot "$f"; done
  for f in scenes/*.yaml; do seed scene "$f"; done
  for f in scenes/sweeps/*.yaml tests/data/sweep/*.yaml; do seed sweep "$f"; done
  # CAD files: the first byte picks the kind, as targets.cpp reads it (0 .wrl, 1 .iv, 2 .xml).
  for f in $(find "$SHARED_ROOT/cad" -name '*.wrl' 2>/dev/null | sort); do seed cad "$f" 0; done
  for f in $(find "$SHARED_ROOT/cad" -name '*.iv' 2>/dev/null | sort | head -20); do seed cad "$f" 1; done
  for f in $(find "$SHARED_ROOT/cad" -name '*.xml' 2>/dev/null | sort); do seed cad "$f" 2; done
  for f in scenes/programs/*.yaml; do seed program "$f"; done
  # Programs and expressions cut from the shipped files: a scene's program list, every fn.
  for f in scenes/*.yaml; do
    awk '/^program:/{p=1;next} /^[a-z]/{p=0} p' "$f" > build-fuzz/prog.tmp
    seed program build-fuzz/prog.tmp
  done
  grep -ho 'fn: *"[^"]*"' assets/*/*.yaml tests/data/bad/*.yaml 2>/dev/null | sed 's/fn: *"//; s/"$//' | sort -u |
    while IFS= read -r e; do printf '%s' "$e" > build-fuzz/expr.tmp; seed expression build-fuzz/expr.tmp; done
  for e in '-x' '0.5*x1 + 2' 'sin(x)^2 + cos(x)' 'x > 0 ? x : -x' 'atan2(x1, 0.5)' '-right/2 + 1e-3'; do
    printf '%s' "$e" > build-fuzz/expr.tmp; seed expression build-fuzz/expr.tmp
  done
  # Meshes: the first byte picks the extension, as targets.cpp reads it.
  local i=0 ext
  for ext in stl obj dae ply off gltf; do
    for f in $(find "$SHARED_ROOT" -iname "*.$ext" -size -64k 2>/dev/null | sort | head -12); do seed mesh "$f" $i; done
    i=$((i + 1))
  done
  rm -f build-fuzz/prog.tmp build-fuzz/expr.tmp
}
make_seeds

dict_of() {
  case $1 in urdf) echo tests/fuzz/dict/xml.dict ;; mesh) echo tests/fuzz/dict/mesh.dict ;; cad) echo tests/fuzz/dict/cad.dict ;; *) echo tests/fuzz/dict/yaml.dict ;; esac
}

# A fixed seed (FUZZ_SEED, default 1): from the same corpus a run makes the same inputs in the same
# order, so a smoke run that passed here passes in CI on a machine as fast or slower (time only
# cuts the sequence shorter). Long runs set FUZZ_SEED=0 (libFuzzer then draws one).
status=0
run_one() {
  local t=$1
  mkdir -p build-fuzz/corpus/$t build-fuzz/findings/$t build-fuzz/logs tests/fuzz/regressions/$t
  local log=build-fuzz/logs/$t.log
  echo "== fuzz_$t: ${SECONDS_EACH}s (log $log)"
  # rss_limit: a reader that needs more than 2 GB for an input of 64 kB is a finding too.
  if LSAN_OPTIONS="suppressions=$ROOT/tests/fuzz/lsan.supp" nice -n "${FUZZ_NICE:-19}" build-fuzz/fuzz_$t -seed="${FUZZ_SEED:-1}" -max_total_time="$SECONDS_EACH" -max_len=65536 -timeout=10 \
       -rss_limit_mb=2048 -print_final_stats=1 -dict="$(dict_of "$t")" -artifact_prefix=build-fuzz/findings/$t/ \
       build-fuzz/corpus/$t build-fuzz/seeds/$t tests/fuzz/regressions/$t > "$log" 2>&1; then
    grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb)' "$log" | tr -s ' \n' ' ' || true
    echo
    grep -E '^#[0-9]+' "$log" | tail -1 || true
  else
    echo "fuzz_$t: FINDING (see $log and build-fuzz/findings/$t/)"; tail -30 "$log"; return 1
  fi
}
for t in "${TARGETS[@]}"; do run_one "$t" || status=1; done
exit $status
