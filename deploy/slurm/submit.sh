#!/usr/bin/env bash
# Submits a sharded netcast sweep to SLURM: a job array of N slices
# (sweep.sbatch) and the merge job (merge.sbatch), which runs once every task of
# the array has succeeded (--dependency=afterok) and is cancelled if one fails.
#
#   deploy/slurm/submit.sh PLAN OUT N [SWEEP OPTIONS...]
#   deploy/slurm/submit.sh --tasks LIST PLAN OUT N [SWEEP OPTIONS...]
#
# PLAN  the study plan (its base scenario beside it), on storage the nodes see;
# OUT   the results folder, on storage that every node sees and that outlives the
#       jobs: slice K goes to OUT/shard-K, the whole sweep to OUT/merged, the job
#       logs to OUT/logs;
# N     the number of slices, 1 or more (at most the plan's runs);
# --tasks LIST  reruns only these slices (a SLURM array list: 3, or 2,5, or 4-6)
#       of an N-slice sweep, each resuming from the runs its folder holds, then
#       merges again: for a task that failed or was cancelled, once the rest of
#       the array has ended.
# SWEEP OPTIONS go to every `netcast sweep` (e.g. --lanes 1, --no-figures).
#
# sbatch reads your cluster's settings from the environment: SBATCH_PARTITION,
# SBATCH_ACCOUNT, SBATCH_QOS, ... apply to both jobs. NETCAST names the netcast
# binary (default: `netcast` on the PATH of the jobs). Prints the two job ids,
# "ARRAY MERGE", on stdout.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

usage() {
    echo "usage: $0 [--tasks LIST] PLAN OUT N [SWEEP OPTIONS...]" >&2
    exit 2
}
tasks=
if [ "${1:-}" = "--tasks" ]; then
    [ $# -ge 2 ] || usage
    tasks=$2
    shift 2
fi
[ $# -ge 3 ] || usage
plan=$(realpath -m -- "$1") out=$(realpath -m -- "$2") n=$3
shift 3
[ -f "$plan" ] || { echo "$0: no plan file $plan" >&2; exit 2; }
[[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "$0: N = \`$n\`: the number of slices must be a whole number >= 1" >&2; exit 2; }
if [ -n "$tasks" ]; then
    [[ "$tasks" =~ ^[0-9][0-9,-]*$ ]] || { echo "$0: --tasks \`$tasks\`: expected a list of slices like 3, 2,5 or 4-6" >&2; exit 2; }
    # A task submitted alone sees an array of one: give every task the count.
    export NETCAST_SHARDS=$n
else
    unset NETCAST_SHARDS
fi
mkdir -p "$out/logs"

jobid() { local id; id=$(sbatch --parsable "$@") || return 1; echo "${id%%;*}"; }
array=$(jobid --array="${tasks:-1-$n}" --output="$out/logs/sweep-%A_%a.out" \
    "$here/sweep.sbatch" "$plan" "$out" "$@")
merge=$(jobid --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --output="$out/logs/merge-%j.out" "$here/merge.sbatch" "$out" "$n")
echo "submitted: array $array (slices ${tasks:-1-$n} of $n into $out/shard-K), merge $merge (into $out/merged, after the array)" >&2
echo "$array $merge"
