#!/usr/bin/env bash
# The Slurm test of issue 14 part 4: stands up a one-node Slurm (Debian's slurm-wlm + munge, as
# root) entirely under OUT_DIR, submits examples/slurm/sweep.sbatch as a 4-task array of the
# 40-run sweep tests/slurm/sweep40.json with `sbatch --wait`, merges the shards with
# examples/slurm/merge.sbatch as a dependent job (--dependency=afterok), and checks that the
# merged rows equal a local `smcmpc-sweep --jobs 2` run of the same sweep (every column but
# wall_time_s). The daemons it started are stopped by their pids on every exit.
#
#   tests/slurm/run.sh OUT_DIR BUILD_DIR      # BUILD_DIR holds examples/smcmpc-sweep
#
# Needs root and the packages slurm-wlm and munge. SMCMPC_SLURM_SMOKE=1 only stands the
# cluster up and runs a trivial 4-task array (for debugging the set-up).
set -euo pipefail

if [[ $# -ne 2 ]]; then
  echo "usage: $0 OUT_DIR BUILD_DIR" >&2
  exit 2
fi
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
SRC=$(cd "$HERE/../.." && pwd)
ROOT=$(realpath -m "$1")
BUILD=$(realpath "$2")
SWEEP="$BUILD/examples/smcmpc-sweep"
SCENARIO="$HERE/sweep40.json"
SMOKE=${SMCMPC_SLURM_SMOKE:-0}
START=$(date +%s)

say() { echo "slurm-test: $*"; }
die() {
  echo "slurm-test: FAILED: $*" >&2
  exit 1
}
[[ $(id -u) -eq 0 ]] || die "must run as root (the daemons run as SlurmUser=root)"
for exe in munged slurmctld slurmd sbatch sinfo scontrol; do
  command -v "$exe" >/dev/null || die "$exe not found (apt-get install -y slurm-wlm munge)"
done
[[ $SMOKE == 1 || -x $SWEEP ]] || die "$SWEEP not built (ninja -C $BUILD smcmpc-sweep)"

# A fresh tree: state, spool, logs, munge socket and key all under ROOT.
rm -rf "$ROOT"
mkdir -p "$ROOT"/{etc,munge,state,spool,log,run,work}
chmod 0755 "$ROOT" "$ROOT/etc"
chmod 0700 "$ROOT/munge"

PIDS=()
print_logs() {
  for f in "$ROOT"/log/*.log; do
    [[ -f $f ]] || continue
    echo "----- $f (last 40 lines)" >&2
    tail -n 40 "$f" >&2
  done
}
cleanup() {
  local rc=$?
  set +e
  # Stop the daemons we started, by their pids, newest first.
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    kill "${PIDS[i]}" 2>/dev/null
  done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  if [[ $rc -ne 0 ]]; then print_logs; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# munge: a new key, its own socket.
dd if=/dev/urandom of="$ROOT/etc/munge.key" bs=1024 count=1 status=none
chmod 0400 "$ROOT/etc/munge.key"
munged -F --force --key-file="$ROOT/etc/munge.key" --socket="$ROOT/munge/munge.socket" \
  --pid-file="$ROOT/run/munged.pid" --log-file="$ROOT/log/munged.log" \
  --seed-file="$ROOT/run/munged.seed" >/dev/null 2>>"$ROOT/log/munged.log" &
PIDS+=($!)

# Slurm: the configuration from the templates (ports away from a system Slurm's 6817/6818).
HOST=$(hostname -s)
CPUS=$(nproc)
sed -e "s|@ROOT@|$ROOT|g" -e "s|@HOST@|$HOST|g" -e "s|@CPUS@|$CPUS|g" \
  -e "s|@CTLD_PORT@|${SMCMPC_SLURM_CTLD_PORT:-16817}|g" \
  -e "s|@SLURMD_PORT@|${SMCMPC_SLURM_SLURMD_PORT:-16818}|g" \
  "$HERE/slurm.conf.in" >"$ROOT/etc/slurm.conf"
cp "$HERE/cgroup.conf" "$ROOT/etc/cgroup.conf"
export SLURM_CONF="$ROOT/etc/slurm.conf"

for _ in $(seq 50); do [[ -S $ROOT/munge/munge.socket ]] && break; sleep 0.1; done
[[ -S $ROOT/munge/munge.socket ]] || die "munged did not create its socket"

slurmctld -D -i -f "$SLURM_CONF" >>"$ROOT/log/slurmctld.stdout" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" >>"$ROOT/log/slurmd.stdout" 2>&1 &
PIDS+=($!)

# Ready when sinfo reports the node idle (about 15 s); give up after 60 s.
ready=0
for _ in $(seq 60); do
  for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null || die "a daemon (pid $pid) exited"; done
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n 1 || true)
  if [[ $state == idle ]]; then
    ready=1
    break
  fi
  sleep 1
done
[[ $ready == 1 ]] || die "the node is not idle after 60 s (sinfo: ${state:-no answer})"
say "one-node Slurm up in $(($(date +%s) - START)) s (node $HOST, $CPUS CPUs)"

if [[ $SMOKE == 1 ]]; then
  sbatch --wait --array=0-3 --chdir="$ROOT/work" --output="$ROOT/work/smoke-%a.out" \
    --wrap 'echo "task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT on $(hostname -s)"' \
    >/dev/null || die "the smoke array failed"
  cat "$ROOT"/work/smoke-*.out
  [[ $(cat "$ROOT"/work/smoke-*.out | wc -l) -eq 4 ]] || die "expected 4 task outputs"
  say "smoke array ok in $(($(date +%s) - START)) s"
  exit 0
fi

# The array: one shard per task (smcmpc-sweep reads SLURM_ARRAY_TASK_ID / _COUNT itself).
SHARDS="$ROOT/work/shards"
export SMCMPC_SWEEP="$SWEEP"
jid=$(sbatch --parsable --wait --array=0-3 --chdir="$ROOT/work" \
  --output="$ROOT/log/sweep-%A_%a.out" \
  "$SRC/examples/slurm/sweep.sbatch" "$SCENARIO" "$SHARDS") ||
  die "the sweep array failed (job ${jid:-?}): $(cat "$ROOT"/log/sweep-*.out 2>/dev/null)"
jid=${jid%%;*}
say "array job $jid done in $(($(date +%s) - START)) s"
# The merge as a dependent job, as a user would submit it.
sbatch --parsable --wait --dependency="afterok:$jid" --kill-on-invalid-dep=yes \
  --chdir="$ROOT/work" --output="$ROOT/log/merge-%j.out" \
  "$SRC/examples/slurm/merge.sbatch" "$SHARDS" "$ROOT/work/merged" >/dev/null ||
  die "the merge job failed: $(cat "$ROOT"/log/merge-*.out 2>/dev/null)"
say "merge job done in $(($(date +%s) - START)) s"

# The same sweep locally on two threads.
"$SWEEP" --scenario "$SCENARIO" --out "$ROOT/work/local" --jobs 2 --quiet >/dev/null ||
  die "the local sweep failed"
"$SWEEP" merge --no-plots --out "$ROOT/work/local-merged" "$ROOT/work/local" >/dev/null ||
  die "the local merge failed"

# Every column but the last (wall_time_s), rows sorted by id in both.
strip() { cut -d, -f"1-$(($(head -n 1 "$1" | tr ',' '\n' | wc -l) - 1))" "$1"; }
for d in merged local-merged; do
  [[ $(head -n 1 "$ROOT/work/$d/runs.csv" | tr ',' '\n' | tail -n 1) == wall_time_s ]] ||
    die "$d/runs.csv: the last column is not wall_time_s"
done
strip "$ROOT/work/merged/runs.csv" >"$ROOT/work/slurm.rows"
strip "$ROOT/work/local-merged/runs.csv" >"$ROOT/work/local.rows"
rows=$(($(wc -l <"$ROOT/work/slurm.rows") - 1))
[[ $rows -eq 40 ]] || die "the merged table has $rows rows, not 40"
diff -q "$ROOT/work/slurm.rows" "$ROOT/work/local.rows" >/dev/null ||
  die "the Slurm rows differ from the local --jobs 2 rows: $(diff "$ROOT/work/slurm.rows" \
    "$ROOT/work/local.rows" | head -n 6)"
[[ -f $ROOT/work/merged/summary.json ]] || die "no summary.json"
say "OK: 4 shards x 10 runs on Slurm == local --jobs 2 (40 rows, all but wall time) in" \
  "$(($(date +%s) - START)) s"
