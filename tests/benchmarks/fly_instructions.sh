#!/usr/bin/env bash
# Issue 16's pairs counted in instructions instead of CPU time: whole smcmpc-fly processes under
# callgrind, which counts every instruction the process executes (its own, libsundials', libm's
# and the dynamic loader's) and is deterministic, so a lever's effect shows at the 0.1 % level
# on a machine whose speed drifts by 10 % within the hour (docs/results.md, 2026-12-19).
# Instructions are not time (over the whole 80 s CVODE is 1.87x the floor in instructions and
# about 2.0x in CPU time; before its history was refreshed at the ticks, 3.56x and 3.3x): use
# the counts to compare a change against its parent, the pairwise CPU times (fly_pairwise.py)
# for the issue's targets.
#
#   tests/benchmarks/fly_instructions.sh FLY [DURATION_S]
#
# FLY: a Release smcmpc-fly. DURATION_S: how much of Case II to fly (default the whole 80 s,
# about 35 s for the five runs here; the counts per second of flight depend on the part flown). Needs
# valgrind (apt-get install valgrind) and bc.
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: $0 FLY [DURATION_S]" >&2
  exit 2
fi
FLY=$(realpath "$1")
DURATION=${2:-80}
[[ -x $FLY ]] || { echo "$FLY is not an executable" >&2; exit 2; }
for tool in valgrind bc; do
  command -v $tool >/dev/null || { echo "$tool not found (apt-get install $tool)" >&2; exit 2; }
done
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# Instructions of one whole process: smcmpc-fly --case waypoints --quiet --duration D ARGS...
count() {
  valgrind --tool=callgrind --callgrind-out-file="$TMP/cg.out" -q \
    "$FLY" --case waypoints --quiet --duration "$DURATION" "$@" >/dev/null 2>"$TMP/vg.err" || {
    cat "$TMP/vg.err" >&2
    exit 1
  }
  awk '/^summary:/ {print $2}' "$TMP/cg.out"
}

floor=$(count --integrator rk4 --rk4-step 1e-3)
cvode=$(count)
erk=$(count --integrator arkode-erk)
csv=$(count --out "$TMP/csv")
npy=$(count --out "$TMP/npy" --format npy)
ratio() { echo "scale=4; $1 / $2" | bc -l; }
printf 'Case II, digital preset, %s s, instructions of the whole process (callgrind)\n' "$DURATION"
printf '  %-32s %14d\n' "rk4-1ms (the floor)" "$floor" "cvode-adams (default)" "$cvode" \
  "arkode-erk" "$erk" "cvode --out (CSV + JSON)" "$csv" "cvode --out --format npy" "$npy"
printf '  cvode / floor %s   erk / floor %s   csv / no log %s   npy / no log %s\n' \
  "$(ratio "$cvode" "$floor")" "$(ratio "$erk" "$floor")" "$(ratio "$csv" "$cvode")" \
  "$(ratio "$npy" "$cvode")"
