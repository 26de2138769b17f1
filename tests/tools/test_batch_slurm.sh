#!/usr/bin/env bash
# walkscan batch --slurm through a real one-node Slurm on localhost: munged with a generated key, slurmctld and
# slurmd with a generated slurm.conf, all in a temporary folder. A 3-row manifest runs as a model job, a job array
# of walks and a summary job; the test waits for them and checks the summary. Skips (exit 77, with the reason) only
# where Slurm cannot start: packages missing or not root.
# usage: test_batch_slurm.sh WALKSCAN OUTDIR
set -u
WS=$1
T=$2
skip() { echo "SKIP: $*"; exit 77; }
fail() {
    echo "FAIL: $*"
    for f in "$T"/slurmctld.log "$T"/slurmd.log "$T"/out/slurm/*.out; do [ -f "$f" ] && { echo "== $f"; tail -20 "$f"; }; done
    exit 1
}
for c in munged slurmctld slurmd sbatch scontrol squeue sinfo; do
    command -v "$c" > /dev/null || skip "'$c' not found (install slurm-wlm and munge: tools/install-deps.sh)"
done
[ "$(id -u)" -eq 0 ] || skip "a private slurmctld/slurmd needs root here (running as uid $(id -u))"

rm -rf "$T" && mkdir -p "$T"/state "$T"/spool "$T"/munge
chmod 700 "$T"/munge
cd "$T" || exit 1
cleanup() {
    for p in slurmd slurmctld munged; do
        [ -s "$T/$p.pid" ] && kill "$(cat "$T/$p.pid")" 2> /dev/null
    done
}
trap cleanup EXIT

# munge with its own key and socket.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/socket" --pid-file="$T/munged.pid" \
    --log-file="$T/munged.log" --seed-file="$T/munge/seed" || skip "munged does not start: $(tail -3 "$T/munged.log")"

# slurm.conf: this host as controller and only node, private ports, no cgroups.
HOST=$(hostname -s)
NODE=$(slurmd -C | head -1 | sed "s/^NodeName=[^ ]*/NodeName=$HOST/")
PORT=$((20000 + RANDOM % 20000))
cat > slurm.conf <<CONF
ClusterName=walkscantest
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
$NODE State=UNKNOWN
PartitionName=walkscan Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$T/slurm.conf
slurmctld -c -f "$SLURM_CONF" || skip "slurmctld does not start: $(tail -3 "$T/slurmctld.log" 2> /dev/null)"
slurmd -f "$SLURM_CONF" || skip "slurmd does not start: $(tail -3 "$T/slurmd.log" 2> /dev/null)"
for _ in $(seq 1 40); do
    sinfo -h -o %t 2> /dev/null | grep -qE '^(idle|mix|alloc)' && break
    sleep 0.25
done
state=$(sinfo -h -o %t 2> /dev/null)
echo "$state" | grep -qE '^(idle|mix|alloc)' || skip "the Slurm node does not come up (state '$state'): $(tail -3 "$T/slurmd.log")"
echo "slurm: one node ($NODE) on port $PORT is $state"

"$WS" scene narrow -o narrow.ply --seed 3 > scene.log 2>&1 || fail "scene: $(cat scene.log)"
cat > three.csv <<'CSV'
model,subject,profile,start,goal
narrow.ply,builtin,adult,"2.5,1,0","8.5,1,0"
narrow.ply,builtin,elderly,"8.5,1,0","12.5,2.5,0"
narrow.ply,builtin,wheelchair,"8.5,1,0","12.5,2.5,0"
CSV
"$WS" batch three.csv -o out --density 200 --slurm --partition walkscan > submit.log 2>&1 ||
    fail "submit: $(cat submit.log)"
cat submit.log
for f in model.sbatch walks.sbatch summary.sbatch; do [ -s "out/slurm/$f" ] || fail "out/slurm/$f missing"; done
grep -q -- '--array=0-2' out/slurm/walks.sbatch || fail "walks.sbatch is not a 3-task array"
grep -q 'afterok:' submit.log || fail "the walks do not depend on the model job"
for _ in $(seq 1 240); do
    [ -z "$(squeue -h 2> /dev/null)" ] && break
    sleep 0.25
done
[ -z "$(squeue -h)" ] || fail "jobs still queued after 60 s: $(squeue)"
[ -s out/batch.csv ] || fail "no batch.csv from the summary job"
cat out/batch.csv
[ "$(tail -n +2 out/batch.csv | wc -l)" -eq 3 ] || fail "batch.csv should have 3 rows"
[ "$(grep -c ',ok,yes,' out/batch.csv)" -eq 3 ] || fail "all three walks should reach the goal"
[ "$(ls out/walks | wc -l)" -eq 3 ] || fail "expected 3 walk folders: $(ls out/walks)"
ls out/slurm/walks-*.out > /dev/null 2>&1 || fail "no array task output"

# A model job that fails outright (a file where its models folder goes): the walk array must not wait for ever on
# afterok. It is cancelled, and the summary still runs and names the model job's failure in every row.
mkdir -p broken/out && : > broken/out/models
sed 's|^narrow.ply|../narrow.ply|' three.csv > broken/three.csv
"$WS" batch broken/three.csv -o broken/out --density 200 --slurm --partition walkscan > broken-submit.log 2>&1 ||
    fail "submit (failing model job): $(cat broken-submit.log)"
cat broken-submit.log
for _ in $(seq 1 240); do
    [ -z "$(squeue -h 2> /dev/null)" ] && break
    sleep 0.25
done
[ -z "$(squeue -h)" ] || fail "jobs still queued 60 s after a failed model job: $(squeue)"
[ -s broken/out/batch.csv ] || fail "no batch.csv from the summary job after a failed model job"
cat broken/out/batch.csv
[ "$(tail -n +2 broken/out/batch.csv | wc -l)" -eq 3 ] || fail "batch.csv should have 3 rows after a failed model job"
[ "$(grep -c 'not run: the model job [0-9]* failed with exit status 1' broken/out/batch.csv)" -eq 3 ] ||
    fail "every row should name the model job's failure"
[ ! -e broken/out/walks ] || fail "a walk task ran although the model job failed"
echo "PASS"
