#!/usr/bin/env bash
# deploy/slurm/selftest.sh: proves the SLURM path of netcast on this machine.
#
#  1. installs Debian's slurm-wlm and munge if they are missing;
#  2. starts a one-node cluster in a temporary folder: munged, slurmctld and
#     slurmd in the foreground as children of this script (no systemd, no
#     cgroups), the node being localhost with every CPU of the machine;
#  3. runs deploy/slurm/selftest-plan.toml locally without shards (the reference);
#  4. submits it with deploy/slurm/submit.sh as an array of 4 slices and the merge
#     job, waits, and checks that the merged results.csv is byte-identical to the
#     reference;
#  5. faults: submits it again into a new folder, cancels slice 1 midway
#     (scancel, once it has stored 2 of its 6 runs), checks that the merge job
#     was cancelled with it, resubmits slice 1 (submit.sh --tasks 1), and checks
#     that it reused every run it had stored (same bytes, and the sweep says so)
#     and that the new merge is byte-identical to the reference;
#  6. on every exit path: cancels the jobs, stops the daemons, checks that none is
#     left and removes the temporary folder.
# Exits 0 when every check holds, 1 on any difference or failure.
#
# NETCAST: the netcast binary to test (default: cargo build --release, then
# target/release/netcast). NETCAST_SELFTEST_KEEP=1 keeps the temporary folder.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
here=$repo/deploy/slurm
plan=$here/selftest-plan.toml
slices=4
began=$SECONDS

say() { printf '[selftest %4ds] %s\n' $((SECONDS - began)) "$*"; }
fail() {
    say "FAIL: $*"
    exit 1
}

[ "$(id -u)" -eq 0 ] ||
    fail "run as root: it installs packages, and slurmd and munged run as root (uid $(id -u) here)"

# --- 0. The binary under test -------------------------------------------------
if [ -z "${NETCAST:-}" ]; then
    say "building netcast (cargo build --release -p netcast-cli)"
    (cd "$repo" && cargo build --release --quiet -p netcast-cli)
    NETCAST=$repo/target/release/netcast
fi
NETCAST=$(realpath -m -- "$NETCAST")
[ -f "$NETCAST" ] && [ -x "$NETCAST" ] || fail "NETCAST=$NETCAST is not an executable"
export NETCAST
say "testing $NETCAST ($("$NETCAST" --version))"

# --- 1. SLURM and munge -------------------------------------------------------
missing=
for tool in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
    command -v "$tool" >/dev/null || missing="$missing $tool"
done
if [ -n "$missing" ]; then
    say "installing slurm-wlm and munge (missing:$missing)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq -o DPkg::Lock::Timeout=600 slurm-wlm munge >/dev/null
fi
say "$(slurmctld -V), munge $(munged -V 2>&1 | awk '{print $2; exit}')"

