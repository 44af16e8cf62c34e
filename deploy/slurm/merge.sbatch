#!/bin/bash
# Joins the N slices OUT/shard-1 .. OUT/shard-N of a sweep into OUT/merged, with
# the results.csv, statistics and figures of an unsharded sweep, byte for byte.
# It refuses, naming the missing runs, when a slice is incomplete.
#
#   sbatch --dependency=afterok:ARRAY deploy/slurm/merge.sbatch OUT N
#
# deploy/slurm/submit.sh submits it after the array. For your cluster: the same
# partition, account and modules as sweep.sbatch.
#SBATCH --job-name=netcast-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
set -euo pipefail

# module load ...

if [ $# -lt 2 ]; then
    echo "usage: sbatch --dependency=afterok:ARRAY merge.sbatch OUT N [MERGE OPTIONS...]" >&2
    exit 2
fi
out=$1 n=$2
shift 2
dirs=()
for k in $(seq 1 "$n"); do dirs+=("$out/shard-$k"); done
echo "netcast-merge: job ${SLURM_JOB_ID:-?} on $(hostname), $n slices, $(date -u +%FT%TZ)"
exec "${NETCAST:-netcast}" sweep merge "${dirs[@]}" --out "$out/merged" "$@"
