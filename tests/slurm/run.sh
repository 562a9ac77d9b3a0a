#!/usr/bin/env bash
# The sweep backend against a real Slurm: starts a single-node cluster (munged,
# slurmctld, slurmd in the foreground, configuration in a temporary directory, ports
# 16817/16818), then
#   1. submits a one-run sweep, requeues its task (`scontrol requeue`) after the run's
#      first checkpoint, and checks that the requeued run's chain of archives carries the
#      same particle, plate and diagnostics messages as an uninterrupted local run;
#   2. submits data/sweeps/tiny.toml with sbatch, waits for it, and checks
#      `simulate sweep status` and the merged table of `analyze sweep`.
# Daemons and the temporary directory are removed on exit.
#
# Outside CI it skips (exit 0, saying so) when Slurm is not installed. With CI set it
# installs slurm-wlm and munge with apt-get when they are missing (as root), and a Slurm
# that cannot start fails. Run by hand as root: tests/slurm/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
START=$(date +%s)
elapsed() { echo "$(($(date +%s) - START)) s"; }
fail() {
    echo "slurm test FAILED after $(elapsed): $*" >&2
    exit 1
}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    if [ -z "${CI:-}" ]; then
        echo "slurm test skipped: Slurm is not installed (as root: apt-get install slurm-wlm munge)"
        exit 0
    fi
    [ "$(id -u)" = 0 ] || fail "CI is set but Slurm is missing and this is not root (cannot apt-get install)"
    echo "== installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
[ "$(id -u)" = 0 ] || fail "the single-node cluster runs its daemons as root; run this as root"
python3 -c "import mcap" 2>/dev/null || pip install --quiet --disable-pip-version-check mcap

echo "== building simulate and analyze"
cargo build --quiet -p simulate -p analyze --bins
echo "built after $(elapsed)"
START=$(date +%s)
# Where cargo put them: CARGO_TARGET_DIR, a .cargo/config target-dir, or ./target.
TARGET=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
SIMULATE=$TARGET/debug/simulate
ANALYZE=$TARGET/debug/analyze
[ -x "$SIMULATE" ] && [ -x "$ANALYZE" ] || fail "no simulate and analyze binaries in $TARGET/debug"
CHECK="python3 $ROOT/tests/slurm/archives.py"

T=$(mktemp -d /tmp/vlayer-slurm.XXXXXX)
PIDS=()
# Stops a daemon we started: SIGTERM, then SIGKILL if it is still there after 15 s.
stop() {
    kill "$1" 2>/dev/null || return 0
    for _ in $(seq 150); do kill -0 "$1" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$1" 2>/dev/null
    wait "$1" 2>/dev/null
}
cleanup() {
    set +e
    if [ "${#PIDS[@]}" -ge 3 ]; then
        # Jobs first (slurmd ends their steps), then the daemons, newest first.
        scancel --quiet --user=root 2>/dev/null
        for _ in $(seq 60); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.5; done
    fi
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do stop "${PIDS[i]}"; done
    if [ -n "${KEEP:-}" ]; then echo "kept $T"; else rm -rf "$T"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

echo "== starting munged, slurmctld, slurmd in $T"
mkdir -p "$T/state" "$T/spool" "$T/logs"
head -c 1024 /dev/urandom >"$T/munge.key"
chmod 400 "$T/munge.key"
munged -F -f --key-file "$T/munge.key" --socket "$T/munge.socket" \
    --pid-file "$T/munged.pid" --log-file "$T/munged.log" --seed-file "$T/munge.seed" \
    >"$T/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$T/munge.socket" ] && break; sleep 0.1; done
[ -S "$T/munge.socket" ] || fail "munged did not start: $(cat "$T/munged.log" 2>/dev/null)"

HOST=$(hostname -s)
MEM=$(($(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) - 1024))
export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=vlayer-test
SlurmctldHost=$HOST
AuthType=auth/munge
AuthInfo=socket=$T/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobRequeue=1
KillWait=60
SchedulerParameters=defer_batch
NodeName=$HOST CPUs=$(nproc) RealMemory=$MEM State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
PIDS+=($!)
up=""
for _ in $(seq 120); do
    if [ "$(sinfo -h -o %t 2>/dev/null)" = "idle" ]; then up=1 && break; fi
    sleep 0.5
done
[ -n "$up" ] || fail "the node did not come up idle: $(sinfo 2>&1; tail -5 "$T/slurmctld.log" "$T/slurmd.log" 2>&1)"
echo "Slurm up after $(elapsed)"

# Waits (at most $2 seconds) until job $1 has left the queue.
wait_job() {
    local job=$1 limit=$2 t0
    t0=$(date +%s)
    while [ -n "$(squeue -h -j "$job" 2>/dev/null)" ]; do
        [ $(($(date +%s) - t0)) -lt "$limit" ] || fail "job $job still queued after $limit s: $(squeue -j "$job")"
        sleep 1
    done
}

