#!/bin/bash
# The merge step after examples/slurm/sweep.sbatch: joins OUT_ROOT/shard-* into MERGED
# (runs.csv sorted by id, summary.json, plots/ when python3 + matplotlib are there). Fails (exit
# 1, the ids listed) if a run id is missing or doubled. Submit it as a dependent job:
#
#   sbatch --dependency=afterok:<array job id> examples/slurm/merge.sbatch OUT_ROOT MERGED
#
# SMCMPC_SWEEP names the binary (default: smcmpc-sweep on PATH).
#SBATCH --job-name=smcmpc-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=smcmpc-sweep-merge-%j.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: sbatch merge.sbatch OUT_ROOT MERGED" >&2
  exit 2
fi
shopt -s nullglob
shards=("$1"/shard-*)
if [[ ${#shards[@]} -eq 0 ]]; then
  echo "merge.sbatch: no $1/shard-* folders" >&2
  exit 1
fi
exec "${SMCMPC_SWEEP:-smcmpc-sweep}" merge --out "$2" "${shards[@]}"
