#!/usr/bin/env bash
# Renders a camera-path sequence on a Slurm cluster with two submissions:
#   1. a job array of N tasks, task K rendering shard K/N (tools/farm/render_array.sbatch);
#   2. a job that starts once every task succeeded (--dependency=afterok) and writes
#      OUT/contact_sheet.png and OUT/summary.txt (tools/farm/summary.sh).
#
#   tools/farm/submit.sh SCENE PATH.json 'OUT/frame_####.exr' N [render flags]
#
# Run it from the folder the jobs should run in (relative paths are resolved there, on every
# node); scene, path and OUT must be on storage all nodes see. Logs go to OUT/logs/.
# Environment: ORBITRACE (executable, default build/orbitrace), FARM_SBATCH_ARGS (extra sbatch
# options for both jobs, e.g. "--partition=gpu --cpus-per-task=8"), FARM_DEPENDENCY (afterok,
# or afterany to get a summary listing the missing frames even when a task failed).
# Prints "ARRAY_JOB_ID SUMMARY_JOB_ID" on stdout.
set -euo pipefail
if [ $# -lt 4 ]; then
    echo "usage: submit.sh SCENE PATH OUT_PATTERN N [render flags]" >&2
    exit 2
fi
scene=$1 campath=$2 pattern=$3 shards=$4
shift 4
here=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd)
orbitrace=${ORBITRACE:-build/orbitrace}
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "submit: N must be a positive integer, got '$shards'" >&2; exit 2; }
[ -x "$orbitrace" ] || { echo "submit: $orbitrace is not executable (build it, or set ORBITRACE)" >&2; exit 2; }
for f in "$scene" "$campath"; do
    [ "$f" = gltf ] || [[ $f == gltf:* ]] || [ -f "$f" ] || { echo "submit: $f does not exist" >&2; exit 2; }
done
outdir=$(dirname -- "$pattern")
mkdir -p -- "$outdir/logs"
export ORBITRACE=$orbitrace  # sbatch passes the environment on to the jobs
read -r -a extra <<<"${FARM_SBATCH_ARGS:-}"

array=$(sbatch --parsable --array="0-$((shards - 1))" --output="$outdir/logs/orbitrace-%A_%a.log" \
    "${extra[@]}" "$here/render_array.sbatch" "$scene" "$campath" "$pattern" "$@")
array=${array%%;*}
summary=$(FARM_ARRAY_JOB_ID=$array sbatch --parsable --dependency="${FARM_DEPENDENCY:-afterok}:$array" \
    --kill-on-invalid-dep=no --output="$outdir/logs/orbitrace-summary-%j.log" \
    "${extra[@]}" "$here/summary.sh" "$campath" "$pattern" --scene "$scene" "$@")
summary=${summary%%;*}
echo "submit: array job $array ($shards tasks), summary job $summary after ${FARM_DEPENDENCY:-afterok}:$array" >&2
echo "submit: watch with: squeue -j $array,$summary; summary in $outdir/summary.txt" >&2
echo "$array $summary"
