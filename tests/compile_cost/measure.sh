#!/usr/bin/env bash
# Compile cost of taking smcmpc as a dependency (issue 13), measured against an Eigen baseline.
#
#   tests/compile_cost/measure.sh            # from the repository root
#   N=5 COMPILERS="clang++" tests/compile_cost/measure.sh
#
# Compiles tests/compile_cost/baseline.cpp (<Eigen/Dense> and one 20x20 LLT) and user.cpp
# (<smcmpc/smcmpc.hpp>, one Controller<double, 10> from digital(), a few step() calls) with each
# compiler at -O2 (-c, no link), N times each, interleaved (baseline, user, baseline, user, ...)
# so that both see the same machine load. Reports the median wall time and the median peak
# resident memory of each, and their ratios. Exits 1 when a ratio exceeds its target
# (MAX_TIME_RATIO = 3, MAX_MEM_RATIO = 2), 2 on a compile error.
# Also reported, not held to a target: user.cpp with -DSMCMPC_EXTERN_TEMPLATES (the controller
# linked from the precompiled smcmpc::instances instead of instantiated in the file).
# With CHECK_HEADERS=1 (the default) it first compiles every public header alone in its own
# translation unit, with and without -fno-exceptions -fno-rtti (-fsyntax-only): a header that
# does not compile on its own fails the script (exit 2).
#
# Needs: bash, GNU time as /usr/bin/time (Debian package `time`: apt-get install time),
# python3 (for the medians), the compilers, Eigen 3 (EIGEN_INCLUDE, default: pkg-config eigen3,
# else /usr/include/eigen3). Not a unit test; ctest does not run it. The machine should be as
# quiet as possible; the ratios are what to compare, not the seconds.
set -euo pipefail

N=${N:-3}
COMPILERS=${COMPILERS:-"clang++ g++"}
MAX_TIME_RATIO=${MAX_TIME_RATIO:-3}
MAX_MEM_RATIO=${MAX_MEM_RATIO:-2}
CHECK_HEADERS=${CHECK_HEADERS:-1}
FLAGS=${FLAGS:-"-std=c++17 -O2"}
if [[ -z "${EIGEN_INCLUDE:-}" ]]; then
  EIGEN_INCLUDE=$(pkg-config --cflags-only-I eigen3 2>/dev/null | sed 's/^-I//; s/ .*//') || true
  [[ -n "$EIGEN_INCLUDE" ]] || EIGEN_INCLUDE=/usr/include/eigen3
fi

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
HERE="$ROOT/tests/compile_cost"
TIME=/usr/bin/time
if ! "$TIME" -f %M true >/dev/null 2>&1; then
  echo "measure.sh: needs GNU time at /usr/bin/time (Debian: apt-get install time)" >&2
  exit 2
fi
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

if [[ "$CHECK_HEADERS" == 1 ]]; then
  cxx=${COMPILERS%% *}
  fails=0
  count=0
  while IFS= read -r h; do
    rel=${h#"$ROOT/include/"}
    for mode in "" "-fno-exceptions -fno-rtti"; do
      count=$((count + 1))
      # shellcheck disable=SC2086
      if ! echo "#include \"$rel\"" |
        "$cxx" $FLAGS $mode -Wall -Wextra -Werror -fsyntax-only -I "$ROOT/include" \
          -I "$EIGEN_INCLUDE" -x c++ - 2>"$WORK/header.err"; then
        echo "header $rel does not compile alone ${mode:+($mode)}:" >&2
        head -20 "$WORK/header.err" >&2
        fails=$((fails + 1))
      fi
    done
  done < <(find "$ROOT/include/smcmpc" -name '*.hpp' | sort)
  echo "headers: $count compilations of each public header alone ($cxx, with and without" \
    "-fno-exceptions -fno-rtti): $fails failed"
  [[ $fails == 0 ]] || exit 2
fi

# One timed compile: appends "wall_s cpu_s maxrss_kb" to $WORK/<tag>.
compile() {
  local tag=$1 cxx=$2 src=$3
  shift 3
  # shellcheck disable=SC2086
  if ! "$TIME" -f "%e %U %S %M" -o "$WORK/t" "$cxx" $FLAGS "$@" -I "$ROOT/include" \
    -I "$EIGEN_INCLUDE" -c "$src" -o "$WORK/out.o" 2>"$WORK/err"; then
    echo "compile failed: $cxx $src $*" >&2
    cat "$WORK/err" >&2
    exit 2
  fi
  awk '{ printf "%s %.2f %s\n", $1, $2 + $3, $4 }' "$WORK/t" >>"$WORK/$tag"
}

median() {  # median of column $2 of file $1
  python3 -c 'import statistics,sys; print(statistics.median(float(l.split()[int(sys.argv[2])]) for l in open(sys.argv[1])))' "$1" "$2"
}

status=0
printf '%-8s %-9s %9s %9s %10s\n' compiler file wall_s cpu_s peak_MB
for cxx in $COMPILERS; do
  "$cxx" --version | head -1
  for ((i = 0; i < N; ++i)); do
    compile "$cxx.base" "$cxx" "$HERE/baseline.cpp"
    compile "$cxx.user" "$cxx" "$HERE/user.cpp"
    compile "$cxx.extern" "$cxx" "$HERE/user.cpp" -DSMCMPC_EXTERN_TEMPLATES
  done
  for f in base user extern; do
    printf '%-8s %-9s %9.2f %9.2f %10.0f\n' "$cxx" "$f" "$(median "$WORK/$cxx.$f" 0)" \
      "$(median "$WORK/$cxx.$f" 1)" "$(python3 -c "print($(median "$WORK/$cxx.$f" 2) / 1024)")"
  done
  read -r tr cr mr xr < <(python3 - "$WORK/$cxx.base" "$WORK/$cxx.user" "$WORK/$cxx.extern" <<'EOF'
import statistics, sys
cols = [list(zip(*[[float(v) for v in l.split()] for l in open(f)])) for f in sys.argv[1:]]
med = [[statistics.median(c) for c in f] for f in cols]  # [wall, cpu, rss] per file
b, u, x = med
print(f"{u[0] / b[0]:.2f} {u[1] / b[1]:.2f} {u[2] / b[2]:.2f} {x[0] / b[0]:.2f}")
EOF
  )
  echo "$cxx: user/baseline wall ${tr}x (target <= ${MAX_TIME_RATIO}x), cpu ${cr}x," \
    "peak memory ${mr}x (target <= ${MAX_MEM_RATIO}x); with SMCMPC_EXTERN_TEMPLATES wall ${xr}x" \
    "(medians of $N)"
  if python3 -c "import sys; sys.exit(0 if $tr <= $MAX_TIME_RATIO and $mr <= $MAX_MEM_RATIO else 1)"; then
    :
  else
    echo "$cxx: OVER TARGET" >&2
    status=1
  fi
done
exit $status
