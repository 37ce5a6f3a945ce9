#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One shard of a `mocap batch` job per task of a Slurm array job:
#   sbatch --array=0-$((N-1)) scripts/slurm-array.sh JOB.json LOGDIR
# Array task I runs `mocap batch JOB.json --shard I/N --log LOGDIR/shard-I.jsonl -j C`, where N is
# the array's size and C the CPUs Slurm gave the task; its exit status is the batch's (the worst
# of its tasks). Task k of the job runs in shard k mod N, so every task runs exactly once and the
# shards' logs together (`cat LOGDIR/shard-*.jsonl`) are the batch's log. Submitting the same
# command again resumes: each shard skips the tasks its own log has as done (keep N the same).
# One shard alone (array task 3 of 10, after a failure): sbatch --array=3 and MOCAP_SHARDS=10.
#
# Environment (sbatch passes the submitting shell's by default):
#   MOCAP         the mocap binary (default: mocap on PATH; sbatch runs a copy of this script, so
#                 the binary is not found next to it)
#   MOCAP_SHARDS  N, when the array is not exactly 0-(N-1)
#
# The #SBATCH lines are defaults; options on the sbatch command line override them.
#SBATCH --job-name=mocap-batch
# CPUs per shard: the shard runs that many tasks at once.
#SBATCH --cpus-per-task=1
# One file of the shard's own stdout and stderr (the batch's summary line) per array task, in the
# folder sbatch was run from: %A is the array's job id, %a the task id.
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "slurm-array.sh: usage: sbatch --array=0-\$((N-1)) slurm-array.sh JOB.json LOGDIR" >&2
  exit 2
fi
job=$1
log_dir=$2
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "slurm-array.sh: error: SLURM_ARRAY_TASK_ID is not set: submit with sbatch --array=0-(N-1)" >&2
  exit 2
fi
shard=$SLURM_ARRAY_TASK_ID
if [ -n "${MOCAP_SHARDS:-}" ]; then
  shards=$MOCAP_SHARDS
elif [ "${SLURM_ARRAY_TASK_MIN:-}" = 0 ] && [ "${SLURM_ARRAY_TASK_COUNT:-}" = $((SLURM_ARRAY_TASK_MAX + 1)) ]; then
  shards=$SLURM_ARRAY_TASK_COUNT
else
  echo "slurm-array.sh: error: the array is ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}" \
       "(${SLURM_ARRAY_TASK_COUNT:-?} tasks), not 0-(N-1): set MOCAP_SHARDS=N" >&2
  exit 2
fi

mkdir -p "$log_dir"
exec "${MOCAP:-mocap}" batch "$job" --shard "$shard/$shards" --log "$log_dir/shard-$shard.jsonl" \
  -j "${SLURM_CPUS_PER_TASK:-1}"
