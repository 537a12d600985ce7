#!/bin/bash
# One shard of a smcmpc-sweep per task of a Slurm job array (issue 14 part 4). smcmpc-sweep
# takes its shard from SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN / SLURM_ARRAY_TASK_COUNT and
# its thread count from SLURM_CPUS_PER_TASK, so the array size is the only thing to choose:
#
#   jid=$(sbatch --parsable --array=0-15 examples/slurm/sweep.sbatch study.json runs/)
#   sbatch --dependency=afterok:$jid examples/slurm/merge.sbatch runs/ runs/merged
#
# Task K writes runs/shard-K (runs.csv, sweep.json). A task that is requeued or resubmitted with
# the same folder resumes: finished runs are skipped. The array must be one contiguous range of
# task ids (0-15, or 1-16; not 0-30:2): smcmpc-sweep refuses a stepped array.
# SMCMPC_SWEEP names the binary (default: smcmpc-sweep on PATH).
#SBATCH --job-name=smcmpc-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=smcmpc-sweep-%A_%a.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: sbatch [--array=0-<M-1>] sweep.sbatch SCENARIO OUT_ROOT" >&2
  exit 2
fi
exec "${SMCMPC_SWEEP:-smcmpc-sweep}" --scenario "$1" \
  --out "$2/shard-$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))" --quiet
