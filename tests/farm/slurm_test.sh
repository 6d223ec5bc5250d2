#!/usr/bin/env bash
# farm.slurm_array: renders a sequence through tools/farm/submit.sh on a real single-node Slurm
# cluster started for the test under a temporary folder (its own munged, slurmctld, slurmd on
# non-default ports; nothing under /etc or /run is used), and checks:
#   1. a 2-task array renders every frame pixel-identical to a local render, and the dependent
#      job writes the contact sheet and the summary;
#   2. a task cancelled mid-frame (scancel JOB_1) and requeued (tools/farm/requeue.sh) completes
#      the sequence, identical to a local render, with no partial or temporary files left.
# Every daemon it started is stopped on exit (by its pid file) and the folder removed.
#
#   bash tests/farm/slurm_test.sh ORBITRACE_BINARY SOURCE_DIR
#
# Needs root and the Debian packages slurm-wlm and munge (tools/install_deps.sh); exits 77
# (ctest: skipped) without them. FARM_TEST_PORT picks the two ports (default: free ones from 16817).
# FARM_TEST_KEEP=1 keeps the folder for a post-mortem.
set -euo pipefail
orbitrace=$(readlink -f "${1:?usage: slurm_test.sh ORBITRACE_BINARY SOURCE_DIR}")
src=$(readlink -f "${2:?usage: slurm_test.sh ORBITRACE_BINARY SOURCE_DIR}")
start_s=$SECONDS

say() { echo "slurm_test: $*"; }
fail() { echo "slurm_test: FAIL: $*" >&2; exit 1; }

if [ "$(id -u)" -ne 0 ]; then say "SKIP: needs root (slurmd runs jobs as root here)"; exit 77; fi
for c in munged munge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
    command -v "$c" >/dev/null || { say "SKIP: $c not installed (tools/install_deps.sh installs slurm-wlm munge)"; exit 77; }
done
[ -x "$orbitrace" ] || fail "$orbitrace is not executable"
# Nothing from an enclosing Slurm job or another cluster may leak in.
unset $(env | sed -n 's/^\(SLURM_[A-Z_]*\|SBATCH_[A-Z_]*\|SQUEUE_[A-Z_]*\)=.*/\1/p') 2>/dev/null || true

tmp=$(mktemp -d /tmp/orbitrace-slurm.XXXXXX)
chmod 755 "$tmp"  # munged insists every folder above its socket is searchable by all