# --- 2. A one-node cluster in a temporary folder --------------------------------
state=$(mktemp -d /tmp/netcast-slurm.XXXXXX)
chmod 700 "$state"
pids=()       # daemons started here, in start order
teardown() {
    local rc=$? pid
    set +e
    trap - EXIT INT TERM
    if [ -S "$state/munge.socket" ] && scontrol ping >/dev/null 2>&1; then
        local jobs
        jobs=$(squeue -h -o %A 2>/dev/null | sort -u)
        [ -n "$jobs" ] && scancel $jobs 2>/dev/null
        for _ in $(seq 1 60); do
            [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break
            sleep 0.5
        done
    fi
    if [ "$rc" -ne 0 ] && [ -d "$state" ]; then
        for f in "$state"/slurmctld.log "$state"/slurmd.log "$state"/munged.log "$state"/*/logs/*.out; do
            [ -f "$f" ] || continue
            echo "--- last lines of $f"
            tail -n 15 "$f"
        done
    fi
    # Stop the daemons, the last started first, and wait for each to end.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        pid=${pids[i]}
        kill -TERM "$pid" 2>/dev/null
        for _ in $(seq 1 40); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.25
        done
        kill -KILL "$pid" 2>/dev/null
        wait "$pid" 2>/dev/null
    done
    # Job steps (slurmstepd) and job processes carry this cluster's SLURM_CONF in
    # their environment: any left is one of ours.
    # (Read with builtins only, so that no process of this script is counted.)
    local left=() envs comm
    for p in /proc/[0-9]*; do
        pid=${p#/proc/}
        [ "$pid" = $$ ] && continue
        { mapfile -d '' -t envs <"$p/environ"; } 2>/dev/null || continue
        comm=
        { read -r comm <"$p/comm"; } 2>/dev/null
        case " ${envs[*]} " in
            *" SLURM_CONF=$state/slurm.conf "*)
                if [ "$comm" = slurmstepd ] || [[ " ${envs[*]} " == *" SLURM_JOB_ID="* ]]; then
                    left+=("$pid")
                fi
                ;;
        esac
    done
    if [ ${#left[@]} -gt 0 ]; then
        say "stopping ${#left[@]} leftover process(es) of this cluster: ${left[*]}"
        kill -KILL "${left[@]}" 2>/dev/null
        [ "$rc" -eq 0 ] && rc=1
    fi
    if [ "${NETCAST_SELFTEST_KEEP:-0}" = 1 ]; then
        say "kept $state"
    else
        rm -rf "$state"
    fi
    if [ "$rc" -eq 0 ]; then
        say "PASS: SLURM self-test passed in $((SECONDS - began)) s; cluster stopped, no daemon left"
    else
        say "self-test FAILED (exit $rc) after $((SECONDS - began)) s; cluster stopped"
    fi
    exit "$rc"
}
trap teardown EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Two free TCP ports for slurmctld and slurmd (6817/6818 unless taken).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ports=()
for p in $(seq 6817 6899); do
    port_free "$p" && ports+=("$p")
    [ ${#ports[@]} -eq 2 ] && break
done
[ ${#ports[@]} -eq 2 ] || fail "no two free TCP ports in 6817-6899"

cpus=$(nproc)
host=$(hostname -s)
mkdir -p "$state/ctld" "$state/spool"
dd if=/dev/urandom of="$state/munge.key" bs=1024 count=1 status=none
chmod 400 "$state/munge.key"
export SLURM_CONF=$state/slurm.conf
cat >"$SLURM_CONF" <<CONF
# One node, this machine, for deploy/slurm/selftest.sh: no systemd, no cgroups,
# no accounting database; everything under $state.
ClusterName=netcast-selftest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=${ports[0]}
SlurmdPort=${ports[1]}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$state/munge.socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
# Keep finished jobs in slurmctld's memory for the checks (no accounting).
MinJobAge=600
KillWait=10
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=selftest Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

say "starting munged, slurmctld and slurmd in $state (ports ${ports[*]}, localhost with $cpus CPUs)"
munged --foreground --force --key-file="$state/munge.key" --socket="$state/munge.socket" \
    --pid-file="$state/munged.pid" --log-file="$state/munged.log" --seed-file="$state/munged.seed" \
    >"$state/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 40); do
    [ -S "$state/munge.socket" ] && break
    sleep 0.25
done
munge --socket="$state/munge.socket" -n | unmunge --socket="$state/munge.socket" >/dev/null ||
    fail "munged does not answer on $state/munge.socket"
slurmctld -D -f "$SLURM_CONF" >"$state/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" >"$state/slurmd.out" 2>&1 &
pids+=($!)
for i in $(seq 1 120); do
    node=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
    [ "$node" = idle ] && break
    [ "$i" -eq 120 ] && fail "the node is not idle after 60 s (sinfo: ${node:-no answer})"
    sleep 0.5
done
say "cluster up: $(sinfo -h -o '%P %D node(s) %T %C (cpus alloc/idle/other/total)')"

# --- Helpers -------------------------------------------------------------------
# The state of job (or array task) $1, from slurmctld.
job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
# The states of every task of array $1, one a line.
array_states() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2; }
# Waits until squeue no longer lists job (or array) $1.
wait_gone() {
    local t0=$SECONDS
    while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
        [ $((SECONDS - t0)) -lt "${2:-300}" ] || fail "job $1 still queued or running after ${2:-300} s"
        sleep 0.5
    done
}
stored() { find "$1/runs" -maxdepth 1 -name 'r*.json' 2>/dev/null | wc -l; }
same() {
    cmp -s "$1" "$2" || {
        diff "$1" "$2" | head -n 20 || true
        fail "$2 differs from $1"
    }
}

# --- 3. The reference: the same plan, locally, without shards --------------------
say "reference: netcast sweep $(basename "$plan") locally, whole"
"$NETCAST" --quiet sweep "$plan" --out "$state/local" --no-figures
runs=$(($(wc -l <"$state/local/results.csv") - 1))
per=$((runs / slices))
say "reference done: $runs runs ($per a slice of $slices)"

# --- 4. The array and the merge job -----------------------------------------------
# --lanes 1: each flight is stored the moment it ends (a batch of lanes is stored
# together), so that the fault below can stop a slice between two runs.
one=$state/cluster
ids=$("$here/submit.sh" "$plan" "$one" "$slices" --lanes 1 --no-figures) || fail "submit.sh failed"
read -r array merge <<<"$ids"
say "submitted array $array ($slices tasks) and merge $merge (afterok:$array)"
wait_gone "$array"
wait_gone "$merge"
states=$(array_states "$array" | sort | uniq -c | xargs)
[ "$(array_states "$array" | grep -vc '^COMPLETED$')" -eq 0 ] || fail "array $array: $states"
[ "$(job_state "$merge")" = COMPLETED ] || fail "merge $merge: $(job_state "$merge")"
for k in $(seq 1 "$slices"); do
    grep -q "\"number\": $k," "$one/shard-$k/study.json" || fail "$one/shard-$k is not slice $k (--shard auto)"
done
same "$state/local/results.csv" "$one/merged/results.csv"
say "array: $states; merge COMPLETED; merged results.csv is byte-identical to the local run"

# --- 5. Faults: cancel slice 1 midway, resubmit it --------------------------------------
two=$state/faults
ids=$("$here/submit.sh" "$plan" "$two" "$slices" --lanes 1 --no-figures) || fail "submit.sh failed"
read -r array merge <<<"$ids"
say "submitted array $array and merge $merge again; cancelling task ${array}_1 after its second run"
t0=$SECONDS
until [ "$(stored "$two/shard-1")" -ge 2 ]; do
    [ $((SECONDS - t0)) -lt 300 ] || fail "slice 1 stored no two runs in 300 s"
    sleep 0.05
done
scancel "${array}_1"
wait_gone "${array}_1" 60
kept=$(stored "$two/shard-1")
say "task ${array}_1: $(job_state "${array}_1") with $kept of $per runs stored"
[ "$(job_state "${array}_1")" = CANCELLED ] || fail "task ${array}_1 is $(job_state "${array}_1"), not CANCELLED"
[ "$kept" -ge 2 ] && [ "$kept" -lt "$per" ] || fail "slice 1 holds $kept of $per runs: not cancelled midway"
stopped=$(grep "interrupted by SIGTERM" "$two"/logs/sweep-"${array}"_1.out) ||
    fail "the log of task ${array}_1 does not say it stopped on SIGTERM"
say "its log: $stopped"
(cd "$two/shard-1/runs" && sha256sum r*.json) >"$state/kept.sha256"
wait_gone "$array"
wait_gone "$merge" 60
[ "$(job_state "$merge")" = CANCELLED ] || fail "merge $merge is $(job_state "$merge"), not cancelled with its failed dependency"
[ ! -e "$two/merged/results.csv" ] || fail "a merge was written although slice 1 was cancelled"
reason=$(scontrol -o show job "$merge" | grep -o 'Reason=[^ ]*' | cut -d= -f2)
say "the rest of the array ended ($(array_states "$array" | sort | uniq -c | xargs)); merge $merge CANCELLED ($reason)"

ids=$("$here/submit.sh" --tasks 1 "$plan" "$two" "$slices" --lanes 1 --no-figures) || fail "submit.sh --tasks 1 failed"
read -r again merge <<<"$ids"
say "resubmitted slice 1 as $again (NETCAST_SHARDS=$slices, --shard auto/$slices) and merge $merge"
wait_gone "$again"
wait_gone "$merge"
[ "$(job_state "$again")" = COMPLETED ] || fail "rerun $again: $(job_state "$again")"
[ "$(job_state "$merge")" = COMPLETED ] || fail "merge $merge: $(job_state "$merge")"
log=$(ls "$two"/logs/sweep-"${again}"_1.out)
grep -q "($kept reused, $((per - kept)) run now)" "$log" ||
    fail "the rerun did not reuse the $kept stored runs: $(grep 'sweep ' "$log" | tail -n 1)"
(cd "$two/shard-1/runs" && sha256sum --quiet -c "$state/kept.sha256") ||
    fail "a run stored before the cancel was rewritten by the rerun"
same "$state/local/results.csv" "$two/merged/results.csv"
say "rerun: $(grep -o 'sweep complete: .*reused, [0-9]* run now)' "$log"); the $kept kept records unchanged"
say "merged results.csv after the fault is byte-identical to the local run"
