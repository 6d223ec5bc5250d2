#!/usr/bin/env bash
# Renders one camera-path sequence as a Slurm job array: task K of N renders the frames
# f with f mod N == K (--shard K/N), and --resume makes a requeued or preempted task pick up
# where it stopped (finished frames are atomic and skipped; a half-written one never exists).
#
#   sbatch --array=0-7 tools/farm/render_array.sbatch SCENE PATH.json 'OUT/frame_####.exr' [render flags]
#
# or, with the contact sheet and summary as a dependent job: tools/farm/submit.sh (README, "Render farms").
# Scene, path and output folder must be on storage every node sees. The job runs in the folder
# sbatch was called from; ORBITRACE (default build/orbitrace, relative to that folder) is the
# executable. Options on the sbatch command line override the #SBATCH lines below.
#SBATCH --job-name=orbitrace
#SBATCH --cpus-per-task=2
#SBATCH --requeue
# A requeued task appends to its log instead of replacing the previous attempt.
#SBATCH --output=orbitrace-%A_%a.log
#SBATCH --open-mode=append
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: sbatch --array=0-(N-1) render_array.sbatch SCENE PATH OUT_PATTERN [render flags]" >&2
    exit 2
fi
scene=$1 path=$2 out=$3
shift 3
shards=${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array=0-(N-1)}
# The shard index is the task ID, so the array must be exactly 0..N-1 (a %limit is fine).
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((shards - 1))}" != $((shards - 1)) ]; then
    echo "render_array: the array must be --array=0-$((shards - 1)) (got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}, ${shards} tasks)" >&2
    exit 2
fi
echo "render_array: job ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} (restart ${SLURM_RESTART_COUNT:-0}) on $(hostname -s): shard ${SLURM_ARRAY_TASK_ID}/${shards}"
# exec: orbitrace itself receives scancel's/preemption's SIGTERM, stops between tiles, writes no
# partial frame and exits 130; the requeued task's --resume skips the frames already written.
# The user's own --threads wins over the task's CPU count, and --overwrite (or --resume=strict)
# over the default --resume: passing either through submit.sh must not make every task fail on a
# repeated or contradictory flag.
resume=(--resume) threads=(--threads "${SLURM_CPUS_PER_TASK:-0}")
for a in "$@"; do
    case $a in
        --overwrite|--resume|--resume=*) resume=() ;;
        --threads|--threads=*) threads=() ;;
    esac
done
exec "${ORBITRACE:-build/orbitrace}" render "$scene" --path "$path" --out "$out" \
    --shard "${SLURM_ARRAY_TASK_ID}/${shards}" "${resume[@]}" "${threads[@]}" "$@"
