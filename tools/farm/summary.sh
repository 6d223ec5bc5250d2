#!/usr/bin/env bash
# The last step of a farm render: a contact sheet of the sequence and a summary of what was
# rendered (frames done, seconds per frame from each EXR's orbitrace:renderSeconds attribute,
# missing or unreadable frames). tools/farm/submit.sh submits it as a job that starts after every
# array task succeeded; it also runs by hand on any machine that sees the output folder:
#
#   tools/farm/summary.sh PATH.json 'OUT/frame_####.exr' [--scene SCENE] [the render flags: --frames ...]
#
# Writes OUT/contact_sheet.png and OUT/summary.txt (also printed). Exit 0 when every expected
# frame is there and readable, 1 otherwise, 2 for bad arguments. Needs ORBITRACE (default
# build/orbitrace) and iinfo (openimageio-tools).
#SBATCH --job-name=orbitrace-summary
#SBATCH --cpus-per-task=1
#SBATCH --output=orbitrace-summary-%j.log
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: summary.sh PATH OUT_PATTERN [render flags]" >&2
    exit 2
fi
campath=$1 pattern=$2
shift 2
orbitrace=${ORBITRACE:-build/orbitrace}
outdir=$(dirname -- "$pattern")

# The frames to expect, and their files, come from orbitrace itself (`orbitrace frames`, the
# selection `orbitrace render` makes from the same flags), never from parsing the path here.
# A glTF animation path needs the scene: submit.sh passes --scene SCENE.
frame_flags=() scene_flag=()
while [ $# -gt 0 ]; do
    case $1 in
        --frames|--frame|--frame-offset|--fps) frame_flags+=("$1" "${2:-}"); shift ;;
        --frames=*|--frame=*|--frame-offset=*|--fps=*) frame_flags+=("$1") ;;
        --scene) scene_flag=(--scene "${2:-}"); shift ;;
        --scene=*) scene_flag=("$1") ;;
    esac
    shift
done
if [[ $campath == gltf || $campath == gltf:* ]]; then
    [ ${#scene_flag[@]} -gt 0 ] || { echo "summary: a glTF animation path ($campath) needs --scene SCENE to know its frames" >&2; exit 2; }
else
    scene_flag=()  # a path file holds its frames itself
fi
list=$("$orbitrace" frames "$campath" "${scene_flag[@]}" "${frame_flags[@]}" --out "$pattern") || {
    echo "summary: cannot list the frames of $campath (orbitrace frames failed)" >&2
    exit 2
}
frames=() files=()
while IFS=$'\t' read -r num file; do
    frames+=("$num")
    files+=("$file")
done <<<"$list"
range="${frame_flags[*]:-all frames}"

table="" done=0 missing=() unreadable=()
for i in "${!frames[@]}"; do
    f=${frames[$i]} file=${files[$i]}
    if [ ! -e "$file" ]; then missing+=("$f"); continue; fi
    secs=$(iinfo -v "$file" 2>/dev/null | sed -n 's/^ *orbitrace:renderSeconds: *//p')
    if [ -z "$secs" ]; then unreadable+=("$f"); continue; fi
    done=$((done + 1))
    table+="$f $secs"$'\n'
done
stats=$(printf '%s' "$table" | awk 'NF == 2 { t += $2; if (n == 0 || $2 < mn) { mn = $2; fmn = $1 }
    if (n == 0 || $2 > mx) { mx = $2; fmx = $1 } n++ }
    END { if (n) printf "total %.3f s, mean %.3f s/frame, min %.3f s (frame %d), max %.3f s (frame %d)", t, t / n, mn, fmn, mx, fmx
          else printf "no frames" }')
temps=$(find "$outdir" -maxdepth 1 -name '.*.tmp-*' 2>/dev/null | wc -l)

sheet="$outdir/contact_sheet.png" sheet_status=written
if [ "$done" -eq 0 ] || ! "$orbitrace" preview "$pattern" --contact-sheet "$sheet" >"$outdir/.contact_sheet.log" 2>&1; then
    sheet_status="FAILED ($(tail -n1 "$outdir/.contact_sheet.log" 2>/dev/null || echo 'no frames'))"
fi
rm -f "$outdir/.contact_sheet.log"
failures=$(( ${#missing[@]} + ${#unreadable[@]} ))

{
    echo "orbitrace farm summary, $(date -u +%Y-%m-%dT%H:%M:%SZ)${SLURM_JOB_ID:+, job $SLURM_JOB_ID (after array ${FARM_ARRAY_JOB_ID:-?})}"
    echo "output:          $pattern"
    echo "frames done:     $done of ${#frames[@]} (${range:-?})"
    echo "render time:     $stats"
    echo "contact sheet:   $sheet: $sheet_status"
    echo "failures:        $failures"
    [ ${#missing[@]} -eq 0 ] || echo "missing frames:  ${missing[*]}"
    [ ${#unreadable[@]} -eq 0 ] || echo "unreadable:      ${unreadable[*]} (no orbitrace:renderSeconds; not an orbitrace EXR?)"
    [ "$temps" -eq 0 ] || echo "stray temporary files: $temps (from killed writers; --resume removes them)"
    echo "frame  renderSeconds"
    printf '%s' "$table" | awk 'NF == 2 { printf "%5d  %s\n", $1, $2 }'
} | tee "$outdir/summary.txt"
[ "$failures" -eq 0 ]
