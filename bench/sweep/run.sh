#!/usr/bin/env bash
# The sweep's speed (issue 14), in one run on one machine:
#   - wall time of an 8-variant sweep with -j 1 and -j 2 (speedup, parallel efficiency),
#   - against a plain loop of `klimt run` over the same 8 variant scenes (per-variant overhead),
#   - and against the same plain runs two at a time (the machine's own parallel ceiling).
# Usage: bench/sweep/run.sh [KLIMT] [REPEATS]   (default build/klimt, 3; the median of each)
set -euo pipefail
cd "$(dirname "$0")/../.."
KLIMT=${1:-build/klimt}
REPEATS=${2:-3}
OUT=$(mktemp -d "${TMPDIR:-/tmp}/klimt_sweep_bench_XXXXXX")
trap 'rm -rf "$OUT"' EXIT
now() { date +%s.%N; }
calc() { awk "BEGIN { printf \"%.6f\", $* }"; }
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
declare -A T
for r in $(seq "$REPEATS"); do
  for j in 1 2; do
    t0=$(now); "$KLIMT" sweep bench/sweep/sweep8.yaml -j $j --quiet -o "$OUT/j$j" ; t1=$(now)
    T[j$j]+="$(calc "$t1 - $t0") "
  done
  # The same runs one after another, as a user's loop would do them; and two at a time (xargs
  # -P 2, the rendering threads shared as the sweep shares them): what two cores give two plain
  # runs, the ceiling of any parallel runner on this machine.
  t0=$(now)
  for s in "$OUT"/j1/variants/*.yaml; do "$KLIMT" run "$s" -o "$OUT/loop/$(basename "$s" .yaml)" --quiet --no-video; done
  t1=$(now)
  T[loop]+="$(calc "$t1 - $t0") "
  t0=$(now)
  ls "$OUT"/j1/variants/*.yaml | LP_NUM_THREADS=1 xargs -P 2 -I{} sh -c \
    '"$0" run "$1" -o "$2/loop2/$(basename "$1" .yaml)" --quiet --no-video' "$KLIMT" {} "$OUT"
  t1=$(now)
  T[loop2]+="$(calc "$t1 - $t0") "
done
j1=$(echo ${T[j1]} | tr ' ' '\n' | median); j2=$(echo ${T[j2]} | tr ' ' '\n' | median); loop=$(echo ${T[loop]} | tr ' ' '\n' | median)
loop2=$(echo ${T[loop2]} | tr ' ' '\n' | median)
echo "cores: $(nproc), load before: $(cut -d' ' -f1-3 /proc/loadavg), repeats: $REPEATS (medians)"
printf "plain loop of 8 klimt runs   %7.2f s  (%.3f s a run)\n" "$loop" "$(calc "$loop / 8")"
printf "plain runs, two at a time    %7.2f s  (efficiency %.0f %% of the loop: the machine's ceiling)\n" "$loop2" \
  "$(calc "$loop / $loop2 / 2 * 100")"
printf "klimt sweep -j 1             %7.2f s  (overhead %+.3f s a variant, %+.2f %% of a run)\n" "$j1" \
  "$(calc "($j1 - $loop) / 8")" "$(calc "($j1 - $loop) / $loop * 100")"
printf "klimt sweep -j 2             %7.2f s  (speedup %.2f over -j 1; efficiency %.0f %% of the loop, %.0f %% of the ceiling)\n" "$j2" \
  "$(calc "$j1 / $j2")" "$(calc "$loop / $j2 / 2 * 100")" "$(calc "$loop2 / $j2 * 100")"
