#!/bin/bash
# One slice of a netcast sweep per task of a SLURM job array: task K of an array
# 1-N runs `netcast sweep PLAN --shard auto` (slice K/N) into OUT/shard-K.
#
#   sbatch --array=1-N deploy/slurm/sweep.sbatch PLAN OUT [SWEEP OPTIONS...]
#
# deploy/slurm/submit.sh submits it with the merge job. A task rerun alone
# (sbatch --array=K) sees an array of one task: give it the count of slices with
# NETCAST_SHARDS=N in its environment (submit.sh --tasks does). The task resumes
# from the runs its folder holds.
#
# For your cluster: add #SBATCH --partition=... and --account=... below (or set
# SBATCH_PARTITION and SBATCH_ACCOUNT before sbatch, which reads them), set
# --cpus-per-task, --mem and --time for your plan, and load your site's modules.
#SBATCH --job-name=netcast-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

# module load ...    # netcast needs no module: it is one binary, no system library

if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=1-N sweep.sbatch PLAN OUT [SWEEP OPTIONS...]" >&2
    exit 2
fi
plan=$1 out=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?submit this script as a job array: sbatch --array=1-N sweep.sbatch PLAN OUT}"
shard=auto${NETCAST_SHARDS:+/$NETCAST_SHARDS}
echo "netcast-sweep: array task ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} on $(hostname), --shard $shard, $(date -u +%FT%TZ)"
exec "${NETCAST:-netcast}" --threads "${SLURM_CPUS_PER_TASK:-1}" sweep "$plan" \
    --out "$out/shard-$SLURM_ARRAY_TASK_ID" --shard "$shard" "$@"