echo "== 1. a task requeued after its first checkpoint resumes exactly"
REQ=$T/requeue
cat >"$T/requeue.toml" <<EOF
# One run long enough (5 simulated s, checkpoints every 0.25 s) to be requeued
# part-way at any machine speed.
scene = "$ROOT/data/scenes/ramp.toml"
[set]
"particles.count" = 500
"integration.steps_per_contact" = 20
"protocol.gamma" = 1.8
"protocol.gamma_end" = 2.2
"protocol.gamma_step" = 0.4
"protocol.settle_min" = 0.5
"protocol.settle_max" = 1.5
"protocol.measure" = 1.0
"output.checkpoint_every" = 0.25
EOF
JOB=$("$SIMULATE" sweep "$T/requeue.toml" -o "$REQ" --backend slurm --threads 1 --time 00:20:00 --submit)
echo "submitted job $JOB"
# Meanwhile the same scene, uninterrupted, as the reference.
"$SIMULATE" run "$REQ/runs/0000/scene.toml" --quiet --threads 1 -o "$T/reference.mcap" &
REF=$!
t0=$(date +%s)
until [ -f "$REQ/runs/0000/run.mcap" ] && [ "$($CHECK checkpoints "$REQ/runs/0000/run.mcap" 2>/dev/null)" -ge 1 ]; do
    [ $(($(date +%s) - t0)) -lt 180 ] || fail "no checkpoint in the task's archive after 180 s"
    sleep 0.2
done
scontrol requeue "${JOB}_0"
echo "requeued ${JOB}_0 after its first checkpoint ($(elapsed))"
# A requeued job is held until a begin time two minutes on: once it is, let it start now.
t0=$(date +%s)
until [ "$(squeue -h -j "${JOB}_0" -o %r 2>/dev/null)" = "BeginTime" ]; do
    [ $(($(date +%s) - t0)) -lt 120 ] || fail "the requeued task is not pending: $(squeue -j "$JOB")"
    sleep 0.5
done
scontrol update jobid="${JOB}_0" starttime=now
wait_job "$JOB" 300
wait "$REF" || fail "the reference run failed"
"$SIMULATE" sweep status "$REQ" | tee "$T/requeue-status.txt"
grep -q "1 runs: 1 done" "$T/requeue-status.txt" || fail "the requeued run is not done"
CHAIN=("$REQ"/runs/0000/run*.mcap)
[ "${#CHAIN[@]}" -ge 2 ] || fail "the requeued run was not resumed: ${CHAIN[*]}"
grep -q "resuming" "$REQ"/logs/*.out || fail "no task log says it resumed: $(cat "$REQ"/logs/*.out)"
$CHECK same "$T/reference.mcap" -- "$REQ/runs/0000/run.mcap" "$REQ"/runs/0000/run-*.mcap ||
    fail "the requeued chain differs from the uninterrupted run"
echo "chain of ${#CHAIN[@]} archives matches the uninterrupted run ($(elapsed))"

echo "== 2. the tiny sweep through sbatch, merged"
SW=$T/tiny
JOB=$("$SIMULATE" sweep data/sweeps/tiny.toml -o "$SW" --backend slurm --submit)
echo "submitted job $JOB"
sleep 2
# While runs are queued or running and none is broken, status exits 3 (not done yet).
code=0
"$SIMULATE" sweep status "$SW" || code=$?
[ "$code" -eq 3 ] || fail "sweep status of a queued sweep exited $code, not 3"
wait_job "$JOB" 420
"$SIMULATE" sweep status "$SW" | tee "$T/tiny-status.txt"
grep -q "4 runs: 4 done" "$T/tiny-status.txt" || fail "the tiny sweep is not done: $(cat "$SW"/logs/*.out)"
"$ANALYZE" sweep "$SW" -o "$SW/analysis" >/dev/null
python3 - "$SW/analysis" <<'EOF' || fail "the merged table is not what it should be"
import csv, sys
out = sys.argv[1]
levels = list(csv.DictReader(open(f"{out}/levels.csv")))
runs = list(csv.DictReader(open(f"{out}/runs.csv")))
ids = {r["id"] for r in levels}
assert ids == {"0000", "0001", "0002", "0003"}, ids
assert all(r["contact.damping"] in ("150.0", "250.0") for r in levels)
crystal = [r for r in levels if r["t_xy_square"] and float(r["square_area_fraction"]) > 0]
assert crystal, "no level with a square crystal"
assert all(r["state"] == "finished" for r in runs), runs
print(f"merged table: {len(levels)} rows (run x level), {len(crystal)} with a crystal; "
      f"nucleation Γ per run: {[r['nucleation_gamma'] or '-' for r in runs]}")
EOF
echo "slurm test passed in $(elapsed) (after the build)"
