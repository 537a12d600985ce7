#!/usr/bin/env bash
# smcmpc-sweep's thread scaling (issue 14 part 3): the same sweep with --jobs 1 and --jobs 2,
# interleaved (1, 2, 1, 2, ...) so that both see the same machine load, REPS times each; prints
# every wall time, the medians and their ratio (target >= 1.8x on 2 idle cores), and the load
# average before and after. Use a Release build (no sanitizers):
#
#   tests/benchmarks/sweep_throughput.sh build/rel [REPS] [RUNS] [DURATION_S]
#
# Defaults: 5 repetitions of a 16-run sweep of 5 s Case II flights (digital preset, mass and J_r
# varied). Each repetition writes a fresh folder under a temporary directory.
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: $0 BUILD_DIR [REPS] [RUNS] [DURATION_S]" >&2
  exit 2
fi
SWEEP="$(realpath "$1")/examples/smcmpc-sweep"
REPS=${2:-5}
RUNS=${3:-16}
DURATION=${4:-5}
[[ -x $SWEEP ]] || { echo "$SWEEP not built" >&2; exit 2; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cat >"$TMP/s.json" <<JSON
{"name": "throughput", "trajectory": {"type": "paper", "case": "waypoints"},
 "controller": {"preset": "digital"}, "sim": {"duration_s": $DURATION},
 "sweep": {"runs": $RUNS, "seed": 1, "vary": {"plant.mass_kg": {"uniform": [0.6, 0.9]},
                                              "plant.Jr_kgm2": {"uniform": [0, 2e-4]}}}}
JSON
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)  ($(nproc) CPUs)"
: >"$TMP/j1"
: >"$TMP/j2"
for r in $(seq "$REPS"); do
  for j in 1 2; do
    t0=$(date +%s.%N)
    "$SWEEP" --scenario "$TMP/s.json" --out "$TMP/out-$r-$j" --jobs "$j" --quiet >/dev/null
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l >>"$TMP/j$j"
    printf 'rep %d --jobs %d: %.3f s\n' "$r" "$j" "$(tail -n 1 "$TMP/j$j")"
  done
done
m1=$(median <"$TMP/j1")
m2=$(median <"$TMP/j2")
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
printf 'median wall: --jobs 1 %.3f s, --jobs 2 %.3f s: %.2fx (%d runs of %s s, %d reps)\n' \
  "$m1" "$m2" "$(echo "$m1 / $m2" | bc -l)" "$RUNS" "$DURATION" "$REPS"
