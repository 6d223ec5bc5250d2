#!/usr/bin/env bash
# Renders one camera-path sequence as a Slurm job array: task K of N renders the frames
# f with f mod N == K (--shard K/N), and --resume makes a requeued or preempted task pick up
# where it stopped (finished frames are atomic and skipped; a half-written one never exists).
#
#   sbatch --array=0-7 tools/farm/render_array.sbatch SCENE PATH.json 'OUT/frame_####.exr' [render flags]
#
# Scene, path and output folder must be on storage every node sees.
#SBATCH --job-name=orbitrace
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --output=orbitrace-%A_%a.log
set -euo pipefail
scene=$1 path=$2 out=$3
shift 3
shards=${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array=0-(N-1)}
exec "${ORBITRACE:-build/orbitrace}" render "$scene" --path "$path" --out "$out" \
    --shard "${SLURM_ARRAY_TASK_ID}/${shards}" --resume --threads "${SLURM_CPUS_PER_TASK:-0}" "$@"
