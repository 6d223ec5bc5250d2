#!/usr/bin/env bash
# Re-runs array tasks of a farm render (tools/farm/submit.sh) that were cancelled, failed or
# should restart now; --resume in each task skips the frames already written.
#
#   tools/farm/requeue.sh ARRAY_JOB_ID TASK_ID... [--summary SUMMARY_JOB_ID]
#
# What Slurm (22.05) does, and what this script does about it:
# - `scontrol requeue JOB_TASK` works on a running task (it is killed, SIGTERM first, and put back
#   in the queue) and on a finished one (cancelled, failed, node failure).
# - A requeued task is held until about two minutes after the requeue (Reason=BeginTime); this
#   script sets its StartTime to now.
# - Once any task ended with a non-zero exit (scancel makes orbitrace exit 130), a dependency
#   `afterok:ARRAY_JOB_ID` on the whole array can never be satisfied again, even when the task is
#   requeued and succeeds: the summary job stays pending with DependencyNeverSatisfied. The
#   script re-points that job's dependency at the tasks one by one (afterok:J_0:J_1:...), which
#   Slurm does evaluate per task. The summary job is found by its dependency on ARRAY_JOB_ID
#   unless --summary names it.
set -euo pipefail
usage() { echo "usage: requeue.sh ARRAY_JOB_ID TASK_ID... [--summary SUMMARY_JOB_ID]" >&2; exit 2; }
[ $# -ge 2 ] || usage
array=$1
shift
tasks=() summary=""
while [ $# -gt 0 ]; do
    case $1 in
        --summary) summary=${2:-}; [ -n "$summary" ] || usage; shift ;;
        *) [[ $1 =~ ^[0-9]+$ ]] || usage; tasks+=("$1") ;;
    esac
    shift
done
[ ${#tasks[@]} -gt 0 ] || usage

for t in "${tasks[@]}"; do
    scontrol requeue "${array}_${t}"
    scontrol update jobid="${array}_${t}" StartTime=now
    echo "requeue: ${array}_${t} requeued, eligible now"
done

if [ -z "$summary" ]; then
    summary=$(squeue -h -t PD -o '%i %E' | awk -v a="$array" 'index($2, "afterok:" a "_") { print $1; exit }')
fi
if [ -n "$summary" ]; then
    # The array's size: the highest task ID in its records (pending ranges read "ArrayTaskId=2-7%2").
    count=$(scontrol show job "$array" | sed -n 's/.*ArrayTaskId=\([0-9,-]*\).*/\1/p' | tr ',-' '\n\n' | sort -n | tail -n1)
    count=$(( ${count:-0} + 1 ))
    dep="afterok"
    for ((k = 0; k < count; k++)); do dep+=":${array}_${k}"; done
    scontrol update jobid="$summary" Dependency="$dep"
    echo "requeue: summary job $summary now waits for $dep"
fi