stop_pidfile() {  # stop_pidfile FILE NAME: SIGTERM, up to 10 s, then SIGKILL
    local pid
    [ -s "$1" ] || return 0
    pid=$(cat "$1")
    kill -0 "$pid" 2>/dev/null || return 0
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
    echo "slurm_test: $2 (pid $pid) ignored SIGTERM, killing" >&2
    kill -KILL "$pid" 2>/dev/null || true
}
cleanup() {
    local rc=$?
    set +e
    if [ -n "${SLURM_CONF:-}" ] && [ $rc -ne 0 ]; then
        echo "--- squeue / sinfo at failure"; squeue 2>&1; sinfo 2>&1
        for f in "$tmp"/log/slurmctld.log "$tmp"/log/slurmd.log "$tmp"/run*/out/logs/*.log; do
            [ -f "$f" ] && { echo "--- $f (tail)"; tail -n 25 "$f"; }
        done
    fi >&2
    [ -n "${SLURM_CONF:-}" ] && scancel --quiet --user=root --partition=test 2>/dev/null
    stop_pidfile "$tmp/run/slurmd.pid" slurmd
    stop_pidfile "$tmp/run/slurmctld.pid" slurmctld
    stop_pidfile "$tmp/munge/munged.pid" munged
    # slurmd may have been started but not yet have written its pid file
    for p in "${bg_pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
    if [ "${FARM_TEST_KEEP:-0}" = 1 ]; then echo "slurm_test: kept $tmp" >&2; else rm -rf "$tmp"; fi
    exit $rc
}
bg_pids=()
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge, on its own key and socket
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/run"
chmod 755 "$tmp/munge"
dd if=/dev/urandom bs=1 count=1024 of="$tmp/munge/munge.key" status=none
chmod 400 "$tmp/munge/munge.key"
sock=$tmp/munge/munge.socket
munged --socket="$sock" --key-file="$tmp/munge/munge.key" --pid-file="$tmp/munge/munged.pid" \
    --log-file="$tmp/munge/munged.log" --seed-file="$tmp/munge/munged.seed" \
    || fail "munged did not start: $(tail -n 3 "$tmp/munge/munged.log" 2>/dev/null)"
echo probe | munge -S "$sock" | unmunge -S "$sock" >/dev/null || fail "munge round trip through $sock failed"

# --- slurm.conf
port_busy() { ss -Htln "sport = :$1" 2>/dev/null | grep -q .; }
port=${FARM_TEST_PORT:-16817}
if [ -z "${FARM_TEST_PORT:-}" ]; then
    while port_busy "$port" || port_busy $((port + 1)); do port=$((port + 2)); done
fi
host=$(hostname -s)
cat >"$tmp/slurm.conf" <<CONF
ClusterName=orbitest
SlurmctldHost=$host
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmUser=root
SlurmdUser=root
ReturnToService=2
MpiDefault=none
JobRequeue=1
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
say "$(slurmctld -V) ($(munged -V 2>&1 | head -n1)), ports $port/$((port + 1)), node $host, in $tmp"

setsid slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 </dev/null &
bg_pids+=($!)
setsid slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 </dev/null &
bg_pids+=($!)
state=""
for _ in $(seq 120); do  # 60 s
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    for p in "${bg_pids[@]}"; do kill -0 "$p" 2>/dev/null || fail "a Slurm daemon exited: $(tail -n 5 "$tmp"/log/*.out)"; done
    sleep 0.5
done
[ "$state" = idle ] || fail "node $host not idle after 60 s (sinfo: '${state}')"
say "cluster up after $((SECONDS - start_s)) s"

# --- helpers
scene=$src/scenes/blog_scene.gltf campath=$src/camera_paths/blog_orbit_y.json
frames=(0 1 2 3 4 5)
wait_empty() {  # wait_empty SECONDS WHAT: until no job is left in the queue
    local deadline=$((SECONDS + $1))
    while [ -n "$(squeue -h -o %i)" ]; do
        [ $SECONDS -lt $deadline ] || fail "$2: jobs still queued after $1 s: $(squeue -h -o '%i %T %r' | tr '\n' ';')"
        sleep 1
    done
}
check_run() {  # check_run REFDIR OUTDIR WHAT
    local f name
    for f in "${frames[@]}"; do
        name=$(printf 'frame_%04d.exr' "$f")
        [ -f "$2/$name" ] || fail "$3: $name missing"
        "$orbitrace" diff "$1/$name" "$2/$name" >/dev/null || fail "$3: $name differs from the local render"
    done
    ! ls -A "$2" | grep -q 'tmp' || fail "$3: temporary files left: $(ls -A "$2" | grep tmp | tr '\n' ' ')"
    [ "$(find "$2" -maxdepth 1 -name 'frame_*.exr' | wc -l)" -eq ${#frames[@]} ] || fail "$3: unexpected frame files: $(ls "$2")"
    [ -s "$2/contact_sheet.png" ] || fail "$3: no contact sheet"
    [ -s "$2/summary.txt" ] || fail "$3: no summary.txt"
    grep -q "^frames done: *${#frames[@]} of ${#frames[@]}" "$2/summary.txt" || fail "$3: summary: $(cat "$2/summary.txt")"
    grep -q '^failures: *0$' "$2/summary.txt" || fail "$3: summary reports failures: $(cat "$2/summary.txt")"
    [ "$(grep -cE '^ +[0-9]+  [0-9.e+-]+$' "$2/summary.txt")" -eq ${#frames[@]} ] || fail "$3: summary lacks per-frame seconds: $(cat "$2/summary.txt")"
}
submit() {  # submit OUTDIR [render flags]: prints "ARRAY SUMMARY"
    local out=$1
    shift
    mkdir -p "$out"
    (cd "$src" && ORBITRACE=$orbitrace FARM_SBATCH_ARGS="--cpus-per-task=1" \
        tools/farm/submit.sh "$scene" "$campath" "$out/frame_####.exr" 2 --frames 0-5 --quiet "$@") \
        || fail "submit.sh failed"
}

# --- 1. plain 2-task array
small=(--width 32 --height 24 --spp 4)
mkdir -p "$tmp/ref1"
"$orbitrace" render "$scene" --path "$campath" --out "$tmp/ref1/frame_####.exr" --frames 0-5 --threads 1 --quiet "${small[@]}" \
    || fail "local reference render failed"
t0=$SECONDS
read -r job1 sum1 < <(submit "$tmp/run1/out" "${small[@]}")
[ -n "${sum1:-}" ] || fail "submit.sh printed no job ids"
say "run 1: array job $job1, summary job $sum1"
wait_empty 300 "run 1"
check_run "$tmp/ref1" "$tmp/run1/out" "run 1"
say "run 1: 6 frames identical to the local render, contact sheet and summary written ($((SECONDS - t0)) s)"

# --- 2. cancel task 1 mid-frame, requeue it
big=(--width 160 --height 120 --spp 192)  # about 2 s a frame on one core
mkdir -p "$tmp/ref2"
"$orbitrace" render "$scene" --path "$campath" --out "$tmp/ref2/frame_####.exr" --frames 0-5 --threads 1 --quiet "${big[@]}" \
    || fail "local reference render (run 2) failed"
t0=$SECONDS
out2=$tmp/run2/out
read -r job2 sum2 < <(submit "$out2" "${big[@]}")
[ -n "${sum2:-}" ] || fail "submit.sh printed no job ids"
say "run 2: array job $job2, summary job $sum2"
deadline=$((SECONDS + 120))
until [ -e "$out2/frame_0001.exr" ]; do  # task 1's first frame; it is now rendering frame 3
    [ $SECONDS -lt $deadline ] || fail "run 2: frame 1 not written after 120 s"
    sleep 0.1
done
scancel "${job2}_1"
deadline=$((SECONDS + 60))
while squeue -h -j "${job2}_1" -t R,CG -o %i 2>/dev/null | grep -q .; do
    [ $SECONDS -lt $deadline ] || fail "run 2: ${job2}_1 still running 60 s after scancel"
    sleep 0.2
done
[ ! -e "$out2/frame_0005.exr" ] || fail "run 2: task 1 finished before it could be cancelled (frames too fast)"
[ ! -e "$out2/frame_0003.exr" ] || say "run 2: note: frame 3 was done before the cancel landed"
grep -q 'interrupted by SIGTERM' "$out2/logs/orbitrace-${job2}_1.log" \
    || fail "run 2: task 1's log does not show the SIGTERM interruption: $(cat "$out2/logs/orbitrace-${job2}_1.log")"
say "run 2: cancelled ${job2}_1 mid-frame: $(grep 'interrupted' "$out2/logs/orbitrace-${job2}_1.log")"
"$src/tools/farm/requeue.sh" "$job2" 1 || fail "run 2: requeue.sh failed"
wait_empty 300 "run 2"
grep -q 'restart 1' "$out2/logs/orbitrace-${job2}_1.log" || fail "run 2: task 1 did not run again after the requeue"
check_run "$tmp/ref2" "$out2" "run 2"
say "run 2: sequence completed after scancel + requeue, identical to the local render ($((SECONDS - t0)) s)"

say "PASS in $((SECONDS - start_s)) s"
